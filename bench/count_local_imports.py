"""Count the imports inside functions of the product packages (ftcbed/, fdm/, controller/),
per package, and how many carry a `# lazy: <reason>` comment (bench/results/local_imports_*.txt).

    .venv/bin/python bench/count_local_imports.py [ROOT] [--lines]
"""
from __future__ import annotations

import ast
import collections
import pathlib
import sys


def package_of(rel: pathlib.Path) -> str:
    """'ftcbed/cli', 'ftcbed (top)', 'fdm/jsbsim', 'fdm', 'controller' for a file path."""
    parts = rel.parts
    if parts[0] == "ftcbed":
        return "/".join(parts[:2]) if len(parts) > 2 else "ftcbed (top)"
    if parts[0] == "fdm" and len(parts) > 2:
        return "fdm/" + parts[1]
    return parts[0]


def local_imports(path: pathlib.Path):
    """(line, has a `# lazy:` comment) of each import nested in a function of `path`."""
    text = path.read_text()
    lines = text.splitlines()
    out = []

    def walk(node, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if in_function and isinstance(child, (ast.Import, ast.ImportFrom)):
                seg = " ".join(lines[child.lineno - 1:child.end_lineno])
                out.append((child.lineno, "# lazy:" in seg))
            walk(child, in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)))

    walk(ast.parse(text), False)
    return out


def main(argv: list[str]) -> int:
    args = [a for a in argv if not a.startswith("-")]
    root = pathlib.Path(args[0] if args else ".")
    counts: collections.Counter = collections.Counter()
    lazy: collections.Counter = collections.Counter()
    rows = []
    for pkg in ("ftcbed", "fdm", "controller"):
        for path in sorted((root / pkg).rglob("*.py")):
            rel = path.relative_to(root)
            for line, has_reason in local_imports(path):
                counts[package_of(rel)] += 1
                lazy[package_of(rel)] += has_reason
                rows.append((rel, line, has_reason))
    for k in sorted(counts):
        print(f"{k:22s} {counts[k]:4d}  with '# lazy:' {lazy[k]}")
    print("total", sum(counts.values()), "with lazy", sum(lazy.values()))
    if "--lines" in argv:
        for rel, line, has_reason in rows:
            print(rel, line, has_reason)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
