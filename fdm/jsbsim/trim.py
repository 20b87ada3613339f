"""Trim of a wrapped JSBSim aircraft where JSBSim's own trim gives up.

`solve_trim` finds (alpha, elevator, throttle) for steady straight flight at the requested
true airspeed, altitude and flight-path angle: least squares on JSBSim's own body
accelerations (udot, wdot, qdot) with the engine and propeller settled at every evaluation:

    set the ICs (h, V, alpha, gamma; beta = phi = p = q = r = 0) and the controls
    (ftcbed/elevator-cmd-in-rad, fcs/throttle-cmd-norm), run_ic in trim mode (actuators pass
    through), FGPropulsion::GetSteadyState (engine RPM settled at that throttle), one run()
    with the integration suspended (forces re-evaluated with the settled engine), read
    accelerations/{u,w}dot-ft_sec2 and accelerations/qdot-rad_sec2.

An evaluation repeats to ~1e-4 (qdot, rad/s^2; the engine's steady state is iterated): the
finite-difference steps are 1e-4 rad and of throttle, the tolerances above that noise.

The bounds are the physical ones: alpha within [-10 deg, the aircraft's alpha limit or
20 deg], the elevator within the servo's position limits, the throttle within [0, 1]. When the
residual stays above the tolerance there is no trim: `TrimError` names the residuals and the
limit that bound (the plant turns it into PlantError, the CLI into exit 2).

An aircraft whose fly-by-wire pitch channel integrates a rate error (an integrator preset
in its copy, ftcbed.fdm.jsbsim.aircraft.integrator_presets) trims over that integrator's
state instead of the elevator (`fbw_preset_trim`, docs/aircraft.md: the f22).

JSBSim leaves the exec in the trimmed state (trim mode off, integration resumed), ready to fly.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ftcbed.fdm.jsbsim.fcs import FBW_PRESET, FBW_PRESET_MAX, FBW_PRESET_MIN, FBW_PRESET_RAW
from ftcbed.fdm.jsbsim.fgfdm import c_stdout_silenced as _c_stdout_silenced

from ftcbed.fdm.units import FT_M
ACCEL_TOL_MPS2 = 1e-3     # |udot|, |wdot| at the trim: 1 mm/s of drift per second
QDOT_TOL_RAD_S2 = 1e-3    # |qdot| at the trim
ALPHA_MIN_RAD = math.radians(-10.0)
ALPHA_MAX_DEFAULT_RAD = math.radians(20.0)


class TrimError(RuntimeError):
    """No trim exists (or none was found) within the bounds."""


def within_tolerances(r, udot_tol_mps2: float = ACCEL_TOL_MPS2) -> bool:
    """True when the residuals r = (udot m/s^2, wdot m/s^2, qdot rad/s^2) are a trim:
    |udot| <= udot_tol_mps2, |wdot| <= ACCEL_TOL_MPS2, |qdot| <= QDOT_TOL_RAD_S2."""
    return abs(r[0]) <= udot_tol_mps2 and abs(r[1]) <= ACCEL_TOL_MPS2 and \
        abs(r[2]) <= QDOT_TOL_RAD_S2


def residuals_text(r) -> str:
    """The residuals r (udot m/s^2, wdot m/s^2, qdot rad/s^2) in a TrimError's words."""
    return f"udot {r[0]:.3g} m/s^2, wdot {r[1]:.3g} m/s^2, qdot {r[2]:.3g} rad/s^2"


def tolerances_text(udot_tol_mps2: float = ACCEL_TOL_MPS2) -> str:
    """within_tolerances' tolerances (udot, wdot, qdot) in a TrimError's words."""
    return f"{udot_tol_mps2:g}, {ACCEL_TOL_MPS2:g}, {QDOT_TOL_RAD_S2:g}"


#: what sets a scenario's trim condition (the `keys` of trim_condition for run and validate)
SCENARIO_TRIM_KEYS = "initial.airspeed_mps / altitude_m / gamma_deg"


def trim_condition(aircraft: str, airspeed_mps: float, altitude_m: float, gamma_rad: float,
                   keys: str = SCENARIO_TRIM_KEYS) -> str:
    """The words naming a trim condition in a failure: 'the pa28 at 45 m/s, 1000 m, gamma 3
    deg (<keys>)', keys the scenario keys or command-line flags that set it."""
    return (f"the {aircraft} at {airspeed_mps:g} m/s, {altitude_m:g} m, gamma "
            f"{math.degrees(gamma_rad):g} deg ({keys})")


@dataclass(frozen=True)
class TrimPoint:
    alpha_rad: float
    elevator_rad: float
    throttle: float
    residual: tuple[float, float, float]    # udot m/s^2, wdot m/s^2, qdot rad/s^2
    # "jsbsim" | "ftcbed" | "time-march" | "glide" | "fbw-integrator" (fbw_preset_trim)
    method: str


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


def has_fbw_preset(fdm) -> bool:
    """The aircraft's fly-by-wire pitch integrator has a preset (FBW_PRESET, see
    fbw_preset_trim)."""
    return fdm.get_property_manager().hasNode(FBW_PRESET)


def evaluate(fdm, airspeed_mps, altitude_m, gamma_rad, alpha_rad, elevator_rad, throttle,
             heading_rad=0.0, q_rad_s=0.0, settle_engine=True, extra: dict | None = None,
             elevator_prop: str = "ftcbed/elevator-cmd-in-rad") -> tuple[float, float, float]:
    """JSBSim's (udot m/s^2, wdot m/s^2, qdot rad/s^2) at a state and controls, the engine
    settled (the exec is left in that state, trim mode on, integration suspended).
    extra: more properties (ICs such as ic/p-rad_sec, commands) written before run_ic.
    elevator_prop: where elevator_rad is written, or FBW_PRESET: elevator_rad is then the
    state the fly-by-wire integrator computes with (its own, FBW_PRESET_RAW, which run_ic
    does not reset, plus the preset's offset), the pilot input 0."""
    _set_ic(fdm, airspeed_mps, altitude_m, gamma_rad, alpha_rad, heading_rad)
    fdm["ic/q-rad_sec"] = q_rad_s
    for k, v in (extra or {}).items():
        fdm[k] = v
    if elevator_prop == FBW_PRESET:    # the state the FBW computes with: its own + offset
        fdm["ftcbed/elevator-cmd-in-rad"] = 0.0
        fdm[FBW_PRESET] = elevator_rad - fdm[FBW_PRESET_RAW]
    else:
        fdm[elevator_prop] = elevator_rad
    fdm["fcs/pitch-trim-cmd-norm"] = 0.0
    fdm["fcs/throttle-cmd-norm"] = throttle
    fdm.set_trim_status(True)
    if fdm.integration_suspended():   # run_ic saves and restores dt: it must see the real one
        fdm.resume_integration()
    if not fdm.run_ic():
        raise TrimError("JSBSim run_ic failed")
    fdm.suspend_integration()
    if settle_engine:               # else: the engines as they are (flown), not re-initialised
        start_engines(fdm)
        fdm.get_propulsion().get_steady_state()
    fdm.run()
    settle_surface(fdm)
    return (fdm["accelerations/udot-ft_sec2"] * FT_M, fdm["accelerations/wdot-ft_sec2"] * FT_M,
            fdm["accelerations/qdot-rad_sec2"])


SURFACE_SETTLE_RUNS = 200     # FCS runs at most until the elevator is steady (as its map is)


def settle_surface(fdm) -> None:
    """Run the FCS (integration suspended: nothing else moves) until fcs/elevator-pos-rad is
    steady: a gearing scheduled on the surface's own position (the X-15's pitch gain) is a
    feedback whose one run() is not yet the surface the command asks for. An aircraft
    without such a loop is steady after one more run()."""
    prev = fdm["fcs/elevator-pos-rad"]
    for _ in range(SURFACE_SETTLE_RUNS):
        fdm.run()
        now = fdm["fcs/elevator-pos-rad"]
        if now == prev:
            return
        prev = now


def start_engines(fdm) -> None:
    """Every engine running (magnetos, fuel...): run_ic resets some engines to off. Some
    engines' InitRunning (the C130's turbines) suspend and resume the integration
    themselves, which loses JSBSim's time step when it was suspended already: it is put
    back."""
    prop = fdm.get_propulsion()
    todo = [i for i in range(prop.get_num_engines())
            if fdm[f"propulsion/engine[{i}]/set-running"] < 0.5]
    if not todo:
        return
    suspended = fdm.integration_suspended()
    if suspended:
        fdm.resume_integration()
    dt = fdm.get_delta_t()
    for i in todo:
        prop.init_running(i)
    if fdm.integration_suspended():
        fdm.resume_integration()
    if fdm.get_delta_t() != dt:
        fdm.set_dt(dt)
    if suspended:
        fdm.suspend_integration()


def elevator_start_rad(limits_rad: tuple[float, float]) -> float:
    """The elevator (rad) the numerical trims start from: 0 when the travel limits_rad
    (min, max) holds it, limits included, else mid-travel."""
    lo, hi = limits_rad
    return 0.0 if lo <= 0.0 <= hi else 0.5 * (lo + hi)


def release(fdm) -> None:
    """Leave trim mode and resume the integration (the state stays where it is)."""
    fdm.set_trim_status(False)
    if fdm.integration_suspended():
        fdm.resume_integration()


def solve_trim(fdm, airspeed_mps: float, altitude_m: float, gamma_rad: float,
               elevator_limits_rad: tuple[float, float], alpha_max_rad: float | None = None,
               throttle_limits: tuple[float, float] = (0.0, 1.0), heading_rad: float = 0.0,
               x0: tuple[float, float, float] | None = None,
               elevator_prop: str = "ftcbed/elevator-cmd-in-rad") -> TrimPoint:
    """ftcbed's own trim (see the module docstring). Raises TrimError naming the residuals
    and the bound that is active when no trim is found. elevator_prop: as evaluate's (the
    elevator variable and its limits are then that property's)."""
    a_hi = alpha_max_rad if alpha_max_rad is not None else ALPHA_MAX_DEFAULT_RAD
    lo = np.array([ALPHA_MIN_RAD, elevator_limits_rad[0], throttle_limits[0]])
    hi = np.array([a_hi, elevator_limits_rad[1], throttle_limits[1]])
    scale = np.array([ACCEL_TOL_MPS2, ACCEL_TOL_MPS2, QDOT_TOL_RAD_S2])

    def resid(x):
        r = evaluate(fdm, airspeed_mps, altitude_m, gamma_rad, x[0], x[1], x[2], heading_rad,
                     elevator_prop=elevator_prop)
        r = np.asarray(r) / scale
        return np.where(np.isfinite(r), r, 1e12)

    if x0 is None:
        x0 = (math.radians(3.0), elevator_start_rad(elevator_limits_rad), 0.6)
    x0 = np.clip(np.asarray(x0, float), lo + 1e-9, hi - 1e-9)
    best = None
    # a coarse start in throttle first (the throttle-speed curve is flat near the drag bucket)
    for thr0 in (x0[2], 0.3, 0.9):
        start = np.clip(np.array([x0[0], x0[1], thr0]), lo + 1e-9, hi - 1e-9)  # in the bounds
        from scipy.optimize import least_squares  # lazy: scipy, only when JSBSim's trim fails
        sol = least_squares(resid, start, bounds=(lo, hi), x_scale=[0.05, 0.05, 0.2],
                            diff_step=1e-4, xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200)
        if best is None or sol.cost < best.cost:
            best = sol
        if np.all(np.abs(sol.fun) <= 1.0):
            break
    x = best.x
    r = evaluate(fdm, airspeed_mps, altitude_m, gamma_rad, x[0], x[1], x[2], heading_rad,
                 elevator_prop=elevator_prop)
    if not within_tolerances(r):
        names = ("alpha", "elevator", "throttle")
        units = (lambda v: f"{math.degrees(v):.2f} deg", lambda v: f"{math.degrees(v):.2f} deg",
                 lambda v: f"{v:.3f}")
        bound = [f"{names[i]} at its {'lower' if abs(x[i] - lo[i]) <= 1e-6 * max(1, abs(lo[i])) else 'upper'} "
                 f"limit {units[i](lo[i] if abs(x[i] - lo[i]) <= 1e-6 * max(1, abs(lo[i])) else hi[i])}"
                 for i in range(3)
                 if abs(x[i] - lo[i]) <= 1e-6 * max(1, abs(lo[i]))
                 or abs(x[i] - hi[i]) <= 1e-6 * max(1, abs(hi[i]))]
        raise TrimError(
            f"no trim: residuals {residuals_text(r)} (tolerances {tolerances_text()}) at "
            f"alpha {math.degrees(x[0]):.2f} deg, elevator "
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
    if flown_as_glider(fdm):
        tp = _glider_trim(fdm, airspeed_mps, altitude_m, gamma_rad, elevator_limits_rad,
                          alpha_max_rad, heading_rad)
        release(fdm)
        return tp
    if has_fbw_preset(fdm):
        tp = fbw_preset_trim(fdm, airspeed_mps, altitude_m, gamma_rad, alpha_max_rad,
                             throttle_limits, heading_rad)
        release(fdm)
        return tp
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
        if within_tolerances(r):
            release(fdm)
            return TrimPoint(float(x0[0]), float(x0[1]), float(x0[2]),
                             tuple(float(v) for v in r), "jsbsim")
    try:
        tp = solve_trim(fdm, airspeed_mps, altitude_m, gamma_rad, elevator_limits_rad,
                        alpha_max_rad, throttle_limits, heading_rad, x0=x0)
    except TrimError as exc:
        failed = str(exc)
        try:
            tp = march_trim(fdm, airspeed_mps, altitude_m, gamma_rad, elevator_limits_rad,
                            alpha_max_rad, throttle_limits, heading_rad)
        except TrimError as exc2:
            raise TrimError(f"{failed}; flown in time: {exc2}") from None
    release(fdm)
    return tp


# ------------------------------------------------------------------ gliders

FCS_SETTLE_RUNS = 120_000    # FCS runs at most until the throttle positions are steady


def settle_throttle(fdm, throttle: float) -> None:
    """The throttle command held and the FCS run (integration suspended: nothing else moves)
    until every engine's fcs/throttle-pos-norm[i] is steady: an aircraft's own throttle
    filter (the f22's lag, 1 rad/s) is a state that one evaluation's few runs leave where
    the previous throttle put it."""
    fdm["fcs/throttle-cmd-norm"] = throttle
    props = [f"fcs/throttle-pos-norm[{i}]" for i in range(fdm.get_propulsion().get_num_engines())]
    prev = [fdm[p] for p in props]
    for _ in range(FCS_SETTLE_RUNS):
        fdm.run()
        now = [fdm[p] for p in props]
        if now == prev:
            return
        prev = now


def fbw_preset_trim(fdm, airspeed_mps: float, altitude_m: float, gamma_rad: float,
                    alpha_max_rad: float | None, throttle_limits: tuple[float, float],
                    heading_rad: float) -> TrimPoint:
    """The trim of an aircraft whose fly-by-wire pitch channel integrates a rate error (no
    static map of the pilot input: any steady pilot input winds the integrator up): the bare
    airframe trimmed over alpha and the state the FBW's integrator computes with (set
    through its preset FBW_PRESET, within its clip), the pilot input 0 (evaluate), by least
    squares on (wdot, qdot) at each throttle, the throttle found by Brent's method on udot
    with the FCS settled at it (settle_throttle). The exec is left with that state at the
    trim: the FBW's output is the trimmed surface with zero rate error, and the pilot input
    0 holds it. The TrimPoint's elevator is the law's command at the trim (0: no pitch-rate
    demand); the surface is fcs/elevator-pos-rad."""
    from scipy.optimize import brentq, least_squares  # lazy: scipy
    a_hi = alpha_max_rad if alpha_max_rad is not None else ALPHA_MAX_DEFAULT_RAD
    lo = np.array([ALPHA_MIN_RAD, float(fdm[FBW_PRESET_MIN])])
    hi = np.array([a_hi, float(fdm[FBW_PRESET_MAX])])
    x = np.clip(np.array([math.radians(3.0), 0.0]), lo + 1e-9, hi - 1e-9)
    seen = {}

    def at(thr: float) -> float:
        nonlocal x
        evaluate(fdm, airspeed_mps, altitude_m, gamma_rad, x[0], x[1], thr, heading_rad,
                 elevator_prop=FBW_PRESET)
        settle_throttle(fdm, thr)

        def resid(v):
            r = evaluate(fdm, airspeed_mps, altitude_m, gamma_rad, v[0], v[1], thr,
                         heading_rad, elevator_prop=FBW_PRESET)
            r = np.array(r[1:]) / np.array([ACCEL_TOL_MPS2, QDOT_TOL_RAD_S2])
            return np.where(np.isfinite(r), r, 1e12)

        sol = least_squares(resid, x, bounds=(lo, hi), x_scale=[0.05, 0.05], diff_step=1e-4,
                            xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200)
        x = sol.x
        r = evaluate(fdm, airspeed_mps, altitude_m, gamma_rad, x[0], x[1], thr, heading_rad,
                     elevator_prop=FBW_PRESET)
        seen[thr] = (x.copy(), r)
        return r[0]

    t_lo, t_hi = throttle_limits
    u_lo, u_hi = at(t_lo), at(t_hi)
    if u_lo * u_hi > 0.0:
        thr = t_lo if abs(u_lo) < abs(u_hi) else t_hi
    else:
        thr = brentq(at, t_lo, t_hi, xtol=1e-7)
    if thr in seen:     # brentq's root was evaluated: restart from its solution
        x = seen[thr][0]
    at(thr)     # the exec left at the trim (the FCS settled at its throttle), once
    x, r = seen[thr]
    if not within_tolerances(r):
        raise TrimError(
            f"no trim over the fly-by-wire integrator's state ({FBW_PRESET}): residuals "
            f"{residuals_text(r)} (tolerances {tolerances_text()}) at alpha "
            f"{math.degrees(x[0]):.2f} deg, integrator state {x[1]:.4g}, throttle {thr:.3f} "
            f"(udot {u_lo:.3g} m/s^2 at throttle {t_lo:g}, {u_hi:.3g} at {t_hi:g})")
    return TrimPoint(float(x[0]), 0.0, float(thr), tuple(float(v) for v in r), "fbw-integrator")


def _bounds(elevator_limits_rad, alpha_max_rad):
    a_hi = alpha_max_rad if alpha_max_rad is not None else ALPHA_MAX_DEFAULT_RAD
    return np.array([ALPHA_MIN_RAD, elevator_limits_rad[0]]), \
        np.array([a_hi, elevator_limits_rad[1]])


def glide_angle(fdm, airspeed_mps: float, altitude_m: float,
                elevator_limits_rad: tuple[float, float], alpha_max_rad: float | None = None,
                heading_rad: float = 0.0) -> float:
    """The flight-path angle (rad, negative) of an aircraft without engines gliding steadily
    at this airspeed: least squares on (alpha, elevator, gamma). TrimError when none."""
    from scipy.optimize import least_squares  # lazy: scipy, heavy: only the numerical trims use it
    lo, hi = _bounds(elevator_limits_rad, alpha_max_rad)
    lo, hi = np.append(lo, math.radians(-45.0)), np.append(hi, math.radians(5.0))
    scale = np.array([ACCEL_TOL_MPS2, ACCEL_TOL_MPS2, QDOT_TOL_RAD_S2])
    feather_propellers(fdm)

    def resid(x):
        r = evaluate(fdm, airspeed_mps, altitude_m, x[2], x[0], x[1], 0.0, heading_rad,
                     settle_engine=False)
        return np.asarray(r) / scale

    start = np.clip([math.radians(3.0), 0.0, math.radians(-3.0)], lo + 1e-9, hi - 1e-9)
    sol = least_squares(resid, start, bounds=(lo, hi), x_scale=[0.05, 0.05, 0.05],
                        diff_step=1e-4, xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200)
    if not np.all(np.abs(sol.fun) <= 1.0):
        r = sol.fun * scale
        raise TrimError(f"no steady glide at {airspeed_mps:g} m/s: residuals udot {r[0]:.3g}, "
                        f"wdot {r[1]:.3g} m/s^2, qdot {r[2]:.3g} rad/s^2 at alpha "
                        f"{math.degrees(sol.x[0]):.2f} deg, elevator "
                        f"{math.degrees(sol.x[1]):.2f} deg, gamma {math.degrees(sol.x[2]):.2f} deg")
    return float(sol.x[2])


def rocket_glider(fdm) -> bool:
    """True when every engine is a rocket (it has propulsion/engine[i]/oxi-flow-rate-pps).
    Such an aircraft is flown as a glider with its engines not lit (throttle held at 0,
    below a rocket's minimum throttle: JSBSim's FGRocket gives no thrust there): a rocket
    has no powered trim (JSBSim's static evaluation has no propellant flow, the mass falls
    fast at full throttle, and the least thrust of a lit rocket is far above any steady
    condition's drag; the bundled rocket aircraft measured: docs/aircraft.md, "Gliders")."""
    pm = fdm.get_property_manager()
    n = fdm.get_propulsion().get_num_engines()
    return n > 0 and all(pm.hasNode(f"propulsion/engine[{i}]/oxi-flow-rate-pps")
                         for i in range(n))


def flown_as_glider(fdm) -> bool:
    """True when the aircraft is trimmed and flown as a glider: no engine, rockets only (not
    lit: rocket_glider) or engines the wrapper found without usable thrust
    (unpowered_flagged). Its throttle is then held at 0 (ftcbed/throttle/max) unless the
    scenario sets plant.actuators.throttle."""
    return fdm.get_propulsion().get_num_engines() == 0 or rocket_glider(fdm) or \
        unpowered_flagged(fdm)


#: set to 1 by the wrapper (its throttle system) when the engines make no usable thrust
UNPOWERED_PROPERTY = "ftcbed/engines-unpowered"
#: engines whose total thrust at full throttle stays below this share of the weight both at
#: rest and in flight make no usable thrust as modelled: the aircraft is flown as a glider.
#: 1 / (L/D) at L/D 50, a high-performance sailplane's: thrust below it cannot hold level
#: flight for any fixed-wing (level flight needs T/W = 1 / (L/D) >= 1 / 50)
UNPOWERED_THRUST_TO_WEIGHT = 1.0 / 50.0
UNPOWERED_RUN_S = 10.0      # simulated time at full throttle before the thrust is read


#: declared by the wrapper (its throttle system) for each engine i of an unpowered aircraft
#: whose propeller has a variable pitch: the feathered blade angle (deg, its <maxpitch>)
FEATHERED_PITCH_PROPERTY = "ftcbed/engine{i}/feathered-pitch-deg"


def feather_propellers(fdm) -> None:
    """The propellers of engines without usable thrust feathered, as a pilot would: the
    feather command on (fcs/feather-cmd-norm[i], which JSBSim's propeller holds at its
    maximum pitch in flight) and the blade at its feathered angle now. A propeller at rest
    on its fine stop is an unstable equilibrium: its power coefficient there is negative
    (windmilling) and JSBSim's explicit RPM step spins it up within steps (the L410's, whose
    99 ft diameter makes that growth eightfold per 1/120 s step; docs/aircraft.md). Only the
    engines the wrapper declared (FEATHERED_PITCH_PROPERTY) are touched."""
    pm = fdm.get_property_manager()
    for i in range(fdm.get_propulsion().get_num_engines()):
        name = FEATHERED_PITCH_PROPERTY.format(i=i)
        if pm.hasNode(name):
            fdm[f"fcs/feather-cmd-norm[{i}]"] = 1.0
            fdm[f"propulsion/engine[{i}]/blade-angle"] = fdm[name]


def unpowered_flagged(fdm) -> bool:
    """True when the wrapper found the engines without usable thrust (UNPOWERED_PROPERTY)."""
    pm = fdm.get_property_manager()
    return pm.hasNode(UNPOWERED_PROPERTY) and fdm[UNPOWERED_PROPERTY] > 0.5


def full_throttle_thrust_lbf(fdm, airspeed_mps: float, altitude_m: float, held: bool,
                             pilot_start: bool) -> tuple[float, float]:
    """(the mean total thrust lbf from 1 s on, weight lbf) over UNPOWERED_RUN_S at full
    throttle (the first second is skipped: it holds what init_running's steady state left;
    later a mean, so an engine that starves or chatters is counted as it flies; the aircraft
    measured: docs/aircraft.md, "Engines without usable thrust"), the engines started
    (init_running; pilot_start: then as the flown trim starts them too: magnetos, fuel, the
    starter for the first half) from level flight at the airspeed and altitude, controls
    neutral. held: the aircraft held at rest (forces/hold-down: the static thrust), else
    flying. The exec is used up (a fresh one per call)."""
    _set_ic(fdm, airspeed_mps, altitude_m, 0.0, math.radians(3.0))
    fdm["fcs/throttle-cmd-norm"] = 1.0
    if not fdm.run_ic():
        raise TrimError("JSBSim run_ic failed")
    start_engines(fdm)
    if fdm.integration_suspended():
        fdm.resume_integration()
    if pilot_start:
        fdm["propulsion/magneto_cmd"] = 3.0
        fdm["propulsion/cutoff_cmd"] = 0.0
        fdm["propulsion/starter_cmd"] = 1.0
    fdm["forces/hold-down"] = 1.0 if held else 0.0
    dt = fdm.get_delta_t()
    n, n_eng = int(round(UNPOWERED_RUN_S / dt)), fdm.get_propulsion().get_num_engines()
    total, m = 0.0, 0
    for k in range(n):
        fdm["fcs/throttle-cmd-norm"] = 1.0
        if pilot_start and k == n // 2:
            fdm["propulsion/starter_cmd"] = 0.0
        fdm.run()
        if k * dt >= 1.0:      # a mean, not a peak: some propellers chatter near rest
            total += sum(fdm[f"propulsion/engine[{i}]/thrust-lbs"] for i in range(n_eng))
            m += 1
    return total / max(m, 1), fdm["inertia/weight-lbs"]


def unpowered_engines(new_fdm, airspeed_mps: float, altitude_m: float) -> str | None:
    """None when the engines make usable thrust; else why not (one line): their total thrust
    at full throttle, held at rest and flying at the airspeed, started either way
    (full_throttle_thrust_lbf), stays below UNPOWERED_THRUST_TO_WEIGHT of the weight every
    time. new_fdm: a factory of fresh execs of the aircraft."""
    rest = flown = -math.inf
    for pilot_start in (False, True):
        r, w = full_throttle_thrust_lbf(new_fdm(), airspeed_mps, altitude_m, True, pilot_start)
        f, _ = full_throttle_thrust_lbf(new_fdm(), airspeed_mps, altitude_m, False, pilot_start)
        rest, flown = max(rest, r), max(flown, f)
        if max(rest, flown) >= UNPOWERED_THRUST_TO_WEIGHT * w:
            return None
    return (f"the engines make no usable thrust as modelled: {rest:.0f} lbf at rest "
            f"and {flown:.0f} lbf flying at {airspeed_mps:.1f} m/s, {altitude_m:g} m, at full "
            f"throttle (means from 1 to {UNPOWERED_RUN_S:g} s), of a weight of {w:.0f} lbf (under "
            f"{100 * UNPOWERED_THRUST_TO_WEIGHT:g} %): flown as a glider")


def _glider_trim(fdm, airspeed_mps, altitude_m, gamma_rad, elevator_limits_rad,
                 alpha_max_rad, heading_rad) -> TrimPoint:
    """An aircraft without engines: (alpha, elevator) at the given gamma, throttle 0; the
    error names the glide angle at that speed when gamma is not it."""
    from scipy.optimize import least_squares  # lazy: scipy, heavy: only the numerical trims use it
    lo, hi = _bounds(elevator_limits_rad, alpha_max_rad)
    scale = np.array([ACCEL_TOL_MPS2, ACCEL_TOL_MPS2, QDOT_TOL_RAD_S2])

    feather_propellers(fdm)

    def resid(x):
        r = evaluate(fdm, airspeed_mps, altitude_m, gamma_rad, x[0], x[1], 0.0, heading_rad,
                     settle_engine=False)
        return np.asarray(r) / scale

    start = np.clip([math.radians(3.0), 0.0], lo + 1e-9, hi - 1e-9)
    sol = least_squares(resid, start, bounds=(lo, hi), x_scale=[0.05, 0.05], diff_step=1e-4,
                        xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200)
    r = evaluate(fdm, airspeed_mps, altitude_m, gamma_rad, sol.x[0], sol.x[1], 0.0,
                 heading_rad, settle_engine=False)
    if within_tolerances(r):
        return TrimPoint(float(sol.x[0]), float(sol.x[1]), 0.0, tuple(float(v) for v in r),
                         "glide")
    try:
        g = f"its glide at {airspeed_mps:g} m/s is gamma {math.degrees(glide_angle(fdm, airspeed_mps, altitude_m, elevator_limits_rad, alpha_max_rad, heading_rad)):.2f} deg"
    except TrimError as exc:
        g = str(exc)
    raise TrimError(f"a glider (no engine, rockets only flown unlit, or engines without usable "
                    f"thrust) has no steady flight at gamma "
                    f"{math.degrees(gamma_rad):.2f} deg: {g}")


# ------------------------------------------------------------------ the time-marching trim

MARCH_MAX_S = 400.0         # simulated time the stabilising loop may take
# udot at the exact condition after the polish: the throttle is the loop's and the engine is
# held as flown, so the polish cannot move udot; what the loop flew and the exact condition
# does not have (sideslip and bank against the propeller's torque, the last 0.01 m/s of
# airspeed) moves udot by up to ~1.5e-2 m/s^2 (p51d): 0.002 g, 0.8 m/s over a 40 s flight
MARCH_UDOT_TOL_MPS2 = 2e-2
MARCH_HOLD_S = 2.0          # the accelerations stay inside the tolerances this long
PITCH_WN_RAD_S = 2.0        # the loop's pitch attitude dynamics (rad/s), damping 0.8
PITCH_KI_1_S = 0.3          # integral of the attitude error on the elevator (the airframe's
                            # own pitch stiffness is not in the proportional gain)
ROLL_WN_RAD_S = 2.0
GAMMA_KP, GAMMA_KI_1_S = 0.5, 0.1     # flight-path error -> pitch attitude (rad/rad, 1/s)
ALT_TIME_S = 20.0           # altitude error closes at 1/ALT_TIME_S through gamma
SPEED_KP_1_MPS, SPEED_KI_1_MPS_S = 0.1, 0.01     # throttle per m/s, per m s


def flight_path_command_rad(gamma_rad: float, altitude_error_m: float,
                            airspeed_mps: float) -> float:
    """The march's flight-path command (rad): gamma_rad plus the altitude error
    altitude_error_m (the reference's altitude minus the aircraft's, m) closed through the
    flight path at 1/ALT_TIME_S at airspeed_mps (the correction within +-0.05 rad)."""
    return gamma_rad + max(-0.05, min(0.05, altitude_error_m
                                      / (max(airspeed_mps, 1.0) * ALT_TIME_S)))


def _control_power(fdm, V, h, gamma, alpha, de, thr, heading):
    """(M_de, M_alpha rad/s^2 per rad; L_da, N_dr rad/s^2 per unit norm) at a state: central
    differences of JSBSim's accelerations (trim mode, nothing moves)."""
    d = math.radians(1.0)
    qp = evaluate(fdm, V, h, gamma, alpha, de + d, thr, heading, settle_engine=False)[2]
    qm = evaluate(fdm, V, h, gamma, alpha, de - d, thr, heading, settle_engine=False)[2]
    ap = evaluate(fdm, V, h, gamma, alpha + d, de, thr, heading, settle_engine=False)[2]
    am = evaluate(fdm, V, h, gamma, alpha - d, de, thr, heading, settle_engine=False)[2]
    out = [(qp - qm) / (2 * d), (ap - am) / (2 * d)]
    for cmd, acc in (("fcs/aileron-cmd-norm", "accelerations/pdot-rad_sec2"),
                     ("fcs/rudder-cmd-norm", "accelerations/rdot-rad_sec2")):
        vals = []
        for u in (0.05, -0.05):
            evaluate(fdm, V, h, gamma, alpha, de, thr, heading, settle_engine=False,
                     extra={cmd: u})
            vals.append(fdm[acc])
        fdm[cmd] = 0.0
        out.append((vals[0] - vals[1]) / 0.1)
    return tuple(out)


def march_trim(fdm, airspeed_mps: float, altitude_m: float, gamma_rad: float,
               elevator_limits_rad: tuple[float, float], alpha_max_rad: float | None,
               throttle_limits: tuple[float, float], heading_rad: float) -> TrimPoint:
    """The third trim: fly to equilibrium in time, then polish.

    From the condition (alpha 3 deg, the elevator mid-travel, half throttle), JSBSim
    integrates with a stabilising loop: pitch attitude and rate on the elevator (gains from
    the measured pitch control power, natural frequency PITCH_WN_RAD_S), the flight-path
    error (and the altitude error through it) integrated into the attitude command, the
    airspeed error PI on the throttle, wings level on aileron and rudder. The engines run as
    they do in flight (an engine that only starts after steps starts). When udot, wdot and
    qdot have stayed inside 10x the tolerances for MARCH_HOLD_S, the loop's alpha, elevator
    and throttle are evaluated at the exact condition with the engine as flown (not settled
    again) and polished by least squares on (alpha, elevator); the throttle is the loop's.
    The polish stops at 60 evaluations of the residual (least_squares' max_nfev).
    TrimError when the loop reaches the ground (a ground reaction: the settled state of a
    power-limited aircraft is otherwise its ground roll), does not settle within MARCH_MAX_S
    (what it reached) or the polished residual is outside the tolerances (udot: MARCH_UDOT_TOL_MPS2;
    a polish stopped unconverged at its budget says so)."""
    from scipy.optimize import least_squares  # lazy: scipy, heavy: only the numerical trims use it
    a_hi = alpha_max_rad if alpha_max_rad is not None else ALPHA_MAX_DEFAULT_RAD
    lo_de, hi_de = elevator_limits_rad
    de = elevator_start_rad(elevator_limits_rad)
    alpha0, thr = math.radians(3.0), 0.5
    m_de, m_a, l_da, n_dr = _control_power(fdm, airspeed_mps, altitude_m, gamma_rad, alpha0, de,
                                      thr, heading_rad)
    if abs(m_de) < 1e-6:
        raise TrimError(f"no pitch control power (dqdot/delevator {m_de:.3g} rad/s^2 per rad)")
    # the airframe's own stiffness |M_alpha| is added: the attitude moves alpha first
    k_th = (PITCH_WN_RAD_S ** 2 + abs(m_a)) / m_de
    k_q = 2.0 * 0.8 * math.sqrt(PITCH_WN_RAD_S ** 2 + abs(m_a)) / m_de
    k_phi = ROLL_WN_RAD_S ** 2 / l_da if abs(l_da) > 1e-6 else 0.0
    k_p = 2.0 * 0.8 * ROLL_WN_RAD_S / l_da if abs(l_da) > 1e-6 else 0.0
    k_r = 1.0 / n_dr if abs(n_dr) > 1e-6 else 0.0
    # start flying: the condition as ICs, integration running, engines commanded on
    _set_ic(fdm, airspeed_mps, altitude_m, gamma_rad, alpha0, heading_rad)
    fdm["ftcbed/elevator-cmd-in-rad"] = de
    fdm["fcs/throttle-cmd-norm"] = thr
    fdm["fcs/aileron-cmd-norm"] = fdm["fcs/rudder-cmd-norm"] = 0.0
    fdm.set_trim_status(False)
    if fdm.integration_suspended():
        fdm.resume_integration()
    if not fdm.run_ic():
        raise TrimError("JSBSim run_ic failed")
    start_engines(fdm)
    # the engines as a pilot starts them: magnetos both, fuel on, the starter cranking until
    # every engine runs (a piston engine whose propeller is at rest dies in init_running)
    fdm["propulsion/magneto_cmd"] = 3.0
    fdm["propulsion/cutoff_cmd"] = 0.0
    fdm["propulsion/starter_cmd"] = 1.0
    n_eng = fdm.get_propulsion().get_num_engines()
    if fdm.integration_suspended():     # an engine's InitRunning can leave it suspended
        fdm.resume_integration()
    dt = fdm.get_delta_t()
    if not dt > 0.0:
        raise TrimError("flown in time: JSBSim's time step is 0")
    t0 = fdm["simulation/sim-time-sec"]
    theta0 = gamma_rad + alpha0
    g_int = phi_int = 0.0
    thr_int, de_int = thr, de
    settled = 0.0
    n = int(round(MARCH_MAX_S / dt))
    sin_g = math.sin(gamma_rad)
    tol_a, tol_q = 10 * ACCEL_TOL_MPS2, 10 * QDOT_TOL_RAD_S2
    worst = None
    for k in range(n):
        t = k * dt
        V = fdm["velocities/vt-fps"] * FT_M
        h = fdm["position/h-sl-ft"] * FT_M
        gam = fdm["flight-path/gamma-rad"]
        phi = fdm["attitude/phi-rad"]
        # flight path (and altitude through it) -> pitch attitude command, PI
        h_ref = altitude_m + airspeed_mps * sin_g * t
        g_ref = flight_path_command_rad(gamma_rad, h_ref - h, V)
        g_err = g_ref - gam
        g_int = max(-0.3, min(0.3, g_int + GAMMA_KI_1_S * g_err * dt))
        theta_c = theta0 + GAMMA_KP * g_err + g_int
        th_err = fdm["attitude/theta-rad"] - theta_c
        de_int = max(lo_de, min(hi_de, de_int - PITCH_KI_1_S * k_th * th_err * dt))
        de_cmd = max(lo_de, min(hi_de, de_int - k_th * th_err - k_q * fdm["velocities/q-rad_sec"]))
        # airspeed -> throttle, PI (anti-windup: the integral stays inside the limits)
        v_err = airspeed_mps - V
        thr_int = max(throttle_limits[0], min(throttle_limits[1],
                                               thr_int + SPEED_KI_1_MPS_S * v_err * dt))
        thr = max(throttle_limits[0], min(throttle_limits[1], thr_int + SPEED_KP_1_MPS * v_err))
        # wings level (PID on bank: propeller torque and rigging) and a yaw damper
        phi_int = max(-0.5, min(0.5, phi_int + phi * dt))
        fdm["ftcbed/elevator-cmd-in-rad"] = de_cmd
        fdm["fcs/throttle-cmd-norm"] = thr
        fdm["fcs/aileron-cmd-norm"] = max(-1.0, min(1.0, -k_phi * (phi + 0.5 * phi_int)
                                                    - k_p * fdm["velocities/p-rad_sec"]))
        fdm["fcs/rudder-cmd-norm"] = max(-1.0, min(1.0, -k_r * fdm["velocities/r-rad_sec"]))
        fdm.run()
        if fdm["propulsion/starter_cmd"] and t >= 1.0 and all(
                fdm[f"propulsion/engine[{i}]/set-running"] for i in range(n_eng)):
            fdm["propulsion/starter_cmd"] = 0.0
        acc = (fdm["accelerations/udot-ft_sec2"] * FT_M, fdm["accelerations/wdot-ft_sec2"] * FT_M,
               fdm["accelerations/qdot-rad_sec2"])
        if not all(math.isfinite(v) for v in acc):
            raise TrimError(f"the state went non-finite at {t:.1f} s")
        if fdm["forces/fbz-gear-lbs"] != 0.0:   # on its wheels: a ground roll is no trim
            raise TrimError(
                f"the stabilising loop reached the ground after {t:.1f} s (from "
                f"{altitude_m:g} m, at {fdm['velocities/vt-fps'] * FT_M:.2f} m/s, throttle "
                f"{thr:.3f}): no steady flight at this condition with the engines as flown")
        worst = (t, V, gam, acc)
        # udot inside the tolerance itself: the polish cannot move the throttle (the engine
        # is held as flown there); wdot and qdot it polishes
        ok = abs(acc[0]) <= ACCEL_TOL_MPS2 and abs(acc[1]) <= tol_a and abs(acc[2]) <= tol_q and \
            abs(v_err) <= 0.01 and abs(gam - gamma_rad) <= math.radians(0.005)
        settled = settled + dt if ok else 0.0
        if settled >= MARCH_HOLD_S:
            break
    else:
        t, V, gam, acc = worst
        raise TrimError(
            f"the stabilising loop did not settle in {MARCH_MAX_S:g} s (at the end: airspeed "
            f"{V:.2f} m/s, gamma {math.degrees(gam):.2f} deg, udot {acc[0]:.3g}, wdot "
            f"{acc[1]:.3g} m/s^2, qdot {acc[2]:.3g} rad/s^2, throttle {thr:.3f})")
    fdm["propulsion/starter_cmd"] = 0.0
    x_m = (fdm["aero/alpha-rad"], fdm["ftcbed/elevator-cmd-in-rad"], fdm["fcs/throttle-cmd-norm"])
    march_s = fdm["simulation/sim-time-sec"] - t0
    scale = np.array([ACCEL_TOL_MPS2, ACCEL_TOL_MPS2, QDOT_TOL_RAD_S2])

    def resid(x):
        r = evaluate(fdm, airspeed_mps, altitude_m, gamma_rad, x[0], x[1], x_m[2], heading_rad,
                     settle_engine=False)
        return np.asarray(r) / scale

    lo = np.array([ALPHA_MIN_RAD, lo_de])
    hi = np.array([a_hi, hi_de])
    start = np.clip(np.array(x_m[:2]), lo + 1e-9, hi - 1e-9)
    sol = least_squares(lambda x: resid(x)[1:], start, bounds=(lo, hi), x_scale=[0.05, 0.05],
                        diff_step=1e-4, xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=60)
    x = (float(sol.x[0]), float(sol.x[1]), float(x_m[2]))
    r = evaluate(fdm, airspeed_mps, altitude_m, gamma_rad, *x, heading_rad, settle_engine=False)
    if not within_tolerances(r, MARCH_UDOT_TOL_MPS2):
        budget = (f"; the polish stopped unconverged at its budget of {sol.nfev} evaluations"
                  if sol.status == 0 else "")
        raise TrimError(
            f"settled after {march_s:.1f} s at alpha {math.degrees(x_m[0]):.2f} deg, elevator "
            f"{math.degrees(x_m[1]):.2f} deg, throttle {x_m[2]:.3f}; polished residuals "
            f"{residuals_text(r)} outside the tolerances ({tolerances_text(MARCH_UDOT_TOL_MPS2)})"
            f"{budget}")
    fdm["fcs/aileron-cmd-norm"] = fdm["fcs/rudder-cmd-norm"] = 0.0
    return TrimPoint(x[0], x[1], x[2], tuple(float(v) for v in r), "time-march")
