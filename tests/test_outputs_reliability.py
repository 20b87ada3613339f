"""Nothing lost, nothing misreported (issue 15, items 2, 5, 6, 9, 10): ground impact on
JSBSim, output folders written as a unit, output errors with their own exit code, symlinks
not followed, SIGINT / SIGTERM leave the outputs of what flew marked partial.
Each test fails on the code before the fix (stated per test)."""
from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ftcbed.cli.main import main
from ftcbed.flight.record import Record

ROOT = Path(__file__).resolve().parent.parent
MINI = ROOT / "tests" / "data" / "mini.yaml"
# the interrupted flights: an hour on the ideal plant with Python kernels (about 30 s of CPU
# here, 10 times the few seconds before the signal; compiled it would be over in ~3 s)
LONG_S = 3600.0
SLOW_ENV = dict(os.environ, FTCBED_JIT="0")
CALM = ROOT / "scenarios" / "paper-calm.yaml"


def _run(*args) -> int:
    return main([str(a) for a in args])


def test_ground_impact_is_detected_on_jsbsim(tmp_path):
    """Before: the gear held the aircraft above ground_altitude_m 0 and it slid for 9.5 s,
    reported 'completed', exit 0. Now the gear contact ends the flight (measured 5.55 s)."""
    out = tmp_path / "gi"
    code = _run("run", CALM, "--set", "initial.altitude_m=30", "--set", "reference.initial_deg=-15",
                "--set", "reference.segments=[]", "--set", "faults=[]", "--set", "duration_s=15",
                "--out", out, "--no-figures")
    assert code == 1
    rec = Record.load(out / "record.npz")
    assert rec.meta.exit_status == "ground_impact"
    assert 3.0 < rec.meta.exit_time_s < 8.0
    # it hits at speed in a dive, not after a slide: the last recorded climb rate < -2 m/s
    assert rec["climb_rate_mps"][-1] < -2.0


def _old_run_folder(path: Path) -> None:
    path.mkdir()
    (path / "record.npz").write_bytes(b"old record")
    (path / "telemetry.tlog").write_bytes(b"old tlog")
    (path / "fig_gamma.png").write_bytes(b"old figure")


def test_a_run_never_mixes_with_an_older_runs_files(tmp_path):
    """Before: the new record and metrics were written beside the old .tlog and figures."""
    out = tmp_path / "o"
    _old_run_folder(out)
    assert _run("run", MINI, "--out", out, "--no-figures", "--set",
                "outputs.telemetry.enabled=false") == 0
    names = sorted(os.listdir(out))
    assert names == [".ftcbed-run", "metrics.json", "record.npz", "scenario.yaml"]
    assert Record.load(out / "record.npz").meta.exit_status == "completed"
    assert all((p.stat().st_mode & 0o777) == 0o644 for p in out.iterdir())
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".o.")]   # no temp left


def test_an_interrupted_write_leaves_the_old_folder(tmp_path, monkeypatch):
    """Ctrl-C while the files are written: the old folder stays as it was, no temp folder."""
    import ftcbed.outputs.write as outputs
    out = tmp_path / "o"
    _old_run_folder(out)

    def interrupted(folder, *a, **k):
        (Path(folder) / "record.npz").write_bytes(b"half")
        raise KeyboardInterrupt

    monkeypatch.setattr(outputs, "_write_files", interrupted)
    assert _run("run", MINI, "--out", out, "--no-figures") == 130
    assert (out / "record.npz").read_bytes() == b"old record"
    assert (out / "fig_gamma.png").read_bytes() == b"old figure"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]


def test_a_full_disk_is_exit_3_with_one_line_and_no_orphan(tmp_path, monkeypatch, capsys):
    """Before: a traceback, exit 1 ('flight terminated'), and an orphan .tmp file."""
    import ftcbed.outputs.write as outputs
    out = tmp_path / "o"
    _old_run_folder(out)

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(outputs, "save_record", full)
    assert _run("run", MINI, "--out", out, "--no-figures") == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"ftcbed: error: could not write the outputs to {out}/: No space left on device"]
    assert (out / "record.npz").read_bytes() == b"old record"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]


def test_symlinks_in_out_are_not_followed(tmp_path):
    """Before: a symlink record.npz inside --out had its target overwritten."""
    victim = tmp_path / "precious.npz"
    victim.write_bytes(b"keep me")
    out = tmp_path / "o"
    out.mkdir()
    (out / "record.npz").symlink_to(victim)
    assert _run("run", MINI, "--out", out, "--no-figures") == 0
    assert victim.read_bytes() == b"keep me"
    assert not (out / "record.npz").is_symlink()
    # a symlink AT --out is replaced by the folder, its target is left alone
    target = tmp_path / "elsewhere"
    target.mkdir()
    (target / "notes.txt").write_text("mine")
    link = tmp_path / "link"
    link.symlink_to(target)
    assert _run("run", MINI, "--out", link, "--no-figures") == 0
    assert not link.is_symlink() and (link / "record.npz").is_file()
    assert sorted(os.listdir(target)) == ["notes.txt"]


def test_a_folder_of_other_files_is_refused_before_flying(tmp_path, capsys):
    out = tmp_path / "home"
    out.mkdir()
    (out / "thesis.tex").write_text("years of work")
    assert _run("run", MINI, "--out", out, "--no-figures") == 2
    assert "ftcbed did not write (thesis.tex)" in capsys.readouterr().err
    assert sorted(os.listdir(out)) == ["thesis.tex"]


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
@pytest.mark.slow
def test_signals_leave_the_outputs_of_what_flew_marked_partial(tmp_path, sig, code):
    """Before: SIGTERM had no handler (exit -15, nothing written); Ctrl-C wrote nothing."""
    out = tmp_path / "o"
    # an hour of flight as Python kernels (~30 s here): still flying when the signal comes
    p = subprocess.Popen([sys.executable, "-m", "ftcbed.cli", "run", str(MINI), "--set",
                          f"duration_s={LONG_S:g}", "--out", str(out), "--no-figures",
                          "--progress"], env=SLOW_ENV,
                         cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    line = ""
    while time.monotonic() < deadline:        # wait until it is flying
        line = p.stderr.readline()
        if "t =" in line:
            break
    time.sleep(2.0)                           # some seconds of flight
    p.send_signal(sig)
    stdout, err = p.communicate(timeout=120)
    assert p.returncode == code, err
    name = signal.Signals(sig).name
    assert f"interrupted ({name})" in err and "Traceback" not in err
    rec = Record.load(out / "record.npz")
    assert rec.meta.partial and rec.meta.interrupted_by == name
    assert rec.meta.exit_status == "interrupted" and 0 < rec.meta.exit_time_s < LONG_S
    assert np.all(np.isfinite(rec["gamma_rad"]))
    note = (out / "PARTIAL").read_text()
    assert note.startswith(f"This run was interrupted by {name}") and note.endswith(").\n")
    assert note.count("\n") == 1                # one line, ending in a newline
    # the summary says "interrupted" as the README's exit codes do (exit 1 is "terminated")
    assert ": INTERRUPTED at t = " in stdout and "TERMINATED" not in stdout, stdout
    assert json.loads((out / "metrics.json").read_text())["exit_status"] == "interrupted"


def test_compare_never_writes_into_a_folder_of_user_files(tmp_path, capsys):
    out = tmp_path / "notes"
    out.mkdir()
    (out / "n.txt").write_text("mine")
    assert _run("compare", MINI, "--plants", "ideal", "--controllers", "proposed,pid", "--out",
                out, "--no-figures") == 2
    assert "ftcbed did not write (n.txt)" in capsys.readouterr().err
    assert sorted(os.listdir(out)) == ["n.txt"]
    # a run is never written over a compare folder either (it holds more than run outputs)
    cmp_ = tmp_path / "cmp"
    assert _run("compare", MINI, "--plants", "ideal", "--controllers", "proposed,pid", "--out",
                cmp_, "--no-figures") == 0
    assert _run("run", MINI, "--out", cmp_, "--no-figures") == 2
    assert (cmp_ / "comparison.json").is_file()


def test_a_second_compare_does_not_mix_with_the_first(tmp_path):
    out = tmp_path / "cmp"
    assert _run("compare", MINI, "--plants", "ideal", "--controllers", "proposed,fractional",
                "--out", out, "--no-figures") == 0
    assert _run("compare", MINI, "--plants", "ideal", "--controllers", "proposed,pid",
                "--out", out, "--no-figures") == 0
    dirs = sorted(p.name for p in out.iterdir() if p.is_dir())
    assert dirs == ["ideal-pid", "ideal-proposed"]


def test_the_current_folder_is_never_replaced(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert _run("run", MINI, "--out", ".", "--no-figures") == 2
    assert "current folder" in capsys.readouterr().err


@pytest.mark.slow
def test_ctrl_c_stops_a_compare_and_keeps_what_flew(tmp_path):
    """Before: the interrupted run ended, the next one flew its full length, exit 1."""
    out = tmp_path / "c"
    p = subprocess.Popen([sys.executable, "-m", "ftcbed.cli", "compare", str(MINI), "--plants",
                          "ideal", "--controllers", "proposed,pid", "--set",
                          f"duration_s={LONG_S:g}", "--out", str(out), "--no-figures",
                          "--progress"], env=SLOW_ENV,
                         cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and "t =" not in p.stderr.readline():
        pass
    time.sleep(2.0)
    t0 = time.monotonic()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    assert time.monotonic() - t0 < 60            # the second flight (an hour) was not flown
    assert "interrupted (SIGINT) during ideal-proposed" in err
    assert Record.load(out / "ideal-proposed" / "record.npz").meta.partial
    assert not (out / "ideal-pid").exists()


def _signalling_writer(monkeypatch, signals):
    """write_run_outputs that sends itself `signals` (one after another) before writing,
    as a signal landing just after the flight's 100 % would."""
    import ftcbed.flight.fly as fly_mod
    real = fly_mod.write_run_outputs

    def writer(*a, **kw):
        for s in signals:
            os.kill(os.getpid(), s)
        return real(*a, **kw)
    monkeypatch.setattr(fly_mod, "write_run_outputs", writer)


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_after_the_flight_lets_its_outputs_be_written(tmp_path, monkeypatch, capsys,
                                                              sig, code):
    """Before: a signal after the flight (while the record was finished and the folder
    written) abandoned the write: no output folder of a flight that had completed. Now the
    first such signal waits for the outputs, which are complete (no PARTIAL), then exits."""
    _signalling_writer(monkeypatch, [sig])
    out = tmp_path / "o"
    assert _run("run", MINI, "--plant", "ideal", "--out", out, "--no-figures") == code
    assert "Traceback" not in capsys.readouterr().err
    rec = Record.load(out / "record.npz")
    assert rec.meta.exit_status == "completed" and not rec.meta.partial
    assert not (out / "PARTIAL").exists() and (out / "metrics.json").is_file()


def test_a_second_signal_after_the_flight_abandons_the_write(tmp_path, monkeypatch, capsys):
    """docs/cli.md: a second signal while the files are being written abandons the write:
    the earlier folder stays as it was."""
    out = tmp_path / "o"
    assert _run("run", MINI, "--plant", "ideal", "--out", out, "--no-figures") == 0
    before = (out / "record.npz").read_bytes()
    _signalling_writer(monkeypatch, [signal.SIGTERM, signal.SIGTERM])
    assert _run("run", MINI, "--plant", "ideal", "--out", out, "--no-figures",
                "--set", "duration_s=2") == 143
    assert "nothing more was written" in capsys.readouterr().err
    assert (out / "record.npz").read_bytes() == before
