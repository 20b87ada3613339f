"""The disturbance observer (14)-(17) on a synthetic scalar plant, and in the closed loop.

Synthetic plant: x' = F(t, x) + d(t) with F known to the observer and d unknown:

    s' = D(pi, p_hat) + F,  p_hat' = |pi| - a p_hat - b p_hat^3,  pi = x - s,  d_hat = D

so that pi' = d - d_hat (17). Gains: the paper's (54): lambda = 10, 0.5, 0.5, eps = delta =
0.5, sigma1/n = 10, sigma2/n^2 = 0.01. Linearised at pi = 0 the estimate obeys
d_hat' = lam (d - d_hat) with lam = l1 + l2^2/eps = 10.5 1/s (p_hat stays tiny).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ftcbed.controller.observer import ObserverGains
from ftcbed.controller.record import get
from law_parts import Observer

G = ObserverGains()
LAM = G.l1 + G.l2 ** 2 / G.eps  # 10.5 1/s, the linearised observer pole


def F_known(t, x):
    """A known drift with its own dynamics and forcing (rad/s)."""
    return -1.5 * x + 0.8 * math.cos(1.3 * t)


def simulate(d_fun, t_end, breaks=(), x0=0.2, t_eval=None, g=G):
    """Integrate (x, s, p_hat) of plant + continuous observer; split at the breaks of d.
    Returns t, x, s, p, d_hat, d on t_eval (default 1 kHz)."""
    if t_eval is None:
        t_eval = np.linspace(0.0, t_end, int(round(t_end * 1000)) + 1)

    def rhs(t, z):
        x, s, p = z
        pi = x - s
        f = F_known(t, x)
        return [f + d_fun(t), g.output(pi, p) + f, g.bound_rate(pi, p)]

    cuts = [0.0, *[b for b in breaks if 0 < b < t_end], t_end]
    z = [x0, x0, 0.0]  # the observer starts at the measurement: pi(0) = 0
    Z = np.empty((3, t_eval.size))
    for k, (a, b) in enumerate(zip(cuts[:-1], cuts[1:])):
        last = k == len(cuts) - 2
        sel = (t_eval >= a) & ((t_eval <= b) if last else (t_eval < b))
        te = np.append(t_eval[sel], b) if not (sel.any() and t_eval[sel][-1] == b) else t_eval[sel]
        sol = solve_ivp(rhs, (a, b), z, method="DOP853", rtol=1e-12, atol=1e-14, t_eval=te)
        assert sol.success
        Z[:, sel] = sol.y[:, :sel.sum()]
        z = sol.y[:, -1]
    x, s, p = Z
    dh = np.array([g.output(xi - si, pi_) for xi, si, pi_ in zip(x, s, p)])
    d = np.array([d_fun(t) for t in t_eval])
    return t_eval, x, s, p, dh, d


def _identity_residual(dt, t_end=3.0):
    """The DIGITAL observer (the tick's kernels observer_correct/commit, channel 0) fed exact
    samples x_k of the plant x' = F(t, x) + d(t), integrated independently (DOP853,
    rtol 1e-12), and F(t_k, x_k). (17), pi' = d - d_hat, integrated over a tick:
    (pi_{k+1} - pi_k)/dt = (1/dt) int d dt - (d_hat_k + d_hat_{k+1})/2 + O(dt^2)
    (trapezoid of F and d_hat; int d in closed form). Returns the residual's max and
    the max of |d - d_hat| (so that the check is not vacuous)."""
    d_fun = lambda t: 0.6 * math.sin(2.0 * t) + 0.3 * math.cos(5.0 * t)  # noqa: E731
    d_int = lambda t: -0.3 * math.cos(2.0 * t) + 0.06 * math.sin(5.0 * t)  # noqa: E731
    n = int(round(t_end / dt))
    t = np.arange(n + 1) * dt
    sol = solve_ivp(lambda tt, x: [F_known(tt, x[0]) + d_fun(tt)], (0.0, t_end), [0.2],
                    method="DOP853", rtol=1e-12, atol=1e-14, t_eval=t)
    x = sol.y[0]
    obs = Observer(G)
    pi, dh = np.empty(n + 1), np.empty(n + 1)
    for k in range(n + 1):
        f = F_known(t[k], x[k])
        dh[k] = obs.correct(0, x[k], f, dt)
        obs.commit(0, x[k], f)
        pi[k] = obs.pi(0)
        assert pi[k] == x[k] - obs.field("s", 0)
    lhs = np.diff(pi) / dt
    rhs = np.array([(d_int(t[k + 1]) - d_int(t[k])) / dt for k in range(n)]) \
        - 0.5 * (dh[:-1] + dh[1:])
    d = np.array([d_fun(tt) for tt in t])
    return np.max(np.abs(lhs - rhs)), np.max(np.abs(d - dh))


def test_identity_17_pi_dot_equals_d_minus_dhat():
    """(17) on the observer's own code path (see _identity_residual): the residual is
    second order in the tick. Measured 5.1e-4 at 100 Hz, 1.25e-4 at 200 Hz, 3.1e-5 at
    400 Hz (ratios 4.12, 4.00) against |d - d_hat| up to 0.3: asserted < 1e-3 at 100 Hz
    and a ratio in (3, 5). A wrong weight or drift in Heun's step (e.g. both ends' drift taken at the
    old state) leaves an O(dt) or O(1) residual and fails it; so does an s that does not
    follow D + F."""
    r100, big = _identity_residual(0.01)
    r200, _ = _identity_residual(0.005)
    assert big > 0.05                      # the check is not vacuous
    assert r100 < 1e-3
    assert 3.0 < r100 / r200 < 5.0


@pytest.mark.parametrize("pi, p", [(0.0, 0.0), (0.3, 0.0), (-2.0, 0.0), (0.05, 1.2),
                                   (-0.4, 0.7), (3.0, 2.5)])
def test_observer_output_and_bound_rate_are_the_papers_15_16(pi, p):
    """D(pi, p_hat) and p_hat' against (15)-(16) written out by hand with the paper's
    gains (54), at small and large pi (the cubic term matters there: 0.5 pi^3 = 13.5 at
    pi = 3) and with a non-zero bound. Same arithmetic: tolerance 1e-12 relative."""
    l1, l2, l3, eps, delta, a, b = 10.0, 0.5, 0.5, 0.5, 0.5, 10.0, 0.01
    D = (l1 * pi + l2 * pi / math.sqrt(pi * pi + (eps / l2) ** 2) + l3 * pi ** 3
         + p * math.tanh(p * pi / delta))
    assert G.output(pi, p) == pytest.approx(D, rel=1e-12, abs=1e-15)
    assert G.bound_rate(pi, p) == pytest.approx(abs(pi) - a * p - b * p ** 3, rel=1e-12,
                                                 abs=1e-15)


def test_default_gains_are_the_papers_54():
    """ObserverGains() is the paper's (54): lambda = 10, 0.5, 0.5, eps = delta = 0.5,
    sigma1/n = 10, sigma2/n^2 = 0.01 (the tests above use these defaults)."""
    g = ObserverGains()
    assert (g.l1, g.l2, g.l3, g.eps, g.delta, g.a, g.b) == (10.0, 0.5, 0.5, 0.5, 0.5, 10.0, 0.01)


@pytest.mark.parametrize("d0", [0.8, -2.7, 5.0])
def test_constant_disturbance_converges(d0):
    """Constant d from t = 0: d_hat -> d. Linear prediction |d - d_hat| = |d0| e^{-10.5 t},
    i.e. 2e-14 |d0| at 3 s; the tolerance 1e-9 |d0| leaves room for the nonlinear terms and
    the solver (rtol 1e-12). p_hat settles at |pi|/a (small, bounded)."""
    t, x, s, p, dh, d = simulate(lambda t: d0, 4.0)
    late = t >= 3.0
    assert np.max(np.abs(dh[late] - d0)) < 1e-9 * abs(d0)
    assert np.all(np.isfinite(p)) and np.max(p) < 0.1 * abs(d0)


@pytest.mark.parametrize("d0", [1.0, -2.7, 5.0])
def test_step_disturbance_within_2pct_in_under_1s(d0):
    """A step of d at t = 1 s (d0 = -2.7 rad/s^2 is the size of d3's jump at the paper's
    fault): d_hat within 2 % of d0 for good in under 1 s. Linear prediction
    ln(50)/10.5 = 0.373 s; the cubic term only speeds up larger steps."""
    t_step = 1.0
    d_fun = lambda t: d0 if t >= t_step else 0.0  # noqa: E731
    t, x, s, p, dh, d = simulate(d_fun, 4.0, breaks=(t_step,))
    post = t >= t_step
    out = np.nonzero(np.abs(dh[post] - d0) > 0.02 * abs(d0))[0]
    t_settle = t[post][out[-1] + 1] - t_step
    assert t_settle < 1.0
    # and it is about the linear prediction (within 15 %: the l2 and cubic terms)
    assert t_settle == pytest.approx(math.log(50.0) / LAM, rel=0.15)


def test_sinusoidal_disturbance_tracked_like_first_order_filter():
    """d = A sin(w t): d_hat behaves as lam/(s + lam) d, so the steady error amplitude is
    A w/sqrt(w^2 + lam^2): 0.187 A at w = 2 rad/s, 0.019 A at w = 0.2 rad/s. After 2 s
    (transient e^{-21} gone) the measured error matches that prediction within 1 %
    (measured 0.04 % and 0.001 %: at |pi| <= A/lam ~ 0.1 the l2 and cubic terms are
    nearly linear and p_hat ~ 0.01 adds ~p_hat^2/delta = 2e-4 to the gain)."""
    A = 1.0
    for w in (2.0, 0.2):
        t_end = 2.0 + 2 * (2 * math.pi / w)
        t, x, s, p, dh, d = simulate(lambda t: A * math.sin(w * t), t_end)  # noqa: B023 (simulate calls it before the loop moves on)
        late = t >= 2.0
        err = np.max(np.abs(dh[late] - d[late]))
        pred = A * w / math.sqrt(w * w + LAM * LAM)
        assert err == pytest.approx(pred, rel=0.01)
        assert np.max(p) < 0.05


def _digital(Z_x, t_k, dt, g=G):
    """The digital observer (channel 0) fed the exact samples x_k and F(t_k, x_k)."""
    obs = Observer(g)
    out = []
    for t, x in zip(t_k, Z_x):
        f = F_known(t, x)
        out.append(obs.correct(0, x, f, dt))
        obs.commit(0, x, f)
    return np.array(out)


def test_digital_observer_matches_fine_reference():
    """Heun at 100 Hz against the continuous observer (DOP853, rtol 1e-12) on the same
    exact plant samples, d = 0.6 sin 2t + a unit step at 1 s (on a tick). Heun's global
    error is O((lam dt)^2): measured 4.5e-4 at 100 Hz against |d| up to 1.6, so the
    tolerance is 1e-3 (0.06 % of the signal); halving the rate must multiply the error by
    about 4 (second order: between 3 and 5)."""
    d_fun = lambda t: 0.6 * math.sin(2.0 * t) + (1.0 if t >= 1.0 else 0.0)  # noqa: E731
    T = 6.0
    t_fine = np.arange(int(round(T / 0.01)) + 1) * 0.01
    t, x, s, p, dh_ref, d = simulate(d_fun, T, breaks=(1.0,), t_eval=t_fine)
    errs = {}
    for m, dt in ((1, 0.01), (2, 0.02)):
        dig = _digital(x[::m], t[::m], dt)
        errs[dt] = np.max(np.abs(dig - dh_ref[::m]))
    assert errs[0.01] < 1e-3
    assert 3.0 < errs[0.02] / errs[0.01] < 5.0


def test_digital_adaptive_bound_matches_fine_reference():
    """The digital p_hat (16) against the continuous one on the same exact plant samples
    (as above; d = 0.6 sin 2t + a unit step at 1 s). p_hat' = |pi| - a p - b p^3 is
    integrated with Heun like s: second order. Measured max |p_dig - p_ref| 6.6e-6 at
    100 Hz and 3.0e-5 at 50 Hz (ratio 4.5) against p up to 0.0150 (at 4.12 s): asserted
    < 3e-5 (0.2 % of the peak) and a ratio in (3, 6); p_hat peaks after the step."""
    d_fun = lambda t: 0.6 * math.sin(2.0 * t) + (1.0 if t >= 1.0 else 0.0)  # noqa: E731
    T = 6.0
    t_fine = np.arange(int(round(T / 0.01)) + 1) * 0.01
    t, x, s, p_ref, dh_ref, d = simulate(d_fun, T, breaks=(1.0,), t_eval=t_fine)
    errs = {}
    for m, dt in ((1, 0.01), (2, 0.02)):
        obs = Observer(G)
        pd = []
        for tk, xk in zip(t[::m], x[::m]):
            f = F_known(tk, xk)
            obs.correct(0, xk, f, dt)
            obs.commit(0, xk, f)
            pd.append(obs.field("p_hat", 0))
        errs[dt] = np.max(np.abs(np.array(pd) - p_ref[::m]))
    assert p_ref.max() > 0.005 and t[np.argmax(p_ref)] > 1.0
    assert errs[0.01] < 3e-5
    assert 3.0 < errs[0.02] / errs[0.01] < 6.0


def test_digital_observer_first_tick_and_reset():
    """The first correct() starts at the measurement: d_hat = 0 (returned and stored: the
    tick's diagnostics read it), pi = 0, whatever a previous flight left in the state."""
    obs = Observer(G)
    for name in ("s", "p_hat", "d_hat"):
        get(obs.state, name)[0] = 5.0          # whatever a previous flight left
    assert obs.correct(0, 0.3, 1.0, 0.01) == 0.0
    assert (obs.field("d_hat", 0), obs.field("p_hat", 0), obs.field("s", 0)) == (0.0, 0.0, 0.3)
    obs.commit(0, 0.3, 1.0)
    assert obs.pi(0) == 0.0
    d = obs.correct(0, 0.32, 1.0, 0.01)
    assert d != 0.0 and obs.field("d_hat", 0) == d      # the stored estimate is the returned one


def test_gains_validation():
    with pytest.raises(ValueError, match="l1"):
        ObserverGains(l1=0.0)
    with pytest.raises(ValueError, match="a"):
        ObserverGains(a=-1.0)


@pytest.fixture(scope="module")
def closed_loop_runs(paper_continuous, paper_digital, paper_continuous_second):
    """The session's paper flights (tests/conftest.py), shared with test_closed_loop_ideal."""
    return (paper_continuous, paper_digital, paper_continuous_second)


@pytest.mark.slow
def test_closed_loop_p_hat_bounded_and_small(closed_loop_runs):
    """Paper scenario on the ideal plant (fault p1 = 0.7, b = 0.07 rad at 20 s): the adaptive
    bounds stay >= 0 (p_hat' >= -a p_hat - b p_hat^3 from p_hat(0) = 0) and below 0.05
    (jsbsim-facts.md: the observer then acts nearly like a linear one, pole 10.5 1/s).
    Measured max p_hat3 = 0.0249 (continuous and 100 Hz)."""
    for r in closed_loop_runs:
        p = r["p_hat"]
        assert np.all(np.isfinite(p))
        assert p.min() >= -1e-12
        assert p.max() < 0.05


@pytest.mark.slow
def test_closed_loop_d3_estimate_after_fault(closed_loop_runs):
    """d3 (pitch channel) jumps to ~ -2.6 rad/s^2 at the fault; the continuous d3_hat is
    within 6 % of d3 from 0.4 s after the fault on (measured 5.2 % at 20.4 s, 1.3 % at
    20.5 s, 0.3 % at 21 s; jsbsim-facts.md: within 5 % after ~0.4 s)."""
    r = closed_loop_runs[0]
    t, d3, d3h = r["t_s"], r["d_true"][:, 2], r["d_hat"][:, 2]
    assert -3.0 < d3[t >= 21.0].mean() < -2.3
    sel = t >= 20.4 - 1e-9
    assert np.max(np.abs(d3h[sel] - d3[sel]) / np.abs(d3[sel])) < 0.06
    pre = (t > 5.0) & (t < 20.0)
    assert np.max(np.abs(d3[pre])) < 1e-9  # no disturbance on the pitch channel before
