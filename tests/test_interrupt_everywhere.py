"""SIGINT / SIGTERM end every command the same way (docs/cli.md): exit 130 / 143, one line on
stderr, no traceback, nothing written that looks like a result. The survey stops on an
interrupted flight (it is no row), a signal before the command starts is handled, an
interrupted benchmark writes no benchmark.json, a signal while the command line itself
imports (docs/cli.md) or as the entry hands over to it is the same one line. Each test fails
on the code before the fix (stated per test)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import ftcbed
from ftcbed.cli import main as cli_main
from ftcbed.cli.main import main


def _interrupt_after(seconds_s: float, sig=signal.SIGINT):
    """A ftcbed.fly that delivers `sig` to this process once its flight passes seconds_s."""
    real = ftcbed.fly

    def fly(*a, **kw):
        sent = []

        def progress(t_s, duration_s):
            if t_s >= seconds_s and not sent:
                sent.append(t_s)
                os.kill(os.getpid(), sig)
        return real(*a, progress=progress, **kw)
    return fly


@pytest.mark.slow
@pytest.mark.parametrize("flag", ["--markdown", "--json"])
def test_an_interrupted_survey_flight_is_an_interruption_not_a_row(tmp_path, monkeypatch,
                                                                    capsys, flag):
    """Before: the interrupted flight was a row ('interrupted at 1.0 s'), exit 0, FILE
    rewritten with '0 of 1 fixed-wing aircraft fly'."""
    from ftcbed.campaign import aircraft_survey as sv
    doc = tmp_path / "a.md"
    before = f"# x\n{sv.BEGIN}\nold\n{sv.END}\ntail\n"
    doc.write_text(before)
    monkeypatch.setattr(ftcbed, "fly", _interrupt_after(1.0))
    argv = ["aircraft", "survey", "c172x"] + (["--markdown", str(doc)] if flag == "--markdown"
                                              else ["--json"])
    assert main(argv) == 130
    out, err = capsys.readouterr()
    assert doc.read_text() == before                 # the earlier output kept
    assert out == ""                                 # no table, no JSON document
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert lines == ["ftcbed: interrupted (SIGINT): nothing more was written (an output "
                     "folder is either the earlier one or a complete new one)"], err


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_before_the_command_starts_is_one_line(monkeypatch, capsys, sig, code):
    """Before: the handlers were installed after the parser and a lazy import (numpy's):
    a Ctrl-C in the first second escaped main() as KeyboardInterrupt (a traceback) and a
    SIGTERM ended the process."""
    real = cli_main.build_parser

    def build_parser():
        os.kill(os.getpid(), sig)         # delivered at once: Python runs the handler here
        return real()
    monkeypatch.setattr(cli_main, "build_parser", build_parser)

    def not_handled(signum, frame):       # instead of SIG_DFL, which would end pytest
        raise RuntimeError("the signal reached the handler installed before main()")
    old = signal.signal(signal.SIGTERM, not_handled)
    try:
        code_seen = main(["list"])
    except KeyboardInterrupt:             # the traceback a user saw
        pytest.fail("KeyboardInterrupt escaped main()")
    finally:
        signal.signal(signal.SIGTERM, old)
    assert code_seen == code
    err = capsys.readouterr().err
    assert f"ftcbed: interrupted ({signal.Signals(sig).name})" in err
    assert len([ln for ln in err.splitlines() if ln.strip()]) == 1


ROOT = Path(__file__).resolve().parent.parent
# Runs a `ftcbed` entry with an import hook that raises SIGNAL in this process when MODULE
# starts importing: the signal lands inside the command line's import, every time. MODULE
# "mod:func" instead raises it when mod's func is called (mod imported, the function's body
# not yet run): "ftcbed.cli.main:main" is the hand-over from the entry to the command line.
_SIGNAL_ON_IMPORT = """
import importlib.machinery, runpy, signal, sys
module, sig, how, what = sys.argv[1:5]
hooked, _, hooked_func = module.partition(":")
class SignalOnImport:
    def find_spec(self, name, path=None, target=None):
        if name != hooked:
            return None
        sys.meta_path.remove(self)
        if not hooked_func:
            signal.raise_signal(int(sig))
            return None
        spec = importlib.machinery.PathFinder.find_spec(name, path)
        run = spec.loader.exec_module
        def exec_module(m):
            run(m)
            real = getattr(m, hooked_func)
            def called(*a, **kw):
                signal.raise_signal(int(sig))
                return real(*a, **kw)
            setattr(m, hooked_func, called)
        spec.loader.exec_module = exec_module
        return spec
sys.meta_path.insert(0, SignalOnImport())
sys.argv = ["ftcbed", "validate", "paper-calm"]
if how == "script":
    runpy.run_path(what, run_name="__main__")
elif how == "module":
    runpy.run_module(what, run_name="__main__", alter_sys=True)
else:                                   # "entry": pyproject's [project.scripts] module:function
    mod, func = what.split(":")
    sys.exit(getattr(__import__(mod, fromlist=[func]), func)())
"""


def _declared_entry() -> str:
    """pyproject.toml's `ftcbed` console script, 'module:function'."""
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]["ftcbed"]


@pytest.mark.parametrize("how, what", [
    ("entry", None),                                    # what pyproject declares
    ("script", Path(sys.executable).parent / "ftcbed"),  # the installed console script
    ("module", "ftcbed"), ("module", "ftcbed.cli")])     # python -m ftcbed / ftcbed.cli
@pytest.mark.parametrize("module, sig", [
    ("ftcbed.cli.main", signal.SIGINT),      # the first import of the command line
    ("ftcbed.resources", signal.SIGINT),     # deep inside it (a command module's import)
    ("ftcbed.cli.exits", signal.SIGINT),     # the module the interrupt's line comes from
    ("ftcbed.cli.common", signal.SIGTERM),
    ("ftcbed.cli.main:main", signal.SIGTERM),  # imported, its handlers not yet installed
    ("ftcbed.cli.main:main", signal.SIGINT)])
def test_a_signal_while_the_command_line_imports_is_one_line(how, what, module, sig):
    """Before: the console script was ftcbed.cli.main:main, so the handlers came after that
    module's import: a Ctrl-C then was a KeyboardInterrupt traceback (exit 1) and a SIGTERM
    killed the process (-15); `python -m ftcbed` did not exist. ftcbed.cli.main:main with
    SIGTERM: the entry put SIGTERM back to SIG_DFL before calling that main, so a SIGTERM
    between the two handlers killed the process (-15, no line)."""
    what = _declared_entry() if how == "entry" else str(what)
    if how == "script" and not Path(what).exists():
        pytest.skip("no console script beside this Python (not installed with make install)")
    r = subprocess.run([sys.executable, "-c", _SIGNAL_ON_IMPORT, module, str(int(sig)), how,
                        what], capture_output=True, text=True, cwd=ROOT, timeout=120)
    name = signal.Signals(sig).name
    assert "Traceback" not in r.stderr, r.stderr
    assert r.returncode == (130 if sig == signal.SIGINT else 143), (r.returncode, r.stderr)
    assert [ln for ln in r.stderr.splitlines() if ln.strip()] == [
        f"ftcbed: interrupted ({name}): nothing more was written (an output folder is either "
        "the earlier one or a complete new one)"], r.stderr
    assert r.stdout == ""


def test_the_command_lines_sigterm_reaching_the_entry_is_named_sigterm(monkeypatch, capsys):
    """A SIGTERM that cli.main's own handler turns into Interrupted(SIGTERM) before its try
    (here: while it decides whether to take SIGINT over) reaches the entry. Before: the
    entry named the signal from the ones its own handler had seen (none), so it printed
    'interrupted (SIGINT)' and exited 130."""
    from ftcbed.cli import entry
    real = cli_main.threading_main
    calls = []

    def threading_main():
        calls.append(1)
        if len(calls) == 2:               # cli.main's SIGTERM handler is installed by now
            os.kill(os.getpid(), signal.SIGTERM)
        return real()
    monkeypatch.setattr(cli_main, "threading_main", threading_main)
    monkeypatch.setattr(sys, "argv", ["ftcbed", "list"])
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        code = entry.main()
    finally:                              # the entry leaves both ignored after its line
        for s, h in old.items():
            signal.signal(s, h)
    assert len(calls) >= 2
    assert code == 143
    err = capsys.readouterr().err
    assert [ln for ln in err.splitlines() if ln.strip()] == [
        "ftcbed: interrupted (SIGTERM): nothing more was written (an output folder is either "
        "the earlier one or a complete new one)"], err
