"""The paper's idealised longitudinal model (1)-(4) as a `Plant`.

State x = (gamma, theta, q, V, north, altitude) in rad, rad, rad/s, m/s, m, m:
gamma is the inertial flight-path angle, V the inertial speed in the vertical
plane. The angle of attack and airspeed are air-relative, computed from the wind
(`air_relative`), so a physical wind acts through alpha, V_air and the pitch-rate
gust exactly as on JSBSim. In calm air the equations are the paper's:

    gamma' = (L + T sin a)/(m V) - (g/V) cos gamma + dgamma
    alpha' = q - gamma' + dalpha        (theta' = q + dalpha, alpha = theta - gamma_air)
    q'     = M / Iyy + dq

with L = qbar S (CL0 + CLa a), M = qbar S c (Cm0 + Cma a + c (q - q_g)/(2 V_air) Cmq
+ Cmde de), T = Tmax dT, and the elevator fault (4) de = p1 de0 + b inside.
speed_model "constant" keeps V' = 0 (the paper); "dynamic" adds
m V' = T cos(a) - D - m g sin(gamma) with the drag polar of the airframe.
The paper's additive wind terms (56) come in through WindSample.paper_delta.
Airframe numbers: a native aircraft's declared aero/coef/* (ftcbed.fdm.jsbsim.airframe), any other aircraft's
identified at the scenario's trim point (ftcbed.fdm.jsbsim.identify.model_airframe), so the ideal model of a
c172x is the paper's model of that c172x.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ftcbed.fdm import jit as _jit
from ftcbed.fdm.jsbsim.aircraft import NO_ACTUATOR_CHANGE, Actuators, AircraftError, resolve_aircraft
from ftcbed.fdm.jsbsim.airframe import Airframe, atmosphere_density_kgm3
from ftcbed.fdm.jsbsim.identify import model_airframe
from ftcbed.fdm.jsbsim.trim import TrimError
from ftcbed.fdm.jit import kernel
from ftcbed.fdm import paper_model
from ftcbed.fdm.plant import (CALM, NOMINAL, Command, FaultState, InitialCondition, Observation,
                       PlantError, WindSample, new_observation)

G0_MPS2 = 9.80665
M_PER_DEG_LAT = 111_319.49
TRIM_ALPHA_MAX_RAD = math.radians(20.0)  # a trim beyond this is on the way to the stall


@dataclass(frozen=True, slots=True)
class IdealParams:
    """Parameters of the ideal model (airframe + modelling choices)."""

    af: Airframe
    rho_kgm3: float
    speed_model: Literal["constant", "dynamic"] = "constant"
    elevator_limits: bool = False  # the paper has none; True clips to the airframe's limits
    g_mps2: float = G0_MPS2


# -- the model, written once as kernels ---------------------------------------------------
# The functions decorated with ftcbed.fdm.jit.kernel are compiled with Numba (plain Python with
# FTCBED_JIT=0; the two give the same numbers bit for bit, tests/test_ideal_kernel.py).
# Compiled code takes no Python objects, so the numbers travel in flat float vectors whose
# slots are named below: PAR the constants of one flight (`constants`), FLT the fault in
# force (`fault_vector`), WND the wind held over a step, ST the plant's state, updated in
# place by one compiled call per plant step.

# PAR: airframe (SI, as in ftcbed.fdm.jsbsim.airframe.Airframe), model choices (flags 1.0/0.0) and plant
P_RHO, P_G, P_AREA, P_MASS, P_CHORD, P_IYY, P_CL0, P_CLA, P_CM0, P_CMA, P_CMQ, P_CMDE, \
    P_DYNAMIC, P_CDP, P_PI_E_AR, P_DE_MIN, P_DE_MAX, P_LIMITS, P_THRUST_MAX, P_DT, \
    P_COS_HDG, P_SIN_HDG, P_LAT0, P_LON0, P_M_PER_DEG_LON, P_HEADING = range(26)
# FLT: ftcbed.fdm.plant.FaultState's fields as floats (flags 1.0/0.0, hardover +1/-1/0)
F_STUCK, F_ZERO, F_HARDOVER, F_RUNAWAY, F_EFF, F_BIAS, F_LIMIT_SCALE, \
    F_THR_EFF, F_THR_BIAS, F_THR_STUCK = range(10)
# WND: wind along track (tailwind +) and up, m/s; pitch-rate gust rad/s; (56) terms
W_X, W_UP, W_QG, W_DGAMMA, W_DALPHA, W_DQ = range(6)
# ST: x = (gamma, theta, q, V, north, alt) rad, rad, rad/s, m/s, m, m; time s; the surface
# (rad) and thrust (N) of the last step; gamma_air (rad) after the last step and whether
# there is one; the wind's alpha rate over the last step (rad/s, for d_true)
S_GAMMA, S_THETA, S_Q, S_V, S_NORTH, S_ALT, S_T, S_DE, S_THRUST, S_GAM_A_PREV, \
    S_HAS_PREV, S_WIND_ALPHA_RATE = range(12)


def _vector(values):
    """A float vector for the kernels: a float64 array when they are compiled, a list of
    floats when they run as Python (faster to index there, and its items stay floats)."""
    if _jit.enabled():
        return np.array(values, dtype=np.float64)
    return [float(v) for v in values]


# the paper's f_i, g_i and d_i (ftcbed.fdm.paper_model: the formulas, written once), compiled
_terms = kernel(paper_model.terms)
_disturbances = kernel(paper_model.disturbances)


@kernel
def _hypot_cpython(x: float, y: float) -> float:
    """math.hypot(x, y) computed as CPython 3.11 computes it (Modules/mathmodule.c,
    vector_norm: power-of-two scaling, Veltkamp-Dekker split squares, compensated sum,
    a differentially corrected square root). Numba's math.hypot is the C library's,
    which differs from Python's in the last bit for ~0.5 % of arguments; the compiled
    model uses this one so that it equals the Python model bit for bit (held equal to
    math.hypot by tests/test_ideal_kernel.py; CPython 3.12 changed its algorithm)."""
    ax, ay = abs(x), abs(y)
    mx = 0.0
    if ax > mx:
        mx = ax
    if ay > mx:
        mx = ay
    if math.isinf(mx):
        return mx
    if math.isnan(ax) or math.isnan(ay):
        return math.nan
    if mx == 0.0:
        return mx
    max_e = math.frexp(mx)[1]
    csum, frac1, frac2, frac3 = 1.0, 0.0, 0.0, 0.0
    if max_e < -1023:          # subnormal: divide by the largest instead of scaling
        for v in (ax, ay):
            v = v / mx
            v = v * v
            old = csum
            csum += v
            frac1 += (old - csum) + v
        return mx * math.sqrt(csum - 1.0 + frac1)
    scale = math.ldexp(1.0, -max_e)
    for v in (ax, ay):
        v = v * scale
        t = v * 134217729.0    # Veltkamp constant 2**27 + 1
        hi = t - (t - v)
        lo = v - hi
        sq = hi * hi
        old = csum
        csum += sq
        frac1 += (old - csum) + sq
        sq = 2.0 * hi * lo
        old = csum
        csum += sq
        frac2 += (old - csum) + sq
        frac3 += lo * lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2 + frac3))
    t = h * 134217729.0
    hi = t - (t - h)
    lo = h - hi
    sq = -hi * hi
    old = csum
    csum += sq
    frac1 += (old - csum) + sq
    sq = -2.0 * hi * lo
    old = csum
    csum += sq
    frac2 += (old - csum) + sq
    sq = -lo * lo
    old = csum
    csum += sq
    frac3 += (old - csum) + sq
    sq = csum - 1.0 + (frac1 + frac2 + frac3)
    return (h + sq / (2.0 * h)) / scale


# the hypotenuse the kernels use: Python's own when they run as Python
_hypot = kernel(_hypot_cpython, python=math.hypot)


@kernel
def _clip(x: float, lo: float, hi: float) -> float:
    """min(max(x, lo), hi): x clipped to [lo, hi]. Numba's min/max keep Python's
    semantics (max keeps x unless lo > x, min keeps it unless hi < it: the same signed
    zero and NaN as the builtins; tests/test_ideal_kernel.py)."""
    return min(max(x, lo), hi)


@kernel
def air_velocity(gamma: float, v: float, wind_x_mps: float, wind_up_mps: float
                 ) -> tuple[float, float]:
    """The air-relative velocity (along track, up) in m/s from inertial (gamma, V) and
    wind along track (x, tailwind +) and vertical (up +)."""
    return v * math.cos(gamma) - wind_x_mps, v * math.sin(gamma) - wind_up_mps


@kernel
def air_relative(gamma: float, v: float, wind_x_mps: float, wind_up_mps: float
                 ) -> tuple[float, float]:
    """Air-relative (V_air m/s, gamma_air rad) from inertial (gamma, V) and wind
    along track (x, tailwind +) and vertical (up +)."""
    vx, vz = air_velocity(gamma, v, wind_x_mps, wind_up_mps)
    return _hypot(vx, vz), math.atan2(vz, vx)


@kernel
def air_path_angle(gamma: float, v: float, wind_x_mps: float, wind_up_mps: float) -> float:
    """gamma_air (rad) of `air_relative`, without its V_air (a hypotenuse saved)."""
    vx, vz = air_velocity(gamma, v, wind_x_mps, wind_up_mps)
    return math.atan2(vz, vx)


@kernel
def _surface(de0, flt, de_prev, de_min, de_max, limits, dt_s):
    """The fault model (4) on the elevator (see `surface`); flt a FLT vector, limits
    1.0 when the travel limits always clip."""
    if flt[F_STUCK] != 0.0:
        de = de_prev
    elif flt[F_ZERO] != 0.0:
        de = 0.0
    elif flt[F_HARDOVER] != 0.0:
        de = de_max if flt[F_HARDOVER] > 0.0 else de_min
    elif flt[F_RUNAWAY] != 0.0:
        de = de_prev + flt[F_RUNAWAY] * dt_s
    else:
        de = flt[F_EFF] * de0 + flt[F_BIAS]
    s = flt[F_LIMIT_SCALE]
    if s != 1.0:
        de = _clip(de, de_min * s, de_max * s)
    elif limits != 0.0 or flt[F_HARDOVER] != 0.0 or flt[F_RUNAWAY] != 0.0:
        de = _clip(de, de_min, de_max)
    return de


@kernel
def _thrust(throttle_cmd, flt, thrust_max_n, thrust_prev_n, has_prev):
    """Thrust (N) under the throttle fault (see `thrust_n`); has_prev: thrust_prev_n is
    the previous step's thrust (else a stuck throttle acts as a healthy one)."""
    if flt[F_THR_STUCK] != 0.0 and has_prev:
        return thrust_prev_n
    thr = flt[F_THR_EFF] * throttle_cmd + flt[F_THR_BIAS]
    thr = _clip(thr, 0.0, 1.0)
    return thrust_max_n * thr


@kernel
def _rhs(gamma, theta, q, v, u, par):
    """The model's right-hand side: xdot (6-tuple, see `dynamics`) at (gamma, theta, q, V)
    under u (8-tuple, see `dynamics`) with the constants par (PAR vector)."""
    va, gam_a = air_relative(gamma, v, u[2], u[3])
    return _rhs_air(gamma, theta, q, v, va, gam_a, u, par)


@kernel
def _rhs_air(gamma, theta, q, v, va, gam_a, u, par):
    """`_rhs` given the air-relative (va m/s, gam_a rad) = air_relative(gamma, v, u[2],
    u[3]) (for a caller that has them). The one formula of the model."""
    de, thrust, qg, dgam, dalp, dq = u[0], u[1], u[4], u[5], u[6], u[7]
    cg, sg = math.cos(gamma), math.sin(gamma)
    alpha = theta - gam_a
    qbar_s = 0.5 * par[P_RHO] * va * va * par[P_AREA]
    cl = par[P_CL0] + par[P_CLA] * alpha
    lift = qbar_s * cl
    # lift is normal to the air-relative velocity; project on the inertial normal
    dg = gam_a - gamma
    normal = lift * math.cos(dg) + thrust * math.sin(theta - gamma)
    m = par[P_MASS]
    if par[P_DYNAMIC] != 0.0:
        drag = qbar_s * (par[P_CDP] + cl * cl / par[P_PI_E_AR])
        normal -= drag * math.sin(dg)
        tang = -drag * math.cos(dg) - lift * math.sin(dg) + thrust * math.cos(theta - gamma)
        v_dot = tang / m - par[P_G] * sg
    else:
        v_dot = 0.0  # the paper: no drag, V a parameter
    gamma_dot = normal / (m * v) - par[P_G] / v * cg + dgam
    c = par[P_CHORD]
    cm = (par[P_CM0] + par[P_CMA] * alpha + c * (q - qg) / (2.0 * va) * par[P_CMQ]
          + par[P_CMDE] * de)
    q_dot = qbar_s * c * cm / par[P_IYY] + dq
    return (gamma_dot, q + dalp, q_dot, v_dot, v * cg, v * sg)


@kernel
def _rk4(x, u, par, h):
    """One classical RK4 step of x' = _rhs(x, u) (u held) of step h (s). Written out for
    the 6 states; the same arithmetic as the textbook tuple form (north and altitude do
    not feed back into the right-hand side)."""
    g0, t0, q0, v0, n0, a0 = x
    hh = 0.5 * h
    k1 = _rhs(g0, t0, q0, v0, u, par)
    k2 = _rhs(g0 + hh * k1[0], t0 + hh * k1[1], q0 + hh * k1[2], v0 + hh * k1[3], u, par)
    k3 = _rhs(g0 + hh * k2[0], t0 + hh * k2[1], q0 + hh * k2[2], v0 + hh * k2[3], u, par)
    k4 = _rhs(g0 + h * k3[0], t0 + h * k3[1], q0 + h * k3[2], v0 + h * k3[3], u, par)
    h6 = h / 6.0
    return (g0 + h6 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            t0 + h6 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
            q0 + h6 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
            v0 + h6 * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]),
            n0 + h6 * (k1[4] + 2.0 * k2[4] + 2.0 * k3[4] + k4[4]),
            a0 + h6 * (k1[5] + 2.0 * k2[5] + 2.0 * k3[5] + k4[5]))


@kernel
def _advance(st, par, flt, wnd, elevator_cmd_rad, throttle_cmd):
    """One plant step of par[P_DT] s in place on st (ST vector): the surface and thrust
    under the fault flt, then RK4 with them and the wind wnd held over the step."""
    dt = par[P_DT]
    de = _surface(elevator_cmd_rad, flt, st[S_DE], par[P_DE_MIN], par[P_DE_MAX],
                  par[P_LIMITS], dt)
    thrust = _thrust(throttle_cmd, flt, par[P_THRUST_MAX], st[S_THRUST], True)
    wx, wz = wnd[W_X], wnd[W_UP]
    u = (de, thrust, wx, wz, wnd[W_QG], wnd[W_DGAMMA], wnd[W_DALPHA], wnd[W_DQ])
    # wind is held over the step, so gamma_air jumps at its start: that jump is
    # the wind's contribution to alpha' over the step (spread over dt, for d_true)
    gam_a_before = air_path_angle(st[S_GAMMA], st[S_V], wx, wz)
    prev = st[S_GAM_A_PREV] if st[S_HAS_PREV] != 0.0 else gam_a_before
    st[S_WIND_ALPHA_RATE] = -(gam_a_before - prev) / dt
    x = _rk4((st[S_GAMMA], st[S_THETA], st[S_Q], st[S_V], st[S_NORTH], st[S_ALT]),
             u, par, dt)
    st[S_GAMMA], st[S_THETA], st[S_Q], st[S_V], st[S_NORTH], st[S_ALT] = x
    st[S_T] += dt
    st[S_GAM_A_PREV] = air_path_angle(x[0], x[3], wx, wz)
    st[S_HAS_PREV] = 1.0
    st[S_DE] = de
    st[S_THRUST] = thrust


@kernel
def _observe(st, par, wnd, elevator_cmd_rad):
    """The Observation of st (after a step under wnd) as (fields, thrust N): fields its
    first 23 fields in the dataclass's order (t_s ... longitude_deg; see `_observation`),
    with the true lumped disturbances d_i = x_i' - f_i - g_i x_{i+1} (ftcbed.fdm.paper_model: the
    paper's f, g at the air-relative V and alpha, the true thrust and the COMMAND u0 =
    elevator_cmd_rad, x_i' the exact derivatives)."""
    gamma, theta, q, v = st[S_GAMMA], st[S_THETA], st[S_Q], st[S_V]
    de, thrust = st[S_DE], st[S_THRUST]
    wx, wz = wnd[W_X], wnd[W_UP]
    u = (de, thrust, wx, wz, wnd[W_QG], wnd[W_DGAMMA], wnd[W_DALPHA], wnd[W_DQ])
    va, gam_a = air_relative(gamma, v, wx, wz)
    alpha = theta - gam_a
    xd = _rhs_air(gamma, theta, q, v, va, gam_a, u, par)
    gamma_dot, theta_dot, q_dot = xd[0], xd[1], xd[2]
    cg, sg = math.cos(gamma), math.sin(gamma)
    # inertial acceleration in the vertical plane (horizontal, up)
    ax_i = xd[3] * cg - v * sg * gamma_dot
    az_i_up = xd[3] * sg + v * cg * gamma_dot
    # gamma_air' at fixed wind (state part); alpha' = theta' - gamma_air'
    vx, vz = air_velocity(gamma, v, wx, wz)
    gam_a_dot = (vx * az_i_up - vz * ax_i) / (va * va)
    alpha_dot = theta_dot - gam_a_dot + st[S_WIND_ALPHA_RATE]
    horiz = st[S_NORTH]  # along-track distance
    n_m, e_m = horiz * par[P_COS_HDG], horiz * par[P_SIN_HDG]
    lat = par[P_LAT0] + n_m / M_PER_DEG_LAT
    lon = par[P_LON0] + e_m / par[P_M_PER_DEG_LON]
    # specific force in body axes (x fwd, z down): a_inertial - g
    fx_up, fz_up = ax_i, az_i_up + par[P_G]  # specific force, (horizontal, up)
    ct, s_t = math.cos(theta), math.sin(theta)
    fxb = fx_up * ct + fz_up * s_t
    fzb = fx_up * s_t - fz_up * ct
    f1, g1, f3, g3 = _terms(gamma, alpha, q, va, par[P_RHO], thrust, par[P_AREA],
                            par[P_MASS], par[P_CL0], par[P_CLA], par[P_CHORD], par[P_CMA],
                            par[P_CM0], par[P_CMQ], par[P_CMDE], par[P_IYY], par[P_G])
    d_true = _disturbances(gamma_dot, alpha_dot, q_dot, alpha, q, elevator_cmd_rad,
                           f1, g1, f3, g3)
    return ((st[S_T], gamma, alpha, q, theta, va, st[S_ALT], n_m, par[P_RHO], de,
             thrust / par[P_THRUST_MAX], d_true, e_m, v * cg, v * sg, 0.0, par[P_HEADING],
             0.0, 0.0, 0.0, (fxb, 0.0, fzb), lat, lon), thrust)


@kernel
def _step(st, par, flt, wnd, elevator_cmd_rad, throttle_cmd):
    """`_advance`, then `_observe` of the new state (one compiled call per observed step)."""
    _advance(st, par, flt, wnd, elevator_cmd_rad, throttle_cmd)
    return _observe(st, par, wnd, elevator_cmd_rad)


@kernel
def _advance_steps(st, par, flt, wnd, elevator_cmd_rad, throttle_cmd, n):
    """`_advance` n times with the same command and wind (one compiled call for the
    runner's sub-steps of a control period in which nothing else changes)."""
    for _ in range(n):
        _advance(st, par, flt, wnd, elevator_cmd_rad, throttle_cmd)


# the argument types of `_step` and `_advance` as the plant passes them (ST, PAR, FLT, WND as
# C-contiguous float64 vectors, `_vector`; the two commands as floats): the signature of
# their direct entry points (ftcbed.fdm.jit.entry_point), called once per plant step
_STEP_SIGNATURE = "(" + "float64[::1], " * 4 + "float64, float64)"


def constants(p: IdealParams, dt_s: float = 0.0,
              initial_condition: InitialCondition | None = None):
    """The PAR vector of p (and of the plant's step dt_s and initial heading/position)."""
    af = p.af
    ic = initial_condition if initial_condition is not None else InitialCondition()
    pi_e_ar = math.pi * af.oswald * (af.span_m * af.span_m / af.wing_area_m2)
    limits = 1.0 if p.elevator_limits else 0.0
    return _vector((
        p.rho_kgm3, p.g_mps2, af.wing_area_m2, af.mass_kg, af.chord_m, af.iyy_kgm2,
        af.CL0, af.CLalpha, af.Cm0, af.Cmalpha, af.Cmq, af.Cmde,
        1.0 if p.speed_model == "dynamic" else 0.0, af.CDp, pi_e_ar,
        af.elevator_min_rad, af.elevator_max_rad, limits, af.thrust_max_n, dt_s,
        math.cos(ic.heading_rad), math.sin(ic.heading_rad), ic.latitude_deg,
        ic.longitude_deg, M_PER_DEG_LAT * math.cos(math.radians(ic.latitude_deg)),
        ic.heading_rad))


def fault_vector(fault: FaultState):
    """The FLT vector of a fault state (the fields the ideal plant applies)."""
    return _vector((
        1.0 if fault.elevator_stuck else 0.0, 1.0 if fault.elevator_zero else 0.0,
        float(fault.elevator_hardover), fault.elevator_runaway_rate_rad_s,
        fault.elevator_effectiveness, fault.elevator_bias_rad, fault.elevator_limit_scale,
        fault.throttle_effectiveness, fault.throttle_bias,
        1.0 if fault.throttle_stuck else 0.0))


def surface(de0: float, fault: FaultState, de_prev: float, p: IdealParams,
            dt_s: float = 0.0) -> float:
    """Elevator surface (rad) from the command under the fault model (4). A runaway
    moves the previous surface by rate x dt_s; reduced position limits clip always."""
    af = p.af
    return _surface(float(de0), fault_vector(fault), float(de_prev), af.elevator_min_rad,
                    af.elevator_max_rad, 1.0 if p.elevator_limits else 0.0, float(dt_s))


def thrust_n(throttle_cmd: float, fault: FaultState, p: IdealParams,
             thrust_prev_n: float | None = None) -> float:
    """Thrust (N) along the body x axis from the throttle command under its fault
    (throttle stuck: the thrust of the previous step, thrust_prev_n)."""
    has_prev = thrust_prev_n is not None
    return _thrust(float(throttle_cmd), fault_vector(fault), p.af.thrust_max_n,
                   float(thrust_prev_n) if has_prev else 0.0, has_prev)


def derivative(p: IdealParams):
    """The model's right-hand side with p's numbers bound: f(gamma, theta, q, V, u) ->
    xdot (6-tuple, see `dynamics`): the kernel `_rhs` with the PAR vector of p."""
    par = constants(p)

    def f(gamma: float, theta: float, q: float, v: float, u: tuple) -> tuple:
        return _rhs(float(gamma), float(theta), float(q), float(v),
                    tuple([float(e) for e in u]), par)

    return f


_last_derivative: list = [None, None]  # (params, its derivative): one-entry cache


def _derivative_of(p: IdealParams):
    if _last_derivative[0] is not p:
        _last_derivative[:] = [p, derivative(p)]
    return _last_derivative[1]


def dynamics(t: float, x: tuple, u: tuple, p: IdealParams) -> tuple:
    """Pure dynamics f(t, x, u, params) -> xdot.

    x = (gamma, theta, q, V, north, alt); u = (de_surface_rad, thrust_n, wind_x_mps,
    wind_up_mps, q_gust_rad_s, dgamma, dalpha, dq). Returns xdot (6-tuple).
    """
    return _derivative_of(p)(x[0], x[1], x[2], x[3], u)


def trim(af: Airframe, rho_kgm3: float, airspeed_mps: float, gamma_rad: float,
         g_mps2: float = G0_MPS2) -> tuple[float, float, float]:
    """Analytic trim of the ideal model (calm air, q = 0, V' = 0 with the drag polar).

    The thrust balances the airframe's drag polar even with speed_model "constant",
    whose dynamics have no drag: that trim thrust is what enters g1 and T sin(alpha),
    and it is the thrust JSBSim trims to (so both plants start alike).

    Returns (alpha_rad, elevator_rad, thrust_n). Solves L + T sin a = m g cos(gamma),
    T cos a = D + m g sin(gamma) by Newton in alpha; then Cm = 0 gives the elevator.
    """
    qs = 0.5 * rho_kgm3 * airspeed_mps ** 2 * af.wing_area_m2
    ar = af.span_m ** 2 / af.wing_area_m2
    w = af.mass_kg * g_mps2

    def thrust_of(a):
        cl = af.CL0 + af.CLalpha * a
        drag = qs * (af.CDp + cl * cl / (math.pi * af.oswald * ar))
        return (drag + w * math.sin(gamma_rad)) / math.cos(a)

    def resid(a):
        return qs * (af.CL0 + af.CLalpha * a) + thrust_of(a) * math.sin(a) - w * math.cos(gamma_rad)

    a = 0.05
    for _ in range(50):
        r = resid(a)
        h = 1e-7
        da = r / ((resid(a + h) - r) / h)
        a -= da
        if abs(da) < 1e-14:
            break
    else:
        raise PlantError(f"ideal trim did not converge at V = {airspeed_mps} m/s")
    de = -(af.Cm0 + af.Cmalpha * a) / af.Cmde
    return a, de, thrust_of(a)


class IdealPlant:
    """The paper's model behind the Plant protocol, integrated with classical RK4
    (inputs held over the step) at dt_s: one compiled call (`_advance`, `_step`) per
    plant step on the state vector."""

    name = "ideal"

    @property
    def capabilities(self) -> frozenset:
        """paper56_terms: adds WindSample.paper_delta to its derivatives; elevator_limits:
        clips the surface to its travel (elevator_limits True, or None for an identified
        aircraft). No actuator
        dynamics, no native turbulence, no ground contact model."""
        return frozenset({"paper56_terms"} | ({"elevator_limits"} if self._elevator_limits else set()))

    def __init__(self, aircraft: str = "aerosonde", sim_rate_hz: float = 1000.0,
                 speed_model: Literal["constant", "dynamic"] = "constant",
                 elevator_limits: bool | None = None,
                 actuators: Actuators = NO_ACTUATOR_CHANGE):
        if speed_model not in ("constant", "dynamic"):
            raise PlantError(f"speed_model: unknown {speed_model!r} (constant, dynamic)")
        if not sim_rate_hz > 0:
            raise PlantError("sim_rate_hz: must be > 0")
        self.aircraft = aircraft
        self.actuators = actuators
        try:
            ac = resolve_aircraft(aircraft)
            # a native airframe's numbers do not depend on the trim point; others are
            # identified in reset(), at the initial condition
            self.af: Airframe | None = model_airframe(aircraft, 25.0, 1000.0,
                                                      actuators=actuators) if ac.native else None
        except (AircraftError, RuntimeError) as exc:
            raise PlantError(str(exc)) from None
        self.dt_s = 1.0 / sim_rate_hz
        self._speed_model = speed_model
        # the same aircraft on both plants: an identified aircraft's surface stops at its
        # JSBSim travel; the native Aerosonde's paper model has no limits (unless asked)
        self._elevator_limits = (not ac.native) if elevator_limits is None else elevator_limits
        self.params: IdealParams | None = None
        self._st = None     # ST vector, None before reset
        self._wind = None   # the WindSample whose numbers WND holds (None: none yet)
        self._bind_kernels()
        self.apply_faults(NOMINAL)

    def _bind_kernels(self) -> None:
        """The per-step kernels called directly (ftcbed.fdm.jit.entry_point: no dispatch on each
        call; Python kernels with FTCBED_JIT=0: the functions themselves)."""
        self._step_k = _jit.entry_point(_step, _STEP_SIGNATURE)
        self._advance_k = _jit.entry_point(_advance, _STEP_SIGNATURE)
        self._advance_n_k = _jit.entry_point(_advance_steps, _STEP_SIGNATURE[:-1] + ", int64)")

    def __getstate__(self) -> dict:
        """Pickled without the compiled entry points (found again by __setstate__)."""
        state = dict(self.__dict__)
        del state["_step_k"], state["_advance_k"], state["_advance_n_k"]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind_kernels()

    # -- protocol -----------------------------------------------------------------
    def reset(self, initial_condition: InitialCondition, seed: int) -> Observation:
        ic = initial_condition
        if self.af is None or not resolve_aircraft(self.aircraft).native:
            try:
                self.af = model_airframe(self.aircraft, ic.airspeed_mps, ic.altitude_m,
                                         ic.gamma_rad, self.actuators, ic.latitude_deg,
                                         ic.longitude_deg)
            except (AircraftError, TrimError) as exc:
                raise PlantError(f"cannot identify the {self.aircraft} at {ic.airspeed_mps:g} "
                                 f"m/s, {ic.altitude_m:g} m: {exc}") from None
        rho = atmosphere_density_kgm3(ic.altitude_m)
        self.params = IdealParams(self.af, rho, self._speed_model, self._elevator_limits)
        a_t, de_t, t_t = trim(self.af, rho, ic.airspeed_mps, ic.gamma_rad)
        self._trim = Command(de_t, t_t / self.af.thrust_max_n)
        where = (f"at {ic.airspeed_mps:g} m/s, {ic.altitude_m:g} m, gamma "
                 f"{math.degrees(ic.gamma_rad):g} deg (initial.airspeed_mps / altitude_m / gamma_deg)")
        if not 0.0 <= self._trim.throttle_cmd <= 1.0:
            raise PlantError(f"the ideal model cannot trim the {self.af.name} {where}: it needs "
                             f"throttle {self._trim.throttle_cmd:.3f}, outside [0, 1]")
        if not self.af.elevator_min_rad <= de_t <= self.af.elevator_max_rad or \
                a_t > TRIM_ALPHA_MAX_RAD:
            raise PlantError(f"the ideal model cannot trim the {self.af.name} {where}: it needs "
                             f"alpha {math.degrees(a_t):.1f} deg and elevator "
                             f"{math.degrees(de_t):.1f} deg (limits "
                             f"{math.degrees(self.af.elevator_min_rad):g}..."
                             f"{math.degrees(self.af.elevator_max_rad):g} deg, alpha up to "
                             f"{math.degrees(TRIM_ALPHA_MAX_RAD):g} deg)")
        if ic.trim:
            x = (ic.gamma_rad, ic.gamma_rad + a_t, 0.0, ic.airspeed_mps, 0.0, ic.altitude_m)
        else:
            x = (0.0, 0.0, 0.0, ic.airspeed_mps, 0.0, ic.altitude_m)
        self._ic = ic
        self._par = constants(self.params, self.dt_s, ic)
        self._st = _initial_state(x, de_t, t_t)
        self.apply_faults(NOMINAL)
        self._ch, self._sh = math.cos(ic.heading_rad), math.sin(ic.heading_rad)
        self._wind = None    # the WindSample whose numbers WND holds (None: none yet)
        self._wnd = _vector((0.0,) * 6)
        return self._observation(_observe(self._st, self._par, self._wnd,
                                          self._trim.elevator_cmd_rad))

    def apply_faults(self, fault: FaultState) -> None:
        self._fault = fault
        self._flt = fault_vector(fault)

    def trim_command(self) -> Command:
        return self._trim

    def step(self, command: Command, wind: WindSample) -> Observation:
        if wind is not self._wind:
            self._hold(wind)
        return self._observation(self._step_k(self._st, self._par, self._flt, self._wnd,
                                              command.elevator_cmd_rad, command.throttle_cmd))

    def advance(self, command: Command, wind: WindSample) -> None:
        """Exactly `step` without building the Observation (the runner's sub-steps)."""
        if wind is not self._wind:
            self._hold(wind)
        self._advance_k(self._st, self._par, self._flt, self._wnd, command.elevator_cmd_rad,
                        command.throttle_cmd)

    def advance_steps(self, command: Command, wind: WindSample, n: int) -> None:
        """Exactly n x `advance(command, wind)`, in one compiled call."""
        if wind is not self._wind:
            self._hold(wind)
        self._advance_n_k(self._st, self._par, self._flt, self._wnd, command.elevator_cmd_rad,
                          command.throttle_cmd, n)

    # -- the state, read (and written) as before the kernels ------------------------
    @property
    def x(self) -> tuple:
        """(gamma, theta, q, V, north, alt) in rad, rad, rad/s, m/s, m, m."""
        return tuple(float(v) for v in self._st[:6])

    @x.setter
    def x(self, value) -> None:
        gamma, theta, q, v, north, alt = value
        for i, e in enumerate((gamma, theta, q, v, north, alt)):
            self._st[i] = float(e)

    @property
    def t_s(self) -> float:
        """Time of the state (s)."""
        return float(self._st[S_T])

    @property
    def _de(self) -> float:
        """The surface (rad) of the last step (the trim elevator after reset)."""
        return float(self._st[S_DE])

    @property
    def _thrust(self) -> float:
        """The thrust (N) of the last step (the trim thrust after reset)."""
        return float(self._st[S_THRUST])

    # -- internals ----------------------------------------------------------------
    def _hold(self, wind: WindSample) -> None:
        """Write `wind` into the WND vector (held until another WindSample object comes)."""
        if self._st is None:
            raise PlantError("step() before reset()")
        w = wind.wind_ned_mps
        pd = wind.paper_delta
        wnd = self._wnd
        wnd[W_X] = w[0] * self._ch + w[1] * self._sh
        wnd[W_UP] = -w[2]
        wnd[W_QG] = wind.gust_pqr_rad_s[1]
        wnd[W_DGAMMA], wnd[W_DALPHA], wnd[W_DQ] = pd
        self._wind = wind

    def _observation(self, o: tuple) -> Observation:
        """The Observation of `_observe`'s (fields, thrust): with the wind's NED vector,
        on_ground False, no extra (ftcbed.fdm.plant.new_observation: every field, in order)."""
        fields, thrust = o
        wind = self._wind if self._wind is not None else CALM
        return new_observation(*fields, tuple(wind.wind_ned_mps), thrust, False, {})


def _initial_state(x: tuple, de_rad: float, thrust_n: float):
    """The ST vector at t = 0: state x, the surface and thrust in force (trim), no
    gamma_air yet, no wind alpha rate."""
    return _vector(tuple(x) + (0.0, de_rad, thrust_n, 0.0, 0.0, 0.0))
