"""`python -m ftcbed.cli`: the `ftcbed` command."""
import sys

from ftcbed.cli.main import main

sys.exit(main())
