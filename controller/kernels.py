"""Every equation of the observer-based backstepping laws (proposed and fractional), each
written once with its number in the paper, and the control tick that chains them.

Two layers, both kernels (`ftcbed.fdm.jit.kernel`: compiled with Numba, or the same source
as Python with FTCBED_JIT=0):
- the equations as scalar functions of floats (`observer_output` (15), `bound_rate` (16),
  `observer_heun` (14)+(16), `filter_h` (37)/(44), `proposed_alpha` (30), `proposed_q` (36),
  `proposed_elevator` (43), ...): what a Python caller (validation/continuous_reference.py,
  the tests) calls;
- the steps of each part on its named state and parameters (records of
  ftcbed.controller.record: `st.observer.s[i]`, `p.filter2.k1`, `law.k11`), and the tick
  `proposed_tick` / `fractional_tick` of (state, params, law gains, measurements). A batched
  loop calls a tick on `states[i], params[i], laws[i]`; `*_tick_one` is the tick of item 0 of
  record arrays, the controller's one call per tick.

The documentation of each part is in the module of its gains and records (observer.py,
sign_observer.py, fixed_time_filter.py, prefilter.py, airspeed_hold.py, actuator_model.py,
proposed.py, fractional.py, backstepping.py), which import this one (it imports no part
module: the codes it branches on are in controller/variants.py).

Units: rad, rad/s, m/s, s. Bit-identity with the Python backend (tests/test_jit.py): only
+, -, *, /, abs, sqrt, tanh, exp, cos, copysign and float powers are used; never an int
power (`z ** 3` is expanded into products by Numba, pow() in Python: write `z ** 3.0`), and
squares are written as products (`w * w`: LLVM turns `w ** 2.0` into `w * w`, which
differs from pow(w, 2.0) in about 1 of 1300 draws).
"""
from __future__ import annotations

import math

from ftcbed.controller.variants import (FILTER_FORWARD_EULER, FILTER_IMPLICIT_EULER,
                                        INPUT_ACTUATOR_MODEL, INPUT_COMMAND,
                                        INPUT_SURFACE_SENSOR, OBS_ADAPTIVE)
from ftcbed.fdm import paper_model
from ftcbed.fdm.jit import kernel

# f1, g1, f3, g3 of the paper's model (6): the formula is ftcbed.fdm.paper_model.terms (the
# plants use it as Python), compiled here for the tick.
terms = kernel(paper_model.terms)


# ----------------------------------------------------------------- smooth sign

@kernel
def sat(z, k, eps):
    """The smooth sign of the laws and filters, sat(z; k, eps) = z / sqrt(z^2 + (eps/k)^2):
    dimensionless, in (-1, 1); k sat(z; k, eps) -> k sign(z) for |z| >> eps/k, slope
    k^2/eps at z = 0. No fractional power anywhere (the paper's point)."""
    w = eps / k
    return z / math.sqrt(z * z + w * w)


@kernel
def dsat_dz(z, k, eps):
    """d sat / dz = w^2 / (z^2 + w^2)^(3/2), w = eps/k."""
    w = eps / k
    w2 = w * w
    r = z * z + w2
    return w2 / (r * math.sqrt(r))


# ------------------------------------------------- adaptive-bound observer (observer.py)

@kernel
def observer_output(pi, p_hat, l1, l2, l3, eps, delta):
    """(15): D_i(pi, p_hat), the disturbance estimate d_hat_i (units of x_i')."""
    return (l1 * pi + l2 * sat(pi, l2, eps) + l3 * pi * pi * pi
            + p_hat * math.tanh(p_hat * pi / delta))


@kernel
def bound_rate(pi, p_hat, a, b):
    """(16): p_hat' = |pi| - a p_hat - b p_hat^3 (a = sigma1/n, b = sigma2/n^2)."""
    return abs(pi) - a * p_hat - b * p_hat * p_hat * p_hat


@kernel
def observer_heun(s0, p0, x_prev, drift_prev, x, drift_now, dt_s, l1, l2, l3, eps, delta, a, b):
    """(14) and (16) over one tick: one Heun step of one channel (s' = D + F, p_hat' of
    (16)) from (s0, p0) at the last tick (state x_prev, drift drift_prev) to the new
    measurement x (drift drift_now). Returns (s, p_hat, d_hat)."""
    pi0 = x_prev - s0
    k1s = observer_output(pi0, p0, l1, l2, l3, eps, delta) + drift_prev
    k1p = bound_rate(pi0, p0, a, b)
    s1 = s0 + dt_s * k1s
    p1 = p0 + dt_s * k1p
    pi1 = x - s1
    k2s = observer_output(pi1, p1, l1, l2, l3, eps, delta) + drift_now
    k2p = bound_rate(pi1, p1, a, b)
    s = s0 + 0.5 * dt_s * (k1s + k2s)
    p = p0 + 0.5 * dt_s * (k1p + k2p)
    return s, p, observer_output(x - s, p, l1, l2, l3, eps, delta)


# ------------------------------------------------- sign observer (sign_observer.py)

@kernel
def sign_implicit_step(a, l, k, phi, dt_s):
    """Solve (1 + l dt) pi + k dt sigma(pi) = a. Returns (pi, sigma), sigma in [-1, 1]."""
    c = 1.0 + l * dt_s
    w = k * dt_s
    if abs(a) <= c * phi + w:
        if phi == 0.0:
            return 0.0, a / w
        pi = a / (c + w / phi)
        return pi, pi / phi
    sg = 1.0 if a > 0.0 else -1.0
    return (a - w * sg) / c, sg


@kernel
def sign_observer_step(s0, drift_prev, x, drift_now, dt_s, k, l, phi):
    """One tick of one channel of the sign observer. Returns (s, sigma, d_hat)."""
    a = x - s0 - 0.5 * dt_s * (drift_prev + drift_now)
    pi, sig = sign_implicit_step(a, l, k, phi, dt_s)
    return x - pi, sig, (a - pi) / dt_s


# ------------------------------------------------- filters (fixed_time_filter.py, fractional.py)

@kernel
def filter_h(y, k1, k2, k3, eps):
    """(37)/(44): xc' = -h(y), h(y) = k1 sat(y; k1, eps) + k2 y^3 + k3 y (xc units per s)."""
    w = eps / k1
    return k1 * y / math.sqrt(y * y + w * w) + k2 * y * y * y + k3 * y


@kernel
def filter_dh(y, k1, k2, k3, eps):
    """h'(y), 1/s."""
    return k1 * dsat_dz(y, k1, eps) + 3.0 * k2 * y * y + k3


@kernel
def filter_slope_at_zero(k1, k3, eps):
    """h'(0) = k1^2/eps + k3, 1/s."""
    return k1 * k1 / eps + k3


@kernel
def implicit_euler_error(a, dt_s, k1, k2, k3, eps):
    """Solve y + dt h(y) = a for y (docstring of controller.fixed_time_filter)."""
    if a == 0.0:
        return 0.0
    s = 1.0 if a > 0.0 else -1.0
    aa = abs(a)
    lo, hi = 0.0, aa
    y = aa / (1.0 + dt_s * filter_slope_at_zero(k1, k3, eps))
    y_sat = (aa - dt_s * k1) / (1.0 + dt_s * k3)
    if y_sat > y:
        y = y_sat
    for _ in range(100):
        r = y + dt_s * filter_h(y, k1, k2, k3, eps) - aa
        if r == 0.0:
            break
        if r > 0.0:
            hi = y
        else:
            lo = y
        y_new = y - r / (1.0 + dt_s * filter_dh(y, k1, k2, k3, eps))
        if not (lo < y_new < hi):
            y_new = 0.5 * (lo + hi)
        if abs(y_new - y) <= 4.4e-16 * y or hi - lo <= 4.4e-16 * hi:
            y = y_new
            break
        y = y_new
    return s * y


@kernel
def filter_step(method, xc_prev, xd, dt_s, k1, k2, k3, eps):
    """(37)/(44) (method FILTER_IMPLICIT_EULER or FILTER_FORWARD_EULER) or the first-order
    filter tau xc' = xd - xc (FILTER_FIRST_ORDER, k1 = tau in s) over one tick from xc_prev
    with the new input xd held. Returns (xc_k, xc'_k, y_k, the state the next step starts
    from)."""
    if method == FILTER_IMPLICIT_EULER:
        y = implicit_euler_error(xc_prev - xd, dt_s, k1, k2, k3, eps)
        xc = xd + y
        return xc, -filter_h(y, k1, k2, k3, eps), y, xc
    if method == FILTER_FORWARD_EULER:
        y = xc_prev - xd
        xc_dot = -filter_h(y, k1, k2, k3, eps)
        return xc_prev, xc_dot, y, xc_prev + dt_s * xc_dot
    r = dt_s / k1
    xc = (xc_prev + r * xd) / (1.0 + r)
    y = xc - xd
    return xc, -y / k1, y, xc


# ------------------------------------------------- prefilter (prefilter.py)

@kernel
def prefilter_step(second_order, w, x, v, u, dt_s):
    """(55), or its critically damped second-order version: advance (x1c, x1c') over one
    period with the input u held (exact ZOH). Returns (x, v); v stays as given for the
    first-order filter."""
    ew = math.exp(-w * dt_s)
    if not second_order:
        return u + (x - u) * ew, v
    e0, v0 = x - u, v
    c = v0 + w * e0
    return u + (e0 + c * dt_s) * ew, (v0 - w * c * dt_s) * ew


@kernel
def prefilter_output(second_order, w, y_d, x, v):
    """(x1c, x1c') with the derivative at the new input y_d."""
    if not second_order:
        return x, w * (y_d - x)
    return x, v


# ------------------------------------------------- airspeed hold (airspeed_hold.py)

@kernel
def hold_step(integral, airspeed_cmd_mps, airspeed_mps, dt_s, kp, ki):
    """PI with clamping anti-windup. Returns (integral, throttle in [0, 1])."""
    e = airspeed_cmd_mps - airspeed_mps
    raw = integral + kp * e
    cand = integral + ki * e * dt_s
    if not ((raw >= 1.0 and e > 0) or (raw <= 0.0 and e < 0)):
        integral = cand
    out = integral + kp * e
    return integral, (0.0 if out < 0.0 else 1.0 if out > 1.0 else out)


# ------------------------------------------------- servo model (actuator_model.py)

@kernel
def actuator_step(lag, pos, command_rad, dt_s, tau_s, rate_max_rad_s, min_rad, max_rad, substeps):
    """One control period of the servo model in `substeps` sub-steps. Returns (lag, pos)."""
    h = dt_s / substeps
    a = 1.0 - math.exp(-h / tau_s) if tau_s > 0.0 else 1.0
    dmax = rate_max_rad_s * h
    for _ in range(substeps):
        lag += a * (command_rad - lag)
        pos += min(max(lag - pos, -dmax), dmax)
        pos = min(max(pos, min_rad), max_rad)
    return lag, pos


# ------------------------------------------------- the proposed laws (proposed.py)

@kernel
def proposed_alpha(z1, f1, g1, d1, x1c_dot, k11, k12, k13, eps_z1, kf23):
    """(30): the virtual angle of attack x2d, rad."""
    return (-f1 - d1 - k11 * sat(z1, k11, eps_z1) - k12 * z1 ** 3.0
            - (0.5 * k13 + g1 * g1 / (2.0 * kf23)) * z1 + x1c_dot) / g1


@kernel
def proposed_q(z1, z2, f2, g1, d2, x2c_dot, k21, k22, k23, eps_z2, kf33):
    """(36): the virtual pitch rate x3d, rad/s (g2 = 1)."""
    return (-f2 - d2 - k21 * sat(z2, k21, eps_z2) - k22 * z2 ** 3.0
            - (0.5 * k23 + 1.0 / (2.0 * kf33)) * z2 + x2c_dot - g1 * z1)


@kernel
def proposed_elevator(z2, z3, f3, g3, d3, x3c_dot, k31, k32, k33, eps_z3):
    """(43): the elevator command u0, rad (g2 = 1)."""
    return (-f3 - d3 - k31 * sat(z3, k31, eps_z3) - k32 * z3 ** 3.0
            - k33 * z3 + x3c_dot - z2) / g3


# ------------------------------------------------- the fractional-power laws (fractional.py)

@kernel
def sig_frac(z, a, eps):
    """|z|^a sign(z) with the C1 quadratic patch on |z| < eps."""
    az = abs(z)
    if az >= eps:
        return math.copysign(az ** a, z) if az > 0.0 else 0.0
    return (2.0 - a) * eps ** (a - 1.0) * z + (a - 1.0) * eps ** (a - 2.0) * z * az


@kernel
def dsig_frac(z, a, eps):
    """d/dz of `sig_frac` (inf at z = 0 when eps = 0 and a < 1)."""
    az = abs(z)
    if az >= eps:
        if az > 0.0:
            return a * az ** (a - 1.0)
        return math.inf if a < 1.0 else (1.0 if a == 1.0 else 0.0)
    return (2.0 - a) * eps ** (a - 1.0) + 2.0 * (a - 1.0) * eps ** (a - 2.0) * az


@kernel
def sig_pow(z, b):
    """|z|^b sign(z), b > 1."""
    return math.copysign(abs(z) ** b, z)


@kernel
def fractional_alpha(z1, f1, g1, d1, x1c_dot, k11, k12, k13, a, b, eps_z1):
    """x2d of the fractional law, rad (controller/fractional.py)."""
    return (-f1 - d1 - k11 * sig_frac(z1, a, eps_z1) - k12 * sig_pow(z1, b)
            - k13 * z1 + x1c_dot) / g1


@kernel
def fractional_q(z1, z2, f2, g1, d2, x2c_dot, k21, k22, k23, a, b, eps_z2):
    """x3d of the fractional law, rad/s (g2 = 1)."""
    return (-f2 - d2 - k21 * sig_frac(z2, a, eps_z2) - k22 * sig_pow(z2, b)
            - k23 * z2 + x2c_dot - g1 * z1)


@kernel
def fractional_elevator(z2, z3, f3, g3, d3, x3c_dot, k31, k32, k33, a, b, eps_z3):
    """u0 of the fractional law, rad (g2 = 1)."""
    return (-f3 - d3 - k31 * sig_frac(z3, a, eps_z3) - k32 * sig_pow(z3, b)
            - k33 * z3 + x3c_dot - z2) / g3


# ================================================= the parts on their named records

@kernel
def model_at(m, x1, x2, x3, v, rho, throttle):
    """(6): (f1, g1, f3, g3) at the measured state with the thrust of `throttle`; m: the
    airframe record (ModelParams' fields)."""
    return terms(x1, x2, x3, v, rho, m.thrust_max_n * throttle, m.wing_area_m2, m.mass_kg,
                 m.CL0, m.CLalpha, m.chord_m, m.Cmalpha, m.Cm0, m.Cmq, m.Cmde, m.iyy_kgm2,
                 m.g_mps2)


@kernel
def observer_correct(o, p, i, x, drift_now, dt_s, started):
    """Advance observer channel i (0, 1, 2) of state o (ObserverState) to the new
    measurement x; drift_now: F_i at the new state with the held command; p: the tick's
    parameters (observer_kind, adaptive, sign). The first tick starts s_i at x_i.
    Returns d_hat_i."""
    if not started:
        o.s[i] = x
        o.d_hat[i] = 0.0
        if p.observer_kind == OBS_ADAPTIVE:
            o.p_hat[i] = 0.0
        else:
            o.sigma[i] = 0.0
        return 0.0
    if p.observer_kind == OBS_ADAPTIVE:
        g = p.adaptive
        s, ph, d = observer_heun(o.s[i], o.p_hat[i], o.x_prev[i], o.drift_prev[i], x,
                                 drift_now, dt_s, g.l1[i], g.l2[i], g.l3[i], g.eps[i],
                                 g.delta[i], g.a[i], g.b[i])
        o.p_hat[i] = ph
    else:
        g = p.sign
        s, sig, d = sign_observer_step(o.s[i], o.drift_prev[i], x, drift_now, dt_s, g.k[i],
                                       g.l[i], g.phi[i])
        o.sigma[i] = sig
    o.s[i] = s
    o.d_hat[i] = d
    return d


@kernel
def observer_commit(o, i, x, drift):
    """Store channel i's measurement and the drift F_i(x_k, u_k) that acts until the next
    tick."""
    o.x_prev[i] = x
    o.drift_prev[i] = drift


@kernel
def filter_update(f, fp, xd, dt_s, started):
    """A dynamic-surface filter (state f: FilterState, parameters fp: FilterParams) takes
    the input xd_k: the first tick starts at the input (y = 0). Returns (xc_k, xc'_k)."""
    if not started:
        f.xc, f.xc_dot, f.y = xd, 0.0, 0.0
        return xd, 0.0
    if fp.method == FILTER_IMPLICIT_EULER or fp.method == FILTER_FORWARD_EULER:
        xc, xc_dot, y, nxt = filter_step(fp.method, f.xc, xd, dt_s, fp.k1, fp.k2, fp.k3, fp.eps)
    else:
        xc, xc_dot, y, nxt = filter_step(fp.method, f.xc, xd, dt_s, fp.tau, 0.0, 0.0, 0.0)
    f.xc, f.xc_dot, f.y = nxt, xc_dot, y
    return xc, xc_dot


@kernel
def prefilter_update(pre, pp, y_d, x0, dt_s, started):
    """Advance the prefilter (state pre: PrefilterState, parameters pp) over the last period
    with the previous y_d held, then take the new y_d. The first tick starts at x1c = x0
    at rest. Returns (x1c, x1c')."""
    second = pp.second_order != 0
    if not started:
        pre.x, pre.v = x0, 0.0
    else:
        pre.x, pre.v = prefilter_step(second, pp.w, pre.x, pre.v, pre.u_prev, dt_s)
    pre.u_prev = y_d
    return prefilter_output(second, pp.w, y_d, pre.x, pre.v)


@kernel
def hold_update(h, hg, airspeed_cmd_mps, airspeed_mps, throttle_now, dt_s, started):
    """The airspeed hold (state h: HoldState, gains hg) over one tick; its integrator
    starts at throttle_now. Returns the throttle command in [0, 1]."""
    if not started:
        h.integral = throttle_now
    h.integral, thr = hold_step(h.integral, airspeed_cmd_mps, airspeed_mps, dt_s,
                                hg.kp_per_mps, hg.ki_per_m)
    return thr


@kernel
def actuator_update(a, ag, command_rad, dt_s):
    """The servo model (state a: ActuatorState, numbers ag) over one control period with
    the command held. Returns the position at its end, rad."""
    a.lag, a.position = actuator_step(a.lag, a.position, command_rad, dt_s, ag.tau_s,
                                      ag.rate_max_rad_s, ag.min_rad, ag.max_rad, ag.substeps)
    return a.position


# ================================================= the tick (order: backstepping.py)

@kernel
def observed_elevator(st, p, elevator_rad):
    """The elevator the observer's channel 3 sees now (`observer_input`): the command held
    over the period, the observed surface or the servo model's position, rad."""
    if p.observer_input == INPUT_COMMAND:
        return st.u_prev
    if p.observer_input == INPUT_SURFACE_SENSOR:
        return elevator_rad
    return st.actuator.position


@kernel
def tick_observe(st, p, x1, x2, x3, v, rho, elevator_rad, throttle, gamma_cmd_rad,
                 airspeed_cmd_mps):
    """Steps 1-3 of the tick up to the reference: the hold's throttle, the model terms,
    the three observer channels and the prefilter. Returns (thr, f1, g1, f3, g3,
    gdot_model, d1, d2, d3, x1c, x1c'); d_i = 0 when the observer is off (ablation)."""
    dt = p.dt_s
    started = st.started != 0
    if not started:
        st.thr_prev = throttle
        st.u_prev = elevator_rad
        if p.observer_input == INPUT_ACTUATOR_MODEL:
            st.actuator.lag = elevator_rad
            st.actuator.position = elevator_rad
    u_obs = observed_elevator(st, p, elevator_rad)
    thr = hold_update(st.hold, p.hold, airspeed_cmd_mps, v, throttle, dt, started)
    f1, g1, f3, g3 = model_at(p.model, x1, x2, x3, v, rho, st.thr_prev)
    # observer: channel 1, then 2 (its drift uses d_hat1), then 3 (the elevator u_obs)
    use = p.use_observer != 0
    o = st.observer
    drift1 = f1 + g1 * x2
    d1 = observer_correct(o, p, 0, x1, drift1, dt, started)
    gdot_model = drift1 + (d1 if use else 0.0)
    d2 = observer_correct(o, p, 1, x2, -gdot_model + x3, dt, started)
    d3 = observer_correct(o, p, 2, x3, f3 + g3 * u_obs, dt, started)
    if not use:
        d1 = d2 = d3 = 0.0
    x1c, x1c_dot = prefilter_update(st.prefilter, p.prefilter, gamma_cmd_rad, x1, dt, started)
    return thr, f1, g1, f3, g3, gdot_model, d1, d2, d3, x1c, x1c_dot


@kernel
def tick_commit(st, p, x1, x2, x3, v, rho, elevator_rad, thr, gdot_model, u0, x1c, x1c_dot,
                z1, z2, z3, x2d, x3d):
    """Step 4 of the tick: the observer stores the drift with the commands that act until
    the next tick, the servo model advances, the diagnostics are kept. Returns
    (u0, thr, `tick_diagnostics(st)`)."""
    u_obs = observed_elevator(st, p, elevator_rad)
    f1n, g1n, f3n, g3n = model_at(p.model, x1, x2, x3, v, rho, thr)
    u_next = u0 if p.observer_input == INPUT_COMMAND else u_obs
    o = st.observer
    observer_commit(o, 0, x1, f1n + g1n * x2)
    observer_commit(o, 1, x2, -gdot_model + x3)
    observer_commit(o, 2, x3, f3n + g3n * u_next)
    if p.observer_input == INPUT_ACTUATOR_MODEL:
        actuator_update(st.actuator, p.actuator, u0, p.dt_s)
    st.u_prev = u0
    st.thr_prev = thr
    st.started = 1
    st.x1c, st.x1c_dot = x1c, x1c_dot
    st.z[0], st.z[1], st.z[2] = z1, z2, z3
    st.x2d, st.x3d = x2d, x3d
    return u0, thr, tick_diagnostics(st)


@kernel
def proposed_tick(st, p, law, x1, x2, x3, v, rho, elevator_rad, throttle, gamma_cmd_rad,
                  airspeed_cmd_mps):
    """One control tick of the proposed law: the fixed-time DSC steps (30) -> (37) ->
    (36) -> (44) -> (43) between `tick_observe` and `tick_commit`. st: BacksteppingState
    (updated in place), p: BacksteppingParams, law: the ProposedGains record. x1, x2, x3 =
    gamma, alpha, q (rad, rad, rad/s); v airspeed (m/s); rho (kg/m^3); elevator_rad,
    throttle: the observed surface and throttle. Returns (elevator command rad, throttle
    command in [0, 1], `tick_diagnostics(st)` of this tick)."""
    started = st.started != 0
    thr, f1, g1, f3, g3, gdot_model, d1, d2, d3, x1c, x1c_dot = tick_observe(
        st, p, x1, x2, x3, v, rho, elevator_rad, throttle, gamma_cmd_rad, airspeed_cmd_mps)
    z1 = x1 - x1c
    x2d = proposed_alpha(z1, f1, g1, d1, x1c_dot, law.k11, law.k12, law.k13, law.eps_z1,
                         law.kf23)
    x2c, x2c_dot = filter_update(st.filter2, p.filter2, x2d, p.dt_s, started)
    z2 = x2 - x2c
    x3d = proposed_q(z1, z2, -gdot_model, g1, d2, x2c_dot, law.k21, law.k22, law.k23,
                     law.eps_z2, law.kf33)
    x3c, x3c_dot = filter_update(st.filter3, p.filter3, x3d, p.dt_s, started)
    z3 = x3 - x3c
    u0 = proposed_elevator(z2, z3, f3, g3, d3, x3c_dot, law.k31, law.k32, law.k33, law.eps_z3)
    return tick_commit(st, p, x1, x2, x3, v, rho, elevator_rad, thr, gdot_model, u0, x1c,
                       x1c_dot, z1, z2, z3, x2d, x3d)


@kernel
def fractional_tick(st, p, law, x1, x2, x3, v, rho, elevator_rad, throttle, gamma_cmd_rad,
                    airspeed_cmd_mps):
    """One control tick of the fractional-power law (controller/fractional.py): its three
    virtual laws with the first-order filters between `tick_observe` and `tick_commit`;
    arguments and result as `proposed_tick` (law: the FractionalGains record)."""
    started = st.started != 0
    thr, f1, g1, f3, g3, gdot_model, d1, d2, d3, x1c, x1c_dot = tick_observe(
        st, p, x1, x2, x3, v, rho, elevator_rad, throttle, gamma_cmd_rad, airspeed_cmd_mps)
    z1 = x1 - x1c
    x2d = fractional_alpha(z1, f1, g1, d1, x1c_dot, law.k11, law.k12, law.k13, law.a, law.b,
                           law.eps_z1)
    x2c, x2c_dot = filter_update(st.filter2, p.filter2, x2d, p.dt_s, started)
    z2 = x2 - x2c
    x3d = fractional_q(z1, z2, -gdot_model, g1, d2, x2c_dot, law.k21, law.k22, law.k23,
                       law.a, law.b, law.eps_z2)
    x3c, x3c_dot = filter_update(st.filter3, p.filter3, x3d, p.dt_s, started)
    z3 = x3 - x3c
    u0 = fractional_elevator(z2, z3, f3, g3, d3, x3c_dot, law.k31, law.k32, law.k33, law.a,
                             law.b, law.eps_z3)
    return tick_commit(st, p, x1, x2, x3, v, rho, elevator_rad, thr, gdot_model, u0, x1c,
                       x1c_dot, z1, z2, z3, x2d, x3d)


@kernel
def proposed_tick_one(states, params, laws, x1, x2, x3, v, rho, elevator_rad, throttle,
                      gamma_cmd_rad, airspeed_cmd_mps):
    """`proposed_tick` on item 0 of record arrays (a record array crosses into compiled
    code faster than a single record)."""
    return proposed_tick(states[0], params[0], laws[0], x1, x2, x3, v, rho, elevator_rad,
                         throttle, gamma_cmd_rad, airspeed_cmd_mps)


@kernel
def fractional_tick_one(states, params, laws, x1, x2, x3, v, rho, elevator_rad, throttle,
                        gamma_cmd_rad, airspeed_cmd_mps):
    """`fractional_tick` on item 0 of record arrays."""
    return fractional_tick(states[0], params[0], laws[0], x1, x2, x3, v, rho, elevator_rad,
                           throttle, gamma_cmd_rad, airspeed_cmd_mps)


@kernel
def tick_diagnostics(st):
    """The internals of the last tick as stored in st, in the order of
    ftcbed.controller.base.Diagnostics: (started, x1c rad, x1c' rad/s, d_hat (3), p_hat (3),
    z (3), y (y2, y3), x2d rad, x3d rad/s); started 0 before the first tick."""
    o = st.observer
    return (st.started, st.x1c, st.x1c_dot, (o.d_hat[0], o.d_hat[1], o.d_hat[2]),
            (o.p_hat[0], o.p_hat[1], o.p_hat[2]), (st.z[0], st.z[1], st.z[2]),
            (st.filter2.y, st.filter3.y), st.x2d, st.x3d)
