"""A fly-by-wire pitch channel (the f16's g-command PID): ftcbed drives its pilot input through
the pilot map, and the elevator's faults act on the aircraft's own surface after its FCS,
read from JSBSim's fcs/elevator-pos-rad; an aircraft without FBW keeps the direct drive."""
from __future__ import annotations

import os
import tempfile

import pytest

os.environ.setdefault("JSBSIM_DEBUG", "0")
os.environ.setdefault("FTCBED_CACHE_DIR", tempfile.mkdtemp(prefix="ftcbed-test-cache-"))

from ftcbed.fdm.jsbsim.aircraft import actuator_values, resolve_aircraft  # noqa: E402

F16_ELEVATOR_GAIN_RAD = 0.436     # the f16's aerosurface_scale fcs/elevator-position: +-0.436 rad


def _flying(ac):
    fdm = ac.new_fdm(1 / 120)
    fdm["ic/h-sl-ft"] = 10000.0
    fdm["ic/vt-fps"] = 600.0
    assert fdm.run_ic()
    return fdm


def test_f16_pilot_input_is_driven_and_faults_act_on_its_surface():
    """The pilot input fcs/elevator-cmd-norm is the law's command through the pilot map
    (piecewise linear over the measured travel, to 1e-12); an effectiveness 0.5 halves the
    surface against the FBW's own output (fcs/elevator-pos-norm x 0.436 rad, 1e-12) and leaves
    the pilot input alone; a stuck surface holds while the FBW's output moves; the servo
    settings in force give the elevator tau 0 (the wrapper's declaration: no lag of its own)."""
    ac = resolve_aircraft("f16")
    m = ac.elevator
    assert m.pilot and m.sign == 1 and m.min_rad < 0.0 < m.max_rad
    fdm = _flying(ac)
    # the servo settings in force: no ftcbed lag on a FBW channel (its own actuator lags)
    assert actuator_values(fdm)["elevator_tau_s"] == 0.0
    for u, norm in ((0.5 * m.max_rad, 0.5), (0.25 * m.min_rad, -0.25), (0.0, 0.0)):
        fdm["ftcbed/elevator-cmd-in-rad"] = u
        fdm.run()
        assert fdm["fcs/elevator-cmd-norm"] == pytest.approx(norm, abs=1e-12)
        assert fdm["fcs/elevator-pos-rad"] == pytest.approx(
            F16_ELEVATOR_GAIN_RAD * fdm["fcs/elevator-pos-norm"], abs=1e-12)

    u = 0.3 * m.min_rad
    fdm["ftcbed/elevator-cmd-in-rad"] = u
    fdm["ftcbed/fault/elevator-effectiveness"] = 0.5
    for _ in range(30):
        fdm.run()
        assert fdm["fcs/elevator-cmd-norm"] == pytest.approx(-0.3, abs=1e-12)
        own = F16_ELEVATOR_GAIN_RAD * fdm["fcs/elevator-pos-norm"]
        assert abs(own) > 1e-4
        assert fdm["fcs/elevator-pos-rad"] == pytest.approx(0.5 * own, abs=1e-12)

    fdm["ftcbed/fault/elevator-effectiveness"] = 1.0
    fdm.run()
    fdm["ftcbed/elevator-fault-servo/malfunction/fail_stuck"] = 1.0
    fdm.run()
    held, own_before = fdm["fcs/elevator-pos-rad"], fdm["fcs/elevator-pos-norm"]
    fdm["ftcbed/elevator-cmd-in-rad"] = 0.8 * m.max_rad
    for _ in range(60):
        fdm.run()
        assert fdm["fcs/elevator-pos-rad"] == held
    assert abs(fdm["fcs/elevator-pos-norm"] - own_before) > 0.05     # the FBW moved


def test_aircraft_without_fbw_keep_the_direct_surface_drive():
    """The c172x's elevator map is static (not the pilot's); its wrapper's servo is ftcbed's
    own (faults before its FCS, as before)."""
    ac = resolve_aircraft("c172x")
    assert not ac.elevator.pilot
    fdm = _flying(ac)
    pm = fdm.get_property_manager()
    assert pm.hasNode("ftcbed/elevator-servo-rad")
    assert not pm.hasNode("ftcbed/elevator-fault-servo/malfunction/fail_stuck")
