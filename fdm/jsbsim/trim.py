"""Trim of a wrapped JSBSim aircraft where JSBSim's own trim gives up.

`solve_trim` finds (alpha, elevator, throttle) for steady straight flight at the requested
true airspeed, altitude and flight-path angle: least squares on JSBSim's own body
accelerations (udot, wdot, qdot) with the engine and propeller settled at every evaluation:

    set the ICs (h, V, alpha, gamma; beta = phi = p = q = r = 0) and the controls
    (ftcbed/elevator-cmd-in-rad, fcs/throttle-cmd-norm), run_ic in trim mode (actuators pass
    through), FGPropulsion::GetSteadyState (engine RPM settled at that throttle), one run()
    with the integration suspended (forces re-evaluated with the settled engine), read
    accelerations/{u,w}dot-ft_sec2 and accelerations/qdot-rad_sec2.

The engine's steady state is found iteratively from the previous one, so an evaluation
repeats to ~1e-4 (qdot, rad/s^2): the finite-difference steps are 1e-4 rad and 1e-4 of
throttle, and the tolerances below sit above that noise.

The bounds are the physical ones: alpha within [-10 deg, the aircraft's alpha limit or
20 deg], the elevator within the servo's position limits, the throttle within [0, 1]. When the
residual stays above the tolerance there is no trim: `TrimError` names the residuals and the
limit that bound (the plant turns it into PlantError, the CLI into exit 2).

JSBSim leaves the exec in the trimmed state (trim mode off, integration resumed), ready to fly.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ftcbed.fdm.jsbsim.airframe import c_stdout_silenced as _c_stdout_silenced

FT_M = 0.3048
ACCEL_TOL_MPS2 = 1e-3     # |udot|, |wdot| at the trim: 1 mm/s of drift per second
QDOT_TOL_RAD_S2 = 1e-3    # |qdot| at the trim
ALPHA_MIN_RAD = math.radians(-10.0)
ALPHA_MAX_DEFAULT_RAD = math.radians(20.0)


class TrimError(RuntimeError):
    """No trim exists (or none was found) within the bounds."""


@dataclass(frozen=True)
class TrimPoint:
    alpha_rad: float
    elevator_rad: float
    throttle: float
    residual: tuple[float, float, float]    # udot m/s^2, wdot m/s^2, qdot rad/s^2
    method: str                              # "jsbsim" | "ftcbed"


LATITUDE_DEG = 47.397742       # the scenario's default start (gravity depends on latitude)
LONGITUDE_DEG = 8.545594


def _set_ic(fdm, airspeed_mps, altitude_m, gamma_rad, alpha_rad, heading_rad=0.0,
            latitude_deg=None, longitude_deg=None):
    if latitude_deg is not None:
        fdm["ic/lat-geod-deg"] = latitude_deg
    if longitude_deg is not None:
        fdm["ic/long-gc-deg"] = longitude_deg
    fdm["ic/h-sl-ft"] = altitude_m / FT_M
    fdm["ic/vt-fps"] = airspeed_mps / FT_M
    fdm["ic/gamma-rad"] = gamma_rad
    fdm["ic/alpha-rad"] = alpha_rad
    fdm["ic/beta-rad"] = 0.0
    fdm["ic/phi-rad"] = 0.0
    fdm["ic/psi-true-rad"] = heading_rad
    fdm["ic/p-rad_sec"] = 0.0
    fdm["ic/q-rad_sec"] = 0.0
    fdm["ic/r-rad_sec"] = 0.0


def evaluate(fdm, airspeed_mps, altitude_m, gamma_rad, alpha_rad, elevator_rad, throttle,
             heading_rad=0.0, q_rad_s=0.0, settle_engine=True, extra: dict | None = None
             ) -> tuple[float, float, float]:
    """JSBSim's (udot m/s^2, wdot m/s^2, qdot rad/s^2) at a state and controls, the engine
    settled (the exec is left in that state, trim mode on, integration suspended).
    extra: more properties (ICs such as ic/p-rad_sec, commands) written before run_ic."""
    _set_ic(fdm, airspeed_mps, altitude_m, gamma_rad, alpha_rad, heading_rad)
    fdm["ic/q-rad_sec"] = q_rad_s
    for k, v in (extra or {}).items():
        fdm[k] = v
    fdm["ftcbed/elevator-cmd-in-rad"] = elevator_rad
    fdm["fcs/pitch-trim-cmd-norm"] = 0.0
    fdm["fcs/throttle-cmd-norm"] = throttle
    fdm.set_trim_status(True)
    if fdm.integration_suspended():   # run_ic saves and restores dt: it must see the real one
        fdm.resume_integration()
    if not fdm.run_ic():
        raise TrimError("JSBSim run_ic failed")
    fdm.suspend_integration()
    start_engines(fdm)
    if settle_engine:
        fdm.get_propulsion().get_steady_state()
    fdm.run()
    return (fdm["accelerations/udot-ft_sec2"] * FT_M, fdm["accelerations/wdot-ft_sec2"] * FT_M,
            fdm["accelerations/qdot-rad_sec2"])


def start_engines(fdm) -> None:
    """Every engine running (magnetos, fuel...): run_ic resets some engines to off."""
    prop = fdm.get_propulsion()
    for i in range(prop.get_num_engines()):
        if fdm[f"propulsion/engine[{i}]/set-running"] < 0.5:
            prop.init_running(i)


def release(fdm) -> None:
    """Leave trim mode and resume the integration (the state stays where it is)."""
    fdm.set_trim_status(False)
    if fdm.integration_suspended():
        fdm.resume_integration()


def solve_trim(fdm, airspeed_mps: float, altitude_m: float, gamma_rad: float,
               elevator_limits_rad: tuple[float, float], alpha_max_rad: float | None = None,
               throttle_limits: tuple[float, float] = (0.0, 1.0), heading_rad: float = 0.0,
               x0: tuple[float, float, float] | None = None) -> TrimPoint:
    """ftcbed's own trim (see the module docstring). Raises TrimError naming the residuals
    and the bound that is active when no trim is found."""
    a_hi = alpha_max_rad if alpha_max_rad is not None else ALPHA_MAX_DEFAULT_RAD
    lo = np.array([ALPHA_MIN_RAD, elevator_limits_rad[0], throttle_limits[0]])
    hi = np.array([a_hi, elevator_limits_rad[1], throttle_limits[1]])
    scale = np.array([ACCEL_TOL_MPS2, ACCEL_TOL_MPS2, QDOT_TOL_RAD_S2])

    def resid(x):
        r = evaluate(fdm, airspeed_mps, altitude_m, gamma_rad, x[0], x[1], x[2], heading_rad)
        r = np.asarray(r) / scale
        return np.where(np.isfinite(r), r, 1e12)

    if x0 is None:
        x0 = (math.radians(3.0), 0.5 * (lo[1] + hi[1]) if not lo[1] <= 0.0 <= hi[1] else 0.0,
              0.6)
    x0 = np.clip(np.asarray(x0, float), lo + 1e-9, hi - 1e-9)
    best = None
    # a coarse start in throttle first (the throttle-speed curve is flat near the drag bucket)
    for thr0 in (x0[2], 0.3, 0.9):
        start = np.array([x0[0], x0[1], thr0])
        from scipy.optimize import least_squares  # lazy: scipy, only when JSBSim's trim fails
        sol = least_squares(resid, start, bounds=(lo, hi), x_scale=[0.05, 0.05, 0.2],
                            diff_step=1e-4, xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200)
        if best is None or sol.cost < best.cost:
            best = sol
        if np.all(np.abs(sol.fun) <= 1.0):
            break
    x = best.x
    r = evaluate(fdm, airspeed_mps, altitude_m, gamma_rad, x[0], x[1], x[2], heading_rad)
    ok = abs(r[0]) <= ACCEL_TOL_MPS2 and abs(r[1]) <= ACCEL_TOL_MPS2 and \
        abs(r[2]) <= QDOT_TOL_RAD_S2
    if not ok:
        names = ("alpha", "elevator", "throttle")
        units = (lambda v: f"{math.degrees(v):.2f} deg", lambda v: f"{math.degrees(v):.2f} deg",
                 lambda v: f"{v:.3f}")
        bound = [f"{names[i]} at its {'lower' if abs(x[i] - lo[i]) <= 1e-6 * max(1, abs(lo[i])) else 'upper'} "
                 f"limit {units[i](lo[i] if abs(x[i] - lo[i]) <= 1e-6 * max(1, abs(lo[i])) else hi[i])}"
                 for i in range(3)
                 if abs(x[i] - lo[i]) <= 1e-6 * max(1, abs(lo[i]))
                 or abs(x[i] - hi[i]) <= 1e-6 * max(1, abs(hi[i]))]
        raise TrimError(
            f"no trim: residuals udot {r[0]:.3g} m/s^2, wdot {r[1]:.3g} m/s^2, qdot "
            f"{r[2]:.3g} rad/s^2 (tolerances {ACCEL_TOL_MPS2:g}, {ACCEL_TOL_MPS2:g}, "
            f"{QDOT_TOL_RAD_S2:g}) at alpha {math.degrees(x[0]):.2f} deg, elevator "
            f"{math.degrees(x[1]):.2f} deg, throttle {x[2]:.3f}; "
            + ("bound: " + ", ".join(bound) if bound else "no bound active (no equilibrium found)"))
    return TrimPoint(float(x[0]), float(x[1]), float(x[2]), tuple(float(v) for v in r), "ftcbed")


def trim_aircraft(fdm, airspeed_mps: float, altitude_m: float, gamma_rad: float,
                  elevator_limits_rad: tuple[float, float], alpha_max_rad: float | None = None,
                  throttle_limits: tuple[float, float] = (0.0, 1.0),
                  heading_rad: float = 0.0, latitude_deg: float = LATITUDE_DEG,
                  longitude_deg: float = LONGITUDE_DEG) -> TrimPoint:
    """JSBSim's longitudinal trim first, then `solve_trim`; the exec is left at the trim,
    flying through ftcbed's route (u0 = ftcbed/elevator-cmd-in-rad, pitch trim 0), trim mode
    off and integration resumed. Raises TrimError (one line) when there is no trim."""
    _set_ic(fdm, airspeed_mps, altitude_m, gamma_rad, 0.0, heading_rad, latitude_deg,
            longitude_deg)
    fdm["ftcbed/elevator-cmd-in-rad"] = 0.0
    fdm["fcs/pitch-trim-cmd-norm"] = 0.0
    fdm["fcs/throttle-cmd-norm"] = 0.5
    if fdm.integration_suspended():
        fdm.resume_integration()
    fdm.set_trim_status(False)
    if not fdm.run_ic():
        raise TrimError("JSBSim run_ic failed")
    start_engines(fdm)
    x0 = None
    try:
        with _c_stdout_silenced():
            fdm.do_trim(0)
        x0 = (fdm["aero/alpha-rad"], fdm["fcs/elevator-pos-rad"], fdm["fcs/throttle-cmd-norm"])
    except Exception:      # jsbsim.TrimFailureError (and its kin): our own solver follows
        x0 = None
        # a failed JSBSim trim can leave the propeller RPM at NaN: back to the ICs
        fdm.reset_to_initial_conditions(0)
    lo, hi = elevator_limits_rad
    a_hi = alpha_max_rad if alpha_max_rad is not None else ALPHA_MAX_DEFAULT_RAD
    if x0 is not None and lo <= x0[1] <= hi and throttle_limits[0] <= x0[2] <= throttle_limits[1] \
            and ALPHA_MIN_RAD <= x0[0] <= a_hi:
        r = evaluate(fdm, airspeed_mps, altitude_m, gamma_rad, *x0, heading_rad)
        if abs(r[0]) <= ACCEL_TOL_MPS2 and abs(r[1]) <= ACCEL_TOL_MPS2 and \
                abs(r[2]) <= QDOT_TOL_RAD_S2:
            release(fdm)
            return TrimPoint(float(x0[0]), float(x0[1]), float(x0[2]),
                             tuple(float(v) for v in r), "jsbsim")
    tp = solve_trim(fdm, airspeed_mps, altitude_m, gamma_rad, elevator_limits_rad,
                    alpha_max_rad, throttle_limits, heading_rad, x0=x0)
    release(fdm)
    return tp
