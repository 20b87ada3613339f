"""summary.py --verify finds each killed_after verdict's statement where its mutant was made:
whole lines only, inside the named function, at the statement's own indentation, the named
occurrence; plant.py replaces that one site; a verdict of a deleted module is reported as
historical; a test that no longer exists is not taken for a kill."""
from __future__ import annotations

import importlib.util
import json
import textwrap
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent / "mutation"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(f"_mutation_{name}", HERE / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


summary = _load("summary")
plant = _load("plant")

# a statement that is the first part of two others in the same function (fdm/sensors.py's
# `extra += e.magnitude`), and try statements at two indentations (ftcbed/campaign/store.py)
SENSOR = textwrap.dedent('''\
    def sample(e, t, n):
        extra = 0.0
        if e.kind == "bias":
            extra += e.magnitude
        elif e.kind == "drift":
            extra += e.magnitude * t
        elif e.kind == "noise":
            extra += e.magnitude * n
        return extra
    ''')

STORE = textwrap.dedent('''\
    class Store:
        def read(self, p):
            try:
                x = p.read()
            except OSError:
                x = None
            return x


    def outcome(g):
        try:
            t0 = g.clock()
        except OSError:
            t0 = 0.0
        try:
            out = g()
        except KeyError as e:
            out = {"status": "timeout", "error": str(e)}
        except Exception as e:         # this run's failure
            out = {"status": "error", "error": str(e)}
        return out
    ''')

TRY_BEFORE = textwrap.dedent('''\
    try:
        out = g()
    except KeyError as e:
        out = {"status": "timeout", "error": str(e)}
    except Exception as e:         # this run's failure
        out = {"status": "error", "error": str(e)}''')


def _changed_lines(a: str, b: str) -> list[int]:
    la, lb = a.split("\n"), b.split("\n")
    assert len(la) == len(lb)
    return [i + 1 for i, (x, y) in enumerate(zip(la, lb)) if x != y]


def test_a_statement_that_begins_two_others_is_planted_on_its_own_line_only():
    e = {"function": "sample", "before": "extra += e.magnitude", "after": "extra = e.magnitude"}
    line, old, new = summary.site(SENSOR, e)
    assert (line, old, new) == (4, "        extra += e.magnitude", "        extra = e.magnitude")
    with pytest.raises(ValueError, match="3 times"):      # the text alone: three places
        plant.planted(SENSOR, old, new)
    out = plant.planted(SENSOR, old, new, line)
    assert _changed_lines(SENSOR, out) == [4]
    assert out.split("\n")[3] == "        extra = e.magnitude"
    with pytest.raises(ValueError, match="does not compile"):  # at another indentation
        plant.planted(SENSOR, old, new.strip(), line)


def test_an_except_handler_keyed_as_its_try_is_planted_in_that_try():
    after = TRY_BEFORE.replace('"status": "error"', '"XXstatusXX": "error"')
    e = {"function": "outcome", "before": TRY_BEFORE, "after": after}
    line, old, new = summary.site(STORE, e)
    assert line == 15               # not the first `try:` of the file (3) nor of outcome (11)
    assert old == textwrap.indent(TRY_BEFORE, "    ")
    out = plant.planted(STORE, old, new, line)
    assert _changed_lines(STORE, out) == [20]
    assert out.split("\n")[19] == '        out = {"XXstatusXX": "error", "error": str(e)}'
    compile(out, "store.py", "exec")


def test_the_named_occurrence_and_function_choose_among_equal_statements():
    src = textwrap.dedent('''\
        def f(fdm):
            fdm["a"] = 0.0
            x = 1
            fdm["a"] = 0.0


        def g(fdm):
            fdm["a"] = 0.0
        ''')
    e = {"function": "f", "before": 'fdm["a"] = 0.0', "after": 'fdm["XXaXX"] = 0.0'}
    with pytest.raises(LookupError, match=r"2 sites in f \(lines 2, 4\)"):
        summary.site(src, e)
    assert summary.site(src, {**e, "occurrence": 2})[0] == 4
    assert summary.site(src, {**e, "occurrence": 1})[0] == 2
    assert summary.site(src, {**e, "function": "g"})[0] == 8
    with pytest.raises(LookupError, match="occurrence 3 of 2"):
        summary.site(src, {**e, "occurrence": 3})
    with pytest.raises(LookupError, match="no function h"):
        summary.site(src, {**e, "function": "h"})


def test_a_dropped_decorator_is_found_with_its_function_and_methods_by_qualified_name():
    src = textwrap.dedent('''\
        @kernel
        def sat(z, k):
            return z


        class S:
            def sat(self, z):
                return z
        ''')
    e = {"function": "sat", "before": "@kernel\ndef sat(z, k):", "after": "def sat(z, k):"}
    line, old, new = summary.site(src, e)
    assert (line, old, new) == (1, "@kernel\ndef sat(z, k):", "def sat(z, k):")
    m = {"function": "S.sat", "before": "return z", "after": "return None"}
    assert summary.site(src, m)[:2] == (8, "        return z")


def test_a_test_that_no_longer_exists_is_named_not_taken_for_a_kill():
    found = {"tests/test_a.py::test_one", "tests/test_a.py::test_two[x-1]"}
    e = {"test": "tests/test_a.py -k \"one or two\"",
         "args": ["tests/test_a.py", "-k", "one or two"]}
    assert summary.node_ids(e) == ["tests/test_a.py"]
    assert summary.missing(["tests/test_a.py", "tests/test_a.py::test_one",
                            "tests/test_a.py::test_two", "tests/test_a.py::test_gone",
                            "tests/test_b.py"], found) == ["tests/test_a.py::test_gone",
                                                           "tests/test_b.py"]


def test_the_verdicts_of_a_deleted_module_are_reported_as_historical(tmp_path, monkeypatch,
                                                                      capsys):
    (tmp_path / "old.json").write_text(json.dumps(
        {"name": "old", "module": "controller/no_such_module.py",
         "keyed_at": "7a8dd5cb7e15139bb3a14ef853756c2c6f815608", "survivors": []}))
    entry = {"function": "sat", "before": "w = eps / k", "after": "w = eps * k",
             "test": "tests/test_filters.py::test_x"}
    monkeypatch.setattr(summary, "load", lambda kind: {"old": [entry, entry]})
    assert summary.verify(tmp_path, {"old"}) == 0
    out = capsys.readouterr().out.splitlines()
    assert [x.split(":")[0] for x in out[:2]] == ["HIST `old` sat"] * 2
    assert "module deleted, historical (controller/no_such_module.py measured at 7a8dd5cb7e" \
        in out[0]
    assert out[-1] == ("0 killed_after entries fail their tests on the planted mutant, 0 do "
                       "not (FAIL), 2 historical (module deleted, not planted)")
