"""Mistakes a user makes that must be caught before flying (exit 2, nothing written,
one line on stderr, nothing on stdout), and what a plant cannot model is said aloud."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ftcbed.fdm.ideal import IdealPlant
from ftcbed.fdm.plant import Command, FaultState, InitialCondition, WindSample
from ftcbed.cli.main import main
from ftcbed.scenario.schema import load_scenario

ROOT = Path(__file__).resolve().parent.parent
CALM_SC = str(ROOT / "scenarios" / "paper-calm.yaml")


@pytest.mark.parametrize("sets, words", [
    (["envelope.alpha_stall_deg=0.4"], ["alpha_stall_deg", "radians"]),
    (["controller.name=pid", "controller.pid.theta_cmd_limit_deg=0.3"], ["theta_cmd_limit_deg"]),
    (["outputs.telemetry.elevator_limit_deg=0.436"], ["elevator_limit_deg"]),
    (["reference.segments.0.value_deg=60"], ["reference.segments", "63 deg"]),
    (["initial.altitude_m=5900", "initial.airspeed_mps=12"], ["cannot trim", "initial.airspeed_mps"]),
])
@pytest.mark.parametrize("plant", ["ideal", "jsbsim"])
def test_unit_slips_and_untrimmable_starts_exit_2(sets, words, plant, tmp_path, capfd):
    out = tmp_path / "o"
    argv = ["run", CALM_SC, "--plant", plant, "--out", str(out), "--no-figures"]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == 2
    cap = capfd.readouterr()
    assert cap.out == ""                      # no table, no JSBSim "Sorry ..." on stdout
    assert all(w in cap.err for w in words), cap.err
    assert len(cap.err.strip().splitlines()) == 1
    assert not out.exists()


def test_speedup_needs_mavlink(tmp_path, capsys):
    assert main(["run", CALM_SC, "--speedup", "5", "--out", str(tmp_path / "o")]) == 2
    assert "--mavlink" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_ideal_plant_says_what_it_cannot_model(tmp_path, capsys):
    """slow-actuator.yaml's rate_limit fault has no meaning without actuator dynamics: the
    ideal run says so on stderr and in the record's meta, and still flies."""
    rc = main(["run", str(ROOT / "scenarios" / "slow-actuator.yaml"), "--plant", "ideal",
               "--out", str(tmp_path / "o"), "--no-figures"])
    err = capsys.readouterr().err
    assert rc == 0                             # the ideal run completes (it ignores the fault)
    assert "rate_limit fault has no effect" in err
    from ftcbed.flight.record import load_record
    _, meta = load_record(tmp_path / "o" / "record.npz")
    assert any("rate_limit" in n for n in meta["notes"])


def test_ideal_throttle_stuck_holds_the_thrust():
    """Throttle stuck on the ideal model: thrust stays exactly where it was while the
    command moves (as on JSBSim)."""
    p = IdealPlant(sim_rate_hz=1000.0)
    p.reset(InitialCondition(), 0)
    tc = p.trim_command()
    o0 = p.step(tc, WindSample())
    p.apply_faults(FaultState(throttle_stuck=True))
    o1 = p.step(Command(tc.elevator_cmd_rad, 1.0), WindSample())
    assert o1.thrust_n == o0.thrust_n
    p.apply_faults(FaultState())
    o2 = p.step(Command(tc.elevator_cmd_rad, 1.0), WindSample())
    assert o2.thrust_n == pytest.approx(p.af.thrust_max_n, rel=1e-12)


def test_paper56_signals_are_recorded(paper_case_run):
    """In paper56 mode the record carries what the ideal model received: paper_delta (the
    (56) terms) equal to the wind field's over the last plant step, i.e. at t - 1 ms
    (measured 6e-14, tolerance 1e-12, against values up to 0.76), and the wind signals
    paper_wind_mps equal to the field's at the tick times (measured exact; 1e-12);
    JSBSim gets the same signals (recorded) and no additive terms. Flights: the session's
    case-14 seed-1 runs (tests/conftest.py)."""
    from ftcbed.fdm.jsbsim.airframe import load_airframe
    from ftcbed.fdm.wind import build_wind_field
    sc = load_scenario(ROOT / "scenarios" / "paper-case14.yaml", seed=1)
    ri = paper_case_run("paper-case14.yaml", "ideal", 1).arrays
    rj = paper_case_run("paper-case14.yaml", "jsbsim", 1).arrays
    ic = sc.initial.initial_condition()
    field = build_wind_field(sc.wind, seed=sc.seed, duration_s=sc.duration_s,
                             airspeed_mps=ic.airspeed_mps, altitude_m=ic.altitude_m,
                             heading_rad=ic.heading_rad,
                             wingspan_m=load_airframe(sc.plant.aircraft).span_m)
    t = ri["t_s"]
    at_t = field.series(t)
    before = field.series(np.maximum(t - 1.0 / sc.sim_rate_hz, 0.0))
    assert np.abs(ri["paper_delta"]).max() > 0.01
    np.testing.assert_allclose(ri["paper_delta"], before["paper_delta"], atol=1e-12, rtol=0)
    np.testing.assert_allclose(ri["paper_wind_mps"], np.column_stack(
        [at_t["paper_wind_x_mps"], at_t["paper_wind_h_mps"]]), atol=1e-12, rtol=0)
    assert np.array_equal(ri["paper_wind_mps"], rj["paper_wind_mps"])
    assert np.abs(ri["paper_wind_mps"][:, 0]).max() > 0.1
    assert np.all(rj["paper_delta"] == 0.0)
    # JSBSim's recorded along-track wind is the (56) horizontal signal (heading north)
    np.testing.assert_allclose(rj["wind_ned_mps"][1:, 0], rj["paper_wind_mps"][1:, 0], atol=2e-3)
