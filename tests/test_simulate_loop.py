"""The flight loop's shortcuts give what the plain per-step evaluation gives:

- the fault schedule is looked at only in ticks where a change time or a varying interval
  falls among the plant steps: the fault state in force at every plant step is still
  `FaultSchedule.state_at` of that step's start time (n / sim_rate_hz);
- a reference that says how long its value holds (`constant_until`) is evaluated only when
  that time is reached: the recorded gamma command is still the profile's value at every
  tick, bit for bit; `constant_until` itself never claims a hold the profile breaks;
- the envelope check's finite-sum shortcut gives the status of the six separate checks.
The plant is handed a changed state exactly at the steps where the schedule's state changes
(ramps, intermittent events: the loop re-evaluates them only where FaultSchedule.constant_until
says they may change).
(Planted: the tick's first step time instead of its last deciding the fault look-up -> the
change inside a tick was applied a tick late: fails; the loop's hold 0.05 s beyond
constant_until's -> fails; constant_until of a doublet without its
margin -> fails at the switching times; the finite-sum shortcut alone (no per-field check
when the sum overflows) -> the 1e308 case fails.)"""
from __future__ import annotations

import math
import random
from pathlib import Path

import numpy as np
import pytest

from ftcbed.controller.base import NO_DIAGNOSTICS
from ftcbed.fdm.faults import FaultEvent, FaultSchedule
from ftcbed.fdm.plant import NOMINAL, Command, InitialCondition, Observation
from ftcbed.fdm.wind import CalmWind
from ftcbed.scenario.reference import ReferenceProfile, ReferenceSegment, ReferenceSignal
from ftcbed.flight.simulate import Envelope, ExitStatus, simulate

ROOT = Path(__file__).resolve().parent.parent

OBS = Observation(t_s=0.0, gamma_rad=0.0, alpha_rad=0.05, q_rad_s=0.0, theta_rad=0.05,
                  airspeed_mps=25.0, altitude_m=1000.0, north_m=0.0, rho_kgm3=1.1,
                  elevator_rad=0.0, throttle=0.4)
CMD = Command(0.0, 0.4)


class RecordingPlant:
    """Logs the fault state in force at each plant step; the same Observation always."""

    name = "recording"

    def __init__(self, rate_hz):
        self.dt_s = 1.0 / rate_hz
        self.fault = None
        self.log = []
        self.applied = []

    def reset(self, initial, seed):
        return OBS

    def apply_faults(self, fault):
        self.fault = fault
        self.applied.append((len(self.log), fault))   # (the plant step it acts from, state)

    def advance(self, command, wind):
        self.log.append(self.fault)

    def step(self, command, wind):
        self.log.append(self.fault)
        return OBS

    def trim_command(self):
        return CMD


class ConstantLaw:
    name = "constant"

    def __init__(self, rate_hz):
        self.period_s = 1.0 / rate_hz

    def reset(self):
        pass

    def update(self, t, obs, ref):
        return CMD

    diagnostics = NO_DIAGNOSTICS


def _fly(plant_hz, control_hz, faults, reference=None, duration_s=3.0):
    plant = RecordingPlant(plant_hz)
    ref = reference or ReferenceSignal(ReferenceProfile(), 25.0)
    rec = simulate(plant, ConstantLaw(control_hz), ref, CalmWind(duration_s),
                   FaultSchedule(faults), InitialCondition(), sim_rate_hz=plant_hz,
                   control_rate_hz=control_hz, duration_s=duration_s)
    return plant, rec


SCHEDULES = {
    # change times on the plant grid, between grid points, inside a control period
    "steps": (FaultEvent("elevator", "effectiveness", 0.5, end_s=1.2345, magnitude=0.7),
              FaultEvent("elevator", "bias", 0.5037, magnitude=0.05),
              FaultEvent("throttle", "effectiveness", 2.0071, magnitude=0.5)),
    "ramp": (FaultEvent("elevator", "effectiveness", 0.4213, ramp_s=0.6, magnitude=0.6),),
    "intermittent": (FaultEvent("elevator", "intermittent", 1.0017, end_s=2.5, magnitude=0.5,
                                period_s=0.3),
                     FaultEvent("throttle", "bias", 1.5, magnitude=0.1)),
    # long intermittent events (one from t = 0, switches on and off the plant grid) and
    # overlapping ramps (a negative bias: its first value is -0.0) with one
    "intermittent_long": (FaultEvent("elevator", "intermittent", 0.2503, magnitude=0.4,
                                     period_s=0.37, duty=0.3),
                          FaultEvent("throttle", "intermittent", 0.0, magnitude=0.7,
                                     period_s=0.1)),
    "ramps_overlap": (FaultEvent("elevator", "bias", 0.3, ramp_s=1.1, magnitude=-0.04),
                      FaultEvent("elevator", "effectiveness", 0.3005, end_s=2.9, ramp_s=0.8,
                                 magnitude=0.5),
                      FaultEvent("throttle", "intermittent", 1.0, end_s=2.2, magnitude=0.5,
                                 period_s=0.25, duty=0.61),
                      FaultEvent("throttle", "bias", 1.7, ramp_s=0.4, magnitude=0.1)),
    "none": (),
}


@pytest.mark.parametrize("rates", [(1000.0, 100.0), (120.0, 120.0), (300.0, 100.0),
                                   (100.0, 25.0)])
@pytest.mark.parametrize("name", sorted(SCHEDULES))
def test_fault_state_at_every_plant_step_is_the_schedules(rates, name):
    plant_hz, control_hz = rates
    schedule = FaultSchedule(SCHEDULES[name])
    plant, rec = _fly(plant_hz, control_hz, SCHEDULES[name])
    assert rec.meta.exit_status == "completed"
    assert len(plant.log) == round(3.0 * plant_hz)
    wants = [schedule.state_at(n / plant_hz) for n in range(len(plant.log))]
    for n, (got, want) in enumerate(zip(plant.log, wants)):
        assert got == want, f"plant step {n} (t = {n / plant_hz:.6f} s)"
    # the plant is handed a changed state exactly at the steps where the schedule's changes
    # (after the nominal state the loop starts with)
    changed = [n for (n, f), (_, before) in zip(plant.applied[1:], plant.applied) if f != before]
    assert plant.applied[0] == (0, NOMINAL)
    assert changed == [n for n, w in enumerate(wants) if w != (wants[n - 1] if n else NOMINAL)]


def _random_profile(rnd: random.Random) -> ReferenceProfile:
    segs = []
    for _ in range(rnd.randint(1, 4)):
        kind = rnd.choice(["step", "ramp", "sine", "doublet"])
        start = rnd.choice([0.0, 0.37, 1.0, rnd.uniform(0, 3)])
        end = start + rnd.choice([0.01, 0.5, 1.3]) if rnd.random() < 0.7 else None
        if kind == "step":
            segs.append(ReferenceSegment("step", start, value_deg=rnd.uniform(-3, 3)))
        elif kind == "ramp":
            segs.append(ReferenceSegment("ramp", start, rate_deg_s=rnd.uniform(-2, 2), end_s=end))
        elif kind == "sine":
            segs.append(ReferenceSegment("sine", start, amplitude_deg=1.0, period_s=0.7, end_s=end))
        else:
            segs.append(ReferenceSegment("doublet", start, amplitude_deg=rnd.uniform(0.5, 2),
                                         duration_s=rnd.choice([0.1, 0.3, 0.77])))
    return ReferenceProfile(initial_deg=rnd.uniform(-2, 2), segments=tuple(segs))


def test_constant_until_never_claims_a_hold_the_profile_breaks():
    rnd = random.Random(11)
    for _ in range(300):
        p = _random_profile(rnd)
        for t in [0.0, rnd.uniform(0, 4)] + [s.start_s for s in p.segments]:
            u = p.constant_until(t)
            if not u > t:
                continue
            v = p.gamma_cmd_rad(t)
            hi = min(u, t + 5.0)
            probes = [t + (hi - t) * f for f in (0.0, 0.25, 0.5, 0.999999)]
            probes += [math.nextafter(u, -math.inf)] if math.isfinite(u) else []
            # the doublet's switching times, from just below
            for s in p.segments:
                if s.kind == "doublet":
                    for edge in (s.start_s + s.duration_s, s.start_s + 2 * s.duration_s):
                        probes += [math.nextafter(edge, -math.inf), edge - 1e-12]
            for tp in probes:
                if t <= tp < u:
                    assert p.gamma_cmd_rad(tp) == v, (p, t, u, tp)


def test_recorded_reference_is_the_profile_at_every_tick():
    """A profile of every segment kind, flown at 100 Hz: with the hold, the raw gamma
    command column is still gamma_cmd_rad(t_k) at every tick (bit for bit)."""
    prof = ReferenceProfile(initial_deg=1.0, segments=(
        ReferenceSegment("step", 0.25, value_deg=2.0),
        ReferenceSegment("doublet", 0.5, amplitude_deg=1.5, duration_s=0.3),
        ReferenceSegment("ramp", 1.4, rate_deg_s=2.0, end_s=1.9),
        ReferenceSegment("sine", 2.1, amplitude_deg=1.0, period_s=0.4, end_s=2.6)))
    ref = ReferenceSignal(prof, 23.0)
    _, rec = _fly(100.0, 100.0, (), reference=ref)
    t = rec["t_s"]
    want = [prof.gamma_cmd_rad(float(x)) for x in t]
    assert rec["gamma_cmd_rad"].tolist() == want
    assert (rec["airspeed_cmd_mps"] == 23.0).all()


def _obs(**kw):
    return Observation(**{**dict(t_s=0.0, gamma_rad=0.0, alpha_rad=0.05, q_rad_s=0.0,
                                 theta_rad=0.05, airspeed_mps=25.0, altitude_m=1000.0,
                                 north_m=0.0, rho_kgm3=1.1, elevator_rad=0.0, throttle=0.4),
                          **kw})


@pytest.mark.parametrize("field", ["gamma_rad", "alpha_rad", "q_rad_s", "theta_rad",
                                   "airspeed_mps", "altitude_m"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_envelope_non_finite_state_is_diverged(field, bad):
    assert Envelope().check(_obs(**{field: bad})) is ExitStatus.DIVERGED


def test_envelope_statuses():
    env = Envelope()
    assert env.check(_obs()) is None
    # finite values whose sum overflows: the separate checks decide, not the sum
    assert env.check(_obs(altitude_m=1e308, airspeed_mps=1e308)) is ExitStatus.OVERSPEED
    assert env.check(_obs(altitude_m=1e308, theta_rad=1e308)) is None
    assert env.check(_obs(altitude_m=-5.0)) is ExitStatus.GROUND_IMPACT
    assert env.check(_obs(on_ground=True)) is ExitStatus.GROUND_IMPACT
    assert env.check(_obs(airspeed_mps=60.0)) is ExitStatus.OVERSPEED
    assert env.check(_obs(airspeed_mps=5.0)) is ExitStatus.STALL
    assert env.check(_obs(alpha_rad=0.5)) is ExitStatus.STALL
    assert env.check(_obs(gamma_rad=1.2)) is ExitStatus.DIVERGED
    assert env.check(_obs(q_rad_s=-11.0)) is ExitStatus.DIVERGED
    # an unbounded envelope still ends a non-finite flight
    free = Envelope(rate_max_rad_s=math.inf, gamma_max_rad=math.inf, airspeed_max_mps=math.inf)
    assert free.check(_obs(q_rad_s=math.inf)) is ExitStatus.DIVERGED
    assert free.check(_obs(q_rad_s=1e300)) is None


def test_quiet_ticks_go_through_advance_steps_and_give_the_same_record():
    """A plant's optional advance_steps(command, wind, n) flies the sub-steps of a tick in
    which neither the fault nor the wind changes; ticks that reach a fault change time use
    advance() step by step. The record equals the one flown without advance_steps, bit for
    bit (paper-calm on the ideal plant: a fault at 20 s, 10 plant steps per tick)."""
    from ftcbed.fdm.ideal import IdealPlant
    from ftcbed.flight.assemble import assemble
    from ftcbed.scenario.schema import load_scenario

    calls = {"steps": 0, "advance": 0}

    class Counting(IdealPlant):
        def advance(self, c, w):
            calls["advance"] += 1
            super().advance(c, w)

        def advance_steps(self, c, w, n):
            calls["steps"] += 1
            super().advance_steps(c, w, n)

    class Plain(IdealPlant):
        advance_steps = None        # not offered: every sub-step through advance()

    sc = load_scenario(ROOT / "scenarios" / "paper-calm.yaml", ("duration_s=22",))
    a = assemble(sc, Counting(sim_rate_hz=sc.sim_rate_hz)).fly()
    b = assemble(sc, Plain(sim_rate_hz=sc.sim_rate_hz)).fly()
    assert calls["steps"] > 2000 and 0 < calls["advance"] < 100, calls
    for col in a:
        assert np.array_equal(a[col], b[col], equal_nan=True), col
