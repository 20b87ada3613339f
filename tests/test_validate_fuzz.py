"""Fuzz the scenario loader and `ftcbed validate` with mutants of the project's scenarios
(issue 15: thousands of variants, exit 0 or 2, never a traceback, each under a time bound).

A seeded generator of our own (no extra dependency): each variant is one of the
scenarios/*.yaml files with one to three mutations, either on the parsed data (drop,
rename, duplicate or move a key; change a value's type; extreme numbers; deep nesting;
aliases) or on the text (truncation, tabs, unicode, deleted, duplicated or re-indented
lines, tags, byte noise). Every variant goes through the loader (`load_scenario`): it
returns a Scenario or raises ConfigError, nothing else, and every error line is
'file[:line]: ...' naming the file. Every 8th variant, and every one the loader accepts,
also goes through `ftcbed.cli.main(["validate", path])` in-process: exit 0 or 2, stderr
lines all 'ftcbed: error: ...', never 'Traceback'.

Time bound (a hang guard, not a speed claim): each variant must use under PER_VARIANT_S =
2 s of CPU time (time.process_time, so that a loaded machine does not fail it), and SIGALRM
interrupts a variant still running after HANG_S = 30 s of wall time (a hang fails the test
instead of blocking it). Measured (seed 20261215, 2000 variants): 229 valid, 314 through
`validate` (86 exit 0, 228 exit 2); 25.5 s of CPU in all, the slowest variant 0.36 s of CPU;
on the shared 2-core machine at load average 12 that was 123 s of wall time, hence `slow`.
FTCBED_FUZZ_N and FTCBED_FUZZ_SEED run more or other variants.

Issue 23 adds two fuzzers that run in the fast suite: `test_plugin_behaviour_fuzz`
(FTCBED_FUZZ_PLUGIN_N = 40 seeded plug-in laws, each misbehaving in one method in one way:
an exception of any kind, SystemExit, KeyboardInterrupt, an odd return value, an odd Command
field, odd diagnostics, a chdir, a print, numpy's error state, sys.stdout = None) through
`ftcbed run`: exit 0, 1 or 2, no traceback, a terminated flight with its outputs and one
line naming the method, the process state ftcbed's; and `test_campaign_file_fuzz`
(FTCBED_FUZZ_CAMPAIGN_N = 300 mutants of scenarios/campaigns/envelope-case15.yaml through
`load_campaign`: a Campaign or ConfigError naming the file, each under the time bound).

It found two defects, both fixed: a control character (DEL, 0x7f) escaped as PyYAML's
ReaderError (a traceback: the reader checks the text when the loader is created, outside
the old try), and a 5000-item list printed whole in an error message.
"""
from __future__ import annotations

import contextlib
import copy
import io
import os
import random
import signal
import time
from pathlib import Path

import pytest
import yaml

from ftcbed.cli.main import main
from ftcbed.scenario.config import ConfigError
from ftcbed.scenario.schema import Scenario, load_scenario

ROOT = Path(__file__).resolve().parent.parent
SEEDS = sorted((ROOT / "scenarios").glob("*.yaml"))
N_VARIANTS = int(os.environ.get("FTCBED_FUZZ_N", "2000"))
SEED = int(os.environ.get("FTCBED_FUZZ_SEED", "20261215"))
PER_VARIANT_S = 2.0
HANG_S = 30

EXTREME = [0, -0.0, -1, 1e-300, 5e-324, 1e308, -1e308, 1.7976931348623157e308, 10 ** 30,
           -(10 ** 30), 2 ** 63, 2 ** 32, 2 ** 32 - 1, 3599.999, 3600, 3600.0000001, 20000,
           20001, 49.9, 1e-9, float("nan"), float("inf"), float("-inf"), 0.5, 7, -7]
ODD_VALUES = [None, True, False, "", " ", "yes", "off", "1e3", "1.0e+3", "0x1F", "~", "null",
              "NaN", ".inf", "2025-01-01T00:00:00Z", "2025-01-01", "12:30", [], {}, [1, 2],
              {"a": 1}, "\u00e9l\u00e9vateur", "\u202e\u0000x", "\U0001F600", "a" * 500,
              "../../etc/passwd", "x/y", "a\nb", "\t"]
TEXT_JUNK = ["\t", "\u00a0", "\ufeff", "\u2028", "\U0001F680", "\u0301", ":", "- ", "&a ",
             "*a", "*nosuch", "!!python/object:os.system ", "!!binary ", "!!set ", "<<: ", "{",
             "}", "[", "]", "'", '"', "#", "|", ">", "%YAML 1.2\n", "---\n", "...\n", "? ",
             "\\", "\r", "\x85", "\x7f"]


def _paths(data, prefix=()):
    """Every (path, value) inside parsed YAML data."""
    yield prefix, data
    if isinstance(data, dict):
        for k, v in data.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from _paths(v, prefix + (i,))


def _parent(data, path):
    node = data
    for p in path[:-1]:
        node = node[p]
    return node


def _mutate_data(rng: random.Random, data):
    """One mutation of the parsed scenario, in place (returns the new root)."""
    spots = list(_paths(data))
    path, value = rng.choice(spots)
    op = rng.choice(["drop", "rename", "retype", "extreme", "odd", "nest", "move", "listify",
                     "duplicate_item", "empty", "huge_list"])
    if not path:
        if op in ("retype", "odd"):
            return copy.deepcopy(rng.choice(ODD_VALUES))
        return {"root": data} if op == "nest" else data
    parent, key = _parent(data, path), path[-1]
    if op == "drop":
        del parent[key]
    elif op == "rename" and isinstance(parent, dict):
        k = str(key)
        choices = [k[:-1], k + "s", k.upper(), k.replace("_", ""), k.split("_")[0],
                   k + "_x", "_" + k, k[::-1], "", "\u00e9" + k]
        new = rng.choice(choices)
        parent[new] = parent.pop(key)
    elif op == "retype":
        parent[key] = (str(value) if not isinstance(value, str) else
                       rng.choice([1, 1.5, [value], {value: value}, None, True]))
    elif op == "extreme":
        parent[key] = rng.choice(EXTREME)
    elif op == "odd":
        parent[key] = copy.deepcopy(rng.choice(ODD_VALUES))
    elif op == "nest":
        depth = rng.choice([1, 3, 20, 63, 64, 65, 100])
        v = value
        for _ in range(depth):
            v = rng.choice([[v], {"k": v}])
        parent[key] = v
    elif op == "move":                          # a key at the wrong level
        target_path, target = rng.choice(spots)
        if isinstance(target, dict) and target is not value:
            target[str(key)] = copy.deepcopy(value)
    elif op == "listify":
        parent[key] = [value, copy.deepcopy(value)]
    elif op == "duplicate_item" and isinstance(parent, list):
        parent.insert(key, copy.deepcopy(value))
    elif op == "empty":
        parent[key] = type(value)() if isinstance(value, (dict, list, str)) else None
    elif op == "huge_list":
        parent[key] = [copy.deepcopy(value)] * rng.choice([2, 50, 500])
    return data


def _mutate_text(rng: random.Random, text: str) -> str:
    """One mutation of the YAML text."""
    lines = text.split("\n")
    op = rng.choice(["truncate", "junk", "delete_line", "dup_line", "indent", "swap", "bytes",
                     "dup_key", "alias_bomb", "tab_indent"])
    i = rng.randrange(len(lines))
    if op == "truncate":
        return text[:rng.randrange(len(text) + 1)]
    if op == "junk":
        pos = rng.randrange(len(text) + 1)
        return text[:pos] + rng.choice(TEXT_JUNK) + text[pos:]
    if op == "delete_line":
        del lines[i]
    elif op == "dup_line":
        lines.insert(i, lines[i])
    elif op == "indent":
        lines[i] = " " * rng.choice([1, 2, 3, 4, 7]) + lines[i]
    elif op == "tab_indent":
        lines[i] = "\t" + lines[i].lstrip(" ")
    elif op == "swap":
        j = rng.randrange(len(lines))
        lines[i], lines[j] = lines[j], lines[i]
    elif op == "bytes":
        pos = rng.randrange(len(text) + 1)
        noise = "".join(chr(rng.choice([rng.randrange(32, 127), rng.randrange(0x80, 0x3000)]))
                        for _ in range(rng.randrange(1, 8)))
        return text[:pos] + noise + text[pos:]
    elif op == "dup_key":
        keyed = [k for k, ln in enumerate(lines) if ":" in ln and not ln.lstrip().startswith("#")]
        if keyed:
            k = rng.choice(keyed)
            lines.insert(k + 1, lines[k])
    elif op == "alias_bomb":
        levels = rng.choice([3, 5, 9])
        bomb = ["bomb:", "  - &b0 [x, x, x, x, x, x, x, x, x]"]
        bomb += [f"  - &b{n} [" + ", ".join([f"*b{n - 1}"] * 9) + "]" for n in range(1, levels)]
        lines = bomb + lines
    return "\n".join(lines)


def variants(n: int, seed: int):
    """n (name, text) variants, deterministic for a seed."""
    rng = random.Random(seed)
    texts = {p.name: p.read_text() for p in SEEDS}
    parsed = {name: yaml.safe_load(t) for name, t in texts.items()}
    for k in range(n):
        name = rng.choice(sorted(texts))
        if rng.random() < 0.55:
            data = copy.deepcopy(parsed[name])
            for _ in range(rng.randint(1, 3)):
                data = _mutate_data(rng, data)
            try:
                text = yaml.safe_dump(data, sort_keys=False, allow_unicode=rng.random() < 0.5)
            except (yaml.YAMLError, RecursionError):
                text = texts[name]
            if rng.random() < 0.2:
                text = _mutate_text(rng, text)
        else:
            text = texts[name]
            for _ in range(rng.randint(1, 3)):
                text = _mutate_text(rng, text)
        yield f"{k:05d}-{name}", text


class _Hang(Exception):
    pass


@contextlib.contextmanager
def _hang_guard(seconds: int):
    def on_alarm(signum, frame):
        raise _Hang(f"still running after {seconds} s")
    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _check_loader(path: Path) -> bool:
    try:
        s = load_scenario(path)
    except ConfigError as e:
        text = str(e)
        assert text.split("\n") == [x.text for x in e.errors]
        assert e.errors and (e.where, e.key, e.message) == (
            e.errors[0].where, e.errors[0].key, e.errors[0].message)
        for x in e.errors:
            assert x.where == str(path) or x.where.startswith(f"{path}:"), x.text
            assert x.message.strip(), x.text
        lines = [x.line for x in e.errors if x.line is not None]
        assert lines == sorted(lines)
        return False
    assert isinstance(s, Scenario)
    return True


def _check_cli(path: Path) -> int:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(["validate", str(path)])
    assert rc in (0, 2), (rc, err.getvalue())
    e = err.getvalue()
    assert "Traceback" not in e and "Traceback" not in out.getvalue()
    if rc == 0:
        assert out.getvalue().startswith(f"{path}: ok ("), out.getvalue()
        assert e == "" or all(ln.startswith("ftcbed: note:") for ln in e.splitlines()), e
    else:
        assert e and all(ln.startswith("ftcbed: error: ") for ln in e.splitlines()), e
    return rc


@pytest.mark.slow
def test_validate_fuzz(tmp_path):
    for p in SEEDS:                 # the originals are valid; this also does the one-off imports
        assert _check_loader(p) and _check_cli(p) == 0  # (scipy: ~1 s) outside the timing
    cpu0 = time.process_time()
    n_valid = n_cli = 0
    slowest = (0.0, "")
    outcomes = {0: 0, 2: 0}
    for k, (name, text) in enumerate(variants(N_VARIANTS, SEED)):
        path = tmp_path / f"{name}.yaml"
        try:
            path.write_text(text, encoding="utf-8", errors="surrogatepass")
        except UnicodeEncodeError:
            path.write_bytes(text.encode("utf-8", "replace"))
        t0 = time.process_time()
        try:
            with _hang_guard(HANG_S):
                ok = _check_loader(path)
                if k % 8 == 0 or (ok and k % 3 == 0):
                    outcomes[_check_cli(path)] += 1
                    n_cli += 1
        except BaseException as e:  # report the variant that broke it, then fail
            raise AssertionError(f"variant {name} ({type(e).__name__}: {e}):\n{text[:3000]}") from e
        dt = time.process_time() - t0
        assert dt < PER_VARIANT_S, f"variant {name} took {dt:.2f} s of CPU:\n{text[:3000]}"
        slowest = max(slowest, (dt, name))
        n_valid += ok
        path.unlink()
    print(f"\n{N_VARIANTS} variants: {n_valid} valid, {n_cli} through `validate` "
          f"(exit 0: {outcomes[0]}, exit 2: {outcomes[2]}); slowest {slowest[0]:.3f} s CPU "
          f"({slowest[1]}); {time.process_time() - cpu0:.1f} s CPU in all")
    # the generator must exercise both outcomes, or it tests nothing
    assert n_valid > N_VARIANTS // 50 and outcomes[2] > N_VARIANTS // 20


# ------------------------------------------------------------------ plug-in behaviour (issue 23)

MINI = ROOT / "tests" / "data" / "mini.yaml"
N_PLUGIN = int(os.environ.get("FTCBED_FUZZ_PLUGIN_N", "40"))
N_CAMPAIGN = int(os.environ.get("FTCBED_FUZZ_CAMPAIGN_N", "300"))
CAMPAIGN_SEED = ROOT / "scenarios" / "campaigns" / "envelope-case15.yaml"
_EXC = ["ValueError('x')", "RuntimeError('x')", "KeyError('x')", "SystemExit(0)",
        "SystemExit('bye')", "KeyboardInterrupt()", "GeneratorExit()", "MemoryError()",
        "ZeroDivisionError()", "OverflowError()", "RecursionError()", "StopIteration()",
        "AttributeError('elevator_cmd_rad')", "TypeError('x')", "Exception()"]
_ODD = ["None", "'up'", "(-0.05, 0.5)", "[1.0]", "{}", "float('nan')", "float('inf')",
        "-1e300", "1e308", "True", "2 ** 80", "np.float64(-0.05)", "np.array([1.0, 2.0])",
        "object()", "-0.0", "5e-324"]
_SIDE = ["os.chdir('/')", "print('plug-in output')", "np.seterr(all='raise')",
         "np.float64(1e308) * 10", "sys.stdout = None", "warnings.warn('plug-in warns')",
         "sys.stderr.write('plug-in stderr\\n')"]


def _plugin_source(rng: random.Random) -> str:
    """A law whose one method misbehaves in one way (module docstring of guard.py)."""
    method = rng.choice(["at_import", "init", "reset", "update", "diagnostics"])
    how = rng.choice(["raise", "return", "side", "command"])
    body = {"at_import": "", "init": "pass", "reset": "pass", "update": "pass",
            "diagnostics": "pass"}
    if how == "raise":
        code = f"raise {rng.choice(_EXC)}"
    elif how == "side":
        code = rng.choice(_SIDE)
    elif how == "command" and method == "update":
        code = f"return Command({rng.choice(_ODD)}, {rng.choice(_ODD + ['0.5'])})"
    elif method == "diagnostics":
        code = rng.choice([f"return {v}" for v in _ODD] + [
            f"return Diagnostics(d_hat={rng.choice(_ODD)})",
            f"return Diagnostics(gamma_ref_rad={rng.choice(_ODD)})"])
    else:
        code = f"return {rng.choice(_ODD)}"
    if method in ("at_import",) and code.startswith("return"):
        code = "pass"
    body[method] = code
    return (
        "import math, os, sys, warnings\nimport numpy as np\n"
        "from ftcbed.fdm.plant import Command\nfrom ftcbed.controller.base import Diagnostics\n"
        f"{body['at_import']}\n"
        "class Law:\n"
        "    def __init__(self, setup, params=None):\n"
        "        self.period_s, self.name = setup.period_s, 'fuzz'\n"
        f"        {body['init'] if not body['init'].startswith('return') else 'pass'}\n"
        "    def reset(self):\n"
        f"        {body['reset']}\n"
        "    def update(self, t, o, ref):\n"
        "        if t > 0.2:\n"
        f"            {body['update']}\n"
        "        return Command(-0.05, 0.5)\n"
        "    @property\n"
        "    def diagnostics(self):\n"
        "        if self.ticks > 5:\n"
        f"            {body['diagnostics']}\n"
        "        self.ticks += 1\n"
        "        return Diagnostics()\n"
        "    ticks = 0\n")


@pytest.mark.slow
def test_plugin_behaviour_fuzz(tmp_path, monkeypatch):
    """Seeded misbehaving laws through `ftcbed run`: exit 0, 1 or 2, never a traceback;
    a terminated flight has its outputs and one error line naming the method; the working
    directory, numpy's error state, sys.stdout and sys.stderr stay ftcbed's."""
    import numpy as np
    import sys
    import warnings
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(tmp_path)
    rng = random.Random(SEED)
    seen = {0: 0, 1: 0, 2: 0}
    for k in range(N_PLUGIN):
        name = f"fuzzlaw_{os.getpid()}_{k}"
        src = _plugin_source(rng)
        (tmp_path / f"{name}.py").write_text(src)
        out, err = io.StringIO(), io.StringIO()
        before = (os.getcwd(), np.geterr())
        try:
            with _hang_guard(HANG_S), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                    real = (sys.stdout, sys.stderr)
                    rc = main(["run", str(MINI), "--controller", f"{name}:Law", "--set",
                               "duration_s=1", "--out", f"o{k}", "--no-figures"])
                    assert (sys.stdout, sys.stderr) == real, "stdout/stderr replaced"
        except BaseException as e:
            raise AssertionError(f"law {k} ({type(e).__name__}: {e}):\n{src}") from e
        e, o = err.getvalue(), out.getvalue()
        assert rc in (0, 1, 2), (rc, e, src)
        assert "Traceback" not in e + o, (e, src)
        assert (os.getcwd(), np.geterr()) == before, src
        assert "plug-in output" not in o, src            # a plug-in's print is not stdout
        errors = [ln for ln in e.splitlines() if ln.startswith("ftcbed: error:")]
        if rc == 1:
            assert (tmp_path / f"o{k}" / "record.npz").is_file(), src
            assert len(errors) == 1 and ("failed in" in errors[0]), (e, src)
        if rc == 2:
            assert len(errors) == 1 and not (tmp_path / f"o{k}").exists(), (e, src)
        seen[rc] += 1
    assert seen[1] and seen[2], seen                     # both kinds of failure exercised


@pytest.mark.slow
def test_campaign_file_fuzz(tmp_path):
    """Mutants of a campaign file through load_campaign: a Campaign or ConfigError naming the
    file, nothing else, each under the time bound (the planned size is counted first)."""
    from ftcbed.campaign.sweep import Campaign, load_campaign
    text0 = CAMPAIGN_SEED.read_text().replace("../paper-case15.yaml", str(MINI))
    text0 = text0.replace("set: [duration_s=35]", "set: [duration_s=4]")
    data0 = yaml.safe_load(text0)
    rng = random.Random(SEED + 1)
    n_ok = n_err = 0
    for k in range(N_CAMPAIGN):
        if rng.random() < 0.6:
            data = copy.deepcopy(data0)
            for _ in range(rng.randint(1, 3)):
                data = _mutate_data(rng, data)
            try:
                text = yaml.safe_dump(data, sort_keys=False)
            except (yaml.YAMLError, RecursionError):
                text = text0
        else:
            text = text0
            for _ in range(rng.randint(1, 3)):
                text = _mutate_text(rng, text)
        path = tmp_path / f"c{k:04d}.yaml"
        path.write_text(text, encoding="utf-8", errors="replace")
        t0 = time.process_time()
        try:
            with _hang_guard(HANG_S):
                camp = load_campaign(path)
            assert isinstance(camp, Campaign)
            n_ok += 1
        except ConfigError as e:
            assert all(x.where.startswith((str(path), "--", "flags", "<")) or
                       x.where.startswith(str(MINI)) for x in e.errors), str(e)
            n_err += 1
        except BaseException as e:
            raise AssertionError(f"campaign variant {k} ({type(e).__name__}: {e}):\n"
                                 f"{text[:3000]}") from e
        dt = time.process_time() - t0
        assert dt < 4 * PER_VARIANT_S, f"campaign variant {k} took {dt:.2f} s:\n{text[:3000]}"
    assert n_ok and n_err, (n_ok, n_err)
