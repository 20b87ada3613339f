"""The paper's disturbance observer with an adaptive bound, (14)-(16).

For each channel i = 1, 2, 3 (x4 = u0):

    pi_i  = x_i - s_i
    D_i   = l1 pi + l2 sat(pi; l2, eps) + l3 pi^3 + p_hat tanh(p_hat pi / delta)   (15)
    d_hat = D_i
    s_i'  = D_i + F_i,                 F_i = f_i + g_i x_{i+1}                     (14)
    p_hat'= |pi| - a p_hat - b p_hat^3  a = sigma1/n, b = sigma2/n^2               (16)

so that pi' = d - d_hat (17). The observer is not stiff (its linearised pole is
l1 + l2^2/eps); the digital version integrates it with Heun's method (explicit trapezoid,
2nd order) over each control period, the drift F held with the command that acted over the
period and evaluated at both ends: `observer_heun`.

The tick's three channels (`observer_correct`, `observer_commit`) run on one named state,
`ObserverState`, for this observer and for the sign observer (controller/sign_observer.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ftcbed.controller.record import record, record_of
from ftcbed.controller.sign_observer import sign_observer_step
from ftcbed.controller.smooth_sign import sat
from ftcbed.controller.variants import OBS_ADAPTIVE
from ftcbed.fdm.jit import kernel

Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class ObserverGains:
    """Gains of one observer channel (the paper's (54): 10, 0.5, 0.5, 0.5, 0.5, 10, 0.01)."""

    l1: float = 10.0
    l2: float = 0.5
    l3: float = 0.5
    eps: float = 0.5
    delta: float = 0.5
    a: float = 10.0   # sigma1_i / n_i, 1/s
    b: float = 0.01   # sigma2_i / n_i^2

    def __post_init__(self):
        for k in ("l1", "l2", "eps", "delta"):
            if not getattr(self, k) > 0.0:
                raise ValueError(f"{k}: must be > 0")
        for k in ("l3", "a", "b"):
            if getattr(self, k) < 0.0:
                raise ValueError(f"{k}: must be >= 0")

    def output(self, pi: float, p_hat: float) -> float:
        """D_i(pi, p_hat) of (15) with these gains (units of x_i')."""
        return observer_output(pi, p_hat, self.l1, self.l2, self.l3, self.eps, self.delta)

    def bound_rate(self, pi: float, p_hat: float) -> float:
        """p_hat' of (16) with these gains."""
        return bound_rate(pi, p_hat, self.a, self.b)


#: the adaptive observer's gains as the kernels read them: ObserverGains' fields, one entry
#: per channel (`g.l1[i]`)
AdaptiveGains = record_of(ObserverGains, channels=3, name="AdaptiveGains")


@record
class ObserverState:
    """The three channels' state between ticks (entry i-1 is channel i).

    s: s_i of (14), units of x_i. p_hat: the adaptive bound of (16) (NaN for the sign
    observer). d_hat: the estimate D_i of (15), units of x_i'. sigma: the sign observer's
    sign value in [-1, 1]. x_prev: x_i at the last tick. drift_prev: the drift
    F_i = f_i + g_i x_(i+1) acting from the last tick until the next one (units of x_i')."""

    s: Vec3
    p_hat: Vec3
    d_hat: Vec3
    sigma: Vec3
    x_prev: Vec3
    drift_prev: Vec3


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
