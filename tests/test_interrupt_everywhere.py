"""SIGINT / SIGTERM end every command the same way (docs/cli.md): exit 130 / 143, one line on
stderr, no traceback, nothing written that looks like a result. The survey stops on an
interrupted flight (it is no row), a signal before the command starts is handled, an
interrupted benchmark writes no benchmark.json. Each test fails on the code before the fix
(stated per test)."""
from __future__ import annotations

import os
import signal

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
