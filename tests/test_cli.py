"""The command line: exit codes, errors without tracebacks, nothing written on bad input,
--set reaching the run, terminated flights, compare, and the small commands.

Most calls go through `ftcbed.cli.main([...])` in-process; a few through a subprocess
(`python -m ftcbed.cli`) to prove what reaches a user's terminal.
"""
from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ftcbed.cli.main import main
from ftcbed.flight.compare import SIGNALS
from ftcbed.flight.record import load_record

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))
BROKEN = sorted((ROOT / "tests" / "broken_scenarios").glob("*.yaml"))
CALM = ROOT / "scenarios" / "paper-calm.yaml"
DOUBLET = ROOT / "scenarios" / "doublet-ideal.yaml"
CRASH = ROOT / "scenarios" / "hardover-crash.yaml"
EXPECTED_EXIT = {"hardover-crash.yaml": 1, "aileron-stuck.yaml": 1,   # every other example
                 "c310-engine-out.yaml": 1}                          # completes

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_scenario import expectation  # noqa: E402


def snapshot(folder: Path) -> dict:
    return {str(p.relative_to(folder)): (p.stat().st_mtime_ns, p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.rglob("*"))}


@pytest.fixture
def guarded(tmp_path):
    """An existing output folder holding a sentinel; yields it and checks on exit that
    nothing in it changed and nothing was added."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "SENTINEL").write_text("do not touch\n")
    before = snapshot(out)
    yield out
    assert snapshot(out) == before, "bad input wrote into the output folder"


def assert_figures_read_back(folder: Path, names) -> None:
    """Every figure in `names` is in `folder` (and no other fig_*.png), each a real plot:
    a PNG over 20 kB with more than 100 distinct colours. Measured on a 4 s record:
    29-70 kB and 270-1771 colours per figure; a blank figure of the same size has
    1 colour and about 6 kB."""
    import matplotlib.image as mpimg
    assert sorted(p.name for p in folder.glob("fig_*.png")) == sorted(names)
    for n in names:
        f = folder / n
        assert f.stat().st_size > 20_000, n
        img = mpimg.imread(f)
        assert img.ndim == 3 and img.shape[1] == 1100, (n, img.shape)
        colours = np.unique(img.reshape(-1, img.shape[-1]), axis=0)
        assert len(colours) > 100, (n, len(colours))


def assert_bad_input(rc, capsys, *needles):
    cap = capsys.readouterr()
    assert rc == 2, cap.err
    assert "Traceback" not in cap.err and "Traceback" not in cap.out
    assert cap.err.startswith(("ftcbed: error:", "usage:")), cap.err
    for n in needles:
        assert n in cap.err, f"{n!r} not in {cap.err!r}"
    return cap.err


# ------------------------------------------------------------------ help and flags

@pytest.mark.parametrize("cmd", [[], ["run"], ["compare"], ["validate"], ["plot"], ["list"], ["export"]])
def test_help(cmd, capsys):
    assert main(cmd + ["--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: ftcbed" + (f" {cmd[0]}" if cmd else ""))
    assert len(out.splitlines()) > 5
    if not cmd:
        for sub in ("run", "compare", "validate", "plot", "list", "export"):
            assert f"    {sub} " in out
        assert "exit codes" in out


@pytest.mark.parametrize("argv", [
    [], ["fly", str(CALM)], ["run"], ["run", str(CALM), "--plant", "xplane"],
    ["run", str(CALM), "--seed", "one"], ["compare", str(CALM)], ["export", "r.npz"],
    ["run", str(CALM), "--frobnicate"],
])
def test_bad_flags_exit_2(argv, capsys, guarded):
    if argv[:1] == ["run"] and len(argv) > 2:
        argv = argv + ["--out", str(guarded)]
    assert_bad_input(main(argv), capsys)


# ------------------------------------------------------------------ the broken corpus

@pytest.mark.parametrize("path", BROKEN, ids=lambda p: p.name)
def test_broken_scenario_run_exits_2_and_writes_nothing(path, capsys, guarded):
    key, line = expectation(path)
    where = f"{path}:{line}:" if line is not None else f"{path}:"
    err = assert_bad_input(main(["run", str(path), "--out", str(guarded)]), capsys, where)
    if key is not None:
        assert f"{where} {key}: " in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("name", ["conflicting-fault-3.yaml", "tabs.yaml", "empty.yaml"])
def test_broken_scenario_compare_writes_nothing(name, capsys, guarded):
    path = ROOT / "tests" / "broken_scenarios" / name
    assert_bad_input(main(["compare", str(path), "--out", str(guarded)]), capsys, str(path))


def test_bad_input_does_not_create_the_output_folder(tmp_path, capsys):
    out = tmp_path / "new" / "run"
    rc = main(["run", str(BROKEN[0]), "--out", str(out)])
    assert_bad_input(rc, capsys)
    assert not (tmp_path / "new").exists()


def test_out_is_a_file(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert_bad_input(main(["run", str(DOUBLET), "--out", str(f)]), capsys, "is not a folder")
    assert_bad_input(main(["run", str(DOUBLET), "--out", str(f / "sub")]), capsys, "is a file")
    assert f.read_text() == "x"


# ------------------------------------------------------------------ --set

def test_set_reaches_the_run(tmp_path, capsys):
    out = tmp_path / "calm"
    rc = main(["run", str(CALM), "--plant", "ideal", "--out", str(out), "--no-figures",
               "--set", "faults.0.magnitude=0.5", "--set", "duration_s=21"])
    assert rc == 0, capsys.readouterr().err
    a, meta = load_record(out / "record.npz")
    t, p1 = a["t_s"], a["fault_elevator_effectiveness"]
    assert t[-1] == pytest.approx(21.0) and len(t) == 2101
    assert np.all(p1[t < 20.0] == 1.0)
    assert np.allclose(p1[t >= 20.0 + 1e-9], 0.5)           # not the file's 0.7
    assert meta["fault_events"][0]["magnitude"] == 0.5
    assert "magnitude: 0.5" in (out / "scenario.yaml").read_text()
    m = json.loads((out / "metrics.json").read_text())
    assert m["exit_status"] == "completed" and m["plant"] == "ideal"


@pytest.mark.parametrize("setting, needle", [
    ("faults.0.magnitude=1.5", "--set: faults.0.magnitude: "),
    ("faults.0.magnitud=0.5", "--set: faults.0.magnitud: unknown key"),
    ("faults.9.magnitude=0.5", "--set: faults.9: no such list item"),
    ("control_rate_hz=300", "--set: control_rate_hz: "),
    ("duration_s=ten", "--set: duration_s: must be a number"),
    ("duration_s", "--set: duration_s: expected KEY=VALUE"),
    ("faults.0.start_s=-3", "--set: faults.0.start_s: must be >= 0"),
])
def test_bad_set_is_rejected_like_a_bad_file(setting, needle, capsys, guarded):
    rc = main(["run", str(CALM), "--out", str(guarded), "--set", setting])
    assert_bad_input(rc, capsys, needle)


def test_bad_seed_flag(capsys, guarded):
    assert_bad_input(main(["run", str(CALM), "--out", str(guarded), "--seed", "-1"]), capsys,
                     "--seed: seed: ")


# ------------------------------------------------------------------ every example flies

@pytest.mark.slow
@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_example_runs_to_its_expected_exit(path, tmp_path, capsys):
    out = tmp_path / path.stem
    assert main(["validate", str(path)]) == 0
    assert ": ok (" in capsys.readouterr().out
    rc = main(["run", str(path), "--out", str(out), "--no-figures"])
    cap = capsys.readouterr()
    assert rc == EXPECTED_EXIT.get(path.name, 0), cap.err + cap.out
    assert "Traceback" not in cap.err
    m = json.loads((out / "metrics.json").read_text())
    assert (m["exit_status"] == "completed") == (rc == 0)
    assert {"record.npz", "metrics.json", "scenario.yaml"} <= {p.name for p in out.iterdir()}
    assert cap.out.splitlines()[0].startswith(path.stem + " on ")


@pytest.mark.slow
def test_crash_exits_1_with_a_partial_record(tmp_path, capsys):
    out = tmp_path / "crash"
    rc = main(["run", str(CRASH), "--out", str(out)])
    cap = capsys.readouterr()
    assert rc == 1, cap.err
    assert "TERMINATED" in cap.out
    a, meta = load_record(out / "record.npz")
    m = json.loads((out / "metrics.json").read_text())
    assert m["exit_status"] in ("stall", "diverged", "ground_impact", "overspeed")
    assert m["exit_status"] != "completed" and meta["exit_status"] == m["exit_status"]
    assert len(a["t_s"]) < 30.0 * 100 + 1                    # shorter than the duration
    assert a["t_s"][-1] == pytest.approx(m["exit_time_s"]) and 5.0 < m["exit_time_s"] < 30.0
    assert np.isfinite(a["gamma_rad"]).all()                 # every kept row is a real row
    from ftcbed.outputs.figures import RUN_FIGURES
    assert_figures_read_back(out, RUN_FIGURES)               # outputs still written, all of them


def test_progress_line(tmp_path, capsys):
    rc = main(["run", str(DOUBLET), "--out", str(tmp_path / "p"), "--no-figures", "--progress"])
    assert rc == 0
    err = capsys.readouterr().err
    assert "t =" in err and "20.0 s" in err


# ------------------------------------------------------------------ compare

@pytest.mark.slow
def test_compare_paper_calm(tmp_path, capsys):
    out = tmp_path / "cmp"
    rc = main(["compare", str(CALM), "--out", str(out)])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    doc = json.loads((out / "comparison.json").read_text())
    labels = ["jsbsim-proposed", "ideal-proposed"]
    assert doc["labels"] == labels and doc["scenario"] == "paper-calm"
    for lab in labels:
        m = doc["metrics"][lab]
        assert m["exit_status"] == "completed"
        assert m["windows"]["post_fault"]["e1_rms_deg"] is not None
        assert (out / lab / "record.npz").is_file() and (out / lab / "metrics.json").is_file()
        assert json.loads((out / lab / "metrics.json").read_text()) == m
        assert doc["side_by_side"]["post_fault.e1_rms_deg"][lab] == m["windows"]["post_fault"]["e1_rms_deg"]
    assert {r["plant"] for r in doc["runs"]} == {"jsbsim", "ideal"}
    (d,) = doc["differences"]
    assert (d["a"], d["b"], d["differ_in"]) == (labels[0], labels[1], "plant")
    assert d["n_samples"] == 4001 and d["t_end_s"] == pytest.approx(40.0)
    assert set(SIGNALS) <= set(d["signals"])
    # every signal's numbers are the records' differences (same grid here), recomputed
    # (1e-9 relative: the summation order differs, measured 3.7e-12)
    a, _ = load_record(out / labels[0] / "record.npz")
    b, _ = load_record(out / labels[1] / "record.npz")
    for s, v in d["signals"].items():
        g = (np.asarray(a[s], float) - np.asarray(b[s], float)).reshape(len(a["t_s"]), -1)
        ok = np.all(np.isfinite(g), axis=1)
        np.testing.assert_allclose(np.atleast_1d(v["max_abs"]),
                                   np.max(np.abs(g[ok]), axis=0), rtol=1e-9, err_msg=s)
        np.testing.assert_allclose(np.atleast_1d(v["rms"]),
                                   np.sqrt(np.mean(g[ok] ** 2, axis=0)), rtol=1e-9, err_msg=s)
    # same airframe, same law: JSBSim and the ideal model differ by the model mismatch,
    # measured max |dgamma| 0.457 deg and RMS 0.0744 deg (deterministic on both plants):
    # asserted within 10 %
    assert math.degrees(d["signals"]["gamma_rad"]["max_abs"]) == pytest.approx(0.457, rel=0.1)
    assert math.degrees(d["signals"]["gamma_rad"]["rms"]) == pytest.approx(0.0744, rel=0.1)
    assert len(d["signals"]["d_hat"]["max_abs"]) == 3
    assert sorted(doc["figures"]) == sorted(p.name for p in out.glob("compare_*.png"))
    assert doc["figures"]
    for lab in labels:
        assert lab in cap.out
    assert "gamma max" in cap.out


def test_compare_replays_jsbsim_native_turbulence_into_the_ideal_run(tmp_path, capsys):
    out = tmp_path / "cmp"
    sc = ROOT / "scenarios" / "jsbsim-turbulence.yaml"
    rc = main(["compare", str(sc), "--out", str(out), "--no-figures", "--set", "duration_s=6", "--set", "faults=[]"])
    assert rc == 0, capsys.readouterr().err
    doc = json.loads((out / "comparison.json").read_text())
    runs = {r["plant"]: r for r in doc["runs"]}
    assert "replay" in runs["ideal"]["wind"] and "native" in runs["jsbsim"]["wind"]
    a, _ = load_record(out / "jsbsim-proposed" / "record.npz")
    b, _ = load_record(out / "ideal-proposed" / "record.npz")
    wa, wb = a["wind_ned_mps"], b["wind_ned_mps"]
    assert np.std(wa[:, 2]) > 0.05                          # there is turbulence
    # the ideal model flew JSBSim's realised wind (sampled one plant step earlier)
    assert np.max(np.abs(wa[1:] - wb[1:])) < 0.25 * np.max(np.abs(wa))
    assert np.corrcoef(wa[1:, 2], wb[1:, 2])[0, 1] > 0.99


def test_compare_several_controllers(tmp_path, capsys):
    from ftcbed.controllers import CONTROLLER_NAMES
    names = list(CONTROLLER_NAMES[:2])
    out = tmp_path / "cmp"
    rc = main(["compare", str(DOUBLET), "--out", str(out), "--plants", "ideal", "--no-figures",
               "--controllers", ",".join(names), "--set", "duration_s=16"])
    assert rc == 0, capsys.readouterr().err
    doc = json.loads((out / "comparison.json").read_text())
    assert doc["labels"] == [f"ideal-{n}" for n in names]
    (d,) = doc["differences"]
    assert d["differ_in"] == "controller" and d["signals"]["elevator_cmd_rad"]["max_abs"] > 0
    for n in names:
        assert doc["metrics"][f"ideal-{n}"]["controller"] == n
        assert f"name: {n}" in (out / f"ideal-{n}" / "scenario.yaml").read_text()


@pytest.mark.parametrize("extra, needle", [
    (["--plants", "jsbsim,xplane"], "--plants: unknown 'xplane'"),
    (["--plants", "ideal,ideal"], "given twice"),
    (["--plants", "ideal"], "at least two runs"),
    (["--plants", "ideal,"], "comma-separated"),
    (["--controllers", "nonesuch"], "--controllers: unknown 'nonesuch'"),
])
def test_compare_bad_options(extra, needle, capsys, guarded):
    assert_bad_input(main(["compare", str(CALM), "--out", str(guarded)] + extra), capsys, needle)


# ------------------------------------------------------------------ validate, list, plot, export

def test_validate(capsys):
    good, bad = str(CALM), str(BROKEN[0])
    assert main(["validate", good, str(DOUBLET)]) == 0
    out = capsys.readouterr().out
    assert out.count(": ok (") == 2
    assert main(["validate", good, bad]) == 2
    cap = capsys.readouterr()
    assert f"{good}: ok" in cap.out and bad in cap.err and "1 of 2" in cap.err


def test_validate_campaign_file(capsys, tmp_path):
    """A campaign file is checked as `campaign` would expand it: its run count, and the
    first error of a broken one as file:line, not the scenario schema's errors."""
    camp = ROOT / "scenarios" / "campaigns" / "envelope-case15.yaml"
    assert main(["validate", str(camp)]) == 0
    out = capsys.readouterr().out
    assert f"{camp}: ok (campaign over paper-case15.yaml: 150 runs;" in out
    bad = tmp_path / "c.yaml"
    bad.write_text(f"scenario: {CALM}\nseeds: '1-2'\naxes:\n"
                   "  - key: faults.0.magnitude\n    valuez: [0.1]\n")
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"ftcbed: error: {bad}:5: axes.0.valuez: unknown key (did you mean "
                   "'values'?); allowed: key, linspace, logspace, loguniform, uniform, values"]


@pytest.mark.parametrize("command", ["validate", "campaign"])
def test_a_broken_campaign_file_with_set_is_one_line(capsys, tmp_path, command):
    """Before: `validate CAMPAIGN --set K=V` on a campaign file whose YAML does not parse
    was a traceback (exit 1); the campaign command read the same file in a second copy."""
    bad = tmp_path / "c.yaml"
    bad.write_text(f"scenario: {CALM}\nseeds: [1\n")
    extra = ["--out", str(tmp_path / "o")] if command == "campaign" else []
    assert main([command, str(bad), "--set", "duration_s=5", *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"ftcbed: error: {bad}:"), err
    assert not (tmp_path / "o").exists()


def test_list(capsys):
    assert main(["list", "--dir", str(ROOT / "scenarios")]) == 0
    out = capsys.readouterr().out
    for p in SCENARIOS:
        line = next(ln for ln in out.splitlines() if ln.startswith(p.name))
        assert "INVALID" not in line and len(line) > len(p.name) + 20
    assert main(["list", "--dir", str(ROOT / "tests" / "broken_scenarios")]) == 0
    assert "INVALID" in capsys.readouterr().out
    assert_bad_input(main(["list", "--dir", str(ROOT / "nonesuch")]), capsys, "no such folder")


@pytest.fixture(scope="module")
def short_record(tmp_path_factory):
    out = tmp_path_factory.mktemp("rec") / "run"
    assert main(["run", str(DOUBLET), "--out", str(out), "--no-figures", "--set", "duration_s=4", "--set", "faults=[]"]) == 0
    return out / "record.npz"


@pytest.mark.slow
def test_plot(short_record, tmp_path, capsys):
    from ftcbed.outputs.figures import RUN_FIGURES
    out = tmp_path / "figs"
    assert main(["plot", str(short_record), "--out", str(out)]) == 0
    assert_figures_read_back(out, RUN_FIGURES)
    not_a_record = tmp_path / "x.npz"
    not_a_record.write_text("hello")
    assert_bad_input(main(["plot", str(not_a_record), "--out", str(out)]), capsys, "not an ftcbed record")
    assert_bad_input(main(["plot", str(tmp_path / "none.npz")]), capsys, "no such file")


def test_export(short_record, tmp_path, capsys):
    tlog = tmp_path / "x" / "flight.tlog"
    tlog.parent.mkdir()
    assert main(["export", str(short_record), "--tlog", str(tlog)]) == 0
    out = capsys.readouterr().out
    # read the file back: as many MAVLink messages of each type as the command reports
    # (4 s at the default rates: 201 ATTITUDE, ... 6851 in all)
    from tlog_reader import read_tlog
    said = dict((k, int(v)) for k, v in re.findall(r"([A-Z_]+) (\d+)", out))
    total = int(re.search(r"(\d+) messages", out).group(1))
    got: dict = {}
    for m in read_tlog(tlog):
        got[m.get_type()] = got.get(m.get_type(), 0) + 1
    assert got == said and sum(got.values()) == total and got["ATTITUDE"] == 201
    assert_bad_input(main(["export", str(short_record), "--tlog", str(tmp_path)]), capsys, "is a folder")
    assert_bad_input(main(["export", str(short_record), "--tlog", str(tlog), "--rate-hz", "0"]),
                     capsys, "--rate-hz")


# ------------------------------------------------------------------ through a real process

def cli(*args, cwd=ROOT):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "ftcbed.cli", *map(str, args)], cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=120)


@pytest.mark.slow
def test_subprocess_bad_input_has_no_traceback(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    r = cli("run", ROOT / "tests" / "broken_scenarios" / "conflicting-fault-3.yaml", "--out", out)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and r.stdout == ""
    assert r.stderr.startswith("ftcbed: error: ") and ":9: faults.3: " in r.stderr
    assert list(out.iterdir()) == []
    r = cli("run", CALM, "--out", out, "--set", "faults.0.magnitude=2")
    assert r.returncode == 2 and "Traceback" not in r.stderr and "--set: faults.0.magnitude" in r.stderr
    r = cli("compare", CALM, "--out", out, "--plants", "ideal,x")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    r = cli("run", CALM, "--bogus")
    assert r.returncode == 2 and "usage: ftcbed run" in r.stderr and "Traceback" not in r.stderr
    assert list(out.iterdir()) == []


@pytest.mark.slow
def test_subprocess_runs(tmp_path):
    r = cli("run", DOUBLET, "--out", tmp_path / "ok", "--no-figures", "--set", "duration_s=4", "--set", "faults=[]")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("doublet-ideal on ideal"), "nothing (e.g. a JSBSim banner) before the table"
    assert r.stderr == ""
    r = cli("run", CRASH, "--out", tmp_path / "crash", "--no-figures")
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert (tmp_path / "crash" / "record.npz").is_file()


@pytest.mark.parametrize("scenario, sets, status", [
    (DOUBLET, ["faults=[]", "reference.segments=[{kind: step, start_s: 1.0, value_deg: -5.0}]",
               "envelope.ground_altitude_m=995"], "ground_impact"),
    (ROOT / "scenarios" / "throttle-loss.yaml", ["envelope.airspeed_min_mps=24.5"], "stall"),
    (ROOT / "scenarios" / "throttle-loss.yaml",        # throttle runaway to full in a dive
     ["faults.0.kind=hardover", "faults.0.magnitude=1", "envelope.airspeed_max_mps=30"], "overspeed"),
    (DOUBLET, ["envelope.pitch_rate_max_deg_s=5"], "diverged"),
])
def test_envelope_ends_the_flight(scenario, sets, status, tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["run", str(scenario), "--out", str(out), "--no-figures"]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == 1, capsys.readouterr().err
    m = json.loads((out / "metrics.json").read_text())
    a, _ = load_record(out / "record.npz")
    assert m["exit_status"] == status
    assert a["t_s"][-1] == pytest.approx(m["exit_time_s"]) and m["exit_time_s"] > 0.5


def test_cli_flies_what_the_runner_flies(tmp_path, capsys):
    """The CLI builds the wind field up front (to catch bad input before writing) and
    passes it to run(): the record equals run()'s own, bit for bit."""
    from ftcbed import fly
    from ftcbed.scenario.schema import load_scenario
    sc_path = ROOT / "scenarios" / "light-turbulence.yaml"
    sets = ["duration_s=23", "plant.name=ideal"]
    out = tmp_path / "cli"
    argv = ["run", str(sc_path), "--out", str(out), "--no-figures"]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == 0, capsys.readouterr().err
    a, _ = load_record(out / "record.npz")
    r = fly(load_scenario(sc_path, tuple(sets)))
    assert set(a) == set(r.arrays)
    for k in a:
        np.testing.assert_array_equal(a[k], r.arrays[k], err_msg=k)


def test_a_run_without_figures_imports_no_matplotlib(tmp_path):
    """`ftcbed run --no-figures` checks the figure flags only where figures are drawn, so
    it never imports matplotlib (0.4 s CPU of start-up); with figures the flags are still
    bad input (exit 2)."""
    code = ("import sys; from ftcbed.cli.main import main; code = main(sys.argv[1:]); "
            "print(code, 'matplotlib' in sys.modules)")
    args = [str(ROOT / "scenarios" / "paper-calm.yaml"), "--plant", "ideal", "--set",
            "duration_s=0.5", "--set", "outputs.telemetry.enabled=false", "--set",
            "reference.segments=[]", "--set", "faults=[]"]
    r = subprocess.run([sys.executable, "-c", code, "run", *args, "--no-figures", "--out",
                        str(tmp_path / "a")], cwd=ROOT, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split()[-2:] == ["0", "False"], r.stdout
    assert main(["run", *args, "--dpi", "5", "--out", str(tmp_path / "b")]) == 2
