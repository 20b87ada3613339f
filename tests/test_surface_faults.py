"""Faults on the aileron, the rudder and each engine, inside JSBSim's FCS: for every new target
and kind the surface (or engine) does what the fault says, read from JSBSim's own positions
(fcs/aileron-pos-rad, fcs/rudder-pos-rad, fcs/throttle-pos-norm[i], propulsion thrust), never
from ftcbed's command. The events go through FaultEvent -> FaultSchedule -> apply_faults, as a
flight's do. The law's aileron/rudder command is held constant (Command.aileron_cmd_rad) so
that the expected surface is known in closed form; tolerances are stated per check."""
from __future__ import annotations

import math
import os

import pytest

os.environ.setdefault("JSBSIM_DEBUG", "0")

from ftcbed.fdm.faults import FaultEvent, FaultSchedule  # noqa: E402
from ftcbed.fdm.jsbsim.fcs import AEROSONDE_SERVOS, native_fcs_xml  # noqa: E402
from ftcbed.fdm.jsbsim.plant import JSBSimPlant  # noqa: E402
from ftcbed.fdm.plant import CALM, Command, InitialCondition, PlantError  # noqa: E402
from ftcbed.resources import aircraft_dir  # noqa: E402

RATE_HZ = 120.0
DT = 1.0 / RATE_HZ
ONSET_S = 0.5
MAX_RAD = AEROSONDE_SERVOS["aileron"].max_rad
RATE_MAX = AEROSONDE_SERVOS["aileron"].rate_max_rad_s
POS = {"aileron": "fcs/aileron-pos-rad", "rudder": "fcs/rudder-pos-rad"}


def test_native_fcs_file_is_the_generated_one():
    """aircraft/systems/ftcbed_fcs.xml is what fdm/jsbsim/fcs.py generates (one source):
    regenerate with `python -m ftcbed.fdm.jsbsim.fcs`."""
    assert (aircraft_dir() / "systems" / "ftcbed_fcs.xml").read_text() == native_fcs_xml()


def test_regenerating_writes_the_file_the_plant_loads(tmp_path, monkeypatch, capsys):
    """`python -m ftcbed.fdm.jsbsim.fcs` (main) writes native_fcs_xml() to
    systems/ftcbed_fcs.xml of the aircraft folder (here a temporary one), the file the
    Aerosonde's XML includes, and says where."""
    from ftcbed.fdm.jsbsim import fcs
    (tmp_path / "systems").mkdir()
    monkeypatch.setattr(fcs, "aircraft_dir", lambda: tmp_path)
    assert fcs.main([]) == 0
    assert (tmp_path / "systems" / "ftcbed_fcs.xml").read_text() == native_fcs_xml()
    assert "ftcbed_fcs.xml" in (aircraft_dir() / "aerosonde" / "aerosonde.xml").read_text()
    assert str(tmp_path / "systems" / "ftcbed_fcs.xml") in capsys.readouterr().out


@pytest.fixture(scope="module")
def plant():
    return JSBSimPlant(sim_rate_hz=RATE_HZ)


def _fly(plant, events, command_at, seconds, read):
    """Reset at the trim, fly `seconds` under the schedule of `events` with the command
    command_at(t, trim) and return [(t_after_step, read(fdm))]."""
    plant.reset(InitialCondition(), 0)
    trim = plant.trim_command()
    sched = FaultSchedule(tuple(events))
    out = []
    for k in range(int(round(seconds * RATE_HZ))):
        t = k * DT
        plant.apply_faults(sched.state_at(t))
        plant.step(command_at(t, trim), CALM)
        out.append(((k + 1) * DT, read(plant.fdm)))
    return out


def _surface_cmd(surface, value_rad):
    def at(t, trim):
        kw = {f"{surface}_cmd_rad": value_rad(t) if callable(value_rad) else value_rad}
        return Command(trim.elevator_cmd_rad, trim.throttle_cmd, **kw)
    return at


def _after(rows, t0):
    return [v for t, v in rows if t >= t0]


@pytest.mark.parametrize("surface", ["aileron", "rudder"])
def test_effectiveness_bias_reversal_position_limit(plant, surface):
    """A constant command c = 0.1 rad: steady surface (the lag settled, 1.5 s after the
    onset: 75 time constants) = p1 c + b for effectiveness 0.6 with bias 0.05 rad, -0.5 c for
    a reversal 0.5, and min(c, 0.2 x 25 deg) for position limits x 0.2 (to 1e-9 rad)."""
    c = 0.1
    cases = [
        ([FaultEvent(surface, "effectiveness", ONSET_S, magnitude=0.6),
          FaultEvent(surface, "bias", ONSET_S, magnitude=0.05)], 0.6 * c + 0.05),
        ([FaultEvent(surface, "reversal", ONSET_S, magnitude=0.5)], -0.5 * c),
        ([FaultEvent(surface, "position_limit", ONSET_S, magnitude=0.2)], 0.2 * MAX_RAD),
        ([], c),
    ]
    for events, expected in cases:
        rows = _fly(plant, events, _surface_cmd(surface, c), 2.0, lambda f: f[POS[surface]])
        assert rows[-1][1] == pytest.approx(expected, abs=1e-9), (events, expected)


@pytest.mark.parametrize("surface", ["aileron", "rudder"])
@pytest.mark.parametrize("direction", [1, -1])
def test_hardover_and_zero(plant, surface, direction):
    """Hard-over +1/-1: the surface at that travel limit (+-25 deg, to 1e-9 rad: JSBSim's
    hard-over lags into the limit at tau 0.02 s) from 0.5 s after the onset on, whatever the
    command (-0.05 rad against it); zero: at 0 rad (to 1e-9)."""
    rows = _fly(plant, [FaultEvent(surface, "hardover", ONSET_S, magnitude=direction)],
                _surface_cmd(surface, -0.05 * direction), 1.5, lambda f: f[POS[surface]])
    assert all(v == pytest.approx(direction * MAX_RAD, abs=1e-9)
               for v in _after(rows, ONSET_S + 0.5))
    rows = _fly(plant, [FaultEvent(surface, "zero", ONSET_S)], _surface_cmd(surface, 0.2), 2.0,
                lambda f: f[POS[surface]])
    assert rows[-1][1] == pytest.approx(0.0, abs=1e-9)
    assert _after(rows, 0.0)[int(0.4 * RATE_HZ)] == pytest.approx(0.2, abs=1e-6)


@pytest.mark.parametrize("surface", ["aileron", "rudder"])
def test_stuck_holds_the_onset_position(plant, surface):
    """A cosine command (0.15 rad, 1 Hz; -0.15 at the onset): from the onset on the surface keeps exactly the
    position it had at the step before the onset, while the command keeps moving."""
    rows = _fly(plant, [FaultEvent(surface, "stuck", ONSET_S)],
                _surface_cmd(surface, lambda t: 0.15 * math.cos(2 * math.pi * t)), 2.0,
                lambda f: f[POS[surface]])
    at_onset = [v for t, v in rows if t <= ONSET_S + 1e-12][-1]
    held = _after(rows, ONSET_S + DT + 1e-12)
    assert abs(at_onset) > 0.05                       # stuck somewhere, not at 0
    assert max(abs(v - at_onset) for v in held) <= 1e-12


@pytest.mark.parametrize("surface", ["aileron", "rudder"])
def test_rate_limit_and_runaway(plant, surface):
    """rate_limit 0.05: a 0.2 rad step command then moves the surface at 0.05 x 200 deg/s
    = 0.1745 rad/s at most (per step, to 1e-12 rad); runaway -0.5 rad/s: the surface drifts
    at 0.5 rad/s (per step to 1e-9) down to -25 deg, against a +0.1 rad command."""
    rows = _fly(plant, [FaultEvent(surface, "rate_limit", 0.0, magnitude=0.05)],
                _surface_cmd(surface, lambda t: 0.2 if t >= ONSET_S else 0.0), 2.5,
                lambda f: f[POS[surface]])
    steps = [b[1] - a[1] for a, b in zip(rows, rows[1:])]
    limit = 0.05 * RATE_MAX * DT
    assert max(abs(d) for d in steps) <= limit + 1e-12
    assert max(abs(d) for d in steps) == pytest.approx(limit, rel=1e-9)   # it binds
    assert rows[-1][1] == pytest.approx(0.2, abs=1e-6)                    # and arrives
    rows = _fly(plant, [FaultEvent(surface, "runaway", ONSET_S, magnitude=-0.5)],
                _surface_cmd(surface, 0.1), 2.5, lambda f: f[POS[surface]])
    drift = [(b[1] - a[1]) / DT for a, b in zip(rows, rows[1:])
             if a[0] > ONSET_S + 0.1 and b[1] > -MAX_RAD + 1e-6]
    assert len(drift) > 20 and all(d == pytest.approx(-0.5, rel=1e-6) for d in drift)
    assert rows[-1][1] == pytest.approx(-MAX_RAD, abs=1e-12)


def test_intermittent_aileron(plant):
    """intermittent 0.25, period 0.5 s, duty 0.5: with the lag settled the surface is 0.25 c
    late in each on-part and c late in each off-part (to 1e-6 rad)."""
    c = 0.1
    rows = _fly(plant, [FaultEvent("aileron", "intermittent", 0.0, magnitude=0.25, period_s=0.5,
                                   duty=0.5)], _surface_cmd("aileron", c), 2.0,
                lambda f: f[POS["aileron"]])
    by_t = dict(rows)
    for t_on, t_off in ((1.24, 1.49), (1.74, 1.99)):
        near = min(by_t, key=lambda t: abs(t - t_on))
        assert by_t[near] == pytest.approx(0.25 * c, abs=1e-6)
        near = min(by_t, key=lambda t: abs(t - t_off))
        assert by_t[near] == pytest.approx(c, abs=1e-6)


def _engine(f):
    return (f["fcs/throttle-pos-norm"], f["propulsion/engine/thrust-lbs"])


def test_engine0_faults_native(plant):
    """The Aerosonde's engine[0] (its unit motor: fcs/throttle-pos-norm = lbf demanded):
    effectiveness 0.5 halves it, zero (flame-out) makes it and the thrust 0, hard-over +1
    gives the full thrust-max, stuck holds the value at onset against a throttle change; a
    per-engine command (engine_throttle_cmds) replaces the shared throttle. Exact (x 1.0)."""
    tmax = plant.fdm["propulsion/thrust-max-lbf"] if plant.fdm is not None else None
    thr = lambda th: (lambda t, trim: Command(trim.elevator_cmd_rad, th(t, trim)))  # noqa: E731
    base = _fly(plant, [], thr(lambda t, tr: tr.throttle_cmd), 1.0, _engine)
    tmax = plant.fdm["propulsion/thrust-max-lbf"]
    trim_thr = plant.trim_command().throttle_cmd
    assert base[-1][1][0] == pytest.approx(trim_thr * tmax, rel=1e-12)
    rows = _fly(plant, [FaultEvent("engine[0]", "effectiveness", ONSET_S, magnitude=0.5)],
                thr(lambda t, tr: tr.throttle_cmd), 1.0, _engine)
    assert rows[-1][1][0] == pytest.approx(0.5 * trim_thr * tmax, rel=1e-12)
    rows = _fly(plant, [FaultEvent("engine[0]", "zero", ONSET_S)],
                thr(lambda t, tr: tr.throttle_cmd), 1.0, _engine)
    assert rows[-1][1] == (0.0, 0.0)
    rows = _fly(plant, [FaultEvent("engine[0]", "hardover", ONSET_S, magnitude=1)],
                thr(lambda t, tr: tr.throttle_cmd), 1.0, _engine)
    assert rows[-1][1][0] == tmax
    rows = _fly(plant, [FaultEvent("engine[0]", "stuck", ONSET_S)],
                thr(lambda t, tr: 0.2 if t >= ONSET_S else tr.throttle_cmd), 1.0, _engine)
    assert rows[-1][1][0] == pytest.approx(trim_thr * tmax, rel=1e-12)
    rows = _fly(plant, [], lambda t, tr: Command(tr.elevator_cmd_rad, tr.throttle_cmd,
                                                 engine_throttle_cmds=(0.3,)), 0.5, _engine)
    assert rows[-1][1][0] == pytest.approx(0.3 * tmax, rel=1e-12)


def test_unknown_targets_and_commands_fail_loudly(plant):
    """engine[1] of a single-engine aircraft and a per-engine command of the wrong length
    are PlantErrors naming them, not silently ignored."""
    plant.reset(InitialCondition(), 0)
    with pytest.raises(PlantError, match=r"engine\[1\]"):
        plant.apply_faults(FaultSchedule((FaultEvent("engine[1]", "zero", 0.0),)).state_at(0.0))
    plant.reset(InitialCondition(), 0)
    trim = plant.trim_command()
    with pytest.raises(PlantError, match="engine_throttle_cmds"):
        plant.step(Command(trim.elevator_cmd_rad, 0.5, engine_throttle_cmds=(0.5, 0.5)), CALM)


def test_target_and_kind_validation():
    """A target that is none, an engine kind only surfaces take, a surface bias in degrees:
    ValueError naming the field."""
    with pytest.raises(ValueError, match="target: must be one of"):
        FaultEvent("flap", "zero", 1.0)
    with pytest.raises(ValueError, match="kind: runaway is an"):
        FaultEvent("engine[0]", "runaway", 1.0, magnitude=0.5)
    with pytest.raises(ValueError, match="aileron bias"):
        FaultEvent("aileron", "bias", 1.0, magnitude=5.0)


def test_engine_out_on_a_twin_wrapped():
    """JSBSim's bundled c310 (wrapped): engine[1] zero (flame-out) at 0.5 s puts that
    engine's own fcs/throttle-pos-norm[1] at 0 exactly and leaves engine 0's at the shared
    throttle; engine 1's thrust (propulsion/engine[1]/thrust-lbs) falls below 20 % of engine
    0's within 3 s while engine 0's stays within 5 % of its trim value; engine[0]
    effectiveness 0.5 halves throttle-pos-norm[0] (exact)."""
    twin = JSBSimPlant("c310", sim_rate_hz=RATE_HZ)
    assert twin.fault_targets >= {"engine[0]", "engine[1]"}
    read = lambda f: (f["fcs/throttle-pos-norm[0]"], f["fcs/throttle-pos-norm[1]"],  # noqa: E731
                      f["propulsion/engine[0]/thrust-lbs"], f["propulsion/engine[1]/thrust-lbs"])
    twin.reset(InitialCondition(airspeed_mps=50.0), 0)
    thr0 = twin.trim_command().throttle_cmd

    def fly(events, seconds):
        twin.reset(InitialCondition(airspeed_mps=50.0), 0)
        sched = FaultSchedule(tuple(events))
        rows = []
        for k in range(int(seconds * RATE_HZ)):
            twin.apply_faults(sched.state_at(k * DT))
            twin.step(twin.trim_command(), CALM)
            rows.append(read(twin.fdm))
        return rows

    rows = fly([FaultEvent("engine[1]", "zero", ONSET_S)], 3.5)
    t0_thrust = rows[int(0.4 * RATE_HZ)][2]
    assert rows[-1][1] == 0.0 and rows[-1][0] == pytest.approx(thr0, rel=1e-12)
    assert rows[-1][3] < 0.2 * rows[-1][2]
    assert rows[-1][2] == pytest.approx(t0_thrust, rel=0.05)
    rows = fly([FaultEvent("engine[0]", "effectiveness", ONSET_S, magnitude=0.5)], 1.0)
    assert rows[-1][0] == pytest.approx(0.5 * thr0, rel=1e-12) and rows[-1][1] == \
        pytest.approx(thr0, rel=1e-12)


def test_surface_fold_by_target_and_order():
    """The schedule folds events on the new targets into FaultState.surfaces: each target's
    SurfaceFault has exactly the fields its events set (the longitudinal fields stay
    nominal), the pairs are sorted by target whatever the events' order, a ramp is linear
    (bias 0.1 rad over 2 s: 0.05 at 1 s), and an engine hard-over is effectiveness 0 with
    bias 1 (full) as the throttle's is."""
    from ftcbed.fdm.plant import NOMINAL, SurfaceFault
    evs = (FaultEvent("rudder", "bias", 0.0, ramp_s=2.0, magnitude=0.1),
           FaultEvent("aileron", "stuck", 0.0),
           FaultEvent("engine[1]", "hardover", 0.0, magnitude=1))
    a = FaultSchedule(evs).state_at(1.0)
    b = FaultSchedule(evs[::-1]).state_at(1.0)
    assert a == b and [t for t, _ in a.surfaces] == ["aileron", "engine[1]", "rudder"]
    assert a.surface("aileron") == SurfaceFault(stuck=True)
    assert a.surface("rudder") == SurfaceFault(bias=pytest.approx(0.05, abs=1e-15))
    assert a.surface("engine[1]") == SurfaceFault(effectiveness=0.0, bias=1.0)
    assert a.surface("engine[0]") == SurfaceFault()
    from dataclasses import replace
    assert replace(a, surfaces=()) == NOMINAL


def test_wrapped_elevator_servo_lag_is_the_tau_the_scenario_sets():
    """A wrapped aircraft (c310) takes the elevator servo's tau from the scenario
    (Actuators.elevator_tau_s = 0.1 s, written to the ftcbed/elevator/tau-sec its wrapper
    declares): a 0.02 rad command step from the trim moves ftcbed/elevator-servo-rad as
    JSBSim's lag filter C1/(s + C1), C1 = 1/tau, discretised by Tustin (FGFilter: y_n =
    ca (u_n + u_(n-1)) + cb y_(n-1), ca = dt/(2 tau + dt), cb = (2 tau - dt)/(2 tau + dt)),
    to 1e-12 rad over 0.5 s."""
    from ftcbed.fdm.jsbsim.aircraft import Actuators
    tau, step = 0.1, 0.02
    p = JSBSimPlant("c310", sim_rate_hz=RATE_HZ, actuators=Actuators(elevator_tau_s=tau))
    assert p.fdm["ftcbed/elevator/tau-sec"] == tau
    p.reset(InitialCondition(airspeed_mps=50.0), 0)
    trim = p.trim_command()
    x0 = p.fdm["ftcbed/elevator-servo-rad"]
    ca, cb = DT / (2 * tau + DT), (2 * tau - DT) / (2 * tau + DT)
    y = u_prev = 0.0
    for _ in range(int(0.5 * RATE_HZ)):
        p.step(Command(trim.elevator_cmd_rad + step, trim.throttle_cmd), CALM)
        y, u_prev = ca * (step + u_prev) + cb * y, step
        assert p.fdm["ftcbed/elevator-servo-rad"] - x0 == pytest.approx(y, abs=1e-12)


@pytest.fixture(scope="module")
def c310():
    return JSBSimPlant("c310", sim_rate_hz=RATE_HZ)


def _fly_wrapped(p, events, seconds):
    """Fly the wrapped aircraft at its trim command (the plant's hold flies the ailerons);
    rows of (left aileron, right aileron, rudder) from JSBSim's own positions."""
    p.reset(InitialCondition(airspeed_mps=50.0), 0)
    sched = FaultSchedule(tuple(events))
    rows = []
    for k in range(int(seconds * RATE_HZ)):
        p.apply_faults(sched.state_at(k * DT))
        p.step(p.trim_command(), CALM)
        f = p.fdm
        rows.append((f["fcs/left-aileron-pos-rad"], f["fcs/right-aileron-pos-rad"],
                     f["fcs/rudder-pos-rad"]))
    return rows


def test_wrapped_separate_ailerons_and_rudder(c310):
    """The c310 (wrapped, left and right ailerons, rudder faulted after its own FCS): a
    rudder hard-over -1 at 0.5 s puts fcs/rudder-pos-rad at the rudder's measured lower
    travel exactly (no ftcbed lag on a wrapped surface) and makes the hold move the ailerons;
    aileron_left stuck at 0.5 s keeps the left surface at its value at the onset (to 1e-12)
    while the right one moves by more than 0.5 deg; aileron_right zero puts only the right
    one at 0; `aileron` effectiveness 0.5 halves both sides against the same flight
    unfaulted (to 1e-9 rad: the surfaces are what the aerodynamics read, so the flights part
    slowly; compared over the first step after the onset)."""
    travel = {t: (lo, hi) for t, _, lo, hi in c310.ac.surfaces}
    assert {"aileron_left", "aileron_right", "rudder"} <= set(travel)
    hard = FaultEvent("rudder", "hardover", ONSET_S, magnitude=-1)
    rows = _fly_wrapped(c310, [hard, FaultEvent("aileron_left", "stuck", ONSET_S)], 3.0)
    k0 = int(ONSET_S * RATE_HZ)
    assert all(r[2] == travel["rudder"][0] for r in rows[k0 + 1:])
    held = [r[0] for r in rows[k0:]]
    assert max(abs(v - held[0]) for v in held) <= 1e-12
    right = [r[1] for r in rows[k0:]]
    assert max(right) - min(right) > math.radians(0.5)
    rows = _fly_wrapped(c310, [hard, FaultEvent("aileron_right", "zero", ONSET_S)], 3.0)
    assert all(r[1] == 0.0 for r in rows[k0 + 1:])
    assert max(abs(r[0]) for r in rows[k0 + 1:]) > math.radians(0.5)
    base = _fly_wrapped(c310, [FaultEvent("rudder", "hardover", 0.0, magnitude=-1)], 2.0)
    half = _fly_wrapped(c310, [FaultEvent("rudder", "hardover", 0.0, magnitude=-1),
                               FaultEvent("aileron", "effectiveness", 1.5, magnitude=0.5)], 2.0)
    k = int(1.5 * RATE_HZ)
    assert abs(base[k][0]) > 1e-3 and abs(base[k][1]) > 1e-3
    assert half[k][0] == pytest.approx(0.5 * base[k][0], abs=1e-9)
    assert half[k][1] == pytest.approx(0.5 * base[k][1], abs=1e-9)
