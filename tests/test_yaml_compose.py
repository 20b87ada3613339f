"""The strict loader's two composers give one answer (ftcbed.scenario.config.FAST_LOADER).

libyaml composes the node tree when it is installed; the Python composer parses whatever
libyaml refuses or whatever fails on libyaml's tree. The invariant: for any text, the data,
the line of every key and the error (its whole text) are those of the Python composer
alone. Checked on every YAML file of the repository, on edge cases where the two scanners
differ, and on 200 mutants of the scenarios (the fuzz test's seeded generator: broken YAML,
tabs, control characters, aliases, tags, deep nesting, truncation; 12 000 mutants of seeds
1-4 gave no difference either, FTCBED_FUZZ_N to run more).
"""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from ftcbed.scenario import config
from ftcbed.scenario.config import ConfigError, parse_yaml
from test_validate_fuzz import variants  # noqa: E402  (tests/ is on the path)

ROOT = Path(__file__).resolve().parent.parent
FILES = sorted(p for d in ("scenarios", "examples", "tests", "ftcbed") for p in (ROOT / d).rglob("*.yaml"))

pytestmark = pytest.mark.skipif(config.FAST_LOADER is None, reason="PyYAML without libyaml")


def _answer(text: str, source: str):
    """(data, lines) or the error text; the type of every value is part of the answer."""
    try:
        data, tree = parse_yaml(text, source)
    except ConfigError as e:
        return "error", str(e)
    return "ok", _typed(data), dict(tree.lines)


def _typed(x):
    if isinstance(x, dict):
        return {k: _typed(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_typed(v) for v in x]
    return type(x).__name__, repr(x)


def _both(text: str, source: str, monkeypatch):
    fast = _answer(text, source)
    with monkeypatch.context() as m:
        m.setattr(config, "FAST_LOADER", None)
        slow = _answer(text, source)
    return fast, slow


def test_libyaml_is_used_for_a_scenario(monkeypatch):
    """The fast composer is the one that parses a valid file (no silent fallback)."""
    made = []

    class Spy(config.FAST_LOADER):
        def __init__(self, text):
            made.append(text)
            super().__init__(text)

        def get_single_node(self):
            node = super().get_single_node()
            made.append(node)
            return node

    monkeypatch.setattr(config, "FAST_LOADER", Spy)
    text = (ROOT / "scenarios" / "paper-case15.yaml").read_text()
    parse_yaml(text, "paper-case15.yaml")
    assert len(made) == 2 and made[1] is not None


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_yaml_file_of_the_repository_parses_alike(path, monkeypatch):
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        pytest.skip("not UTF-8: refused before either composer")
    fast, slow = _both(text, str(path), monkeypatch)
    assert fast == slow


def test_mutants_parse_alike(monkeypatch):
    differ = []
    n_ok = n_err = 0
    n = int(os.environ.get("FTCBED_FUZZ_N", "200"))
    for name, text in variants(n, 20261225):
        fast, slow = _both(text, name, monkeypatch)
        if fast != slow:
            differ.append((name, fast, slow))
        n_ok += fast[0] == "ok"
        n_err += fast[0] == "error"
    assert not differ, differ[:3]
    assert n_ok > n // 10 and n_err > n // 10, (n_ok, n_err)   # both answers were compared


@pytest.mark.parametrize("text", [
    "a: 1\nb: [1, 2\n", "a: 1\n\tb: 2\n", "a: &x [*x]\n", "a: !!python/name:os.system x\n",
    "a: 1\na: 2\n", "- a\nb: 1\n", "a: \x7f\n", "a: 'unterminated\n", "<<: *nowhere\n",
    "a: " + "[" * 70 + "]" * 70 + "\n", "%YAML 1.2\n---\na: 1\n", "a: 1\n---\nb: 2\n",
    "? [1, 2]\n: 3\n", "a: 2001-12-14t21:59:43.10-05:00\n", "a: 0o17\nb: 0x1F\nc: 1_000\n",
    "a: .inf\nb: -.nan\nc: yes\nd: ~\n", "",
    # where libyaml accepts what the Python scanner refuses (hence _NOT_FOR_FAST)
    "a: {b: x?y}\n", "a: [b?]\n", "a: 'x'\t\n", "a:\t1\n", "a: {b: 1,\n\tc: 2}\n",
    # where libyaml refuses what the Python scanner accepts (the fallback)
    "a: [b, c:]\n",
])
def test_edge_cases_parse_alike(text, monkeypatch):
    fast, slow = _both(text, "t.yaml", monkeypatch)
    assert fast == slow
