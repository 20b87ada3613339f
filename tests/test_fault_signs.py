"""Every fault kind with a sign or a direction, flown with both signs, and every limit kind at
both travel limits, on both plants: what the surface does is read from the plant's own
surface position (JSBSim: fcs/elevator-pos-rad through the Observation), never from ftcbed's
command. A sign slip in any one branch (a runaway that drifts the wrong way, a bias of the
wrong sign, a hard-over to the wrong stop) fails one case here."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ftcbed.fdm.ideal import IdealPlant
from ftcbed.fdm.jsbsim.airframe import load_airframe
from ftcbed.fdm.jsbsim.plant import JSBSimPlant
from ftcbed.fdm.plant import CALM, NOMINAL, Command, FaultState, InitialCondition

IC = InitialCondition(altitude_m=1000.0, airspeed_mps=25.0)
AF = load_airframe()
LO, HI = AF.elevator_min_rad, AF.elevator_max_rad
# JSBSim's servo: first-order lag 0.05 s plus a rate limit; 1.5 s = 30 time constants
SETTLE_S = 1.5


@pytest.fixture(scope="module", params=["ideal", "jsbsim"])
def plant(request):
    if request.param == "ideal":
        return IdealPlant(sim_rate_hz=1000.0, elevator_limits=True)
    return JSBSimPlant()


def _fly(plant, seconds: float, cmd: Command) -> np.ndarray:
    """The surface position (rad) after each plant step."""
    return np.array([plant.step(cmd, CALM).elevator_rad
                     for _ in range(int(round(seconds / plant.dt_s)))])


def _start(plant, fault: FaultState) -> Command:
    plant.reset(IC, 0)
    tc = plant.trim_command()
    plant.apply_faults(NOMINAL)
    _fly(plant, 0.2, tc)
    plant.apply_faults(fault)
    return tc


def _tol(plant) -> float:
    return 1e-12 if plant.name == "ideal" else 1e-9


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_bias_moves_the_surface_by_its_signed_amount(plant, sign):
    b = sign * 0.05
    tc = _start(plant, FaultState(elevator_bias_rad=b))
    de = _fly(plant, SETTLE_S, tc)
    assert de[-1] - tc.elevator_cmd_rad == pytest.approx(b, abs=_tol(plant))


@pytest.mark.parametrize("sign, stop", [(1, HI), (-1, LO)])
def test_hardover_drives_to_the_stop_of_its_sign(plant, sign, stop):
    tc = _start(plant, FaultState(elevator_hardover=sign))
    de = _fly(plant, SETTLE_S, tc)
    assert de[-1] == pytest.approx(stop, abs=_tol(plant))
    assert np.all(np.sign(np.diff(de))[np.abs(np.diff(de)) > 1e-12] == sign)


@pytest.mark.parametrize("rate", [0.2, -0.2])
def test_runaway_drifts_in_the_direction_of_its_rate_to_that_stop(plant, rate):
    """Slope over the first 0.4 s = the rate (1e-3 rad/s: JSBSim's servo lags the start by
    its time constant), then rests at the travel limit of the rate's sign."""
    tc = _start(plant, FaultState(elevator_runaway_rate_rad_s=rate))
    de = _fly(plant, 0.6, tc)
    t = np.arange(1, de.size + 1) * plant.dt_s
    sel = (t >= 0.2) & (t <= 0.6)
    assert np.polyfit(t[sel], de[sel], 1)[0] == pytest.approx(rate, abs=1e-3)
    travel = (HI - de[-1]) if rate > 0 else (de[-1] - LO)
    de = _fly(plant, travel / abs(rate) + SETTLE_S, tc)
    assert de[-1] == pytest.approx(HI if rate > 0 else LO, abs=1e-6)


@pytest.mark.parametrize("cmd_deg", [4.0, -4.0])
def test_reversal_turns_either_command_around(plant, cmd_deg):
    m = 0.6
    _start(plant, FaultState(elevator_effectiveness=-m))
    u = math.radians(cmd_deg)
    de = _fly(plant, SETTLE_S, Command(u, 0.5))
    assert de[-1] == pytest.approx(-m * u, abs=_tol(plant))
    assert np.sign(de[-1]) == -np.sign(u)


@pytest.mark.parametrize("side", ["upper", "lower"])
def test_position_limit_scales_both_travel_limits(plant, side):
    """A command past the travel rests on the scaled limit of its side, exactly."""
    s = 0.3
    _start(plant, FaultState(elevator_limit_scale=s))
    u = 2.0 * (HI if side == "upper" else LO)
    de = _fly(plant, SETTLE_S, Command(u, 0.5))
    want = s * (HI if side == "upper" else LO)
    assert de[-1] == pytest.approx(want, abs=_tol(plant))
    assert np.all(de <= s * HI + 1e-12) and np.all(de >= s * LO - 1e-12)


@pytest.mark.parametrize("side", ["upper", "lower"])
def test_unfaulted_surface_stops_at_each_travel_limit(plant, side):
    _start(plant, NOMINAL)
    u = 2.0 * (HI if side == "upper" else LO)
    de = _fly(plant, SETTLE_S, Command(u, 0.5))
    assert de[-1] == pytest.approx(HI if side == "upper" else LO, abs=_tol(plant))


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_throttle_bias_of_either_sign(plant, sign):
    """Applied throttle = command + bias exactly (no throttle dynamics on either plant)."""
    b = sign * 0.1
    plant.reset(IC, 0)
    tc = plant.trim_command()
    plant.apply_faults(FaultState(throttle_bias=b))
    o = None
    for _ in range(5):
        o = plant.step(Command(tc.elevator_cmd_rad, 0.5), CALM)
    assert o.throttle == pytest.approx(0.5 + b, abs=1e-12)
