"""Hostile and careless input to the scenario loader and the CLI's checks (issue 15 items
7, 8, 11; issue 16 item 4): size and alias limits, the run's memory/step estimate with
--force, tags on collections, unquoted timestamps, --set blame, shear of a calm wind,
empty --out and absurd --speedup, and every error of a file reported at once.

Each test fails on the code before these limits (the bug planted to see it fail is named
in its docstring)."""
from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from ftcbed.scenario import config
from ftcbed.cli.main import main
from ftcbed.scenario.config import MAX_FILE_BYTES, MAX_NODES, ConfigError, _suggest
from ftcbed.scenario.schema import (MAX_PLANT_STEPS, MAX_RECORD_BYTES, load_scenario, run_estimate,
                             scenario_from_text)

ROOT = Path(__file__).resolve().parent.parent
CALM = str(ROOT / "scenarios" / "paper-calm.yaml")
BROKEN = ROOT / "tests" / "broken_scenarios"
MINIMAL = "name: t\nduration_s: 10.0\n"
HUGE = ("--set", "sim_rate_hz=20000", "--set", "control_rate_hz=20000", "--set", "duration_s=3600")


def err_lines(capsys) -> list[str]:
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err
    return cap.err.strip().splitlines()


# ------------------------------------------------------------------ size and alias limits

def nine_by_nine(path: Path) -> Path:
    """The alias bomb of issue 15: nine nested levels of nine aliases (9^9 strings)."""
    lines = ["name: bomb", "duration_s: 20.0", "description:",
             "  - &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    lines += [f"  - &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 9)]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_alias_bomb_is_refused_quickly_in_a_fresh_process(tmp_path):
    """Nine nested levels of nine aliases (9^9 leaves). Before: validate hangs (seven levels
    took 40 s and 1.7 GB). In a subprocess, whose timeout turns a hang into a failure (and
    whose memory dies with it); measured about 1.6 s wall in all, 0.14 s of CPU for the
    loading itself; bound 60 s and 2 GiB of address space (a hang guard, not a speed claim).
    Planted: the node count check removed -> TimeoutExpired after 60 s (the cap keeps the
    memory of the runaway process bounded)."""
    import resource

    def cap_memory():               # a regression dies of MemoryError, not the machine
        resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))

    path = nine_by_nine(tmp_path / "bomb.yaml")
    r = subprocess.run([sys.executable, "-m", "ftcbed.cli", "validate", str(path)],
                       capture_output=True, text=True, timeout=60, cwd=ROOT,
                       preexec_fn=cap_memory)
    assert r.returncode == 2
    assert r.stderr.strip() == (
        f"ftcbed: error: {path}:3: description: too many aliases/nodes: the document has "
        f"more than {MAX_NODES:,} YAML nodes once aliases and merges are expanded (the limit "
        "of a scenario file; an alias bomb?)")


def test_node_cap_counts_expansions_exactly():
    """A list of 9 aliases of a 9-item list is 1 + 9 * 10 = 91 nodes (plus the two top-level
    values): with the cap at 92 it passes, at 91 it is refused. Planted: counting only
    distinct nodes (not expansions) -> never refused."""
    text = "name: t\ndefs: [&a [1, 2, 3, 4, 5, 6, 7, 8, 9]]\nd: [" + ", ".join(["*a"] * 9) + "]\n"
    # nodes: root 1, name 1, defs list 1 + a 10, d list 1 + 9 x 10 = 104
    old = config.MAX_NODES
    try:
        config.MAX_NODES = 104
        config.parse_yaml(text, "s.yaml")
        config.MAX_NODES = 103
        with pytest.raises(ConfigError, match="too many aliases/nodes") as ei:
            config.parse_yaml(text, "s.yaml")
        assert (ei.value.where, ei.value.key) == ("s.yaml:3", "d")
    finally:
        config.MAX_NODES = old


def test_merge_bomb_is_bounded_before_flattening(monkeypatch):
    """`<<` merges of merges: the flattened size is bounded before PyYAML flattens (an older
    PyYAML without duplicate removal builds the whole list first). With the cap lowered to
    100, a mapping merging 9 x a 9-entry mapping (upper bound 82 entries) passes and
    9 x 9 x 9 is refused. Planted: the _flat_size check removed -> no error."""
    monkeypatch.setattr(config, "MAX_NODES", 100)
    base = "m0: &m0 {k0: 1, k1: 2, k2: 3, k3: 4, k4: 5, k5: 6, k6: 7, k7: 8, k8: 9}\n"
    one = "m1: &m1\n  <<: [" + ", ".join(["*m0"] * 9) + "]\n  own: 1\n"
    config.parse_yaml(base + one, "s.yaml")
    # m1 defined inside m2's merge list: not flattened yet when m2's size is bounded
    two = ("m2:\n  <<: [&m1 {<<: [" + ", ".join(["*m0"] * 9) + "], own: 1}, "
           + ", ".join(["*m1"] * 8) + "]\n")
    with pytest.raises(ConfigError, match=r"merges \(<<\) give more than 100 YAML nodes") as ei:
        config.parse_yaml(base + two, "s.yaml")
    assert (ei.value.where, ei.value.key) == ("s.yaml:2", "m2")


def test_deep_nesting_is_an_error_not_a_recursion_error():
    """1000 nested lists: PyYAML's composer recursed until RecursionError (a traceback).
    Planted: the RecursionError handler removed -> RecursionError escapes."""
    with pytest.raises(ConfigError, match="nested more than 64 levels"):
        config.parse_yaml("a: " + "[" * 1000 + "]" * 1000 + "\n", "s.yaml")


def test_big_regular_file_is_refused_from_its_size(tmp_path, capsys):
    """A 2 MiB file is refused without being parsed. Planted: no size limit -> the
    message is a YAML one, not the size."""
    p = tmp_path / "big.yaml"
    p.write_text(MINIMAL + "description: " + "x" * (2 * MAX_FILE_BYTES) + "\n")
    assert main(["validate", str(p)]) == 2
    lines = err_lines(capsys)
    assert lines == [f"ftcbed: error: {p}: larger than 1 MiB, the limit of a scenario file: "
                     f"is this really a YAML scenario? ({p.stat().st_size:,} bytes)"]


def test_fifo_is_read_with_a_bounded_read(tmp_path, capsys):
    """A FIFO whose writer sends 3 MiB: at most MAX_FILE_BYTES + 1 bytes are read, then the
    file is refused (the writer sees the reader go). Planted: read() instead of
    read(limit + 1) -> 3 MiB read, and the error is not about the size."""
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    sent = []

    def writer():
        try:
            with open(fifo, "wb") as f:
                for _ in range(48):
                    f.write(b"# " + b"x" * 65533 + b"\n")
                    sent.append(65536)
        except BrokenPipeError:
            pass

    th = threading.Thread(target=writer, daemon=True)
    th.start()
    assert main(["validate", str(fifo)]) == 2
    th.join(10)
    assert err_lines(capsys) == [f"ftcbed: error: {fifo}: larger than 1 MiB, the limit of a "
                                 "scenario file: is this really a YAML scenario?"]
    assert sum(sent) < 3 * MAX_FILE_BYTES        # the writer was cut off


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_dev_zero_is_refused():
    """/dev/zero as the scenario: one bounded read, then exit 2 (before: read until the kernel
    killed the process). Checked on the new code only; the planted-bug check is the FIFO
    test above, which does not exhaust memory."""
    with pytest.raises(ConfigError, match="larger than 1 MiB"):
        load_scenario("/dev/zero")


# ------------------------------------------------------------------ the run's estimate

def test_estimate_is_what_the_runner_allocates():
    """rows x columns x 8 bytes, columns counted from the declared record (ftcbed.flight.record.
    COLUMNS, each its width): equal (exactly) to the bytes of a completed ideal flight's
    record, whose rows are the control ticks + 1. Planted: rows = ticks (no t = 0 row) ->
    off by one row."""
    from ftcbed.flight.record import COLUMNS
    from ftcbed import fly
    sc = scenario_from_text(MINIMAL.replace("10.0", "1.0") + "plant: {name: ideal}\n")
    est = run_estimate(sc)
    assert est.columns == sum(c.width for c in COLUMNS)
    assert est.rows == 101 and est.plant_steps == 1000
    res = fly(sc, plant="ideal")
    assert res.exit_status.ok
    assert sum(a.nbytes for a in res.arrays.values()) == est.record_bytes
    assert all(a.dtype == np.float64 for a in res.arrays.values())


@pytest.mark.parametrize("scenario, extra, sets", [
    ("c310-engine-out", 3 * 2, ("faults=[]",)),          # a twin: 3 columns per engine
    ("sensor-gyro-bias", None,                            # one measured column per signal
     ("reference.segments=[]", "sensors.faults=[]")),
])
def test_the_estimate_counts_the_columns_a_recorded_flight_has(scenario, extra, sets):
    """run_estimate's columns are the recorded flight's (record_columns, shared with the
    loop). Planted: the declared COLUMNS only -> the twin's estimate is 6 columns short."""
    from ftcbed import fly
    from ftcbed.flight.record import COLUMNS
    sc = load_scenario(str(ROOT / "scenarios" / f"{scenario}.yaml"), ("duration_s=0.05", *sets))
    est = run_estimate(sc)
    rec = fly(sc)
    width = sum(1 if a.ndim == 1 else a.shape[1] for a in rec.arrays.values())
    assert est.columns == width and rec.arrays["t_s"].shape[0] == est.rows
    declared = sum(c.width for c in COLUMNS)
    if extra is None:
        extra = len(sc.sensors.sensed())
        assert extra >= 1
    assert est.columns == declared + extra


def test_huge_run_is_refused_with_its_estimate(capsys, tmp_path):
    """20 kHz / 20 kHz / 3600 s: 72 000 001 rows x 66 columns = 35.4 GiB of record and 7.2e7
    plant steps. validate and run exit 2 with one line giving the estimate, nothing written;
    validate --force passes and prints the estimate. Planted: no check -> validate exits 0."""
    ncol = run_estimate(load_scenario(CALM)).columns
    gib = 72_000_001 * ncol * 8 / 2 ** 30
    assert main(["validate", CALM, *HUGE]) == 2
    (line,) = err_lines(capsys)
    assert line.startswith(f"ftcbed: error: {CALM}: too large a run: record {gib:.3g} GiB > "
                           "the 2 GiB limit; 72,000,000 plant steps > the 20,000,000 limit")
    assert f"72,000,001 rows x {ncol} columns x 8 bytes" in line and "--force" in line
    out = tmp_path / "o"
    assert main(["run", CALM, *HUGE, "--out", str(out)]) == 2
    assert "too large a run" in err_lines(capsys)[0] and not out.exists()
    assert main(["validate", CALM, *HUGE, "--force"]) == 0
    assert f"record {gib:.3g} GiB (72,000,001 rows" in capsys.readouterr().out


@pytest.mark.parametrize("sets, over", [
    # 3600 s at 2 kHz control: 7.2e6 rows x 65 x 8 = 3.5 GiB > 2 GiB; 7.2e6 steps < 2e7
    (("sim_rate_hz=2000", "control_rate_hz=2000", "duration_s=3600"), "record"),
    # 3600 s at 10 kHz plant, 100 Hz control: 3.6e7 steps > 2e7; record 179 MiB
    (("sim_rate_hz=10000", "duration_s=3600"), "plant steps"),
])
def test_each_limit_on_its_own(sets, over):
    est = run_estimate(load_scenario(CALM, sets))
    (why,) = est.beyond_limits()
    assert over in why
    assert (est.record_bytes > MAX_RECORD_BYTES) == (over == "record")
    assert (est.plant_steps > MAX_PLANT_STEPS) == (over == "plant steps")


def test_compare_counts_every_run_it_holds():
    """compare keeps all its records: 3600 s at 1 kHz control is 1.6 GiB per run, inside the
    limit alone, 3.2 GiB for two runs."""
    est = run_estimate(load_scenario(CALM, ("duration_s=3600", "control_rate_hz=1000")))
    assert est.beyond_limits(1) == [] and len(est.beyond_limits(2)) == 1


def test_validate_ok_line_shows_the_estimate(capsys):
    """Planted: the estimate left out of the ok line -> fails."""
    assert main(["validate", CALM]) == 0
    out = capsys.readouterr().out
    assert out.strip().endswith("; record 2.01 MiB (4,001 rows x 66 columns x 8 bytes), "
                                "40,000 plant steps)"), out


# ------------------------------------------------------------------ minor items (issue 15.11)

def test_set_of_an_unknown_section_is_blamed_on_set():
    """Before: '--set nosuch.key=1' said 'file:1: nosuch: unknown key'."""
    with pytest.raises(ConfigError) as ei:
        load_scenario(CALM, ("nosuch.key=1",))
    assert (ei.value.where, ei.value.key) == ("--set", "nosuch")
    with pytest.raises(ConfigError) as ei:      # an existing section keeps its own blame
        load_scenario(CALM, ("initial.nosuch=1",))
    assert (ei.value.where, ei.value.key) == ("--set", "initial.nosuch")


@pytest.mark.parametrize("text, key, tag", [
    ("initial: !!python/object:ftcbed.fdm.plant.InitialCondition {altitude_m: 500.0}\n", "initial",
     "!!python/object:ftcbed.fdm.plant.InitialCondition"),
    ("initial: !!python/object/apply:os.system\n  args: [echo]\n", "initial",
     "!!python/object/apply:os.system"),
    ("faults: !!python/tuple []\n", "faults", "!!python/tuple"),
    ("initial: !!omap [{altitude_m: 500.0}]\n", "initial", "!!omap"),
    ("initial: !mine {altitude_m: 500.0}\n", "initial", "!mine"),
    ("description: !!binary aGVsbG8=\n", "description", "!!binary"),
])
def test_tags_on_any_node_are_refused(text, key, tag):
    """Before: tags on mappings and lists were silently dropped (the data read as plain)."""
    with pytest.raises(ConfigError) as ei:
        scenario_from_text(MINIMAL + text, "s.yaml")
    assert (ei.value.where, ei.value.key) == ("s.yaml:3", key)
    assert f"YAML tag {tag} is not allowed" in ei.value.message


def test_unquoted_start_time_is_accepted_as_written():
    """The documented unquoted form (YAML 1.1 makes it a datetime): kept as the text.
    Before: 'must be a string, got datetime...'."""
    s = scenario_from_text(MINIMAL + "outputs:\n  telemetry:\n    start_time_utc: "
                                     "2025-06-01T12:30:00Z\n")
    assert s.outputs.telemetry.start_time_utc == "2025-06-01T12:30:00Z"
    assert s.outputs.telemetry.start_time_unix_us == 1748781000 * 10 ** 6
    with pytest.raises(ConfigError, match="no time zone"):   # still checked as before
        scenario_from_text(MINIMAL + "outputs: {telemetry: {start_time_utc: 2025-06-01 12:30:00}}\n")
    with pytest.raises(ConfigError, match="must be a number, got '2025-06-01'"):
        scenario_from_text(MINIMAL + "seed: 1\ninitial: {altitude_m: 2025-06-01}\n")


@pytest.mark.parametrize("kind", ["linear", "power_law"])
def test_shear_of_a_calm_steady_wind_is_an_error(kind):
    """Before: accepted, and the flight saw no wind at all."""
    text = MINIMAL + f"wind:\n  model: physical\n  shear: {{kind: {kind}}}\n"
    with pytest.raises(ConfigError) as ei:
        scenario_from_text(text, "s.yaml")
    assert ei.value.key == "wind.steady.speed_mps" and ei.value.line == 3
    ok = scenario_from_text(text.replace("model: physical", "model: physical\n  steady: "
                                                             "{speed_mps: 5.0}"))
    assert ok.wind.shear.kind == kind


@pytest.mark.parametrize("argv, needle", [
    (["run", CALM, "--out", ""], "--out '': empty path"),
    (["run", CALM, "--out", "  "], "--out '  ': empty path"),
    (["compare", CALM, "--out", ""], "--out '': empty path"),
    (["plot", "r.npz", "--out", ""], None),           # the record is checked first
    # (a bad --mavlink URL behind it: without the check the test fails, it does not fly)
    (["run", CALM, "--mavlink", "nosuchscheme:1", "--speedup", "1e-9"],
     "--speedup 1e-09: must be in [0.01, 1e+06]"),
    (["run", CALM, "--mavlink", "nosuchscheme:1", "--speedup", "inf"], "--speedup inf"),
])
def test_empty_out_and_absurd_speedup(argv, needle, capsys, tmp_path, monkeypatch):
    """Before: '--out \"\"' wrote into out/<name>-<plant>, '--speedup 1e-9' paced a 40 s
    flight over 1300 years. Nothing is written (cwd is an empty folder)."""
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    lines = err_lines(capsys)
    assert len(lines) == 1 and lines[0].startswith("ftcbed: error: ")
    if needle:
        assert needle in lines[0]
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ all errors at once

EIGHT = """\
name: multi
duraton_s: 10.0
seed: 1.5
initial:
  airspeed: 25
  altitude_m: 10
  gamma_deg: 40
plant: {name: xplane}
faults:
  - {target: elevator, kind: effectivenes, start_s: 1.0}
  - {target: elevator, kind: bias, start_s: 1.0, magnitud: 0.1}
"""


def test_every_error_of_a_file_in_one_pass(tmp_path, capsys):
    """Eight mistakes, eight lines, sorted by line, each 'file:line: key: ...', with a
    suggestion for every unknown key at every depth. Before: one at a time (the first),
    and no suggestion for initial.airspeed. Planted: from_data raising at the first error
    -> 1 line."""
    p = tmp_path / "multi.yaml"
    p.write_text(EIGHT)
    with pytest.raises(ConfigError) as ei:
        load_scenario(p)
    e = ei.value
    got = [(x.line, x.key) for x in e.errors]
    assert got == [(2, "duraton_s"), (3, "seed"), (5, "initial.airspeed"),
                   (6, "initial.altitude_m"), (7, "initial.gamma_deg"), (8, "plant.name"),
                   (10, "faults.0.kind"), (11, "faults.1.magnitud")]
    assert (e.where, e.key) == (f"{p}:2", "duraton_s")            # the first one
    assert str(e) == "\n".join(x.text for x in e.errors)
    assert "did you mean 'duration_s'" in e.errors[0].message
    assert "did you mean 'airspeed_mps'" in e.errors[2].message
    assert "did you mean 'effectiveness'" in e.errors[6].message
    assert "did you mean 'magnitude'" in e.errors[7].message
    assert main(["validate", str(p)]) == 2
    lines = err_lines(capsys)
    assert lines == [f"ftcbed: error: {x.text}" for x in e.errors]


def test_single_error_keeps_its_text():
    with pytest.raises(ConfigError) as ei:
        scenario_from_text(MINIMAL + "initial: {altitude_m: 10}\n", "s.yaml")
    assert str(ei.value) == "s.yaml:3: initial.altitude_m: 10.0 outside 30-6000 m"
    assert ei.value.errors == [ei.value]


@pytest.mark.parametrize("text, keys", [
    # an invalid child: the parent's cross checks (airspeed inside the envelope) are skipped
    ("initial: {airspeed_mps: 70}\n", ["initial.airspeed_mps"]),
    # (else the default initial.airspeed_mps, 25, would be blamed for leaving this envelope)
    ("initial: {airspeed_mps: 45, altitude_m: 10}\nenvelope: {airspeed_min_mps: 30}\n",
     ["initial.altitude_m"]),
    # a typo'd key: the checks about the field it meant (here left at its default) are skipped
    ("sim_rate_hz: 50\ncontrol_rat_hz: 50\n", ["control_rat_hz"]),
    # a rejected field is set back to its default: the errors naming it are left out
    ("sim_rate_hz: 30000\ncontrol_rate_hz: 30000\n", ["sim_rate_hz"]),
    # but the other fields of the same section are still checked
    ("sim_rate_hz: 30\nseed: -1\n", ["sim_rate_hz", "seed"]),
    ("initial: {altitude_m: 10, gamma_deg: 40, latitude_deg: 99}\n",
     ["initial.altitude_m", "initial.gamma_deg", "initial.latitude_deg"]),
])
def test_no_cascades(text, keys):
    """Planted: running __post_init__ although a child failed -> 'initial.airspeed_mps:
    outside the envelope' reported twice; not skipping errors that name a rejected or
    meant field -> a control_rate_hz error for a typo."""
    with pytest.raises(ConfigError) as ei:
        scenario_from_text(MINIMAL + text, "s.yaml")
    assert [e.key for e in ei.value.errors] == keys, str(ei.value)


@pytest.mark.parametrize("word, names, meant", [
    ("airspeed", ["airspeed_mps", "altitude_m"], "airspeed_mps"),
    ("altitude", ["airspeed_mps", "altitude_m"], "altitude_m"),
    ("altitude_ft", ["airspeed_mps", "altitude_m"], "altitude_m"),
    ("duration_sec", ["duration_s", "description"], "duration_s"),
    ("magnitud", ["magnitude", "start_s"], "magnitude"),
    ("Magnitude", ["magnitude"], "magnitude"),
    ("duraton_s", ["duration_s", "description"], "duration_s"),
    ("gain", ["gains", "name"], "gains"),
    ("frobnicate", ["duration_s", "description", "name"], None),
    ("x", ["x_m"], None),                   # too short to be a prefix
])
def test_suggestions(word, names, meant):
    """Before: only a difflib ratio >= 0.8 within 3 characters: 'airspeed' -> nothing."""
    assert _suggest(word, names) == meant


def test_every_nested_section_suggests():
    """An unknown key in each nested dataclass of the schema gets a suggestion."""
    cases = {
        "initial": ("airspeed", "airspeed_mps"), "reference": ("prefilter_bandwidth", None),
        "plant": ("aircrafts", "aircraft"), "envelope": ("ground_altitude", "ground_altitude_m"),
        "outputs": ("figure", "figures"), "controller": ("nam", "name"),
    }
    for section, (bad, good) in cases.items():
        with pytest.raises(ConfigError) as ei:
            scenario_from_text(MINIMAL + f"{section}:\n  {bad}: 1\n", "s.yaml")
        e = ei.value
        assert e.key == f"{section}.{bad}", str(e)
        if good is None:
            assert "did you mean 'prefilter_bandwidth_rad_s'" in e.message, e.message
        else:
            assert f"did you mean {good!r}" in e.message, e.message
