"""A fly-by-wire pitch channel that integrates a rate error (the f22's pitch-rate command:
surface = -0.5 K(vc) x the integral of q_cmd - q, no static map of the pilot input): its
integrator gets a preset (ftcbed.fdm.jsbsim.aircraft.integrator_presets) and the bare
airframe trims over the state the FBW computes with (ftcbed.fdm.jsbsim.trim.fbw_preset_trim);
an actuator's zero `<lag>` is dropped from the copy (JSBSim froze the f22's surfaces)."""
from __future__ import annotations

import math
import os
import tempfile

import pytest

os.environ.setdefault("JSBSIM_DEBUG", "0")
os.environ.setdefault("FTCBED_CACHE_DIR", tempfile.mkdtemp(prefix="ftcbed-test-cache-"))

from ftcbed.fdm.jsbsim.aircraft import drop_zero_lags, resolve_aircraft  # noqa: E402
from ftcbed.fdm.jsbsim.fcs import FBW_PRESET, FBW_PRESET_RAW  # noqa: E402
from ftcbed.fdm.jsbsim.trim import ACCEL_TOL_MPS2, QDOT_TOL_RAD_S2, trim_aircraft  # noqa: E402

#: the f22's pitch law (its f22.xml, fcs/el-pitch-cmd and the scales after it) below 200 kt
#: and 19 deg alpha, with q = 0: surface = 0.5236 x (-0.5 x 38.8840 x state) / 5 rad
F22_GAIN = -0.5 * 38.8840
F22_SURFACE_RAD_PER_UNIT = 0.5236 / 5.0


def test_drop_zero_lags_removes_only_a_zero_lag():
    text = ("<a><lag> 0.0 </lag><lag>0</lag><lag> .0 </lag><lag> 10 </lag><lag>0.05</lag>"
            "<!-- <lag> 0 </lag> --></a>")
    out, n = drop_zero_lags(text)
    assert n == 3
    assert "<lag> 10 </lag>" in out and "<lag>0.05</lag>" in out
    assert "<!-- <lag> 0 </lag> -->" in out


def test_f22_trims_over_its_integrator_and_holds_the_trim_in_flight():
    """At 100.8 m/s, 1000 m and the plant's 1 kHz: the trim is the preset's, inside the
    tolerances; the FBW's output is its own law at the trimmed state (analytic, 1e-9 rad)
    with zero rate error (1e-12); the offset 0 of another exec leaves the integrator's own
    output bit for bit; flown 1 s with the pilot input 0, the surface follows the FBW (the
    zero lag removed) and the trim holds (|q| < 2e-3 rad/s, alpha within 0.3 deg)."""
    ac = resolve_aircraft("f22")
    fdm = ac.new_fdm(1 / 1000)
    tp = trim_aircraft(fdm, 100.8, 1000.0, 0.0, (ac.elevator.min_rad, ac.elevator.max_rad),
                       ac.alpha_max_rad)
    assert tp.method == "fbw-integrator" and tp.elevator_rad == 0.0
    assert abs(tp.residual[0]) <= ACCEL_TOL_MPS2 and abs(tp.residual[1]) <= ACCEL_TOL_MPS2
    assert abs(tp.residual[2]) <= QDOT_TOL_RAD_S2
    state = fdm["fcs/pitch-rate-integrator"]
    assert state == pytest.approx(fdm[FBW_PRESET_RAW] + fdm[FBW_PRESET], abs=1e-15)
    assert fdm["fcs/pitch-rate-error"] == pytest.approx(0.0, abs=1e-12)
    assert fdm["fcs/elevator-pos-rad"] == pytest.approx(
        F22_SURFACE_RAD_PER_UNIT * F22_GAIN * state, abs=1e-9)
    assert 0.02 < fdm["fcs/elevator-pos-rad"] < 0.2      # nose-down trim, inside the travel
    alpha0 = fdm["aero/alpha-rad"]
    moved = 0.0
    surface0 = fdm["fcs/elevator-pos-rad"]
    for _ in range(1000):
        fdm.run()
        assert fdm["fcs/elevator-pos-rad"] == pytest.approx(
            0.5236 * fdm["fcs/elevator-pos-norm"], abs=1e-12)
        moved = max(moved, abs(fdm["fcs/elevator-pos-rad"] - surface0))
        assert abs(fdm["velocities/q-rad_sec"]) < 2e-3
    assert moved > 1e-6                                  # the surface is not frozen
    assert abs(fdm["aero/alpha-rad"] - alpha0) < math.radians(0.3)

    other = ac.new_fdm(1 / 1000)
    other["ic/h-sl-ft"] = 3000.0
    other["ic/vt-fps"] = 330.0
    assert other.run_ic()
    other["fcs/elevator-cmd-norm"] = 0.2
    for _ in range(300):
        other.run()
        assert other[FBW_PRESET] == 0.0
        assert other["fcs/pitch-rate-integrator"] == other[FBW_PRESET_RAW]
    assert abs(other[FBW_PRESET_RAW]) > 1e-4


@pytest.mark.slow
def test_f22_without_a_trim_in_its_throttle_travel_is_a_trim_error():
    """No throttle of the travel trims the f22 (100.8 m/s, 1000 m, level) when the travel
    lies just above its trim throttle (+0.002 .. +0.004: udot a few 1e-2 m/s^2, the same
    sign at both ends): a TrimError naming the residuals and udot at both ends of the
    travel (the nearer end taken), not a root search on an interval that does not bracket
    one."""
    from ftcbed.fdm.jsbsim.trim import TrimError
    ac = resolve_aircraft("f22")
    lims = (ac.elevator.min_rad, ac.elevator.max_rad)
    t = trim_aircraft(ac.new_fdm(1 / 1000), 100.8, 1000.0, 0.0, lims, ac.alpha_max_rad).throttle
    with pytest.raises(TrimError, match="no trim over the fly-by-wire integrator's state") as ei:
        trim_aircraft(ac.new_fdm(1 / 1000), 100.8, 1000.0, 0.0, lims, ac.alpha_max_rad,
                      (t + 0.002, t + 0.004))
    msg = str(ei.value)
    u_lo = float(msg.split("(udot ")[1].split(" m/s^2")[0])
    u_hi = float(msg.split(", ")[-1].split(" at ")[0])
    assert 0.0 < u_lo < u_hi < 0.5, msg            # more thrust than drag at both ends
    assert f"throttle {t + 0.002:.3f}" in msg, msg
