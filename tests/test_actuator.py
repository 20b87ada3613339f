"""The elevator actuator wrapper (ftcbed.fdm.actuator) against its stated model, step by step:
first-order lag exact at the plant step, x += (u - x)(1 - exp(-dt/tau)), then a rate limit
rate_max x dt a step, then the travel clip; each elevator fault kind; the inner plant gets
the surface; d_true's d3 referred to the command u0: d3 + g3 (surface - u0), with g3 =
qbar S c Cm_de / Iyy written out here."""
from __future__ import annotations

import math

import pytest

from ftcbed.fdm.actuator import ElevatorActuator
from ftcbed.fdm.ideal import IdealPlant
from ftcbed.fdm.jsbsim.airframe import load_airframe
from ftcbed.fdm.plant import CALM, NOMINAL, Command, FaultState, InitialCondition

IC = InitialCondition(altitude_m=1000.0, airspeed_mps=25.0)
AF = load_airframe()
TAU_S, RATE, LO, HI = 0.05, 1.0, -0.4, 0.3
DT = 1e-3


def _wrapped(tau_s=TAU_S, rate=RATE):
    p = ElevatorActuator(IdealPlant(sim_rate_hz=1000.0), tau_s, rate, LO, HI)
    obs = p.reset(IC, 0)
    return p, obs.elevator_rad, p.trim_command().throttle_cmd


def _surfaces(p, u0: float, thr: float, n: int) -> list[float]:
    return [p.step(Command(u0, thr), CALM).elevator_rad for _ in range(n)]


def _lag_then_rate(x: float, u: float, r: float) -> float:
    """One step of the stated model, unclipped: the lag's step, limited to +-r."""
    step = (u - x) * (1.0 - math.exp(-DT / TAU_S))
    return x + max(-r, min(r, step))


def test_small_step_is_the_exact_first_order_lag():
    """A 0.01 rad step (the lag's first step 2e-4 rad, under the rate limit's 1e-3):
    x_n = u + (x0 - u) exp(-n dt / tau), to 1e-12 rad over 200 steps."""
    p, x0, thr = _wrapped()
    u = x0 + 0.01
    got = _surfaces(p, u, thr, 200)
    for n, x in enumerate(got, 1):
        assert x == pytest.approx(u + (x0 - u) * math.exp(-n * DT / TAU_S), abs=1e-12)
    assert got[-1] - x0 == pytest.approx(0.01 * (1.0 - math.exp(-0.2 / TAU_S)), abs=1e-12)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_large_step_moves_at_the_rate_limit_then_lags(sign):
    """A 0.2 rad step either way: the lag asks for 3.9e-3 rad a step, the rate limit allows
    1e-3 (rate 1 rad/s x 1 ms), so the surface moves exactly 1e-3 rad a step until the lag's
    step falls below it; every step equals the stated model's."""
    p, x0, thr = _wrapped()
    u = x0 + sign * 0.2
    got = _surfaces(p, u, thr, 400)
    assert got[0] - x0 == pytest.approx(sign * RATE * DT, abs=1e-15)
    assert got[49] - x0 == pytest.approx(sign * 50 * RATE * DT, abs=1e-12)
    x = x0
    for g in got:
        x = _lag_then_rate(x, u, RATE * DT)
        assert g == pytest.approx(x, abs=1e-12)


@pytest.mark.parametrize("u, stop", [(2.0, HI), (-2.0, LO)])
def test_travel_clips_at_each_stop_and_the_limit_scale_shrinks_both(u, stop):
    p, _, thr = _wrapped(tau_s=0.0, rate=1000.0)
    assert _surfaces(p, u, thr, 5)[-1] == stop
    p.apply_faults(FaultState(elevator_limit_scale=0.5))
    assert _surfaces(p, u, thr, 5)[-1] == pytest.approx(0.5 * stop, abs=1e-15)


def test_each_fault_kind_of_the_surface_path():
    """No lag (tau 0) and a rate of 1 rad a step, so each fault's target surface is reached in a step:
    effectiveness and bias p1 u0 + b; zero; hard-over to the stop of its sign; stuck holds
    the position of its onset; the rate scale scales the rate limit; a runaway drifts at
    |rate| in the rate's direction to the stop."""
    p, x0, thr = _wrapped(tau_s=0.0, rate=1000.0)   # 1 rad a step: any target at once
    u0 = 0.1
    p.apply_faults(FaultState(elevator_effectiveness=0.5, elevator_bias_rad=-0.02))
    assert _surfaces(p, u0, thr, 2)[-1] == pytest.approx(0.5 * u0 - 0.02, abs=1e-15)
    p.apply_faults(FaultState(elevator_zero=True))
    assert _surfaces(p, u0, thr, 2)[-1] == 0.0
    for h, stop in ((1, HI), (-1, LO)):
        p.apply_faults(FaultState(elevator_hardover=h))
        assert _surfaces(p, u0, thr, 2)[-1] == stop
    p.apply_faults(NOMINAL)
    held = _surfaces(p, 0.07, thr, 2)[-1]
    p.apply_faults(FaultState(elevator_stuck=True))
    assert _surfaces(p, -0.3, thr, 20) == [held] * 20
    p.apply_faults(FaultState(elevator_rate_limit_scale=0.001))   # 1000 x 0.001 = 1 rad/s
    a, b = _surfaces(p, 0.2, thr, 2)
    assert b - a == pytest.approx(1.0 * DT, abs=1e-15)
    for rate in (0.2, -0.2):
        p.apply_faults(NOMINAL)
        start = _surfaces(p, 0.0, thr, 2)[-1]
        p.apply_faults(FaultState(elevator_runaway_rate_rad_s=rate))
        got = _surfaces(p, 0.0, thr, 100)
        assert got[-1] - start == pytest.approx(100 * rate * DT, abs=1e-12)
        assert _surfaces(p, 0.0, thr, 3000)[-1] == (HI if rate > 0 else LO)


def test_inner_plant_flies_the_surface_and_d3_is_referred_to_the_command():
    """A twin ideal plant fed the wrapper's surface positions as commands gives the same
    state; the wrapper's d3 is the twin's plus g3 (surface - u0), g3 = qbar S c Cm_de/Iyy."""
    p, x0, thr = _wrapped()
    twin = IdealPlant(sim_rate_hz=1000.0)
    twin.reset(IC, 0)
    u0 = x0 - 0.05
    for _ in range(50):
        o = p.step(Command(u0, thr), CALM)
        t = twin.step(Command(o.elevator_rad, thr), CALM)
        assert (o.gamma_rad, o.q_rad_s, o.airspeed_mps) == (t.gamma_rad, t.q_rad_s,
                                                            t.airspeed_mps)
        g3 = (0.5 * o.rho_kgm3 * o.airspeed_mps ** 2 * AF.wing_area_m2 * AF.chord_m * AF.Cmde
              / AF.iyy_kgm2)
        assert o.d_true[:2] == t.d_true[:2]
        assert o.d_true[2] == pytest.approx(t.d_true[2] + g3 * (o.elevator_rad - u0),
                                            rel=1e-12, abs=1e-12)
    assert abs(o.elevator_rad - u0) > 1e-3   # the lag is still visible: the term is tested


@pytest.mark.parametrize("rate", [50.0, -50.0])
def test_a_fast_runaway_is_the_lag_towards_one_radian(rate):
    """As in the FCS, a runaway drives the surface towards +-1 rad (the rate's sign) through
    the lag and a rate limit of |rate|: at 50 rad/s the limit (0.05 rad a step) is above the
    lag's step, so the surface follows the lag to +-1 rad until the travel clips it."""
    p, x0, thr = _wrapped()
    p.apply_faults(FaultState(elevator_runaway_rate_rad_s=rate))
    got = _surfaces(p, x0, thr, 3)
    x, target = x0, math.copysign(1.0, rate)
    for g in got:
        x = _lag_then_rate(x, target, abs(rate) * DT)
        assert g == pytest.approx(x, abs=1e-12)


def test_the_wrapper_is_named_after_its_plant_and_checks_its_numbers():
    p, _, _ = _wrapped()
    assert p.name == "ideal+actuator"     # the plant name the record and the outputs carry
    for bad in ((-0.01, 1.0, LO, HI), (TAU_S, 0.0, LO, HI), (TAU_S, 1.0, HI, HI),
                (TAU_S, 1.0, HI, LO)):
        with pytest.raises(ValueError, match="rate_max_rad_s > 0"):
            ElevatorActuator(IdealPlant(sim_rate_hz=1000.0), *bad)
