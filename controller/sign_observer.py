"""Sign-function (first-order sliding-mode) disturbance observer: the paper's ref. [31] class.

Remark 9 of the paper: an observer of the structure of (14)-(15) whose switching term is a
sign function with a gain above the (known in advance) bound of the disturbance, where the
paper puts its adaptive p_hat tanh(.) term. For each channel i = 1, 2, 3 (F_i = f_i +
g_i x_{i+1} the model drift, x4 = u0):

    pi_i    = x_i - s_i
    d_hat_i = l_i pi_i + k_i sign(pi_i)
    s_i'    = F_i + d_hat_i          so that   pi_i' = d_i - l_i pi_i - k_i sign(pi_i)

Digital implementation: each tick is one implicit (backward) Euler step of the correction
term with the drift integrated by the trapezoid rule, solved in closed form
(`sign_implicit_step`), with sigma the set-valued sign (phi = 0) or its boundary-layer
version sat(pi/phi): no chattering. Its properties, the error bounds and the default
design rule (k, l, phi): docs/baselines.md ("How controller/sign_observer.py works").

The step is the kernel `sign_observer_step`; the tick (controller/observer.py:
`observer_correct`) runs it on the same named state as the adaptive observer
(`ObserverState`; `p_hat` is NaN), so the backstepping laws can swap observers.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ftcbed.controller.record import record_of
from ftcbed.fdm.jit import kernel


def _finite_triple(name: str, v) -> None:
    if not (isinstance(v, tuple) and len(v) == 3
            and all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
                    for x in v)):
        raise ValueError(f"{name}: must be a list of 3 finite numbers, got {v!r}")


@dataclass(frozen=True, slots=True)
class SignObserverGains:
    """Per-channel gains (channel 1: rad/s, 2: rad/s, 3: rad/s^2 for k; x_i units for phi).

    k: switching gains, must exceed the bound of |d_i| (known in advance).
    l: linear gains, 1/s.  phi: boundary-layer widths (0 = the exact set-valued sign).
    """

    k: tuple[float, float, float] = (0.2, 0.2, 6.0)
    l: tuple[float, float, float] = (0.0, 0.0, 0.0)
    phi: tuple[float, float, float] = (0.2 / 10.5, 0.2 / 10.5, 6.0 / 10.5)

    def __post_init__(self):
        for name in ("k", "l", "phi"):
            _finite_triple(name, getattr(self, name))
        if not all(x > 0.0 for x in self.k):
            raise ValueError(f"k: switching gains must be > 0 (they bound |d_i|), got {self.k}")
        if not all(x >= 0.0 for x in self.l):
            raise ValueError(f"l: must be >= 0, got {self.l}")
        if not all(x >= 0.0 for x in self.phi):
            raise ValueError(f"phi: boundary layers must be >= 0 (0 = exact sign), got {self.phi}")

    def layer_pole(self, i: int) -> float:
        """In-layer pole lam_i = l_i + k_i/phi_i (1/s); inf for phi = 0 (deadbeat)."""
        return math.inf if self.phi[i] == 0.0 else self.l[i] + self.k[i] / self.phi[i]

    def error_bound(self, i: int, rate_bound: float, dt_s: float) -> float:
        """Ultimate bound of |d_hat_i - d_i| at the ticks once pi_i is in the layer, for
        |d_i'| <= rate_bound: L/lam + L dt/2 (phi = 0: L dt/2). Excludes the drift's
        trapezoid error (zero when F is constant over the step)."""
        lam = self.layer_pole(i)
        return rate_bound * ((0.0 if math.isinf(lam) else 1.0 / lam) + 0.5 * dt_s)

    def reach_time_s(self, i: int, pi0: float, d_bound: float) -> float:
        """Upper bound of the time for |pi_i| to enter the layer from pi0, |d_i| <= d_bound < k_i."""
        if not d_bound < self.k[i]:
            return math.inf
        return max(abs(pi0) - self.phi[i], 0.0) / (self.k[i] - d_bound)


#: the sign observer's gains as the kernels read them (k, l, phi: one entry per channel)
SignGains = record_of(SignObserverGains, name="SignGains")


@kernel
def sign_implicit_step(a, l, k, phi, dt_s):
    """Solve (1 + l dt) pi + k dt sigma(pi) = a for pi (the closed form above). Returns
    (pi, sigma), pi in the unit of x_i, sigma in [-1, 1]."""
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
    """One tick of one channel: from s0 (the last tick, drift F_(k-1) = drift_prev) to the
    new measurement x (drift F_k = drift_now), the implicit step above. Returns (s, sigma,
    d_hat), d_hat in the unit of x_i per s."""
    a = x - s0 - 0.5 * dt_s * (drift_prev + drift_now)
    pi, sig = sign_implicit_step(a, l, k, phi, dt_s)
    return x - pi, sig, (a - pi) / dt_s
