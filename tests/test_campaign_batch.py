"""Campaigns of ideal runs flown through the batched model (ftcbed.campaign.batching): the
same store as flown one run per worker, bit for bit; the runs it cannot fly go the single
path and the campaign says so; a group interrupted midway is finished on resume."""
from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import numpy as np
import pytest

from ftcbed.campaign import batching
from ftcbed.campaign.orchestrate import run_campaign
from ftcbed.campaign.sweep import load_campaign
from ftcbed.flight.record import Record

ROOT = Path(__file__).resolve().parent.parent
MINI = ROOT / "tests" / "data" / "mini.yaml"
#: what differs between any two flights of the same run: the machine's timing and who flew it
TIMING = {"wall_time_s", "realtime_factor", "pid", "finished_utc", "host"}


#: the winds of the batched-equals-unbatched test (YAML flow): Dryden turbulence; a steady
#: wind from the north without updraft (its east and down parts -0.0); the paper's (56)
#: on a calm air mass (wind_ned_mps -0.0 throughout), its sines and Dryden parts
WINDS = {
    "dryden": "{model: physical, turbulence: {intensity: light}}",
    "steady": "{model: physical, steady: {speed_mps: 4.0, from_deg: 0.0}}",
    "paper56": "{model: paper56, paper56: {"
               "horizontal: {sines: [{amplitude_mps: 0.8, frequency_hz: 0.25}], "
               "turbulence: {source: dryden, w20_mps: 7.62, severity: 1}, smoothing_s: 0.5}, "
               "vertical: {sines: [{amplitude_mps: 0.12, frequency_hz: 0.1}], "
               "turbulence: {source: dryden, w20_mps: 7.62, severity: 1}, "
               "smoothing_s: 100.0}}}",
}


def _campaign(tmp_path, extra="", wind="dryden") -> Path:
    """Ideal runs descending in WINDS[wind] (light turbulence unless told) with elevator
    faults at 1 and 1.2 s, 3 seeds x 2 envelopes (a ground 0.3 m below the start ends
    flights early: the batch records their last row as the loop does), the paper's law
    (batchable) and the fractional law (not); no figures (they are the run's outputs, the
    same either way, but slow)."""
    p = tmp_path / "c.yaml"
    p.write_text(
        f"scenario: {MINI}\n"
        f"set: [duration_s=2.0, 'wind={WINDS[wind]}',\n"
        "      reference.segments.0.value_deg=-1, initial.altitude_m=1000,\n"
        "      outputs.figures=false,\n"
        "      'faults=[{target: elevator, kind: effectiveness, start_s: 1.0, "
        "magnitude: 0.4}, {target: elevator, kind: bias, start_s: 1.2, magnitude: 0.1}]']\n"
        "seeds: 1-3\nplants: [ideal]\ncontrollers: [proposed, fractional]\n"
        "axes:\n  - key: envelope.ground_altitude_m\n    values: [0, 999.7]\n" + extra)
    return p


def _strip(doc):
    """A JSON document without its timing fields (at any depth)."""
    if isinstance(doc, dict):
        return {k: _strip(v) for k, v in doc.items() if k not in TIMING}
    if isinstance(doc, list):
        return [_strip(v) for v in doc]
    return doc


def _store(out: Path) -> dict:
    """run id -> {file: content}: record.npz as its columns' bytes and its meta without
    timing, JSON files without timing, every other file's bytes."""
    runs = {}
    for run in sorted((out / "runs").iterdir()):
        files = {}
        for f in sorted(run.iterdir()):
            if f.name == "record.npz":
                rec = Record.load(f)
                files[f.name] = ({k: rec[k].tobytes() for k in rec},
                                 _strip(json.loads(json.dumps(rec.meta.to_dict(), default=str))))
            elif f.suffix == ".json":
                doc = _strip(json.loads(f.read_text()))
                if f.name == "run.json":      # sizes and sha256 of the files it lists
                    doc.pop("files", None)
                files[f.name] = doc
            else:
                files[f.name] = f.read_bytes()
        runs[run.name] = files
    return runs


@pytest.mark.slow   # a campaign of 12 runs flown twice; the record-level equivalence,
# test_the_batch_record_is_the_flown_record and the tick-for-tick test (every wind) stay
# in the fast set
@pytest.mark.parametrize("wind", list(WINDS))
def test_a_batched_campaign_is_the_unbatched_one_bit_for_bit(tmp_path, wind):
    """Every stored file (record columns as bytes, so -0.0 != +0.0) of the batched
    campaign is the unbatched one's, but the timing fields."""
    camp = load_campaign(_campaign(tmp_path, wind=wind))
    one = run_campaign(camp, tmp_path / "single", batch=False)
    both = run_campaign(camp, tmp_path / "batch", batch=True)
    assert one.n_flown == both.n_flown == 12 and not one.paths
    # the paper's law's runs: a batch per envelope; the fractional law's alone
    assert sorted((p["path"], p["runs"]) for p in both.paths) == \
        [("batch", 3), ("batch", 3), ("single", 6)], both.paths
    assert all(p["why"] is None for p in both.paths if p["path"] == "batch")
    assert "fractional" in next(p["why"] for p in both.paths if p["path"] == "single")
    statuses = {r["status"] for r in both.rows}
    assert "completed" in statuses and statuses - {"completed"}, statuses  # some end early
    a, b = _store(tmp_path / "single"), _store(tmp_path / "batch")
    assert list(a) == list(b)                                   # the same run ids
    for rid in a:
        assert a[rid].keys() == b[rid].keys(), rid
        for name in a[rid]:
            assert a[rid][name] == b[rid][name], (rid, name)
    assert [r for r in one.rows] == [r for r in both.rows]       # the tables' rows


def test_an_interrupted_batch_keeps_its_finished_runs_and_resume_flies_the_rest(
        tmp_path, monkeypatch):
    """The group's worker dies after committing 2 of its 3 runs: those are stored, the
    third flies alone in the same campaign (tests/test_campaign_batch_failures.py: a run
    that fails alone too is the only failure); the same campaign again flies nothing."""
    camp = load_campaign(_campaign(tmp_path))
    camp.specs[:] = [s for s in camp.specs if s.controller == "proposed"
                     and dict(s.point)["envelope.ground_altitude_m"] == 0]
    real = batching.store_outcome
    n = {"committed": 0}

    def dies_after_two(store, spec, tmp, out):
        if n["committed"] == 2:
            os._exit(3)                       # the worker dies midway through its group
        n["committed"] += 1
        return real(store, spec, tmp, out)
    monkeypatch.setattr(batching, "store_outcome", dies_after_two)
    first = run_campaign(camp, tmp_path / "o")
    assert first.n_flown == 3 and first.n_failed == 0
    assert {r["status"] for r in first.rows} == {"completed"}
    assert [(p["path"], p["runs"]) for p in first.paths] == [("batch", 2), ("single", 1)]
    assert "worker_died" in first.paths[1]["why"]
    assert not list((tmp_path / "o" / "runs").glob(".tmp-*"))   # no half-written folder
    monkeypatch.setattr(batching, "store_outcome", real)
    again = run_campaign(camp, tmp_path / "o")
    assert (again.n_skipped, again.n_flown, again.n_failed) == (3, 0, 0)
    # and the store is the one flown without the batch
    fresh = run_campaign(camp, tmp_path / "ref", batch=False)
    assert fresh.n_flown == 3
    assert _store(tmp_path / "o") == _store(tmp_path / "ref")


def test_what_the_batch_cannot_fly_goes_the_single_path_said_why(tmp_path):
    camp = load_campaign(_campaign(tmp_path))
    spec = next(s for s in camp.specs if s.controller == "proposed")
    assert batching.refusal(spec) is None
    frac = next(s for s in camp.specs if s.controller == "fractional")
    assert "paper's law" in batching.refusal(frac)
    ramp = dict(spec.scenario, faults=[dict(spec.scenario["faults"][0], ramp_s=0.5)])
    assert "step faults" in batching.refusal(type(spec)(**{**spec.__dict__, "scenario": ramp}))
    groups, alone = batching.plan(camp.specs)
    assert [len(g) for _, g in groups] == [3, 3] and len(alone) == 6
    assert len({k for k, _ in groups}) == 2     # the envelopes differ: two batches
    assert [len(g) for _, g in batching.plan(camp.specs, jobs=2)[0]] == [2, 1, 2, 1]
    # an hour at 1 kHz: 3.6e6 plant steps of wind and 360 001 whole rows, about 590 MiB
    hour = type(spec)(**{**spec.__dict__, "scenario": dict(spec.scenario, duration_s=3600.0)})
    groups, alone = batching.plan([hour])
    assert not groups and "a long run" in alone[0][1]


@pytest.mark.parametrize("status", ["completed", "ground_impact"])
def test_the_batch_record_is_the_flown_record(status):
    """IdealBatch.record gives ftcbed.fly's record (every declared column, the meta but its
    wall time), also for a flight that ends early."""
    import dataclasses

    import ftcbed
    from ftcbed.flight.assemble import assemble
    from ftcbed.flight.batch import IdealBatch
    from ftcbed.flight.fly import scenario_of
    extra = {"reference.segments.0.value_deg": -1.0, "initial.altitude_m": 1000.0}
    if status != "completed":              # the descent ends at 1.49 s
        extra["envelope"] = {"ground_altitude_m": 999.7}
    sc = scenario_of(MINI, {"duration_s": 2.0, **extra,
                            "wind": {"model": "physical", "turbulence": {"intensity": "light"}},
                            "faults": [{"target": "elevator", "kind": "effectiveness",
                                        "start_s": 0.7, "magnitude": 0.5}]})
    cases = [dataclasses.replace(sc, seed=s) for s in (4, 5)]
    flights = [assemble(c, "ideal") for c in cases]
    b = IdealBatch(cases[0], len(cases))
    for i, (c, f) in enumerate(zip(cases, flights)):
        b.start(i, b.prepare(c, f.wind_field))
    full = b.run(full=True)
    for i, c in enumerate(cases):
        got, want = b.record(i, full, flights[i]), ftcbed.fly(c, plant="ideal")
        assert want.meta.exit_status == status
        assert list(got) == list(want)
        for k in want:
            assert got[k].tobytes() == want[k].tobytes(), k
        assert _strip(got.meta.to_dict()) == _strip(want.meta.to_dict())
    assert np.isnan(full[0, b.k[0] + 1:]).all()


def test_the_batch_holds_no_second_list_of_the_record_columns():
    """The batch's records come from the record's one declaration (RowBuffer.put_columns
    over ftcbed.flight.record.COLUMNS): no record column is named in ftcbed/flight/batch.py
    or ftcbed/campaign/batching.py but the law's inputs (OBS_COLUMNS, what the agent sees)
    and the wind series' keys."""
    import ast

    from ftcbed.flight.batch import OBS_COLUMNS
    from ftcbed.flight.record import COLUMNS
    # the wind field's series keys (WindField.series) share the wind columns' names
    names = {c.name for c in COLUMNS} - set(OBS_COLUMNS) - {
        "wind_ned_mps", "gust_pqr_rad_s", "paper_delta"}
    for rel in ("ftcbed/flight/batch.py", "ftcbed/campaign/batching.py"):
        tree = ast.parse((ROOT / rel).read_text())
        found = {n.value for n in ast.walk(tree)
                 if isinstance(n, ast.Constant) and isinstance(n.value, str)} & names
        assert not found, (rel, found)


def test_a_group_with_a_run_that_cannot_be_built_gives_each_run_its_own_reason(tmp_path):
    """A T38 group of two ideal runs (elevator effectiveness, elevator bias: refused on the
    T38's normalised elevator when built): the bias run's reason is its PlantError, naming
    it; the valid run's is that it was grouped with it, not the other run's error."""
    base = tmp_path / "t38.yaml"
    base.write_text(
        "name: t38\nduration_s: 2\ninitial: {altitude_m: 1000, airspeed_mps: 120, "
        "gamma_deg: 0, start: trim}\nreference: {initial_deg: 3.0}\n"
        "plant: {name: ideal, aircraft: T38}\noutputs: {figures: false}\n"
        "faults:\n  - {target: elevator, kind: effectiveness, start_s: 1.0, magnitude: 0.7}\n")
    c = tmp_path / "c.yaml"
    c.write_text(f"scenario: {base}\nseeds: 1\nplants: [ideal]\naxes:\n  - key: faults\n"
                 "    values:\n      - [{target: elevator, kind: effectiveness, start_s: 1.0, "
                 "magnitude: 0.7}]\n      - [{target: elevator, kind: bias, start_s: 1.0, "
                 "magnitude: 0.05}]\n")
    camp = load_campaign(c)
    res = run_campaign(camp, tmp_path / "o", jobs=1)
    bias = next(s.index for s in camp.specs if s.scenario["faults"][0]["kind"] == "bias")
    whys = sorted((p["path"], p["runs"], p["why"]) for p in res.paths)
    assert len(whys) == 2 and all(p == "single" and n == 1 for p, n, _ in whys), whys
    own = [w for _, _, w in whys if w.startswith(f"run {bias}: PlantError")]
    other = [w for _, _, w in whys if "PlantError" not in w]
    assert len(own) == 1 and "bias" in own[0], whys
    assert other == [f"grouped with run {bias}, which the batch could not build"], whys


@pytest.mark.parametrize("actuators,whose", [
    ("actuators: {elevator: {tau_s: 0.05}}", "the scenario's (plant.actuators.elevator)"),
    ("", "the c172x's own")])
def test_the_servo_refusal_says_whose_servo_it_is(actuators, whose):
    """The batch refuses an ideal model behind a servo and says whose: the J3Cub has none
    of its own (j3cub-calm's is the scenario's plant.actuators); the c172x's is its own."""
    from ftcbed.flight.batch import IdealBatch
    from ftcbed.scenario.schema import load_scenario
    ac = "J3Cub" if actuators else "c172x"
    sc = load_scenario(MINI, ("duration_s=1", f"plant={{name: ideal, aircraft: {ac}"
                              + (f", {actuators}" if actuators else "") + "}")
                       + (() if actuators else ("initial.airspeed_mps=45",)))
    with pytest.raises(ValueError, match=f"flies behind {whose.replace('(', '.').replace(')', '.')} "
                                         "elevator servo"):
        IdealBatch(sc, 1)
    assert f"flies behind {whose} elevator servo" in batching.servo_refusal(sc)   # plan's


#: winds of the tick-for-tick test (scenario overrides): one per wind component the batch
#: flies, the calm model and the paper's (56) on a calm and on a moving air mass
TICK_WINDS = {
    "none": {"model": "none"},
    "steady": {"model": "physical", "steady": {"speed_mps": 4.0, "from_deg": 0.0}},
    "dryden": {"model": "physical", "turbulence": {"intensity": "moderate",
                                                    "pitch_rate_gust": True}},
    "jsbsim_milspec": {"model": "physical", "turbulence": {"intensity": "light",
                                                            "source": "jsbsim_milspec"}},
    "gusts": {"model": "physical", "gusts": [{"start_s": 0.3, "amplitude_mps": -3.0,
                                              "axis": "w", "duration_s": 0.5}]},
    "paper56": {"model": "paper56", "paper56": {
        "horizontal": {"sines": [{"amplitude_mps": 0.8, "frequency_hz": 0.25}],
                       "turbulence": {"source": "dryden", "w20_mps": 7.62, "severity": 1},
                       "smoothing_s": 0.5},
        "vertical": {"sines": [{"amplitude_mps": 0.12, "frequency_hz": 0.1}]}}},
    "paper56+steady": {"model": "paper56", "steady": {"speed_mps": 3.0, "from_deg": 90.0,
                                                      "vertical_mps": 0.5},
                       "paper56": {"horizontal": {"sines": [{"amplitude_mps": 0.8,
                                                             "frequency_hz": 0.25}]}}},
}
#: fault schedules (mini.yaml: 1 kHz plant, 100 Hz law, m = 10): none; a change at t = 0;
#: on a control tick (0.5 s), inside one (0.505 s: a plant step of the tick, not its
#: first), at its last plant step (0.509 s: recorded at the next tick); several changes,
#: one ending (back to nominal at 1.0 s)
TICK_FAULTS = {
    "none": [],
    "at_zero": [{"target": "elevator", "kind": "bias", "start_s": 0.0, "magnitude": 0.05}],
    "on_tick": [{"target": "elevator", "kind": "effectiveness", "start_s": 0.5,
                 "magnitude": 0.5}],
    "mid_tick": [{"target": "elevator", "kind": "bias", "start_s": 0.505,
                  "magnitude": -0.05}],
    "last_step": [{"target": "elevator", "kind": "bias", "start_s": 0.509,     # step 509 =
                   "magnitude": -0.05}],                                      # 51 x 10 - 1
    "several": [{"target": "elevator", "kind": "stuck", "start_s": 0.4},
                {"target": "throttle", "kind": "zero", "start_s": 0.6, "end_s": 1.0}],
}


@pytest.mark.parametrize("wind", list(TICK_WINDS))
def test_the_batch_samples_wind_fault_and_reference_as_the_loop_tick_for_tick(wind):
    """IdealBatch._ticks' rule (the wind, fault state and reference recorded at tick k: the
    wind and fault of plant step k m - 1, the reference at k / control rate) against the
    flight loop's (ftcbed.flight.simulate.FlightStepper._ticks) on every wind kind and
    fault schedule above: every record column bit for bit, the first differing tick named."""
    import dataclasses

    import ftcbed
    from ftcbed.flight.assemble import assemble
    from ftcbed.flight.batch import IdealBatch
    from ftcbed.flight.fly import scenario_of
    from ftcbed.flight.record import COLUMNS
    base = scenario_of(MINI, {"duration_s": 1.2, "wind": TICK_WINDS[wind],
                              "reference.segments.0.start_s": 0.505})
    cases = [dataclasses.replace(scenario_of(MINI, {"duration_s": 1.2,
                                                    "wind": TICK_WINDS[wind],
                                                    "reference.segments.0.start_s": 0.505,
                                                    "faults": f}), seed=7 + j)
             for j, f in enumerate(TICK_FAULTS.values())]
    flights = [assemble(c, "ideal") for c in cases]
    b = IdealBatch(base, len(cases))
    for i, (c, f) in enumerate(zip(cases, flights)):
        b.start(i, b.prepare(c, f.wind_field))
    full = b.run(full=True)
    sampled = {c.name for c in COLUMNS if c.source in ("wind", "fault", "reference")}
    assert {"wind_ned_mps", "paper_delta", "fault_elevator_effectiveness"} <= sampled
    for i, (name, c) in enumerate(zip(TICK_FAULTS, cases)):
        got, want = b.record(i, full, flights[i]), ftcbed.fly(c, plant="ideal")
        assert want.meta.exit_status == "completed", (name, want.meta.exit_status)
        assert list(got) == list(want)
        for k in [k for k in want if k in sampled] + [k for k in want if k not in sampled]:
            g, w = np.asarray(got[k]), np.asarray(want[k])
            rows = np.flatnonzero([a.tobytes() != bb.tobytes() for a, bb in zip(g, w)])
            assert not rows.size, (name, k, f"first differing tick {rows[0]}: batch "
                                   f"{g[rows[0]]!r}, loop {w[rows[0]]!r}")


def test_flat_observation_is_checked_against_the_observation_dataclass():
    """flat_observation (written out for the compiler) lays out Observation's fields as
    `flatten` and `_unflatten` do; a changed dataclass (a field added before d_true, a
    3-vector made a float, a float made a 3-vector) is caught by the check run at import."""
    from ftcbed.fdm.plant import Observation
    from ftcbed.flight import batch
    batch.check_flat_layout()
    names = [f.name for f in dataclasses.fields(Observation)]

    def variant(order, types):
        return dataclasses.make_dataclass("Observation", [(n, types.get(n, float),
                                                           dataclasses.field(default=(
                                                               0.0, 0.0, 0.0) if types.get(
                                                               n, float) is tuple else 0.0))
                                                          for n in order])
    tuples = {"d_true": tuple, "accel_body_mps2": tuple, "wind_ned_mps": tuple}
    batch.check_flat_layout(variant(names, tuples))               # the same layout passes
    added = names[:11] + ["spare"] + names[11:]
    for cls in (variant(added, tuples), variant(names, {**tuples, "d_true": float}),
                variant(names, {**tuples, "east_m": tuple})):
        with pytest.raises(ValueError, match="flat_observation"):
            batch.check_flat_layout(cls)


def test_the_batch_record_times_its_share_of_the_batch_and_its_rebuild():
    """A batched record's meta.wall_time_s (metrics.json's wall time and real-time factor
    are computed from it) is its aircraft's share of the batch's time (busy_s / n: prepare,
    start, run) plus its rebuild, not the rebuild alone."""
    import time

    from ftcbed.flight.assemble import assemble
    from ftcbed.flight.batch import IdealBatch
    from ftcbed.flight.fly import scenario_of
    sc = scenario_of(MINI, {"duration_s": 1.0})
    cases = [dataclasses.replace(sc, seed=s) for s in (1, 2)]
    flights = [assemble(c, "ideal") for c in cases]
    b = IdealBatch(sc, 2)
    t0 = time.perf_counter()
    for i, (c, f) in enumerate(zip(cases, flights)):
        b.start(i, b.prepare(c, f.wind_field))
    full = b.run(full=True)
    spent = time.perf_counter() - t0
    assert 0.0 < b.busy_s <= spent                 # what the batch measured of its calls
    b.busy_s = 100.0                               # a known batch time: 50 s a record
    t1 = time.perf_counter()
    rec = b.record(0, full, flights[0])
    took = time.perf_counter() - t1
    assert 50.0 <= rec.meta.wall_time_s <= 50.0 + took, rec.meta.wall_time_s
