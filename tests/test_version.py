"""The version: pyproject.toml's, read from the installed metadata when asked (`import
ftcbed` stays light: the start-up budget)."""
from __future__ import annotations

import subprocess
import sys
from importlib.metadata import version

import ftcbed
from ftcbed.cli.main import main


def test_version_is_the_distributions(capsys):
    assert ftcbed.__version__ == version("ftcbed")
    assert main(["--version"]) == 0
    assert capsys.readouterr().out == f"ftcbed {version('ftcbed')}\n"


def test_import_ftcbed_reads_no_metadata():
    code = "import sys, ftcbed; print('importlib.metadata' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
