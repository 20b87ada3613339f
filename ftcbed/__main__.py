"""`python -m ftcbed`: the `ftcbed` command (ftcbed.cli.entry)."""
import sys

from ftcbed.cli.entry import main

sys.exit(main())
