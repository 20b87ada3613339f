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
"""
from __future__ import annotations

from dataclasses import dataclass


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


def observer_output(pi: float, p_hat: float, g: ObserverGains) -> float:
    """D_i(pi, p_hat): the disturbance estimate (units of x_i'); the formula is the kernel
    ftcbed.controller.kernels.observer_output."""
    from ftcbed.controller import kernels
    return kernels.observer_output(pi, p_hat, g.l1, g.l2, g.l3, g.eps, g.delta)


def bound_rate(pi: float, p_hat: float, g: ObserverGains) -> float:
    """p_hat' of (16) (the kernel ftcbed.controller.kernels.bound_rate)."""
    from ftcbed.controller import kernels
    return kernels.bound_rate(pi, p_hat, g.a, g.b)


class ObserverChannels:
    """What every three-channel observer here shares: the stored state of the last tick
    (x_prev, the drift F_i(x_k, u_k) acting until the next tick) and pi_i = x_i - s_i.
    Subclasses define the slots s, _x_prev, _drift_prev, _started and `correct`."""

    __slots__ = ()

    def commit(self, x: tuple[float, float, float], drift: tuple[float, float, float]) -> None:
        """Store the state and the drift F_i(x_k, u_k) that acts until the next tick."""
        self._x_prev = [x[0], x[1], x[2]]
        self._drift_prev = [drift[0], drift[1], drift[2]]
        self._started = True

    def pi(self, i: int) -> float:
        """Observer error pi_i = x_i - s_i at the last tick."""
        return self._x_prev[i] - self.s[i]


class DisturbanceObserver(ObserverChannels):
    """Three-channel observer; states s (3,) and p_hat (3,)."""

    __slots__ = ("gains", "s", "p_hat", "d_hat", "_x_prev", "_drift_prev", "_started")

    def __init__(self, gains: tuple[ObserverGains, ObserverGains, ObserverGains]):
        self.gains = gains
        self.reset()

    def reset(self) -> None:
        self.s = [0.0, 0.0, 0.0]
        self.p_hat = [0.0, 0.0, 0.0]
        self.d_hat = [0.0, 0.0, 0.0]
        self._x_prev = [0.0, 0.0, 0.0]
        self._drift_prev = [0.0, 0.0, 0.0]
        self._started = False

    def correct(self, i: int, x: float, drift_now: float, dt_s: float) -> float:
        """Advance channel i to the new measurement x_i; drift_now = F_i at the new
        state with the held command. Returns d_hat_i."""
        g = self.gains[i]
        if not self._started:
            self.s[i] = x
            self.p_hat[i] = 0.0
            self.d_hat[i] = 0.0
            return 0.0
        from ftcbed.controller import kernels
        s, p, d = kernels.observer_heun(self.s[i], self.p_hat[i], self._x_prev[i],
                                        self._drift_prev[i], x, drift_now, dt_s, g.l1, g.l2,
                                        g.l3, g.eps, g.delta, g.a, g.b)
        self.s[i], self.p_hat[i], self.d_hat[i] = s, p, d
        return d
