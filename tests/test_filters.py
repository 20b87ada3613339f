"""The fixed-time dynamic-surface filters (37) and (44) and their implicit Euler step.

    xc' = -h(y),  y = xc - xd,  h(y) = k1 sat(y; k1, eps) + k2 y^3 + k3 y
    (37): k = (10, 1, 10), eps = 0.1     -> sat width w = eps/k1 = 0.01,  h'(0) = 1010 1/s
    (44): k = (1, 0.001, 10), eps = 1e-4 -> w = 1e-4,                     h'(0) = 10010 1/s
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from ftcbed.controller.fixed_time_filter import FilterGains
from ftcbed.controller.proposed import ProposedGains
from law_parts import Filter

PG = ProposedGains()
F37, F44 = PG.filter2, PG.filter3
# neighbourhood: a tenth of the smooth sign's width w, well inside its linear zone
FILTERS = [pytest.param(F37, 1e-3, id="f37"), pytest.param(F44, 1e-5, id="f44")]
Y0S = (1e-2, 1e-1, 1.0, 10.0, 100.0, 1000.0)


def settle_time(F: FilterGains, y0: float, nb: float) -> float:
    """Exact time for y' = -h(y) (xd constant) to go from y0 to nb: int_nb^y0 dy/h(y)."""
    pts = np.geomspace(nb, y0, 40)
    return sum(quad(lambda y: 1.0 / F.h(y), a, b, epsrel=1e-12)[0] for a, b in zip(pts[:-1], pts[1:]))


def settle_sup(F: FilterGains, nb: float) -> float:
    """sup over y0 of the settling time: int_nb^inf dy/h(y), finite because h ~ k2 y^3."""
    return settle_time(F, 1e6, nb) + quad(lambda u: 1.0 / (u * u * F.h(1.0 / u)), 0.0, 1e-6)[0]


def test_slopes_at_zero_are_stiff():
    assert F37.slope_at_zero() == pytest.approx(1010.0)
    assert F44.slope_at_zero() == pytest.approx(10010.0)


@pytest.mark.parametrize("F, nb", FILTERS)
def test_fixed_time_settling_nearly_independent_of_y0(F, nb):
    """Fixed-time property. The settling time T(y0) into |y| <= nb grows with y0 but is
    bounded by T_sup = int_nb^inf dy/h (0.161 s for (37), 0.691 s for (44)): the cubic term
    brings any y0 down in bounded time. Over the three decades y0 = 1 .. 1000 T changes by
    0.091 s (37) and 0.451 s (44), and over the last decade (100 -> 1000) by < 6 %
    of T_sup; a linear filter y' = -k3 y would add ln(10)/k3 = 0.23 s per decade forever.
    The quadrature is checked against solve_ivp with a terminal event (rel 1e-6)."""
    T = np.array([settle_time(F, y0, nb) for y0 in Y0S])
    T_sup = settle_sup(F, nb)
    assert np.all(np.diff(T) > 0)           # monotone in y0
    assert np.all(T <= T_sup)               # uniform bound
    assert T_sup < 1.0                       # and a small one (s)
    assert T[-1] - T[-2] < 0.06 * T_sup      # the last decade hardly counts
    assert T[-1] - T[-2] < 0.2 * math.log(10.0) / F.k3
    assert T[-1] > 0.9 * T_sup
    for y0, Ty in zip((1e-1, 10.0, 1000.0), T[[1, 3, 5]]):
        sol = solve_ivp(lambda t, y: [-F.h(y[0])], (0.0, 5.0), [y0], method="Radau",
                        rtol=1e-11, atol=1e-14, events=lambda t, y: y[0] - nb)
        assert sol.t_events[0][0] == pytest.approx(Ty, rel=1e-6)


@pytest.mark.parametrize("F, nb", FILTERS)
def test_digital_filter_settling_is_bounded_too(F, nb):
    """The implicit Euler filter at 100 Hz and 1 kHz from y0 (input held) also enters the
    neighbourhood in bounded time. Implicit Euler contracts by 1/(1 + dt h'(y)) per step,
    less than exp(-dt h'(y)): it lags the exact flow by a few steps in each regime
    (measured at 100 Hz: 0.22 s vs T_sup 0.161 s for (37), 0.76 s vs 0.691 s for (44)),
    hence the bound T_sup + 10 dt."""
    T_sup = settle_sup(F, nb)
    for dt in (0.01, 0.001):
        Ts = []
        for y0 in Y0S:
            y, k = y0, 0
            while abs(y) > nb:
                y = F.implicit_euler_error(y, dt)
                k += 1
                assert k < 10_000
            Ts.append(k * dt)
        assert max(Ts) <= T_sup + 10 * dt
        assert Ts[-1] - Ts[-2] <= 0.1 * T_sup + dt


@pytest.mark.parametrize("F", [F37, F44], ids=["f37", "f44"])
@pytest.mark.parametrize("dt", [1e-4, 1e-3, 1e-2, 2e-2])
def test_implicit_euler_step_exact_monotone_and_contracting(F, dt):
    """y = implicit_euler_error(a): the root of y + dt h(y) = a. Residual within a few ulps
    of the terms: |y + dt h(y) - a| <= 4 eps_mach (|a| + |y| + dt |h(y)|) (~1e-15 relative);
    sign(y) = sign(a), |y| <= |a|, and y(a) non-decreasing in a (h increasing)."""
    a = np.concatenate([-np.geomspace(1e3, 1e-12, 300), [0.0], np.geomspace(1e-12, 1e3, 300)])
    ys = np.array([F.implicit_euler_error(float(ai), dt) for ai in a])
    eps = np.finfo(float).eps
    for ai, yi in zip(a, ys):
        hy = F.h(yi)
        r = yi + dt * hy - ai
        assert abs(r) <= 4 * eps * (abs(ai) + abs(yi) + dt * abs(hy)) + 1e-300
        assert abs(yi) <= abs(ai)
        assert yi == 0.0 if ai == 0.0 else math.copysign(1.0, yi) == math.copysign(1.0, ai)
    assert np.all(np.diff(ys) >= 0.0)
    assert F.implicit_euler_error(0.0, dt) == 0.0


def smooth_input(t):
    """A smooth, monotone virtual control: a ramp with a wobble, xd' in [0.04, 0.06] rad/s."""
    return 0.05 * t + 0.02 * np.sin(0.5 * t)


@pytest.mark.parametrize("F", [F37, F44], ids=["f37", "f44"])
def test_implicit_euler_no_oscillation_forward_euler_limit_cycles_at_100hz(F):
    """Stiffness demonstration at 100 Hz (dt h'(0) = 10.1 for (37), 100.1 for (44)).

    Implicit Euler (the digital filter): y keeps the sign of -xd' after the first samples
    (no sign change at all from sample 2 on) and stays within 25 % of the continuous lag
    -xd'/h'(0) (the implicit step gives -xd' dt/(1 + dt h'(0)) per step, a factor
    dt h'(0)/(1 + dt h'(0)) ~ 0.91-1.0 of it, plus the input's curvature).
    Forward Euler at the same rate: the linearised factor 1 - dt h'(0) = -9.1 / -99.1 makes
    zero unstable; the error settles in a +/- limit cycle, changing sign at > 90 % of the
    samples with an amplitude > 100 x the implicit one (measured 0.05 and 0.01 rad)."""
    dt = 0.01
    n = int(10.0 / dt)
    t = np.arange(n + 1) * dt
    xd = smooth_input(t)
    flt = Filter(F)
    y_ie = []
    for v in xd:
        flt.update(float(v), dt)
        y_ie.append(flt.y)
    y_ie = np.array(y_ie)
    assert np.count_nonzero(np.diff(np.sign(y_ie[2:]))) == 0
    xd_dot = 0.05 + 0.01 * np.cos(0.5 * t)
    lag = -xd_dot / F.slope_at_zero()
    assert np.all(np.abs(y_ie[5:] / lag[5:] - 1.0) < 0.25)
    # forward Euler, same input and rate
    xc = float(xd[0])
    y_fe = [0.0]
    for k in range(n):
        xc = xc - dt * F.h(xc - float(xd[k]))
        y_fe.append(xc - float(xd[k + 1]))
        if not (math.isfinite(xc) and abs(xc) < 1e6):
            break  # divergence counts as a failure of forward Euler as well
    y_fe = np.array(y_fe)
    diverged = y_fe.size < n + 1
    changes = np.count_nonzero(np.diff(np.sign(y_fe[2:])))
    assert diverged or changes > 0.9 * (y_fe.size - 3)
    assert diverged or np.max(np.abs(y_fe[10:])) > 100 * np.max(np.abs(y_ie[10:]))


def test_filter_first_update_starts_at_input_and_derivative_is_step_difference():
    """y(0) = 0 (start at the input); afterwards xc'_k = -h(y_k) = (xc_k - xc_{k-1})/dt; the
    state FilterState holds the xc' returned (0 at the first tick)."""
    from ftcbed.controller.record import get
    flt = Filter(F37)
    assert flt.update(0.3, 0.01) == (0.3, 0.0)
    assert (flt.xc, get(flt.state, "xc_dot"), flt.y) == (0.3, 0.0, 0.0)   # the stored state
    xc_prev = flt.xc
    xc, xc_dot = flt.update(0.35, 0.01)
    assert xc_dot == pytest.approx((xc - xc_prev) / 0.01, rel=1e-12)
    assert xc_dot == -F37.h(flt.y)
    assert get(flt.state, "xc_dot") == xc_dot
    flt = Filter(F37)
    assert flt.update(-1.0, 0.01) == (-1.0, 0.0)


@pytest.mark.parametrize("F", [F37, F44], ids=["f37", "f44"])
def test_the_slopes_are_the_derivatives_of_sat_and_h(F):
    """dsat_dz and h' (Newton's slope in the implicit step) against central differences of
    sat and h, from inside the smooth sign's width w to far outside it (relative step
    1e-5 of max(|y|, w): truncation ~1e-10 relative), and sat's own limits: sat -> sign
    for |y| >> w, slope 1/w at 0."""
    from ftcbed.controller import smooth_sign as K
    w = F.eps / F.k1
    for y in w * np.array([-30.0, -1.0, -0.1, 0.0, 0.02, 0.5, 1.0, 3.0, 100.0]):
        h = 1e-5 * max(abs(y), w)
        num_sat = (K.sat(y + h, F.k1, F.eps) - K.sat(y - h, F.k1, F.eps)) / (2 * h)
        assert K.dsat_dz(y, F.k1, F.eps) == pytest.approx(num_sat, rel=1e-7)
        num_h = (F.h(y + h) - F.h(y - h)) / (2 * h)
        assert F.dh(y) == pytest.approx(num_h, rel=1e-7)
    assert K.dsat_dz(0.0, F.k1, F.eps) == pytest.approx(1.0 / w, rel=1e-14)
    assert K.sat(1e6 * w, F.k1, F.eps) == pytest.approx(1.0, abs=1e-11)
    assert K.sat(-1e6 * w, F.k1, F.eps) == pytest.approx(-1.0, abs=1e-11)


@pytest.mark.parametrize("k1, k2, k3, eps", [(2.0, 0.5, 1.0, 0.01), (0.7, 3.0, 0.2, 0.3)])
def test_h_is_k1_sat_plus_the_polynomial(k1, k2, k3, eps):
    """filter_h writes sat out (the records' order of operations): it must stay
    h(y) = k1 sat(y; k1, eps) + k2 y^3 + k3 y, the one statement in smooth_sign, to rounding
    (4 ulp of the largest term)."""
    from ftcbed.controller.fixed_time_filter import filter_h
    from ftcbed.controller.smooth_sign import sat
    for y in np.linspace(-3.0, 3.0, 601):
        terms = (k1 * sat(y, k1, eps), k2 * y ** 3, k3 * y)
        tol = 4 * np.spacing(max(abs(t) for t in terms) + 1e-300)
        assert abs(filter_h(y, k1, k2, k3, eps) - sum(terms)) <= tol


def test_first_order_filter_is_the_implicit_euler_step_of_its_lag():
    """The first-order filter (fractional law's filters; method None, tau): tau xc' = xd - xc
    stepped by implicit Euler, xc_k = (xc_(k-1) + r xd) / (1 + r), r = dt/tau. From the
    first tick at 0 with xd = 1 held, tau = 0.05 s, dt = 10 ms: xc_k = 1 - (1 + r)^-k and
    xc'_k = (xd - xc_k)/tau, to 1e-12, for 60 ticks (within 0.05 of the continuous
    1 - exp(-t/tau) throughout)."""
    tau, dt = 0.05, 0.01
    flt = Filter(None, method=None, tau_s=tau)
    assert flt.update(0.0, dt) == (0.0, 0.0)
    r = dt / tau
    for k in range(1, 61):
        xc, xc_dot = flt.update(1.0, dt)
        assert xc == pytest.approx(1.0 - (1.0 + r) ** -k, abs=1e-12)
        assert xc_dot == pytest.approx((1.0 - xc) / tau, abs=1e-10)
        assert flt.xc == xc and flt.y == pytest.approx(xc - 1.0, abs=1e-15)
        assert abs(xc - (1.0 - math.exp(-k * dt / tau))) < 0.05


@pytest.mark.parametrize("F, dt", [(F37, 1e-4), (F44, 1e-5)], ids=["f37", "f44"])
def test_forward_euler_filter_is_the_explicit_step_of_xc_dot_minus_h(F, dt):
    """method forward_euler: each tick returns the state it starts from and xc' = -h(y),
    y = xc - xd, and steps xc <- xc + dt xc' (exact); at dt h'(0) = 0.1 it follows the
    filter's ODE y' = -h(y) (scipy, rtol 1e-10) from y0 = 0.2 to within 1 % of y0 over 200
    ticks."""
    flt = Filter(F, method="forward_euler")
    assert flt.update(0.2, dt) == (0.2, 0.0)
    n = 200
    for _ in range(n):
        before = flt.xc
        xc, xc_dot = flt.update(0.0, dt)
        assert xc == before and xc_dot == -F.h(before)
        assert flt.xc == before + dt * xc_dot
    ode = solve_ivp(lambda t, y: [-F.h(y[0])], (0.0, n * dt), [0.2], rtol=1e-10, atol=1e-14)
    assert abs(flt.xc - ode.y[0, -1]) < 0.01 * 0.2
