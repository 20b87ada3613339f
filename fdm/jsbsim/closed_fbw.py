"""The pitch model a law flies through a fly-by-wire pitch channel, identified in flight.

ftcbed drives a fly-by-wire pitch channel at its pilot input (Aircraft.elevator.pilot,
ftcbed.fdm.jsbsim.aircraft.measure_pilot_map): the law's elevator command is a stick input,
and what it moves is the FBW's closed loop (a pitch-rate or load-factor command), not the
bare airframe that the frozen derivatives of ftcbed.fdm.jsbsim.identify see. From the trim,
JSBSim flies here with the FBW closed and the pilot input stepped (PILOT_STEPS, each held
STEP_S, amplitude PILOT_STEP_SHARE of the smaller side of the pilot travel), and the paper's
pitch equation with the pilot input as its input,

    q' = qbar S c (Cm0 + Cm_alpha alpha + Cm_q c q / (2 V) + Cm_de u) / Iyy,

is fitted by least squares over the flown samples (q' JSBSim's accelerations/qdot-rad_sec2,
alpha, q, V, qbar as flown, Iyy the trim's), through the trim point (q' there is the
trim's residual: Cm0 = Cm_trim - Cm_alpha alpha_trim - Cm_de u_trim). The coefficients are
the closed FBW's effective ones: Cm_q < 0 its rate damping, Cm_de < 0 a nose-down pilot
input pitching the nose down, Cm_alpha < 0 the closed loop statically stable (a rate-command
channel holding its attitude has Cm_alpha near 0). r2 (the share of q' the fit explains)
says how well the paper's structure describes the closed loop. docs/aircraft.md
("A fly-by-wire pitch channel: the model the law flies").
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ftcbed.fdm.units import FT_M, LBF_N, SLUGFT2_KGM2, SQFT_M2

PSF_PA = LBF_N / SQFT_M2
#: the pilot input's steps, in units of the amplitude, each held STEP_S: a rate-command
#: loop reaches its steady rate within a step, and the sequence returns to 0
PILOT_STEPS = (0.0, 1.0, -1.0, 0.0, -1.0, 1.0, 0.0)
STEP_S = 3.0
LEAD_S = 0.5              # the first "step" (0) is this short: the trim, flown
#: the steps' amplitude: this share of the smaller side of the pilot travel (rad of the law's
#: command): small enough to stay linear (the f22's amplitude and pitch rate: docs/aircraft.md)
PILOT_STEP_SHARE = 0.04


@dataclass(frozen=True)
class ClosedFbwPitch:
    """The closed FBW's effective pitch coefficients (per rad; Cm_de per rad of the law's
    command), the fit's r2 (1 - residual / total variance of q' Iyy / (qbar S c)), the
    step amplitude (rad) and the number of samples fitted."""

    Cm0: float
    Cmalpha: float
    Cmq: float
    Cmde: float
    r2: float
    amplitude_rad: float
    samples: int


def pilot_input(t_s: float, amplitude_rad: float) -> float:
    """The law's elevator command (rad) of the identification flight at t_s after the trim:
    the trim's command plus amplitude x PILOT_STEPS (LEAD_S, then STEP_S each; 0 after)."""
    if t_s < LEAD_S:
        return 0.0
    k = int((t_s - LEAD_S) // STEP_S) + 1
    return amplitude_rad * PILOT_STEPS[k] if k < len(PILOT_STEPS) else 0.0


def flight_s() -> float:
    """The identification flight's length, s."""
    return LEAD_S + STEP_S * (len(PILOT_STEPS) - 1)


def identify_closed_fbw(fdm, alpha_trim_rad: float, elevator_trim_rad: float,
                        travel_rad: tuple[float, float], elevator_prop: str =
                        "ftcbed/elevator-cmd-in-rad") -> ClosedFbwPitch:
    """Fly `fdm` (left at the trim by ftcbed.fdm.jsbsim.trim.trim_aircraft: integration
    running, the trim's commands held) through the pilot steps at its own time step and fit
    the paper's pitch equation (module docstring). travel_rad: the law's command range
    (the pilot map's travel). The exec is used up (it ends wherever the steps took it)."""
    S = fdm["metrics/Sw-sqft"] * SQFT_M2
    c = fdm["metrics/cbarw-ft"] * FT_M
    iyy = fdm["inertia/iyy-slugs_ft2"] * SLUGFT2_KGM2
    qbar0 = fdm["aero/qbar-psf"] * PSF_PA
    y_trim = fdm["accelerations/qdot-rad_sec2"] * iyy / (qbar0 * S * c)
    amp = PILOT_STEP_SHARE * min(-travel_rad[0], travel_rad[1])
    dt = fdm.get_delta_t()
    n = int(round(flight_s() / dt))
    X = np.empty((n, 3))        # alpha - alpha_trim, c q / (2 V), u - u_trim
    y = np.empty(n)             # q' Iyy / (qbar S c) - the trim's
    for k in range(n):
        u = elevator_trim_rad + pilot_input(k * dt, amp)
        fdm[elevator_prop] = u
        fdm.run()
        # after run(): the state JSBSim integrated to and the accelerations at it
        v = fdm["velocities/vt-fps"] * FT_M
        qbar_sc = fdm["aero/qbar-psf"] * PSF_PA * S * c
        q = fdm["velocities/q-rad_sec"]
        X[k] = (fdm["aero/alpha-rad"] - alpha_trim_rad, c * q / (2.0 * v),
                u - elevator_trim_rad)
        y[k] = fdm["accelerations/qdot-rad_sec2"] * iyy / qbar_sc - y_trim
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    cma, cmq, cmde = (float(v) for v in coef)
    resid = y - X @ coef
    total = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(resid ** 2)) / total if total > 0.0 else float("nan")
    cm0 = float(y_trim) - cma * alpha_trim_rad - cmde * elevator_trim_rad
    return ClosedFbwPitch(cm0, cma, cmq, cmde, r2, amp, n)
