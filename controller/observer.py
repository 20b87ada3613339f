"""The paper's disturbance observer with an adaptive bound, (14)-(16).

For each channel i = 1, 2, 3 (x4 = u0):

    pi_i  = x_i - s_i
    D_i   = l1 pi + l2 sat(pi; l2, eps) + l3 pi^3 + p_hat tanh(p_hat pi / delta)
    d_hat = D_i
    s_i'  = D_i + F_i,                 F_i = f_i + g_i x_{i+1}
    p_hat'= |pi| - a p_hat - b p_hat^3  a = sigma1/n, b = sigma2/n^2

so that pi' = d - d_hat (17). The observer is not stiff (pole ~ l1 + l2^2/eps =
10.5 1/s with the paper's gains); the digital version integrates it with Heun's
method (explicit trapezoid, 2nd order) over each control period, the drift F held
with the command that acted over the period and evaluated at both ends.

The equations are the kernels `observer_output` (15), `bound_rate` (16) and
`observer_heun` / `observer_correct` ((14) and (16) over one tick) in
controller/kernels.py; this module holds the gains and the observer's named state,
`ObserverState`, which the kernels read and write (one record for the three channels,
the adaptive observer and the sign observer of controller/sign_observer.py).
"""
from __future__ import annotations

from dataclasses import dataclass

from ftcbed.controller import kernels
from ftcbed.controller.record import record, record_of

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


#: the adaptive observer's gains as the kernels read them: ObserverGains' fields, one entry
#: per channel (`g.l1[i]`)
AdaptiveGains = record_of(ObserverGains, channels=3, name="AdaptiveGains")


def observer_output(pi: float, p_hat: float, g: ObserverGains) -> float:
    """D_i(pi, p_hat) of (15) with the gains g: the kernel
    ftcbed.controller.kernels.observer_output (units of x_i')."""
    return kernels.observer_output(pi, p_hat, g.l1, g.l2, g.l3, g.eps, g.delta)


def bound_rate(pi: float, p_hat: float, g: ObserverGains) -> float:
    """p_hat' of (16) with the gains g (the kernel ftcbed.controller.kernels.bound_rate)."""
    return kernels.bound_rate(pi, p_hat, g.a, g.b)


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
