"""The pitch model of a fly-by-wire pitch channel, identified in flight with the FBW closed
and the pilot input as the input (ftcbed.fdm.jsbsim.closed_fbw), and the f22 flying the
survey's calm case through it (docs/aircraft.md, "A fly-by-wire pitch channel: the model the
law flies")."""
from __future__ import annotations

import dataclasses
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("JSBSIM_DEBUG", "0")
os.environ.setdefault("FTCBED_CACHE_DIR", tempfile.mkdtemp(prefix="ftcbed-test-cache-"))

import ftcbed  # noqa: E402
from ftcbed.fdm.jsbsim.aircraft import resolve_aircraft  # noqa: E402
from ftcbed.fdm.jsbsim.identify import identify  # noqa: E402
from ftcbed.fdm.jsbsim.trim import trim_aircraft  # noqa: E402
from ftcbed.fdm.paper_model import model_terms  # noqa: E402
from ftcbed.flight.metrics import window_metrics  # noqa: E402
from ftcbed.resources import scenarios_dir  # noqa: E402

F22_V_MPS, F22_H_M = 100.8, 1000.0      # the survey's condition of the f22
SLUGFT3_KGM3 = 515.3788184              # slug/ft^3 -> kg/m^3
VALIDATION_STEP_RAD = 0.015             # not the fit's amplitude (PILOT_STEP_SHARE) nor rate
VALIDATION_S = 5.0


def _jsbsim_pitch_rate(step_rad: float) -> tuple[np.ndarray, float]:
    """JSBSim's f22 at the plant's 1 kHz, from the trim, the law's command stepped to
    step_rad (a pilot input through the closed FBW): q (rad/s) each ms, and the density."""
    ac = resolve_aircraft("f22")
    fdm = ac.new_fdm(1 / 1000)
    trim_aircraft(fdm, F22_V_MPS, F22_H_M, 0.0, (ac.elevator.min_rad, ac.elevator.max_rad),
                  ac.alpha_max_rad)
    rho = fdm["atmosphere/rho-slugs_ft3"] * SLUGFT3_KGM3
    q = np.empty(int(VALIDATION_S * 1000))
    for k in range(q.size):
        fdm["ftcbed/elevator-cmd-in-rad"] = step_rad
        fdm.run()
        q[k] = fdm["velocities/q-rad_sec"]
    return q, rho


def _model_pitch_rate(af, thrust_n: float, rho: float, alpha0: float, step_rad: float,
                      n: int) -> np.ndarray:
    """The paper's model (6) of `af` at the trim airspeed, from the trim (gamma 0, alpha0,
    q 0), the same step: q (rad/s) each ms (forward Euler at 1 ms)."""
    dt, g, a, q = 1e-3, 0.0, alpha0, 0.0
    out = np.empty(n)
    for k in range(n):
        mt = model_terms(g, a, q, F22_V_MPS, rho, thrust_n, af)
        gdot = mt.f1 + mt.g1 * a
        g, a, q = g + dt * gdot, a + dt * (q - gdot), q + dt * (mt.f3 + mt.g3 * step_rad)
        out[k] = q
    return out


@pytest.mark.slow
def test_f22_closed_fbw_model_holds_jsbsim_pitch_rate_step():
    """The f22's pitch channel is a pitch-rate command (an integral of q_cmd - q): the
    identified closed-FBW model, flown as the paper's model (6), follows JSBSim's pitch-rate
    response to a pilot-input step it was not fitted on (another amplitude, 1 kHz instead of
    120 Hz) within 10 % RMS of the steady rate over 5 s, and its steady rate within 10 %;
    the bare airframe's frozen derivatives (statically unstable) do not: their RMS error
    is above 20 % of the steady rate (docs/aircraft.md has the figures)."""
    ident = identify("f22", F22_V_MPS, F22_H_M)
    assert ident.pitch_model == "closed-fbw"
    af = ident.airframe
    # the closed loop's signs (docs/aircraft.md): stable, damped, a nose-down input pitches down
    assert af.Cmalpha < 0.0 and af.Cmq < 0.0 and af.Cmde < 0.0
    assert ident.extra("bare_Cmalpha") > 0.0           # the bare airframe is unstable
    assert ident.extra("closed_fbw_r2") > 0.7
    q_js, rho = _jsbsim_pitch_rate(VALIDATION_STEP_RAD)
    thrust = ident.extra("thrust_trim_n")
    q_m = _model_pitch_rate(af, thrust, rho, ident.trim.alpha_rad, VALIDATION_STEP_RAD,
                            q_js.size)
    q_ss = float(np.mean(q_js[-1000:]))
    assert q_ss < -math.radians(0.3)                  # a nose-down pitch rate, held
    rms = float(np.sqrt(np.mean((q_m - q_js) ** 2)))
    assert rms <= 0.10 * abs(q_ss)
    assert float(np.mean(q_m[-1000:])) == pytest.approx(q_ss, rel=0.10)
    bare = dataclasses.replace(af, **{k: ident.extra(f"bare_{k}")
                                      for k in ("Cm0", "Cmalpha", "Cmq", "Cmde")})
    q_b = _model_pitch_rate(bare, thrust, rho, ident.trim.alpha_rad, VALIDATION_STEP_RAD,
                            q_js.size)
    assert float(np.sqrt(np.mean((q_b - q_js) ** 2))) > 0.2 * abs(q_ss)


def test_f16_closed_fbw_fit_equals_its_frozen_derivatives():
    """The f16's g-command FBW reaches its surface as a static function of the stick and the
    state in the frozen probe: the in-flight fit through the closed loop reproduces the
    frozen derivatives (an independent route to the same numbers, within 5 %)."""
    ident = identify("f16", 96.7, 1000.0)
    assert ident.pitch_model == "closed-fbw"
    af = ident.airframe
    for k in ("Cmalpha", "Cmq", "Cmde"):
        assert getattr(af, k) == pytest.approx(ident.extra(f"bare_{k}"), rel=0.05)
    assert ident.extra("closed_fbw_r2") > 0.99


def test_aircraft_without_fbw_keep_the_frozen_pitch_model():
    ident = identify("c172x", 45.0, 1000.0)
    assert ident.pitch_model == "airframe"
    assert not any(k.startswith(("bare_", "closed_fbw")) for k, _ in ident.extras)


@pytest.mark.slow
def test_f22_flies_the_calm_case_with_the_paper_law():
    """The survey's calm case (paper-calm without faults, 40 s, gamma 3 -> 5 deg at 20 s) at
    the f22's condition with the paper's law: it completes with post-step max |e1| under
    6 deg, and the yaw axis stays put (|beta| < 10 deg: the FBW's yaw-rate integrator damps
    it; ftcbed's yaw damper, placed from a frozen N_dr, drove it to 45 deg)."""
    sets = {"plant.aircraft": "f22", "initial.airspeed_mps": F22_V_MPS,
            "initial.altitude_m": F22_H_M, "faults": [], "controller.name": "proposed"}
    rec = ftcbed.fly(Path(scenarios_dir()) / "paper-calm.yaml", set=sets)
    assert rec.meta.exit_status == "completed"
    win = window_metrics(rec, 20.0, rec["t_s"][-1] + 1e-9)
    assert win["e1_max_abs_deg"] < 6.0
    assert np.max(np.abs(rec["beta_rad"])) < math.radians(10.0)
