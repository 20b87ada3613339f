"""Flying through ftcbed.fly: determinism, sub-stepping, the paper's (56) wind reaching JSBSim, wind
direction, faults and terminated flights."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ftcbed.fdm.plant import Command, InitialCondition, WindSample
from ftcbed import fly
from ftcbed.flight.simulate import ExitStatus
from ftcbed.scenario.schema import load_scenario

ROOT = Path(__file__).resolve().parent.parent
SC = ROOT / "scenarios"


def _short(name, *extra):
    return load_scenario(SC / name, ("duration_s=24", "outputs.figures=false") + tuple(extra))


@pytest.mark.parametrize("plant", ["ideal", "jsbsim"])
def test_same_scenario_and_seed_is_bit_identical(plant):
    """Two runs of the same scenario and seed: every recorded array equal to the bit
    (np.array_equal, NaN-aware), including turbulence drawn from the seed."""
    sc = _short("light-turbulence.yaml")
    a = fly(sc, plant=plant).arrays
    b = fly(sc, plant=plant).arrays
    assert a.keys() == b.keys()
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=True), k
    c = fly(load_scenario(SC / "light-turbulence.yaml", ("duration_s=24",), seed=sc.seed + 1),
            plant=plant).arrays
    assert not np.array_equal(a["wind_ned_mps"], c["wind_ned_mps"])


@pytest.mark.parametrize("plant_cls", ["ideal", "jsbsim"])
def test_advance_equals_step(plant_cls):
    """Plant.advance (used for sub-steps) leaves exactly the state `step` would: 30
    steps one way and 29 advances + 1 step the other give identical observations."""
    if plant_cls == "ideal":
        from ftcbed.fdm.ideal import IdealPlant as P
    else:
        from ftcbed.fdm.jsbsim.plant import JSBSimPlant as P
    ic = InitialCondition()
    wind = WindSample((1.0, -0.5, 0.3), (0.0, 0.01, 0.0))
    p1, p2 = P(sim_rate_hz=1000.0), P(sim_rate_hz=1000.0)
    p1.reset(ic, 0)
    p2.reset(ic, 0)
    cmd = Command(p1.trim_command().elevator_cmd_rad + 0.02, p1.trim_command().throttle_cmd)
    for _ in range(30):
        o1 = p1.step(cmd, wind)
    for _ in range(29):
        p2.advance(cmd, wind)
    o2 = p2.step(cmd, wind)
    assert o1 == o2


def test_paper56_reaches_jsbsim_as_physical_wind(paper_case_run):
    """On JSBSim the (56) signals arrive as physical wind: the recorded wind is
    omega_x along track (north here) and -omega_h down (case 15, seed 1: omega_x up to
    2.0 m/s, omega_h up to 0.24 m/s), and the ideal plant sees no physical wind in that
    mode (it takes (56)'s terms). The recorded wind is the one applied over the last plant
    step (1 ms earlier): tolerance 1.5 x (1 ms x the signal's largest rate), measured max
    difference 2.7e-3 m/s north, 1.7e-4 m/s down. A sign error in the vertical wind would
    miss by 2 |omega_h| = 0.48 m/s. (The cases 14/15 completion tests: test_reproduction.py.)"""
    rj = paper_case_run("paper-case15.yaml", "jsbsim", 1).arrays
    ri = paper_case_run("paper-case15.yaml", "ideal", 1).arrays
    wx, wh = rj["paper_wind_mps"][1:, 0], rj["paper_wind_mps"][1:, 1]
    assert np.abs(wx).max() > 0.3 and np.abs(wh).max() > 0.02
    dt_ctrl = rj["t_s"][1] - rj["t_s"][0]
    for got, want in ((rj["wind_ned_mps"][1:, 0], wx), (rj["wind_ned_mps"][1:, 2], -wh)):
        tol = 1.5 * 1e-3 * np.abs(np.diff(want)).max() / dt_ctrl
        np.testing.assert_allclose(got, want, atol=tol, rtol=0)
    assert np.abs(rj["wind_ned_mps"][:, 1]).max() < 1e-12
    assert np.abs(ri["wind_ned_mps"]).max() == 0.0


def test_terminated_flight_keeps_its_record():
    """A hard-over elevator ends the flight early with a non-completed exit; the record
    stops at the exit tick and every array has that length."""
    sc = load_scenario(SC / "hardover-crash.yaml")
    r = fly(sc, plant="jsbsim")
    assert r.exit_status is not ExitStatus.COMPLETED
    n = r.arrays["t_s"].size
    assert 1 < n < sc.duration_s * sc.control_rate_hz
    assert all(v.shape[0] == n for v in r.arrays.values())
    assert r.meta["exit_status"] == r.exit_status.value
    assert r.meta["exit_time_s"] == pytest.approx(r.arrays["t_s"][-1])


def test_ramped_fault_reaches_its_full_magnitude():
    """A 2 s effectiveness ramp from 1 to 0.6 starting at 1 s: the recorded effectiveness
    is 1 before, linear during (to 1e-12), and exactly 0.6 once the ramp is over."""
    sc = load_scenario(SC / "paper-calm.yaml", (
        "duration_s=6", "reference.segments=[]",
        "faults=[{target: elevator, kind: effectiveness, start_s: 1.0, ramp_s: 2.0, magnitude: 0.6}]"))
    a = fly(sc, plant="ideal").arrays
    t, eff = a["t_s"], a["fault_elevator_effectiveness"]
    assert np.all(eff[t < 1.0] == 1.0)
    mid = (t > 1.05) & (t < 2.95)
    # the row at tick t records the state applied over the step starting at t - dt
    expect = 1.0 - 0.4 * ((t[mid] - 0.001) - 1.0) / 2.0
    assert np.abs(eff[mid] - expect).max() < 1e-12
    assert np.all(eff[t >= 3.01] == 0.6)


@pytest.mark.parametrize("plant", ["ideal", "jsbsim"])
@pytest.mark.parametrize("from_deg, sign", [(0.0, -1.0), (180.0, 1.0)])
def test_steady_wind_direction_on_both_plants(plant, from_deg, sign):
    """Wind *from* the north (from_deg = 0) is a headwind for an aircraft flying north:
    the horizontal groundspeed is the air-relative horizontal speed minus 5 m/s; from the
    south (180) plus 5 m/s. Checked over the last 5 s of a 15 s level flight (0.05 m/s:
    the air-relative flight-path angle differs from gamma by well under 1 deg)."""
    sc = load_scenario(SC / "paper-calm.yaml", (
        "duration_s=15", "faults=[]", "reference.segments=[]", "reference.initial_deg=0",
        "wind.model=physical", "wind.steady.speed_mps=5", f"wind.steady.from_deg={from_deg}"))
    a = fly(sc, plant=plant).arrays
    late = a["t_s"] >= 10.0
    w = a["wind_ned_mps"][late]
    assert np.allclose(w[:, 0], 5.0 * sign, atol=1e-9) and np.allclose(w[:, 1:], 0.0, atol=1e-9)
    air_h = a["airspeed_mps"][late] * np.cos(a["gamma_rad"][late])
    np.testing.assert_allclose(a["groundspeed_mps"][late] - air_h, 5.0 * sign, atol=0.05)
