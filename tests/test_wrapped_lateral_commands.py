"""A law's aileron, rudder and per-engine throttle commands on wrapped JSBSim aircraft (the
bundled c310 and c172x, never edited), read from JSBSim's own surface positions and engine
thrust, never from ftcbed's command. The radian command goes through the inverse of the
surface's static map measured on the aircraft's own FCS (fdm/jsbsim/aircraft.py
measure_lateral_maps), so in the steady state the surface is the command: exact to 1e-9 rad
on the c310 (no hysteresis), within half the c172x's hysteresis width (0.005 rad) there."""
from __future__ import annotations

import math
import os

import pytest

os.environ.setdefault("JSBSIM_DEBUG", "0")

from ftcbed.fdm.jsbsim.plant import JSBSimPlant  # noqa: E402
from ftcbed.fdm.plant import CALM, LATERAL_COMMANDS, Command, InitialCondition  # noqa: E402
from ftcbed.testing import plant_problems  # noqa: E402

RATE_HZ = 120.0
IC = InitialCondition(altitude_m=1000.0, airspeed_mps=50.0)


@pytest.fixture(scope="module")
def c310():
    return JSBSimPlant("c310", sim_rate_hz=RATE_HZ)


def _fly(p, command, seconds):
    obs = None
    for _ in range(int(seconds * RATE_HZ)):
        obs = p.step(command, CALM)
    return obs


def test_surfaces_follow_radian_commands_on_a_wrapped_twin(c310):
    """c310: aileron +0.05 rad puts its left aileron (fcs/left-aileron-pos-rad) at +0.05 rad
    (trailing edge down) and the right one up, and rolls right (p > 0); rudder -0.05 rad puts
    fcs/rudder-pos-rad at -0.05 rad and yaws right (r > 0); the record's aileron_rad is the
    left aileron JSBSim reports. After 1 s (the c310's actuators are settled well before)."""
    assert LATERAL_COMMANDS in c310.capabilities
    c310.reset(IC, 0)
    trim = c310.trim_command()
    obs = _fly(c310, Command(trim.elevator_cmd_rad, trim.throttle_cmd, 0.05, -0.05), 1.0)
    f = c310.fdm
    assert f["fcs/left-aileron-pos-rad"] == pytest.approx(0.05, abs=1e-9)
    assert f["fcs/right-aileron-pos-rad"] < -0.05           # its own differential linkage
    assert f["fcs/rudder-pos-rad"] == pytest.approx(-0.05, abs=1e-9)
    assert obs.extra["aileron_rad"] == f["fcs/left-aileron-pos-rad"]
    assert obs.p_rad_s > 0.02 and obs.r_rad_s > 0.02
    # the other sign and a command past the travel: the surface stops at its own limit
    travel = dict((k, m) for k, m in c310.ac.lateral_maps)
    obs = _fly(c310, Command(trim.elevator_cmd_rad, trim.throttle_cmd, -1.0, 1.0), 1.0)
    assert f["fcs/left-aileron-pos-rad"] == pytest.approx(travel["aileron"].min_rad, abs=1e-9)
    assert f["fcs/rudder-pos-rad"] == pytest.approx(travel["rudder"].max_rad, abs=1e-9)


def test_none_hands_the_axis_back_to_the_hold_bit_for_bit(c310):
    """After a lateral command, a reset and commands of None fly exactly as a fresh plant
    (the built-in hold flies: same bank, heading and surfaces, bit for bit)."""
    fresh = JSBSimPlant("c310", sim_rate_hz=RATE_HZ)
    fresh.reset(IC, 3)
    trim = fresh.trim_command()
    want = [(o.phi_rad, o.psi_rad, o.extra["aileron_rad"], o.extra["rudder_rad"])
            for o in (fresh.step(trim, CALM) for _ in range(240))]
    c310.reset(IC, 3)
    _fly(c310, Command(trim.elevator_cmd_rad, trim.throttle_cmd, 0.1, 0.1), 0.5)
    c310.reset(IC, 3)
    got = [(o.phi_rad, o.psi_rad, o.extra["aileron_rad"], o.extra["rudder_rad"])
           for o in (c310.step(trim, CALM) for _ in range(240))]
    assert got == want
    assert max(abs(r[2]) for r in got) > 1e-4       # the hold did move the aileron


def test_per_engine_throttles_on_a_wrapped_twin(c310):
    """c310, engine_throttle_cmds (1.0, 0.2): each engine's own fcs/throttle-pos-norm[i] is
    its command exactly, engine 0's thrust (propulsion/engine[0]/thrust-lbs) is more than
    3 times engine 1's after 2 s, and the aircraft yaws toward engine 1 (r > 0: the left
    engine pushes harder); the observation reports each engine's thrust in newtons."""
    c310.reset(IC, 0)
    trim = c310.trim_command()
    obs = _fly(c310, Command(trim.elevator_cmd_rad, trim.throttle_cmd,
                             engine_throttle_cmds=(1.0, 0.2)), 2.0)
    f = c310.fdm
    assert (f["fcs/throttle-pos-norm[0]"], f["fcs/throttle-pos-norm[1]"]) == (1.0, 0.2)
    t0, t1 = f["propulsion/engine[0]/thrust-lbs"], f["propulsion/engine[1]/thrust-lbs"]
    assert t0 > 3.0 * t1 > 0.0
    assert obs.r_rad_s > 0.005
    lbf_n = 4.4482216152605
    assert obs.extra["engine0_thrust_n"] == pytest.approx(t0 * lbf_n, rel=1e-12)
    assert obs.extra["engine1_thrust_n"] == pytest.approx(t1 * lbf_n, rel=1e-12)


def test_hysteresis_of_the_aircraft_stays_its_own():
    """c172x: its aileron actuators have a hysteresis of width 0.005 rad: the left aileron
    ends within half of it of the command (approached from 0)."""
    p = JSBSimPlant("c172x", sim_rate_hz=RATE_HZ)
    assert LATERAL_COMMANDS in p.capabilities
    p.reset(IC, 0)
    trim = p.trim_command()
    _fly(p, Command(trim.elevator_cmd_rad, trim.throttle_cmd, 0.05, 0.02), 1.0)
    assert abs(p.fdm["fcs/left-aileron-pos-rad"] - 0.05) <= 0.0025 + 1e-9
    assert p.fdm["fcs/rudder-pos-rad"] == pytest.approx(0.02, abs=1e-9)


def test_conformance_checker_on_a_wrapped_plant(c310):
    """ftcbed.testing's plant checks (units, finite, reset determinism, the lateral command
    moving the bank) pass on the wrapped c310."""
    assert plant_problems(JSBSimPlant("c310", sim_rate_hz=RATE_HZ), IC) == []
    assert math.isfinite(c310.dt_s)
