"""Reference prefilters: the paper's first-order 5/(s+5) and the critically damped
second-order option, both discretised exactly for a reference held over the period (ZOH)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ftcbed.controller.prefilter import Prefilter

W = 5.0  # rad/s, the paper's (55)


def analytic(kind, t, u, x0, v0=0.0, w=W):
    """Step response from (x0, v0) to a constant input u after time t."""
    e = math.exp(-w * t)
    if kind == "first_order":
        x = u + (x0 - u) * e
        return x, w * (u - x)
    e0 = x0 - u
    c = v0 + w * e0
    return u + (e0 + c * t) * e, (v0 - w * c * t) * e


@pytest.mark.parametrize("kind", ["first_order", "second_order"])
@pytest.mark.parametrize("dt", [0.001, 0.01, 0.02])
def test_exact_discretisation_equals_analytic_step_response(kind, dt):
    """From x1c(0) = gamma(0) = 0.02 rad, y_d = 3 deg: every tick equals the analytic step
    response at t_k to 1e-12 (rad, rad/s; the recursion's round-off is ~1e-16 per step,
    k <= 2000 steps). For first_order the returned derivative is w (y_d - x1c)."""
    u, x0 = math.radians(3.0), 0.02
    pf = Prefilter(kind, W)
    n = int(round(2.0 / dt))
    for k in range(n + 1):
        x, v = pf.update(u, dt, x0)
        xa, va = analytic(kind, k * dt, u, x0)
        assert abs(x - xa) < 1e-12
        assert abs(v - va) < 1e-12


@pytest.mark.parametrize("kind", ["first_order", "second_order"])
def test_exact_across_a_step_of_the_reference(kind):
    """3 deg -> 5 deg at 20 s at 100 Hz: after the step the ticks follow the analytic
    response restarted from the state at 20 s (1e-12)."""
    dt = 0.01
    pf = Prefilter(kind, W)
    u1, u2 = math.radians(3.0), math.radians(5.0)
    x20 = v20 = None
    for k in range(int(round(25.0 / dt)) + 1):
        t = k * dt
        u = u1 if k < 2000 else u2
        x, v = pf.update(u, dt, 0.0)
        if k == 2000:
            x20 = x
            v20 = pf.v
            xa, _ = analytic(kind, 20.0, u1, 0.0)
            assert abs(x - xa) < 1e-12  # the state at 20 s still comes from the old input
        if k > 2000:
            xa, va = analytic(kind, t - 20.0, u2, x20, v20)
            assert abs(x - xa) < 1e-12 and abs(v - va) < 1e-12


def test_first_order_derivative_jumps_second_order_is_continuous():
    """At a step Dy of y_d the first-order derivative jumps by w Dy (what filter (37)
    turns into the elevator spike); the second-order derivative x1c' is a state, equal
    to its value before the step at the step tick, and changes over a period by at most
    w^2 |Dy| dt (bound on |x1c''| = |w^2 (y_d - x1c) - 2 w x1c'| for a settled filter),
    i.e. it is continuous as dt -> 0."""
    dt = 0.01
    dy = math.radians(2.0)
    out = {}
    for kind in ("first_order", "second_order"):
        pf = Prefilter(kind, W)
        vs = []
        for k in range(3000):
            u = math.radians(3.0) + (dy if k >= 2000 else 0.0)
            vs.append(pf.update(u, dt, math.radians(3.0))[1])
        out[kind] = np.array(vs)
    v1, v2 = out["first_order"], out["second_order"]
    assert v1[2000] - v1[1999] == pytest.approx(W * dy, rel=1e-9)
    assert v2[2000] == v2[1999]
    assert np.max(np.abs(np.diff(v2))) <= W * W * dy * dt * (1 + 1e-9)
    for dt_f in (1e-3, 1e-4):  # the increment at the step shrinks with dt
        pf = Prefilter("second_order", W)
        pf.update(math.radians(3.0), dt_f, math.radians(3.0))
        a = pf.update(math.radians(5.0), dt_f, 0.0)[1]
        b = pf.update(math.radians(5.0), dt_f, 0.0)[1]
        assert abs(b - a) <= W * W * dy * dt_f * (1 + 1e-9)


def test_starts_at_measured_gamma_at_rest_and_derivative_form():
    pf = Prefilter("second_order", W)
    x, v = pf.update(math.radians(3.0), 0.01, 0.0123)
    assert (x, v) == (0.0123, 0.0)
    assert pf.derivative(0.1, 0.0, 0.0) == (0.0, W * W * 0.1)
    pf1 = Prefilter("first_order", W)
    assert pf1.update(0.1, 0.01, 0.02) == (0.02, W * (0.1 - 0.02))
    assert pf1.derivative(0.1, 0.0, 0.0) == (W * 0.1, 0.0)


def test_validation():
    with pytest.raises(ValueError, match="kind"):
        Prefilter("third_order")
    with pytest.raises(ValueError, match="bandwidth"):
        Prefilter("first_order", 0.0)


@pytest.mark.parametrize("kind", ["first_order", "second_order"])
def test_continuous_derivative_integrates_to_the_analytic_step_response(kind):
    """The right-hand side `derivative` (what the continuous reference integrates) is the
    filter's ODE: integrated by DOP853 (rtol 1e-12) from (x0, v0) = (0.02, -0.03) towards
    y_d = 3 deg for 0.1 .. 2 s it gives the analytic step response to 1e-9 (rad, rad/s);
    for first_order the second component is 0 (no state)."""
    from scipy.integrate import solve_ivp
    u, x0, v0 = math.radians(3.0), 0.02, (-0.03 if kind == "second_order" else 0.0)
    pf = Prefilter(kind, W)
    ts = [0.1, 0.5, 1.0, 2.0]
    sol = solve_ivp(lambda t, y: pf.derivative(u, y[0], y[1]), (0.0, 2.0), [x0, v0],
                    method="DOP853", rtol=1e-12, atol=1e-14, t_eval=ts)
    for k, t in enumerate(ts):
        xa, va = analytic(kind, t, u, x0, v0)
        assert sol.y[0, k] == pytest.approx(xa, abs=1e-9)
        if kind == "second_order":
            assert sol.y[1, k] == pytest.approx(va, abs=1e-9)
        else:
            assert pf.derivative(u, sol.y[0, k], 0.0) == (pytest.approx(va, abs=1e-9), 0.0)


def test_default_is_the_papers_55_and_the_state_is_readable():
    """Prefilter() is (55): first order at 5 rad/s, tick for tick; x and v read the state
    the last update left (x = the returned x1c; v = 0 for first_order)."""
    a, b = Prefilter(), Prefilter("first_order", 5.0)
    for _ in range(50):
        ya = a.update(math.radians(3.0), 0.01, 0.01)
        assert ya == b.update(math.radians(3.0), 0.01, 0.01)
        assert a.x == ya[0]
        assert a.v == 0.0
    s = Prefilter("second_order", W)
    for _ in range(50):
        x, v = s.update(math.radians(3.0), 0.01, 0.0)
        assert (s.x, s.v) == (x, v)


_SERIES_CHILD = '''
import math, sys
import numpy as np
from ftcbed.controller.prefilter import Prefilter, prefilter_series
from ftcbed.fdm import jit
rng = np.random.default_rng(26)
bad = 0
for kind in ("first_order", "second_order"):
    for trial in range(40):
        y = np.repeat(rng.uniform(-0.3, 0.3, 30), rng.integers(1, 60, 30))
        if trial % 4 == 1:
            y[rng.integers(0, y.size)] = [np.nan, np.inf, -np.inf][trial % 3]
        x0, w, dt = float(rng.uniform(-0.2, 0.2)), float(rng.uniform(0.5, 20.0)), float(rng.choice([0.01, 0.002]))
        want = np.full(y.shape, np.nan)
        pre = Prefilter(kind, w)
        for k, y_k in enumerate(y.tolist()):
            if not math.isfinite(y_k):
                break
            want[k] = pre.update(y_k, dt, x0)[0]
        got = prefilter_series(y, kind, w, x0, dt)
        bad += got.tobytes() != want.tobytes()
print(jit.backend().split()[0], bad)
'''


@pytest.mark.parametrize("jit_mode, backend", [("1", "numba"), ("0", "python")])
def test_a_whole_series_in_one_call_gives_the_bits_of_update_after_update(jit_mode, backend):
    """prefilter_series (the metrics' common reference: one kernel call over the series)
    equals Prefilter.update called for each command in turn, bit for bit, with compiled
    and with Python kernels, both kinds, a series cut by a NaN or an infinity (NaN from
    there on)."""
    import os
    import subprocess
    import sys
    from pathlib import Path
    env = dict(os.environ, FTCBED_JIT=jit_mode,
               PYTHONPATH=str(Path(__file__).resolve().parent.parent))
    out = subprocess.run([sys.executable, "-c", _SERIES_CHILD], env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == [backend, "0"]


def test_a_series_starts_at_rest_and_stops_at_the_first_non_finite_command():
    """The first output is x0 (at rest), the next the exact first-order step
    u + (x0 - u) e^(-w dt) for the command u held over the period; NaN from a NaN on."""
    from ftcbed.controller.prefilter import prefilter_series
    got = prefilter_series([0.2, 0.2, math.nan, 0.2], "first_order", 5.0, 0.05, 0.01)
    assert got[0] == 0.05
    assert got[1] == pytest.approx(0.2 + (0.05 - 0.2) * math.exp(-0.05), rel=1e-15)
    assert np.isnan(got[2:]).all()
