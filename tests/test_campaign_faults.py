"""The GUAM-like fault kinds (reversal, runaway, position_limit) on both plants, and the
seeded fault-suite generator (ftcbed/campaign/fault_suite.py)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import ftcbed
from ftcbed.scenario.schema import load_scenario
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CALM = ROOT / "scenarios" / "paper-calm.yaml"
LIMIT_RAD = math.radians(25.0)       # the Aerosonde's elevator travel (aircraft XML)


def fly(plant, fault: str, duration=4.0, extra=()):
    sc = load_scenario(CALM, (f"duration_s={duration}", "reference.segments=[]",
                              f"faults=[{fault}]", "plant.elevator_limits=true") + tuple(extra))
    return ftcbed.fly(sc, plant=plant).arrays


@pytest.mark.parametrize("plant", ["ideal", "jsbsim"])
def test_runaway_drifts_at_its_rate_to_the_limit(plant):
    """runaway 0.2 rad/s from 1 s: the surface's slope over [1.3, 2.3] s is 0.2 rad/s
    (measured: ideal 0.2000, JSBSim 0.2000 within 1e-3) whatever the controller
    commands, then it rests at the +25 deg limit (1e-6 rad ideal, 1e-3 JSBSim)."""
    a = fly(plant, "{target: elevator, kind: runaway, start_s: 1.0, magnitude: 0.2}", 5.0)
    t, de = a["t_s"], a["elevator_rad"]
    sel = (t >= 1.3) & (t <= 2.3)
    slope = np.polyfit(t[sel], de[sel], 1)[0]
    assert slope == pytest.approx(0.2, abs=1e-3)
    # it started from where the surface was (no jump at onset)
    k = np.searchsorted(t, 1.0)
    assert abs(de[k + 1] - de[k - 1]) < 0.2 * 0.03 + 1e-3
    end = (t > 4.6)
    if end.any():     # the aircraft may leave the envelope first: then check what flew
        assert de[end] == pytest.approx(LIMIT_RAD, abs=1e-6 if plant == "ideal" else 1e-3)


@pytest.mark.parametrize("plant", ["ideal", "jsbsim"])
def test_reversal_negates_the_command(plant):
    """reversal 0.6: the faulted command is -0.6 x the command (ideal: the surface
    itself, 1e-12; JSBSim: ftcbed/elevator-faulted-cmd-rad, 1e-12, and the surface
    follows it through the 50 ms actuator)."""
    sc = load_scenario(CALM, ("duration_s=2.5", "reference.segments=[]",
                              "faults=[{target: elevator, kind: reversal, start_s: 1.0, "
                              "magnitude: 0.6}]"))
    res = ftcbed.fly(sc, plant=plant)
    a = res.arrays
    t = a["t_s"]
    after = t >= 1.02
    assert np.all(a["fault_elevator_effectiveness"][after] == -0.6)
    if plant == "ideal":
        # the record's surface is the plant's last step under the command of that tick
        de, cmd = a["elevator_rad"][after][1:], a["elevator_cmd_rad"][after][:-1]
        assert np.max(np.abs(de - (-0.6 * cmd))) < 1e-12
    else:
        from ftcbed.fdm.jsbsim.plant import JSBSimPlant
        p = JSBSimPlant("aerosonde", 1000.0)
        from ftcbed.fdm.plant import Command, FaultState, CALM as still
        p.reset(sc.initial.initial_condition(), 0)
        p.apply_faults(FaultState(elevator_effectiveness=-0.6))
        o = None
        for _ in range(500):         # 0.5 s = 10 actuator time constants
            o = p.step(Command(0.05, 0.5), still)
        assert o.extra["elevator_faulted_cmd_rad"] == pytest.approx(-0.03, abs=1e-12)
        assert o.elevator_rad == pytest.approx(-0.03, abs=1e-4)


@pytest.mark.parametrize("plant", ["ideal", "jsbsim"])
def test_position_limit_clips_the_travel(plant):
    """position_limit 0.1 from 1 s: the travel becomes +-2.5 deg = +-0.04363 rad, less
    than the trim elevator needs (about -3.8 deg), so the surface sits on the lower
    reduced limit and never passes it (ideal: exact; JSBSim: 1e-9 rad)."""
    a = fly(plant, "{target: elevator, kind: position_limit, start_s: 1.0, magnitude: 0.1}", 3.0)
    t, de = a["t_s"], a["elevator_rad"]
    lim = 0.1 * LIMIT_RAD
    assert np.min(de[t < 1.0]) < -lim                   # it needed more before the fault
    after = t >= 1.5
    assert np.max(np.abs(de[after])) <= lim + 1e-9
    assert np.min(de[after]) == pytest.approx(-lim, abs=1e-9)


def test_fault_kind_schema():
    from ftcbed.fdm.faults import FaultEvent
    with pytest.raises(ValueError, match="runaway rate"):
        FaultEvent("elevator", "runaway", 1.0, magnitude=0.0)
    with pytest.raises(ValueError, match="deg/s"):
        FaultEvent("elevator", "runaway", 1.0, magnitude=20.0)
    with pytest.raises(ValueError, match="elevator"):
        FaultEvent("throttle", "reversal", 1.0, magnitude=0.5)
    from ftcbed.fdm.faults import check_conflicts
    with pytest.raises(ValueError, match="effectiveness"):
        check_conflicts((FaultEvent("elevator", "effectiveness", 1.0, magnitude=0.5),
                         FaultEvent("elevator", "reversal", 2.0, magnitude=0.5)))


# ------------------------------------------------------------------ fault suites

def test_fault_suite_is_identical_from_the_same_seed(tmp_path):
    """Two suites from seed 7 are the same, and the files written byte for byte; seed 8
    differs. Every onset lies in the window, every magnitude in its kind's range, and
    every case is a valid scenario (write_suite validates it)."""
    from ftcbed.campaign.fault_suite import DEFAULT_KINDS, SuiteSpec, generate, write_suite
    spec = SuiteSpec(n=40, onset_s=(5.0, 15.0), seed=7, events=(1, 3))
    a, b = generate(spec, 40.0), generate(spec, 40.0)
    assert a == b
    assert generate(SuiteSpec(n=40, onset_s=(5.0, 15.0), seed=8, events=(1, 3)), 40.0) != a
    ranges = {(k.kind, k.target): k for k in DEFAULT_KINDS}
    kinds = set()
    for case in a:
        assert 1 <= len(case) <= 3
        for e in case:
            kinds.add(e["kind"])
            assert 5.0 <= e["start_s"] <= 15.0
            k = ranges[(e["kind"], e["target"])]
            if k.magnitude is not None:
                lo, hi = k.magnitude
                m = abs(e["magnitude"]) if k.signed else e["magnitude"]
                assert lo - 1e-4 <= m <= hi + 1e-4
    assert len(kinds) >= 6                  # the draw covers the kinds, not one of them
    p1 = write_suite(CALM, spec, tmp_path / "s1")
    p2 = write_suite(CALM, spec, tmp_path / "s2")
    assert [p.read_bytes() for p in p1] == [p.read_bytes() for p in p2]
    sc = load_scenario(p1[3])                # an explicit scenario file, flyable as is
    assert [e.kind for e in sc.faults] == [e["kind"] for e in a[3]]


def test_campaign_over_a_fault_suite(tmp_path):
    """A campaign file's fault_suite: 3 cases x 1 controller, the suite written as
    scenario files next to the table, each row's faults the case's."""
    import csv
    import json as js

    from ftcbed.cli.main import main
    c = tmp_path / "c.yaml"
    c.write_text(f"scenario: {CALM}\nset: [duration_s=3, 'faults=[]', 'reference.segments=[]']\n"
                 "seeds: 1\nplants: [ideal]\nfault_suite: {n: 3, seed: 2, onset_s: [1.0, 2.0]}\n")
    out = tmp_path / "o"
    assert main(["campaign", str(c), "--out", str(out)]) in (0, 1)
    rows = list(csv.DictReader(open(out / "campaign.csv")))
    assert len(rows) == 3
    for i, r in enumerate(rows):
        case = load_scenario(out / "fault_suite" / f"case-{i:03d}.yaml")
        assert [e.to_dict()["kind"] for e in case.faults] == [e["kind"] for e in js.loads(r["faults"])]
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"scenario: {CALM}\nseeds: 1\nfault_suite:\n  n: 3\n  onset_s: [1.0, 50.0]\n")
    assert main(["campaign", str(bad), "--out", str(tmp_path / "b")]) == 2


def test_runaway_and_position_limit_on_a_wrapped_aircraft():
    """The same two kinds through the generated wrapper of a foreign aircraft (pa28, servo
    rate limit 100 deg/s): runaway 0.3 rad/s moves the servo 0.3 rad/s x dt per step
    (rel 1e-9) up to its travel limit; position_limit 0.5 holds it within half the travel
    (exact) with a command beyond it."""
    from ftcbed.fdm.jsbsim.aircraft import Actuators
    from ftcbed.fdm.jsbsim.plant import JSBSimPlant
    from ftcbed.fdm.plant import CALM as still, Command, FaultState, InitialCondition
    p = JSBSimPlant("pa28", 200.0, actuators=Actuators(elevator_rate_max_rad_s=math.radians(100.0)))
    p.reset(InitialCondition(altitude_m=1000.0, airspeed_mps=45.0), seed=1)
    g = p.fdm.__getitem__
    trim = p.trim_command()
    cmd = Command(trim.elevator_cmd_rad, trim.throttle_cmd)
    lo, hi = g("ftcbed/elevator/min-rad"), g("ftcbed/elevator/max-rad")
    p.apply_faults(FaultState(elevator_runaway_rate_rad_s=0.3))
    before = g("ftcbed/elevator-servo-rad")
    p.step(cmd, still)
    assert g("ftcbed/elevator-servo-rad") - before == pytest.approx(0.3 * p.dt_s, rel=1e-9)
    for _ in range(int((hi - before) / (0.3 * p.dt_s)) + 20):
        p.step(cmd, still)
    assert g("ftcbed/elevator-servo-rad") == hi
    p.apply_faults(FaultState(elevator_limit_scale=0.5))
    for _ in range(400):
        p.step(Command(lo * 2.0, trim.throttle_cmd), still)
    assert g("ftcbed/elevator-servo-rad") == 0.5 * lo


@pytest.mark.parametrize("rng,at", [("[1.5, 1.9]", "1.5"), ("[0.3, 1.9]", "1.9")])
def test_fault_suite_magnitude_range_checked_against_the_kind(tmp_path, capsys, rng, at):
    """A kind's magnitude range outside the kind's domain (effectiveness: (0, 1]) is exit 2
    at load naming fault_suite.kinds.0.magnitude, its file:line and the domain, not a
    draw failure (all outside) nor a silent redraw of the draws above 1 (part outside)."""
    from ftcbed.cli.main import main
    c = tmp_path / "c.yaml"
    c.write_text(f"scenario: {CALM}\nseeds: 1\nplants: [ideal]\nfault_suite:\n  n: 3\n"
                 f"  onset_s: [1.0, 2.0]\n  kinds:\n    - {{kind: effectiveness, magnitude: {rng}}}\n")
    assert main(["campaign", str(c), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert f"{c}:8: fault_suite.kinds.0.magnitude: the range" in err[0], err[0]
    assert "(0, 1]" in err[0] and f"at {at}" in err[0] and "could not draw" not in err[0]


def test_gym_fault_range_checked_against_the_kind():
    """gym's faults= takes the same spec: a range beyond the kind's domain is refused."""
    from ftcbed.campaign.fault_suite import KindDraw
    with pytest.raises(ValueError, match=r"^magnitude: the range \[0.3, 1.9\].*\(0, 1\]"):
        KindDraw("effectiveness", "elevator", (0.3, 1.9))
    with pytest.raises(ValueError, match=r"^magnitude: the range .*signed.*at -0.1"):
        KindDraw("reversal", "elevator", (0.1, 0.5), signed=True)   # a drawn sign: -0.1
    KindDraw("effectiveness", "elevator", (0.3, 1.0))       # the whole domain is fine


def test_a_suite_with_a_shorter_duration_ignores_the_base_faults_it_replaces(tmp_path, capsys):
    """paper-case15's faults start at 20 s; a fault suite replaces them, so a campaign of it
    at duration_s=18 with onsets in [5, 15] s is valid (its 3 cases' own faults are
    checked); a bad set: entry is reported at the set: line (4), not at fault_suite."""
    from ftcbed.campaign.sweep import load_campaign
    from ftcbed.cli.main import main
    base = ROOT / "scenarios" / "paper-case15.yaml"
    assert min(f.start_s for f in load_scenario(base).faults) > 18.0
    text = (f"scenario: {base}\nseeds: 1\nplants: [ideal]\n"
            "set: [duration_s=18, \"reference.segments=[]\"]\n"
            "fault_suite: {n: 3, seed: 3, onset_s: [5.0, 15.0]}\n")
    c = tmp_path / "fs.yaml"
    c.write_text(text)
    camp = load_campaign(c)
    assert len(camp.specs) == 3
    for s in camp.specs:
        assert s.scenario["duration_s"] == 18.0
        assert s.scenario["faults"] and all(5.0 <= f["start_s"] <= 15.0 for f in s.scenario["faults"])
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("duration_s=18", "duration_s=-1"))
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"ftcbed: error: {bad}:4: set: "), err
    assert "duration_s" in err[0] and "fault_suite" not in err[0], err
