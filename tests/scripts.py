"""The checkout's scripts (validation/, bench/, examples/) loaded by their own file path for
the tests: the test session imports ftcbed.* only, never the checkout's top-level folders
as packages (tests/conftest.py takes the checkout off sys.path)."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def load_script(relpath: str):
    """The module of the checkout file `relpath` (e.g. 'validation/continuous_reference.py'),
    imported once under its file's stem."""
    path = ROOT / relpath
    name = path.stem
    mod = sys.modules.get(name)
    if mod is not None and Path(getattr(mod, "__file__", "")).resolve() == path:
        return mod
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod
