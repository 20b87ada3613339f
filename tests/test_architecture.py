"""The import graph of the ftcbed namespace, read from the sources with ast (imports inside
functions count, so a lazy import cannot hide a dependency):

- no circle between ftcbed modules;
- ftcbed.controller (controller/) imports no jsbsim, and from the rest of ftcbed only
  ftcbed.fdm.paper_model, ftcbed.fdm.plant, ftcbed.resources and the kernel decorator
  ftcbed.fdm.jit;
- ftcbed.fdm (fdm/) imports nothing from ftcbed.controller or the orchestration (ftcbed.*
  outside fdm/ and controller/), ftcbed.resources excepted;
- no code, test, example, bench or validation script imports the top-level names `fdm` or
  `controller` (installed, ftcbed has only the one namespace; a user's controller.py is
  theirs). docs/architecture.md.
"""
from __future__ import annotations

import ast
import functools
import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# dotted package -> source folder (setuptools' package-dir in pyproject.toml)
PACKAGES = {"ftcbed": ROOT / "ftcbed", "ftcbed.fdm": ROOT / "fdm",
            "ftcbed.controller": ROOT / "controller"}
# ftcbed.fdm.jit: the compiled-or-Python kernel decorator the laws' kernels share with the
# plants' (it imports nothing of ftcbed but ftcbed.resources)
CONTROLLER_MAY_IMPORT = ("ftcbed.controller", "ftcbed.fdm.paper_model", "ftcbed.fdm.lateral_hold",
                         "ftcbed.fdm.plant",
                         "ftcbed.resources", "ftcbed.fdm.jit")
FDM_MAY_IMPORT = ("ftcbed.fdm", "ftcbed.resources")
SCRIPT_FOLDERS = ("ftcbed", "fdm", "controller", "tests", "examples", "bench", "validation")


def modules(packages=PACKAGES) -> dict[str, Path]:
    """Dotted module name -> source file, for every .py file of the namespace."""
    out: dict[str, Path] = {}
    for top, folder in packages.items():
        for f in sorted(folder.rglob("*.py")):
            rel = f.relative_to(folder).with_suffix("").parts
            name = ".".join((top, *rel)).removesuffix(".__init__")
            out.setdefault(name, f)
    return out


@functools.lru_cache(maxsize=None)
def _tree(path: str, text: str) -> ast.Module:
    """ast.parse of one file's text, once per (file, text) in this process: four tests read
    the product modules (the graph, the top-level names, the local imports, the docstrings);
    keyed by the text, so a file written anew is parsed anew. Read only, never changed."""
    return ast.parse(text, path)


def imported_names(path: Path, module: str | None = None) -> list[tuple[str, int]]:
    """(dotted name, line) of everything `path` imports, anywhere in the file; `from a import
    b` gives 'a.b' (a module or a name in a). Relative imports resolved against `module`."""
    tree = _tree(str(path), path.read_text())
    is_pkg = path.name == "__init__.py"
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                assert module is not None, f"{path}:{node.lineno}: relative import"
                parts = module.split(".")
                parts = parts if is_pkg else parts[:-1]
                parts = parts[:len(parts) - (node.level - 1)]
                base = ".".join(parts + ([base] if base else []))
            out += [(f"{base}.{a.name}" if a.name != "*" else base, node.lineno)
                    for a in node.names]
    return out


def graph(mods: dict[str, Path]) -> dict[str, dict[str, int]]:
    """module -> {ftcbed module it imports: line}. `from pkg import name` is an edge to the
    module pkg.name if there is one, else to pkg."""
    g: dict[str, dict[str, int]] = {}
    for name, path in mods.items():
        edges: dict[str, int] = {}
        for target, line in imported_names(path, name):
            while target and target not in mods:
                target = target.rpartition(".")[0]
            if target and target != name:
                edges.setdefault(target, line)
        g[name] = edges
    return g


def circles(g: dict[str, dict[str, int]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in g.get(v, {}):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    import sys
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10 * len(g) + 100))
    try:
        for v in sorted(g):
            if v not in index:
                visit(v)
    finally:
        sys.setrecursionlimit(limit)
    return sorted(out)


def _cycle_text(g, comp: list[str]) -> str:
    """The component's edges, 'a -> b (a's file:line)'."""
    mods = modules()
    inside = set(comp)
    return "; ".join(f"{a} -> {b} ({mods[a].relative_to(ROOT)}:{line})"
                     for a in comp for b, line in g[a].items() if b in inside)


@pytest.fixture(scope="module")
def the_graph():
    return graph(modules())


def test_the_graph_sees_imports_inside_functions(tmp_path):
    """A local import is an edge; a two-module circle through one is found."""
    pkg = tmp_path / "p"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("import p.b\n")
    (pkg / "b.py").write_text("def f():\n    from p import a\n    from . import c\n")
    (pkg / "c.py").write_text("X = 1\n")
    g = graph(modules({"p": pkg}))
    assert g["p.b"] == {"p.a": 2, "p.c": 3}
    assert circles(g) == [["p.a", "p.b"]]


def test_no_import_circle(the_graph):
    found = circles(the_graph)
    assert not found, "import circles: " + " | ".join(_cycle_text(the_graph, c) for c in found)


def _outside(g, prefix: str, allowed: tuple[str, ...]) -> list[str]:
    mods = modules()
    return [f"{mods[a].relative_to(ROOT)}:{line}: imports {b}"
            for a, edges in sorted(g.items()) if a == prefix or a.startswith(prefix + ".")
            for b, line in edges.items()
            if not any(b == ok or b.startswith(ok + ".") for ok in allowed)]


def test_controller_imports_only_the_model_terms(the_graph):
    """ftcbed.controller: no jsbsim, and of ftcbed only the paper's model terms, the plant
    protocol's types, the package data and the kernel decorator."""
    bad = _outside(the_graph, "ftcbed.controller", CONTROLLER_MAY_IMPORT)
    for name, path in modules().items():
        if name.startswith("ftcbed.controller"):
            bad += [f"{path.relative_to(ROOT)}:{line}: imports {t}"
                    for t, line in imported_names(path, name) if t.split(".")[0] == "jsbsim"]
    assert not bad, "\n".join(bad)


def test_fdm_imports_nothing_above_it(the_graph):
    """ftcbed.fdm: nothing from ftcbed.controller or the orchestration."""
    bad = _outside(the_graph, "ftcbed.fdm", FDM_MAY_IMPORT)
    assert not bad, "\n".join(bad)


def test_nothing_imports_top_level_fdm_or_controller():
    bad = []
    for folder in SCRIPT_FOLDERS:
        for f in sorted((ROOT / folder).rglob("*.py")):
            if "/.venv/" in f.as_posix():
                continue
            for t, line in imported_names(f, _module_of(f)):
                if t.split(".")[0] in ("fdm", "controller"):
                    bad.append(f"{f.relative_to(ROOT)}:{line}: imports {t}")
    assert not bad, "\n".join(bad)


def test_the_checkout_folders_are_not_packages_in_the_test_session():
    """`import fdm` and `import controller` fail here too (tests import ftcbed.* only; the
    checkout's scripts load by path, tests/scripts.py): a test cannot pass by reaching a
    module under a second name."""
    for name in ("fdm", "controller", "validation", "bench", "examples"):
        spec = importlib.util.find_spec(name)
        if spec is None:
            continue
        # a plug-in test's own `controller.py` (tmp_path) may be imported by that name:
        # only the checkout's folder is a defect
        where = [spec.origin, *(spec.submodule_search_locations or ())]
        assert not any(w and Path(w).resolve().is_relative_to((ROOT / name).resolve())
                       for w in where), (name, where)


def _module_of(f: Path) -> str | None:
    for top, folder in PACKAGES.items():
        if f.is_relative_to(folder):
            rel = f.relative_to(folder).with_suffix("").parts
            return ".".join((top, *rel))
    return None


def local_imports_without_reason(path: Path) -> list[int]:
    """Lines of the imports inside functions of `path` whose statement carries no
    `# lazy: <reason>` comment (an optional dependency or the start-up budget)."""
    text = path.read_text()
    lines = text.splitlines()
    out = []

    def visit(node, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inside = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            if in_function and isinstance(child, (ast.Import, ast.ImportFrom)):
                seg = lines[child.lineno - 1:child.end_lineno]
                if not any(re.search(r"# lazy: \S", s) for s in seg):
                    out.append(child.lineno)
            visit(child, inside)

    visit(_tree(str(path), text), False)
    return out


def test_every_local_import_says_why_it_is_local(tmp_path):
    """An import inside a function of the product packages carries `# lazy: <reason>`;
    every other import is at the top of its module (docs/architecture.md)."""
    planted = tmp_path / "m.py"
    planted.write_text("import os\n\ndef f():\n    import json  # lazy: start-up budget\n"
                       "    import csv\n    return os, json, csv\n")
    assert local_imports_without_reason(planted) == [5]
    bad = [f"{path.relative_to(ROOT)}:{line}" for path in modules().values()
           for line in local_imports_without_reason(path)]
    assert not bad, "local imports without a `# lazy:` reason: " + ", ".join(bad)


MAX_MODULE_DOCSTRING_LINES = 25     # "a screen at most" (house rule 6)


def long_module_docstrings(paths) -> list[str]:
    """'file: n lines' for each module whose docstring is over MAX_MODULE_DOCSTRING_LINES."""
    out = []
    for path in paths:
        doc = ast.get_docstring(_tree(str(path), path.read_text()), clean=False)
        n = len(doc.splitlines()) if doc else 0
        if n > MAX_MODULE_DOCSTRING_LINES:
            out.append(f"{path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}: {n} lines")
    return out


def test_module_docstrings_are_a_screen_at_most(tmp_path):
    """Every module of the product packages has a docstring of at most 25 lines (the detail
    and any measurement go to docs/)."""
    planted = tmp_path / "long.py"
    planted.write_text('"""' + "line\n" * 26 + '"""\n')
    assert long_module_docstrings([planted]) == [f"{planted}: 26 lines"]
    bad = long_module_docstrings(modules().values())
    assert not bad, "module docstrings over a screen: " + ", ".join(bad)
