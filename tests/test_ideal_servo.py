"""The same aircraft on both plants: the ideal model of a wrapped aircraft steps its elevator
behind the aircraft's own servo, measured from JSBSim (ftcbed.fdm.jsbsim.aircraft
.measure_elevator_servo). The c172x's elevator actuator is `<lag> 60 </lag>` (tau 1/60 s):
the measurement holds it to 5 %; the surface's time constant after a 0.15 rad command
step (from the decay of the remaining error: the c172x's actuator also has a 0.05 rad
hysteresis, a dead time the ideal model does not have), JSBSim plant against ideal plant
at 1 kHz, agree within 10 % of tau.
A c172x copy with `<rate_limit> 0.5 </rate_limit>` added: its measured rate 0.5 rad/s to 2 %."""
from __future__ import annotations

import math
import re
import shutil

import pytest

from ftcbed.fdm.jsbsim.aircraft import BUNDLED_ROOT, lag_time_constant_s, resolve_aircraft
from ftcbed.fdm.plant import CALM, Command, InitialCondition
from ftcbed.plants import PlantSetup, build_plant, ideal_servo

IC = InitialCondition(altitude_m=1000.0, airspeed_mps=45.0)
RATE_HZ = 1000.0
STEP_RAD = 0.15


def _tau(plant) -> float:
    """The surface's time constant (s) after a STEP_RAD command step from the trim (from
    the decay of its remaining error: lag_time_constant_s)."""
    plant.reset(IC, 0)
    trim = plant.trim_command()
    x0 = plant.step(trim, CALM).elevator_rad
    cmd = Command(trim.elevator_cmd_rad + STEP_RAD, trim.throttle_cmd)
    xs = [x0] + [plant.step(cmd, CALM).elevator_rad for _ in range(300)]
    return lag_time_constant_s(xs, 1.0 / RATE_HZ)


def test_c172x_servo_measured_as_its_lag():
    servo = resolve_aircraft("c172x").elevator_servo
    assert servo.tau_s == pytest.approx(1.0 / 60.0, rel=0.05)
    assert math.isinf(servo.rate_max_rad_s)


def test_ideal_model_steps_its_elevator_as_jsbsim_does():
    tau = resolve_aircraft("c172x").elevator_servo.tau_s
    setup = PlantSetup(aircraft="c172x", sim_rate_hz=RATE_HZ)
    t_jsb = _tau(build_plant("jsbsim", setup))
    t_ideal = _tau(build_plant("ideal", setup))
    assert t_jsb == pytest.approx(tau, rel=0.05)
    assert abs(t_ideal - t_jsb) <= 0.1 * tau


def test_scenario_servo_replaces_the_measured_one():
    from ftcbed.fdm.jsbsim.aircraft import Actuators
    tau, rate, lo, hi = ideal_servo("c172x", Actuators(elevator_tau_s=0.1))
    assert tau == 0.1 and math.isinf(rate)
    assert ideal_servo("aerosonde") is None          # the paper's model keeps its actuator


def test_rate_limit_measured_on_a_rate_limited_copy(tmp_path):
    src = BUNDLED_ROOT / "aircraft" / "c172x"
    dst = tmp_path / "c172x"
    shutil.copytree(src, dst)
    xml = dst / "c172x.xml"
    text = xml.read_text()
    text, n = re.subn(r"(<actuator name=\"fcs/elevator-actuator\">\s*<input>[^<]*</input>)",
                      r"\1\n<rate_limit> 0.5 </rate_limit>", text)
    assert n == 1
    xml.write_text(text)
    servo = resolve_aircraft(str(dst)).elevator_servo
    assert servo.rate_max_rad_s == pytest.approx(0.5, rel=0.02)
