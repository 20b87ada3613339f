"""`ftcbed campaign`: campaign files and sweeps, the run store, the tables and statistics,
bad input (exit 2 with file:line). Ideal plant, flights of a few seconds."""
from __future__ import annotations

import csv
import json
import time
from pathlib import Path

import numpy as np
import pytest

from ftcbed.campaign.orchestrate import bootstrap_mean_interval, wilson_interval
from ftcbed.cli.main import main
from ftcbed.campaign.sweep import Axis, Range, Sample, lhs_unit, parse_seeds, sweep_points, yaml_value

ROOT = Path(__file__).resolve().parent.parent
CALM = ROOT / "scenarios" / "paper-calm.yaml"
SHORT = ["duration_s=3", "faults.0.start_s=1.5", "faults.1.start_s=1.5", "reference.segments=[]"]


def campaign_file(tmp_path, body: str, name="c.yaml") -> Path:
    p = tmp_path / name
    p.write_text(f"scenario: {CALM}\nset: {json.dumps(SHORT)}\n" + body)
    return p


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


# ------------------------------------------------------------------ sweeps

def test_seeds_are_counted_before_any_list_is_built():
    """'0-4294967295' is 2^32 seeds: refused by arithmetic, not after building a list
    (measured: a few microseconds; the limit is MAX_SEEDS = 100000)."""
    with pytest.raises(ValueError, match="more than 100000"):
        parse_seeds("0-4294967295")
    assert parse_seeds("1-3,7") == (1, 2, 3, 7)
    assert parse_seeds([4, 2]) == (4, 2)
    for bad, msg in (("3-1", "ends before"), ("1,1", "twice"), ("1-5,3", "twice"),
                     ("-1", "2\\^32"), ("0-4294967296", "2\\^32"), ("a", "expected")):
        with pytest.raises(ValueError, match=msg):
            parse_seeds(bad)


def test_cli_huge_seed_range_exits_2_at_once(tmp_path, capsys):
    t0 = time.perf_counter()
    rc = main(["campaign", str(CALM), "--seeds", "0-4294967295", "--out", str(tmp_path / "o")])
    assert rc == 2
    assert "more than 100000" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
    assert time.perf_counter() - t0 < 30   # generous: it used to raise MemoryError


def test_grid_values_and_latin_hypercube():
    """linspace / logspace hit both ends exactly (1e-15 relative); every LHS stratum of
    every axis holds exactly one point; random and LHS draws repeat from their seed."""
    assert Axis("x", linspace=Range(0.2, 1.0, 5)).grid_values() == pytest.approx(
        [0.2, 0.4, 0.6, 0.8, 1.0], rel=1e-15)
    lg = Axis("x", logspace=Range(0.01, 1.0, 3)).grid_values()
    assert lg == pytest.approx([0.01, 0.1, 1.0], rel=1e-14)
    u = lhs_unit(17, 3, seed=5)
    for j in range(3):
        assert sorted(np.floor(u[:, j] * 17).astype(int)) == list(range(17))
    assert np.array_equal(u, lhs_unit(17, 3, seed=5))
    assert not np.array_equal(u, lhs_unit(17, 3, seed=6))
    axes = (Axis("a", values=(1, 2)), Axis("b", uniform=__import__("ftcbed.campaign.sweep", fromlist=["Bounds"]).Bounds(0.0, 10.0)))
    pts = sweep_points(axes, "product", Sample("lhs", 4, 1))
    assert len(pts) == 8 and [p[0] for p in pts[:4]] == [("a", 1)] * 4
    assert all(0.0 <= p[1][1] < 10.0 for p in pts)
    assert [p[1][1] for p in pts[:4]] == [p[1][1] for p in pts[4:]]   # the block is crossed


def test_yaml_value_round_trips_floats():
    """Axis values reach the scenario through --set text: YAML 1.1 reads 1e-05 as a
    string, so floats are written with a dot and a signed exponent."""
    from ftcbed.scenario.config import parse_yaml
    for v in (1e-05, 0.1, -0.15, 3.0, 1e22, 123456789.123, 2, True, "x y", [0.5, {"a": 1e-7}]):
        back, _ = parse_yaml(yaml_value(v), "t")
        assert back == v and type(back) is type(v)


def test_campaign_file_product_zip_and_table(tmp_path):
    """2 x 2 product of two axes x 2 seeds x 2 controllers = 16 rows, in plan order;
    each row equals its stored metrics.json; the swept values reach the flown scenario;
    zip of the same axes gives 2 points."""
    c = campaign_file(tmp_path, """seeds: 1-2
plants: [ideal]
controllers: [proposed, pid]
axes:
  - key: faults.0.magnitude
    values: [0.5, 0.9]
  - key: faults.1.magnitude
    linspace: {start: -0.05, stop: 0.05, num: 2}
""")
    out = tmp_path / "o"
    assert main(["campaign", str(c), "--out", str(out), "--jobs", "2"]) in (0, 1)
    rows = read_csv(out / "campaign.csv")
    assert len(rows) == 16
    assert [int(r["index"]) for r in rows] == list(range(16))
    for r in rows:
        run = out / "runs" / r["run_id"]
        m = json.loads((run / "metrics.json").read_text())
        assert float(r["post_fault.e1_rms_deg"]) == m["windows"]["post_fault"]["e1_rms_deg"]
        import yaml
        sc = yaml.safe_load((run / "scenario.yaml").read_text())
        assert sc["faults"][0]["magnitude"] == float(r["faults.0.magnitude"])
        assert sc["faults"][1]["magnitude"] == float(r["faults.1.magnitude"])
        # calm air, no sensors: the seeds share one run, flown once with the first seed
        assert sc["controller"]["name"] == r["controller"] and sc["seed"] == 1
        assert (out / r["label"]).resolve() == run.resolve()
    # the fault magnitude really changes the flight (calm air: the seed does not)
    assert len({r["post_fault.e1_rms_deg"] for r in rows if r["controller"] == "pid"}) == 4
    assert len({r["run_id"] for r in rows}) == 8                  # 16 rows, 8 flights
    doc = json.loads((out / "campaign.json").read_text())
    assert all(g["n"] == 2 and g["n_flights"] == 1 and g["deterministic"]
               for g in doc["groups"])
    z = campaign_file(tmp_path, """seeds: 1
plants: [ideal]
combine: zip
axes:
  - {key: faults.0.magnitude, values: [0.5, 0.9]}
  - {key: faults.1.magnitude, values: [-0.05, 0.05]}
""", "z.yaml")
    assert main(["campaign", str(z), "--out", str(tmp_path / "z")]) in (0, 1)
    zr = read_csv(tmp_path / "z" / "campaign.csv")
    assert [(r["faults.0.magnitude"], r["faults.1.magnitude"]) for r in zr] == \
        [("0.5", "-0.05"), ("0.9", "0.05")]
    # the zipped runs are the same runs as two of the product's: same ids, not flown twice
    assert {r["run_id"] for r in zr} <= {r["run_id"] for r in rows}


def test_statistics_against_independent_values(tmp_path):
    """Wilson 8/10 = (0.4902, 0.9433) (the textbook value, 1e-4); the bootstrap interval
    of the mean of 400 N(0, 1) draws is within 15 % of +-1.96/sqrt(400) and repeats
    exactly; the summary's mean / std / percentiles equal numpy's (1e-12)."""
    lo, hi = wilson_interval(8, 10)
    assert (lo, hi) == pytest.approx((0.4902, 0.9433), abs=1e-4)
    assert wilson_interval(0, 5)[0] == 0.0 and wilson_interval(5, 5)[1] == 1.0
    v = np.random.default_rng(3).standard_normal(400)
    a, b = bootstrap_mean_interval(v, "g")
    assert (b - a) / 2 == pytest.approx(1.96 / 20.0, rel=0.15)
    assert a < v.mean() < b and bootstrap_mean_interval(v, "g") == (a, b)
    c = campaign_file(tmp_path, """seeds: 1-4
plants: [ideal]
controllers: [pid]
axes:
  - key: initial.airspeed_mps
    uniform: {low: 22.0, high: 28.0}
sample: {method: random, n: 1, seed: 0}
""")
    out = tmp_path / "o"
    assert main(["campaign", str(c), "--out", str(out), "--set",
                 "wind={model: physical, steady: {speed_mps: 3.0, from_deg: 20.0}, "
                 "turbulence: {intensity: light}}"]) in (0, 1)
    rows = read_csv(out / "campaign.csv")
    assert len(rows) == 4 and len({r["initial.airspeed_mps"] for r in rows}) == 1
    summ = [r for r in read_csv(out / "campaign_summary.csv") if r["metric"] == "pre_fault.e1_rms_deg"]
    assert len(summ) == 1
    x = np.array([float(r["pre_fault.e1_rms_deg"]) for r in rows if r["status"] == "completed"])
    s = summ[0]
    assert len(set(x)) == x.size            # the seeds change the turbulence
    assert float(s["mean"]) == pytest.approx(x.mean(), rel=1e-12)
    assert float(s["std"]) == pytest.approx(x.std(ddof=1), rel=1e-12)
    assert float(s["p25"]) == pytest.approx(np.percentile(x, 25), rel=1e-12)
    assert float(s["survival"]) == x.size / 4


def test_store_skips_finished_runs_and_redo_flies_again(tmp_path, capsys):
    c = campaign_file(tmp_path, "seeds: 1-2\nplants: [ideal]\n")
    out = tmp_path / "o"
    assert main(["campaign", str(c), "--out", str(out)]) == 0
    first = {p.parent.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*/run.json")}
    assert len(first) == 1             # calm air: the two seeds are one flight
    capsys.readouterr()
    assert main(["campaign", str(c), "--out", str(out)]) == 0
    assert "1 runs were in the store, 0 flown now" in capsys.readouterr().out
    assert {p.parent.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*/run.json")} == first
    # a change of anything that decides the run (here a gain) is a new run
    assert main(["campaign", str(c), "--out", str(out), "--set", "controller.gains.k11=0.12"]) in (0, 1)
    assert "0 runs were in the store, 1 flown now" in capsys.readouterr().out
    assert main(["campaign", str(c), "--out", str(out), "--redo"]) == 0
    assert "0 runs were in the store, 1 flown now" in capsys.readouterr().out
    assert main(["campaign", str(c), "--out", str(out), "--force"]) == 0   # the name
    assert "0 runs were in the store, 1 flown now" in capsys.readouterr().out


def test_run_key_covers_what_decides_a_run():
    """The id changes with the scenario, plant, controller, seed (where it can change
    the flight: turbulence here) and the code version and stays the same for the same
    spec."""
    from ftcbed.campaign import store
    from ftcbed.campaign.sweep import expand
    gusty = tuple(SHORT) + ("wind={model: physical, turbulence: {intensity: light}}",)
    camp = expand(CALM, overrides=gusty, seeds=(1, 2), plants=("ideal", "jsbsim"),
                  controllers=("proposed", "pid"))
    ids = [store.run_id(s) for s in camp.specs]
    assert len(set(ids)) == 8
    again = expand(CALM, overrides=gusty, seeds=(1, 2), plants=("ideal", "jsbsim"),
                   controllers=("proposed", "pid"))
    assert [store.run_id(s) for s in again.specs] == ids
    store.code_version.cache_clear()
    real = store.code_version()
    try:
        store.code_version.cache_clear()
        store.code_version.__wrapped__  # noqa: B018 - exists (lru_cache)
        import unittest.mock as um
        with um.patch.object(store, "code_version", lambda: dict(real, sources_sha256="0")):
            assert store.run_id(camp.specs[0]) != ids[0]
    finally:
        store.code_version.cache_clear()


# ------------------------------------------------------------------ bad input

BAD_FILES = [
    ("scenario: {calm}\nseeds: 1-2\naxes:\n  - key: faults.0.magnitude\n    values: [0.5, 1.7]\n",
     4, "magnitude"),
    ("scenario: {calm}\nseeds: 1-2\nplantz: [ideal]\n", 3, "unknown key"),
    ("scenario: {calm}\nseeds: 3-1\n", 2, "ends before"),
    ("scenario: {calm}\naxes:\n  - key: faults.0.magnitude\n    values: [0.5]\n"
     "    linspace: {{start: 0, stop: 1, num: 3}}\n", 5, "exactly one"),
    ("scenario: {calm}\naxes:\n  - key: faults.0.magnitude\n    uniform: {{low: 0.2, high: 0.9}}\n",
     3, "sample"),
    ("scenario: {calm}\naxes:\n  - key: faults.0.magnitud\n    values: [0.5]\n", 3, "unknown key"),
    ("scenario: nothere.yaml\n", 1, "no such file"),
    ("scenario: {calm}\ncontrollers: [proposed, nope]\n", 2, "nope"),
    ("scenario: {calm}\ncombine: zip\naxes:\n  - {{key: duration_s, values: [2, 3]}}\n"
     "  - {{key: seed, values: [1]}}\n", 5, "seeds"),
    ("scenario: {calm}\nsample: {{method: lhs, n: 0}}\n", 2, "n: must be"),
    ("scenario: {calm}\n\tseeds: 1\n", 2, "tab"),
]


@pytest.mark.parametrize("text,line,what", BAD_FILES)
def test_bad_campaign_file_exits_2_with_file_and_line(tmp_path, capsys, text, line, what):
    p = tmp_path / "bad.yaml"
    p.write_text(text.format(calm=CALM))
    out = tmp_path / "o"
    rc = main(["campaign", str(p), "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert f"bad.yaml:{line}:" in err and what in err, err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize("bad,what", [
    (["--seeds", "1-2", "--plants", "x"], "x"),
    (["--seeds", "1-2", "--controllers", "nope"], "nope"),
    (["--seeds", "1-2", "--set", "seed=-1"], "seed"),
    (["--seeds", "1-2", "--jobs", "0"], "--jobs"),
    (["--seeds", "1", "--axis", "faults.0.magnitude=lin(0.2,1.0)"], "lin(start,stop,num)"),
    (["--seeds", "1", "--axis", "faults.0.magnitude=2.0"], "magnitude"),
    (["--seeds", "1", "--axis", "x=uniform(0,1)"], "sample"),
    (["--seeds", "1", "--timeout-s", "-1"], "--timeout-s"),
    (["--seeds", "1", "--scheduler", "tcp://h:1"], "--executor dask"),
])
def test_bad_flags_exit_2_and_write_nothing(tmp_path, bad, what, capsys):
    out = tmp_path / "o"
    rc = main(["campaign", str(CALM), "--out", str(out)] + bad)
    err = capsys.readouterr().err
    assert rc == 2 and what in err, err
    assert not out.exists()


def test_plug_in_controller_in_a_campaign(tmp_path):
    """A 'module:Class' plug-in (examples/pitch_pi.py) and a built-in law in one campaign:
    both fly; the built-in one does not get the plug-in's params (set up as compare
    does); the plug-in's source file is part of its run key."""
    from ftcbed.campaign import store
    from ftcbed.campaign.sweep import load_campaign
    c = tmp_path / "c.yaml"
    c.write_text(f"scenario: {ROOT / 'examples' / 'pitch-pi.yaml'}\n"
                 "set: [duration_s=3, 'faults=[]', 'reference.segments=[]']\nseeds: 1\n"
                 "plants: [ideal]\ncontrollers: ['pitch_pi:PitchPI', pid]\n")
    out = tmp_path / "o"
    assert main(["campaign", str(c), "--out", str(out), "--jobs", "2"]) == 0
    rows = read_csv(out / "campaign.csv")
    assert [r["controller"] for r in rows] == ["pitch_pi:PitchPI", "pid"]
    camp = load_campaign(c)
    key = store.run_key(camp.specs[0])
    assert len(key["plugins_sha256"]["pitch_pi:PitchPI"]) == 64
    assert "plugins_sha256" not in store.run_key(camp.specs[1])
    assert camp.specs[1].scenario["controller"].get("params") is None
