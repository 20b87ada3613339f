"""A plug-in that does not import is one line naming its own file and line
(docs/extending.md): a SyntaxError at the offending line, any other exception at the
plug-in's deepest frame (not importlib's, numpy's or ftcbed's), exit 2."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

from ftcbed.cli.common import ExitCode
from ftcbed.cli.main import main

ROOT = Path(__file__).resolve().parents[1]

SOURCES = {
    "syntax": ("x = 1\n\n\ndef f(:\n    pass\n", 4, "SyntaxError: invalid syntax"),
    "numpy": ("import numpy as np\n\n\ndef helper():\n    return np.zeros('bad')\n\n\n"
              "X = helper()\n", 5, "TypeError: "),
    "helper": ("import {helper}\n", 2, "ValueError: from the helper"),
    "exit": ("import sys\nsys.exit(3)\n", 2, "SystemExit: sys.exit(3)"),
}


@pytest.mark.parametrize("kind", sorted(SOURCES))
def test_import_failure_names_the_plugins_file_and_line(tmp_path, capsys, monkeypatch, kind):
    src, line, what = SOURCES[kind]
    mod = f"c_imp_{kind}"
    helper = f"{mod}_helper"
    (tmp_path / f"{helper}.py").write_text("x = 0\nraise ValueError('from the helper')\n")
    (tmp_path / f"{mod}.py").write_text(src.format(helper=helper))
    (tmp_path / "p.yaml").write_text((ROOT / "examples" / "pitch-pi.yaml").read_text())
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        rc = main(["run", "p.yaml", "--plant", "ideal", "--controller", f"{mod}:Law",
                   "--out", "o"])
    finally:
        for m in (mod, helper):
            sys.modules.pop(m, None)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == ExitCode.BAD_INPUT and len(err) == 1, err
    where = tmp_path / (f"{helper}.py" if kind == "helper" else f"{mod}.py")
    assert f"importing {mod!r} failed: {where}:{line}: {what}" in err[0], err[0]
    assert "frozen" not in err[0] and "importlib" not in err[0]
    assert not (tmp_path / "o").exists()
