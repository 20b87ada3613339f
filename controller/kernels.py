"""Every formula of the observer-based backstepping laws (proposed and fractional), written
once as scalar kernels (`ftcbed.fdm.jit.kernel`: compiled with Numba, or plain Python with
FTCBED_JIT=0), and `backstepping_tick`, the whole control tick as one kernel on a state
array.

The classes (controller/observer.py, sign_observer.py, fixed_time_filter.py, prefilter.py,
airspeed_hold.py, actuator_model.py, proposed.py, fractional.py, backstepping.py) describe
the parts and hold their gains; their methods call these kernels, so no formula has a
second copy. The documentation of each formula is in the module of its class.

Import this module only where a controller is built (it imports Numba): `ftcbed validate`
and `ftcbed list` import the classes' modules, which import it lazily.

Units: rad, rad/s, m/s, s as in the classes; all arguments and results are floats.
Bit-identity with the Python backend (tests/test_jit.py): only +, -, *, /, abs, sqrt, tanh,
exp, cos, copysign and float powers are used; never an int power (`z ** 3` is expanded into
products by Numba, pow() in Python: write `z ** 3.0`), and squares are written as products
(`w * w`: LLVM turns `w ** 2.0` into `w * w`, which differs from pow(w, 2.0) in about 1 of
1300 draws).
"""
from __future__ import annotations

import math

from ftcbed.controller import kernel_layout as L   # the S_*, G_* indices and the codes
from ftcbed.fdm import paper_model
from ftcbed.fdm.jit import kernel

# f1, g1, f3, g3 of the paper's model (6): the formula is ftcbed.fdm.paper_model.terms (the
# plants use it as Python), compiled here for the tick.
terms = kernel(paper_model.terms)


# ----------------------------------------------------------------- smooth sign (smooth.py)

@kernel
def sat(z, k, eps):
    """Smooth sign z / sqrt(z^2 + (eps/k)^2), dimensionless, in (-1, 1)."""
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
    """D_i(pi, p_hat) of (15): the disturbance estimate (units of x_i')."""
    return (l1 * pi + l2 * sat(pi, l2, eps) + l3 * pi * pi * pi
            + p_hat * math.tanh(p_hat * pi / delta))


@kernel
def bound_rate(pi, p_hat, a, b):
    """p_hat' of (16)."""
    return abs(pi) - a * p_hat - b * p_hat * p_hat * p_hat


@kernel
def observer_heun(s0, p0, x_prev, drift_prev, x, drift_now, dt_s, l1, l2, l3, eps, delta, a, b):
    """One Heun step of one channel from (s0, p0) at the last tick (state x_prev, drift
    drift_prev) to the new measurement x (drift drift_now). Returns (s, p_hat, d_hat)."""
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
    """h(y) = k1 sat(y; k1, eps) + k2 y^3 + k3 y of (37)/(44), units of xc per second."""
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
    """One tick of a dynamic-surface filter from xc_prev with the new input xd held.
    Returns (xc_k, xc'_k, y_k, the stored state). First-order: k1 is tau (s)."""
    if method == L.FILTER_IMPLICIT_EULER:
        y = implicit_euler_error(xc_prev - xd, dt_s, k1, k2, k3, eps)
        xc = xd + y
        return xc, -filter_h(y, k1, k2, k3, eps), y, xc
    if method == L.FILTER_FORWARD_EULER:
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
    """Advance the prefilter (x1c, x1c') over one period with the input u held (exact
    ZOH). Returns (x, v); v stays as given for the first-order filter."""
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
    """x2d of (30), rad."""
    return (-f1 - d1 - k11 * sat(z1, k11, eps_z1) - k12 * z1 ** 3.0
            - (0.5 * k13 + g1 * g1 / (2.0 * kf23)) * z1 + x1c_dot) / g1


@kernel
def proposed_q(z1, z2, f2, g1, d2, x2c_dot, k21, k22, k23, eps_z2, kf33):
    """x3d of (36), rad/s (g2 = 1)."""
    return (-f2 - d2 - k21 * sat(z2, k21, eps_z2) - k22 * z2 ** 3.0
            - (0.5 * k23 + 1.0 / (2.0 * kf33)) * z2 + x2c_dot - g1 * z1)


@kernel
def proposed_elevator(z2, z3, f3, g3, d3, x3c_dot, k31, k32, k33, eps_z3):
    """u0 of (43), rad (g2 = 1)."""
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


# ------------------------------------------------- the tick (backstepping.py)

@kernel
def model_at(gp, x1, x2, x3, v, rho, throttle):
    """(f1, g1, f3, g3) at the measured state with the thrust of `throttle`."""
    m = L.G_MODEL
    return terms(x1, x2, x3, v, rho, gp[m + 11] * throttle, gp[m], gp[m + 1], gp[m + 2],
                 gp[m + 3], gp[m + 4], gp[m + 5], gp[m + 6], gp[m + 7], gp[m + 8], gp[m + 9],
                 gp[m + 10])


@kernel
def observer_correct(st, gp, i, x, drift_now, dt_s, started):
    """Advance observer channel i to the new measurement x (drift_now: F_i at the new state
    with the held command). The first tick starts s_i at x_i. Returns d_hat_i."""
    if not started:
        st[L.S_OBS_S + i] = x
        st[L.S_OBS_D + i] = 0.0
        if gp[L.G_OBS_KIND] == L.OBS_ADAPTIVE:
            st[L.S_OBS_P + i] = 0.0
        else:
            st[L.S_OBS_SIGMA + i] = 0.0
        return 0.0
    o = L.G_OBS + 7 * i
    if gp[L.G_OBS_KIND] == L.OBS_ADAPTIVE:
        s, p, d = observer_heun(st[L.S_OBS_S + i], st[L.S_OBS_P + i], st[L.S_OBS_X + i],
                                st[L.S_OBS_F + i], x, drift_now, dt_s, gp[o], gp[o + 1],
                                gp[o + 2], gp[o + 3], gp[o + 4], gp[o + 5], gp[o + 6])
        st[L.S_OBS_P + i] = p
    else:
        s, sig, d = sign_observer_step(st[L.S_OBS_S + i], st[L.S_OBS_F + i], x, drift_now, dt_s,
                                       gp[o], gp[o + 1], gp[o + 2])
        st[L.S_OBS_SIGMA + i] = sig
    st[L.S_OBS_S + i] = s
    st[L.S_OBS_D + i] = d
    return d


@kernel
def filter_update(st, gp, at, gat, xd, dt_s, started):
    """A dynamic-surface filter with state at st[at:at+3] (xc, xc', y) and gains at
    gp[gat:gat+5]: the first tick starts at the input (y = 0). Returns (xc_k, xc'_k)."""
    if not started:
        st[at], st[at + 1], st[at + 2] = xd, 0.0, 0.0
        return xd, 0.0
    xc, xc_dot, y, state = filter_step(gp[gat], st[at], xd, dt_s, gp[gat + 1], gp[gat + 2],
                                       gp[gat + 3], gp[gat + 4])
    st[at], st[at + 1], st[at + 2] = state, xc_dot, y
    return xc, xc_dot


@kernel
def law_alpha(gp, z1, f1, g1, d1, x1c_dot):
    """The first virtual law x2d (rad) of the law in gp."""
    k = L.G_LAW_GAINS
    if gp[L.G_LAW] == L.LAW_PROPOSED:
        return proposed_alpha(z1, f1, g1, d1, x1c_dot, gp[k], gp[k + 1], gp[k + 2], gp[k + 3],
                              gp[k + 4])
    return fractional_alpha(z1, f1, g1, d1, x1c_dot, gp[k], gp[k + 1], gp[k + 2], gp[k + 12],
                            gp[k + 13], gp[k + 3])


@kernel
def law_q(gp, z1, z2, f2, g1, d2, x2c_dot):
    """The second virtual law x3d (rad/s)."""
    k = L.G_LAW_GAINS
    if gp[L.G_LAW] == L.LAW_PROPOSED:
        return proposed_q(z1, z2, f2, g1, d2, x2c_dot, gp[k + 5], gp[k + 6], gp[k + 7],
                          gp[k + 8], gp[k + 9])
    return fractional_q(z1, z2, f2, g1, d2, x2c_dot, gp[k + 4], gp[k + 5], gp[k + 6],
                        gp[k + 12], gp[k + 13], gp[k + 7])


@kernel
def law_elevator(gp, z2, z3, f3, g3, d3, x3c_dot):
    """The elevator law u0 (rad)."""
    k = L.G_LAW_GAINS
    if gp[L.G_LAW] == L.LAW_PROPOSED:
        return proposed_elevator(z2, z3, f3, g3, d3, x3c_dot, gp[k + 10], gp[k + 11],
                                 gp[k + 12], gp[k + 13])
    return fractional_elevator(z2, z3, f3, g3, d3, x3c_dot, gp[k + 8], gp[k + 9], gp[k + 10],
                               gp[k + 12], gp[k + 13], gp[k + 11])


@kernel
def backstepping_tick(st, gp, x1, x2, x3, v, rho, elevator_rad, throttle,
                      gamma_cmd_rad, airspeed_cmd_mps):
    """One control tick of the observer-based backstepping loop (the order is the one of
    controller/backstepping.py's docstring). st: the state array (updated in place), gp:
    the gains array. x1, x2, x3 = gamma, alpha, q (rad, rad, rad/s); v airspeed (m/s); rho
    (kg/m^3); elevator_rad, throttle: the observed surface and throttle. Returns
    (elevator command rad, throttle command in [0, 1], `tick_diagnostics(st)` of this tick:
    the internals come back with the command, no second call)."""
    dt = gp[L.G_DT]
    started = st[L.S_STARTED] != 0.0
    mode = gp[L.G_INPUT]
    if not started:
        st[L.S_THR_PREV] = throttle
        st[L.S_U_PREV] = elevator_rad
        if mode == L.INPUT_ACTUATOR_MODEL:
            st[L.S_ACT_LAG] = elevator_rad
            st[L.S_ACT_POS] = elevator_rad
        st[L.S_HOLD_I] = throttle          # the hold's integrator starts at the trim throttle
    # the elevator the observer's channel 3 sees now
    if mode == L.INPUT_COMMAND:
        u_obs = st[L.S_U_PREV]
    elif mode == L.INPUT_SURFACE_SENSOR:
        u_obs = elevator_rad
    else:
        u_obs = st[L.S_ACT_POS]
    integral, thr = hold_step(st[L.S_HOLD_I], airspeed_cmd_mps, v, dt, gp[L.G_HOLD],
                              gp[L.G_HOLD + 1])
    st[L.S_HOLD_I] = integral
    f1, g1, f3, g3 = model_at(gp, x1, x2, x3, v, rho, st[L.S_THR_PREV])
    # observer: channel 1, then 2 (its drift uses d_hat1), then 3 (held u)
    use = gp[L.G_USE_OBS] != 0.0
    drift1 = f1 + g1 * x2
    d1 = observer_correct(st, gp, 0, x1, drift1, dt, started)
    gdot_model = drift1 + (d1 if use else 0.0)
    drift2 = -gdot_model + x3
    d2 = observer_correct(st, gp, 1, x2, drift2, dt, started)
    d3 = observer_correct(st, gp, 2, x3, f3 + g3 * u_obs, dt, started)
    if not use:
        d1 = d2 = d3 = 0.0
    # reference, then the three steps with their filters
    second = gp[L.G_PRE] != 0.0
    w = gp[L.G_PRE + 1]
    if not started:
        st[L.S_PRE_X], st[L.S_PRE_V] = x1, 0.0
    else:
        st[L.S_PRE_X], st[L.S_PRE_V] = prefilter_step(second, w, st[L.S_PRE_X], st[L.S_PRE_V],
                                                  st[L.S_PRE_U], dt)
    st[L.S_PRE_U] = gamma_cmd_rad
    x1c, x1c_dot = prefilter_output(second, w, gamma_cmd_rad, st[L.S_PRE_X], st[L.S_PRE_V])
    z1 = x1 - x1c
    x2d = law_alpha(gp, z1, f1, g1, d1, x1c_dot)
    x2c, x2c_dot = filter_update(st, gp, L.S_F2, L.G_F2, x2d, dt, started)
    z2 = x2 - x2c
    x3d = law_q(gp, z1, z2, -gdot_model, g1, d2, x2c_dot)
    x3c, x3c_dot = filter_update(st, gp, L.S_F3, L.G_F3, x3d, dt, started)
    z3 = x3 - x3c
    u0 = law_elevator(gp, z2, z3, f3, g3, d3, x3c_dot)
    # drift for the next observer step, with the commands that now act
    f1n, g1n, f3n, g3n = model_at(gp, x1, x2, x3, v, rho, thr)
    u_next = u0 if mode == L.INPUT_COMMAND else u_obs
    st[L.S_OBS_X], st[L.S_OBS_X + 1], st[L.S_OBS_X + 2] = x1, x2, x3
    st[L.S_OBS_F], st[L.S_OBS_F + 1], st[L.S_OBS_F + 2] = f1n + g1n * x2, drift2, f3n + g3n * u_next
    if mode == L.INPUT_ACTUATOR_MODEL:
        a = L.G_ACT
        st[L.S_ACT_LAG], st[L.S_ACT_POS] = actuator_step(
            st[L.S_ACT_LAG], st[L.S_ACT_POS], u0, dt, gp[a], gp[a + 1], gp[a + 2], gp[a + 3],
            int(gp[a + 4]))
    st[L.S_U_PREV] = u0
    st[L.S_THR_PREV] = thr
    st[L.S_STARTED] = 1.0
    st[L.S_X1C], st[L.S_X1C_DOT] = x1c, x1c_dot
    st[L.S_Z], st[L.S_Z + 1], st[L.S_Z + 2] = z1, z2, z3
    st[L.S_X2D], st[L.S_X3D] = x2d, x3d
    return u0, thr, tick_diagnostics(st)


@kernel
def tick_diagnostics(st):
    """The internals of the last tick as stored in the state array st, in the order of
    ftcbed.controller.base.Diagnostics: (started, x1c rad, x1c' rad/s, d_hat (3), p_hat (3), z (3),
    y (y2, y3), x2d rad, x3d rad/s); started 0.0 before the first tick (the rest is then
    what reset left). One call instead of reading the array item by item in Python."""
    d, p, z = L.S_OBS_D, L.S_OBS_P, L.S_Z
    return (st[L.S_STARTED], st[L.S_X1C], st[L.S_X1C_DOT], (st[d], st[d + 1], st[d + 2]),
            (st[p], st[p + 1], st[p + 2]), (st[z], st[z + 1], st[z + 2]),
            (st[L.S_F2 + 2], st[L.S_F3 + 2]), st[L.S_X2D], st[L.S_X3D])
