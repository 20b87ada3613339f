"""Product code states what it requires with an explicit error (or `typing.cast` where a
value cannot be None): an `assert` inside a function of fdm/, controller/ or ftcbed/
vanishes under `python -O` and fails with a bare AssertionError otherwise. (Module-level
asserts over constant tables, checked at import, are allowed.)"""
from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PRODUCT = ("fdm", "controller", "ftcbed")


def _asserts_in_functions(path: Path) -> list[int]:
    tree = ast.parse(path.read_text(), str(path))
    lines = []
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            lines += [n.lineno for n in ast.walk(fn) if isinstance(n, ast.Assert)]
    return sorted(set(lines))


def test_no_assert_in_product_functions():
    """Planted: `assert res.outputs is not None` back in campaign/store.py -> listed."""
    found = [f"{p.relative_to(ROOT)}:{line}" for pkg in PRODUCT
             for p in sorted((ROOT / pkg).rglob("*.py")) for line in _asserts_in_functions(p)]
    assert found == [], found
