"""Sign-function (first-order sliding-mode) disturbance observer: the paper's ref. [31] class.

Remark 9 of the paper says what [31] is: an observer of the same structure as (14)-(15)
whose switching term is a sign function with a gain that must exceed the (known in
advance) bound of the disturbance, where the paper puts its adaptive p_hat tanh(.) term.
The standard form of that observer, implemented here, is, for each channel i = 1, 2, 3
(F_i = f_i + g_i x_{i+1} the model drift, x4 = u0):

    pi_i   = x_i - s_i
    d_hat_i = l_i pi_i + k_i sign(pi_i)
    s_i'   = F_i + d_hat_i                      so that   pi_i' = d_i - l_i pi_i - k_i sign(pi_i)

Needs in advance: a bound D_i >= |d_i| (choose k_i > D_i: then pi_i reaches 0 in a finite
time <= |pi_i(0)| / (k_i - D_i) and stays there; d_hat_i equals d_i in the equivalent-
control sense only), and a bound L_i >= |d_i'| to size the boundary layer (below).

Digital implementation (why it does not chatter). A sign evaluated at the sampled pi and
integrated forward makes pi oscillate around 0 with amplitude ~ k dt and d_hat switch
between +-k at every tick. Instead each tick is ONE IMPLICIT (backward) EULER STEP of the
correction term, the known drift integrated with the trapezoid rule (held command, both
ends, as controller/observer.py does):

    a_k = x_k - s_{k-1} - dt (F_{k-1} + F_k) / 2         (the "predicted" pi)
    solve  (1 + l dt) pi_k + k dt sigma(pi_k) = a_k       for pi_k   (unique: monotone)
    s_k = x_k - pi_k,        d_hat_k = l pi_k + k sigma(pi_k) = (a_k - pi_k) / dt

with sigma the set-valued sign (phi = 0) or its boundary-layer version sat(pi/phi)
(phi > 0, linear for |pi| <= phi). Closed form, c = 1 + l dt, w = k dt:

    |a| <= c phi + w :  pi = a / (c + w/phi)   (phi = 0: pi = 0, sigma = a/w in [-1, 1])
    otherwise         :  pi = (a - w sign(a)) / c,   sigma = sign(a)

Properties (a_k - pi_{k-1} = dt * dbar_k, dbar_k the mean of d over the step plus the
trapezoid error of the drift; |dbar| <= D < k, |dbar_k - dbar_{k-1}| <= L dt):
- outside the layer |pi| falls by at least (k - D) dt per tick: the layer (phi = 0: the
  sliding set pi = 0) is reached within (|pi_0| - phi) / ((k - D) dt) ticks and is
  invariant (it needs only D <= l phi + k);
- phi = 0: in sliding d_hat_k = dbar_k exactly (no chattering), so
  |d_hat_k - d(t_k)| <= L dt / 2;
- phi > 0: in the layer d_hat_k = rho d_hat_{k-1} + (1 - rho) dbar_k, a first-order
  low-pass with pole lam = l + k/phi (rho = 1/(1 + lam dt)), so after its transient
  |d_hat_k - d(t_k)| <= L / lam + L dt / 2   (`SignObserverGains.error_bound`).

The boundary layer is a design choice, documented as such: it trades the deadbeat
(finite-difference) estimate of phi = 0 for a bandwidth lam, which matters when the plant
has unmodelled actuator lag or sensor noise (on JSBSim, with its 0.05 s servo, phi -> 0
makes the ELEVATOR chatter although the observer itself does not: docs/baselines.md).
Default design rule (docs/baselines.md):
- k = (0.2 rad/s, 0.2 rad/s, 6 rad/s^2): the bounds known in advance. k3 covers the
  fault envelope designed for, |d3| <= |g3| ((1 - p1) |de0|max + |b_f1|) with p1 >= 0.5,
  |b_f1| <= 0.1 rad, |de0| <= 25 deg: 16 x 0.32 = 5.1 rad/s^2 at 25 m/s, plus margin;
  k1, k2 cover the calm/turbulent-air d1, d2 seen on the ideal and JSBSim plants;
- l = 0: the pure sliding-mode form, d_hat = k sat(pi/phi), |d_hat| <= k always;
- phi = k / 10.5: the in-layer pole k/phi = 10.5 1/s equals the small-signal pole
  lambda_i1 + lambda_i2^2/eps_i of the paper's observer with its gains (54), so that the
  two observers differ by their nonlinear parts only.

The step is the kernel `sign_observer_step` (with `sign_implicit_step`) below; the tick
(controller/observer.py: `observer_correct`) runs it on the same named state as the adaptive
observer (`ObserverState`; `p_hat` is NaN, this observer has no adaptive bound), so the
backstepping laws can swap observers.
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
