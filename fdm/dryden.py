"""The Dryden turbulence model of MIL-F-8785C (and MIL-HDBK-1797), exactly discretised.

One concept: turbulence intensities and scale lengths from altitude and severity, the
analytic Dryden spectra, and exact sampled realisations of the forming filters on a
uniform time grid of the generator's own. Wind fields (steady wind, gusts, frames,
sampling by the plant) live in `fdm/wind.py`. Spectra, forming filters and derivations:
docs/wind.md.

Units: the specification is written in feet; the formulas are evaluated in ft (`*_ft`,
`*_fps`) exactly as printed, and every public result is SI (m, m/s, rad/s).
MIL-HDBK-1797 writes the v, w spectra with 2 L_v, 2 L_w and halves those scale lengths;
the two forms are the same spectra (`DrydenParameters.spectral_lengths_m` gives the
MIL-F-8785C lengths for both).

Forming filters (u: first order; v, w: second order; q_g: a lag of w' / V) are driven by
unit white noise with states scaled to unit variance. Every system is lower triangular (a
cascade), so its exact discretisation z[k+1] = Phi z[k] + L eps[k] (Phi = expm(A h),
L L^T = Qd from Van Loan's method) is run row by row; row i is discretised from the leading
(i+1)-state subsystem, so appending a state changes no bit of the states before it.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Literal, Sequence

import numpy as np

from ftcbed.fdm.array_cache import cached_arrays
from ftcbed.fdm.units import FT_M

Form = Literal["mil-f-8785c", "mil-hdbk-1797"]

# MIL-F-8785C figure 7: rms turbulence amplitude (ft/s) against altitude (ft), one row per
# probability of exceedance, 2e-1 (row 1) to 1e-6 (row 7) (row index = "severity", as in
# JSBSim's atmosphere/turbulence/milspec/severity).
EXCEEDANCE_ALTITUDES_FT: tuple[float, ...] = (
    500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0, 55000.0, 65000.0,
    75000.0, 80000.0)
EXCEEDANCE_SIGMA_FPS: dict[int, tuple[float, ...]] = {
    1: (3.2, 2.2, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    2: (4.2, 3.6, 3.3, 1.6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    3: (6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0),
    4: (8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0),
    5: (11.8, 13.0, 16.0, 15.1, 11.6, 9.7, 8.1, 8.2, 7.9, 4.9, 3.2, 2.1),
    6: (15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1),
    7: (18.7, 21.5, 28.4, 30.2, 30.7, 31.0, 25.2, 23.1, 17.5, 10.7, 8.4, 7.2),
}

LOW_ALTITUDE_FT = 1000.0     # low-altitude model at and below
HIGH_ALTITUDE_FT = 2000.0    # medium/high-altitude model at and above
MIN_ALTITUDE_FT = 10.0       # the low-altitude formulas are clipped here (as JSBSim does)
HIGH_SCALE_LENGTH_FT = 1750.0


def exceedance_sigma_mps(altitude_m: float, severity: int) -> float:
    """Medium/high-altitude rms intensity (MIL-F-8785C fig. 7), linear in altitude
    between the tabulated points, held beyond the table's ends."""
    if severity not in EXCEEDANCE_SIGMA_FPS:
        raise ValueError(f"severity: must be 1..7, got {severity!r}")
    h_ft = altitude_m / FT_M
    return float(np.interp(h_ft, EXCEEDANCE_ALTITUDES_FT, EXCEEDANCE_SIGMA_FPS[severity])) * FT_M


@dataclass(frozen=True, slots=True)
class DrydenParameters:
    """Intensities and scale lengths at one altitude, in the nomenclature of `form`.

    regime: 'low' (h <= 1000 ft), 'transition' (linear interpolation between the
    1000 ft low-altitude and 2000 ft medium/high-altitude values, MIL-F-8785C 3.7.3)
    or 'medium_high' (h >= 2000 ft). Low-altitude values use h clipped at 10 ft.
    """

    form: str
    regime: str
    altitude_m: float
    sigma_u_mps: float
    sigma_v_mps: float
    sigma_w_mps: float
    length_u_m: float
    length_v_m: float
    length_w_m: float

    @property
    def spectral_lengths_m(self) -> tuple[float, float, float]:
        """(L_u, L_v, L_w) of the MIL-F-8785C spectra (= 1797's (L_u, 2 L_v, 2 L_w))."""
        if self.form == "mil-hdbk-1797":
            return (self.length_u_m, 2.0 * self.length_v_m, 2.0 * self.length_w_m)
        return (self.length_u_m, self.length_v_m, self.length_w_m)


def _low_altitude_fps(h_ft: float, w20_fps: float) -> tuple[float, float, float, float]:
    """(sigma_u, sigma_w, L_u, L_w) in ft, ft/s: MIL-F-8785C figs. 10, 11 (h <= 1000 ft)."""
    h = max(h_ft, MIN_ALTITUDE_FT)
    k = 0.177 + 0.000823 * h
    sigma_w = 0.1 * w20_fps
    return sigma_w / k ** 0.4, sigma_w, h / k ** 1.2, h


def dryden_parameters(altitude_m: float, w20_mps: float, severity: int,
                      form: Form = "mil-f-8785c") -> DrydenParameters:
    """Intensities and scale lengths at `altitude_m` above ground.

    w20_mps (wind speed at 20 ft) sets the low-altitude intensity; severity (1..7, the
    exceedance-probability row of fig. 7) the medium/high-altitude one.
    """
    if form not in ("mil-f-8785c", "mil-hdbk-1797"):
        raise ValueError(f"form: must be 'mil-f-8785c' or 'mil-hdbk-1797', got {form!r}")
    if not math.isfinite(altitude_m):
        raise ValueError(f"altitude_m: must be finite, got {altitude_m!r}")
    if not (w20_mps >= 0.0 and math.isfinite(w20_mps)):
        raise ValueError(f"w20_mps: must be >= 0, got {w20_mps!r}")
    if severity not in EXCEEDANCE_SIGMA_FPS:
        raise ValueError(f"severity: must be 1..7, got {severity!r}")
    h_ft = altitude_m / FT_M
    w20_fps = w20_mps / FT_M
    if h_ft <= LOW_ALTITUDE_FT:
        regime = "low"
        su, sw, lu, lw = _low_altitude_fps(h_ft, w20_fps)
        sv, lv = su, lu
    else:
        s_high = exceedance_sigma_mps(altitude_m if h_ft >= HIGH_ALTITUDE_FT
                                      else HIGH_ALTITUDE_FT * FT_M, severity) / FT_M
        if h_ft >= HIGH_ALTITUDE_FT:
            regime = "medium_high"
            su = sv = sw = s_high
            lu = lv = lw = HIGH_SCALE_LENGTH_FT
        else:
            regime = "transition"
            f = (h_ft - LOW_ALTITUDE_FT) / (HIGH_ALTITUDE_FT - LOW_ALTITUDE_FT)
            su0, sw0, lu0, lw0 = _low_altitude_fps(LOW_ALTITUDE_FT, w20_fps)
            su = su0 + f * (s_high - su0)
            sw = sw0 + f * (s_high - sw0)
            sv = su
            lu = lu0 + f * (HIGH_SCALE_LENGTH_FT - lu0)
            lw = lw0 + f * (HIGH_SCALE_LENGTH_FT - lw0)
            lv = lu
    if form == "mil-hdbk-1797":      # L_u = 2 L_v = 2 L_w (same spectra, see module doc)
        lv, lw = lv / 2.0, lw / 2.0
    return DrydenParameters(form=form, regime=regime, altitude_m=altitude_m,
                            sigma_u_mps=su * FT_M, sigma_v_mps=sv * FT_M, sigma_w_mps=sw * FT_M,
                            length_u_m=lu * FT_M, length_v_m=lv * FT_M, length_w_m=lw * FT_M)


# ---------------------------------------------------------------- analytic spectra

def psd_u(omega_rad_s, sigma_mps: float, length_m: float, airspeed_mps: float):
    """One-sided Phi_u(w), (m/s)^2 per rad/s."""
    x = np.asarray(omega_rad_s, dtype=float) * length_m / airspeed_mps
    return sigma_mps ** 2 * (2.0 * length_m / (math.pi * airspeed_mps)) / (1.0 + x * x)


def psd_vw(omega_rad_s, sigma_mps: float, length_m: float, airspeed_mps: float):
    """One-sided Phi_v(w) or Phi_w(w) (MIL-F-8785C length), (m/s)^2 per rad/s."""
    x = np.asarray(omega_rad_s, dtype=float) * length_m / airspeed_mps
    return (sigma_mps ** 2 * (length_m / (math.pi * airspeed_mps))
            * (1.0 + 3.0 * x * x) / (1.0 + x * x) ** 2)


def psd_q(omega_rad_s, sigma_w_mps: float, length_w_m: float, airspeed_mps: float,
          wingspan_m: float):
    """One-sided Phi_q(w), (rad/s)^2 per rad/s."""
    w = np.asarray(omega_rad_s, dtype=float)
    tq = 4.0 * wingspan_m / (math.pi * airspeed_mps)
    return ((w / airspeed_mps) ** 2 / (1.0 + (tq * w) ** 2)
            * psd_vw(w, sigma_w_mps, length_w_m, airspeed_mps))


def sigma_q_rad_s(sigma_w_mps: float, length_w_m: float, airspeed_mps: float,
                  wingspan_m: float) -> float:
    """rms of q_g, closed form of integral_0^inf Phi_q dw (docs/wind.md):
    with a = V/L_w, c = 1/tau_q, sigma_q^2 = sigma_w^2 a c^2 I(a, c) / (pi V^2)."""
    a = airspeed_mps / length_w_m
    c = 1.0 / q_time_constant_s(wingspan_m, airspeed_mps)
    return math.sqrt(sigma_w_mps ** 2 * a * c * c * _integral_q(a, c)
                     / (math.pi * airspeed_mps ** 2))


def _integral_q(a: float, c: float) -> float:
    """I(a, c) = integral_0^inf w^2 (a^2 + 3 w^2) / ((a^2 + w^2)^2 (c^2 + w^2)) dw.

    Partial fractions in s = w^2: A/(a^2+s) + B/(a^2+s)^2 + C/(c^2+s) with
    C = c^2 (3c^2 - a^2)/d^2, B = 2 a^4/d, A = 3 - C, d = c^2 - a^2; then
    integral dw/(k^2+w^2) = pi/(2k), integral dw/(k^2+w^2)^2 = pi/(4k^3).
    """
    if abs(c - a) < 1e-6 * max(a, c):   # removable singularity: nudge (relative 1e-6)
        c = a * (1.0 + 1e-6)
    d = c * c - a * a
    C = c * c * (3.0 * c * c - a * a) / (d * d)
    B = 2.0 * a ** 4 / d
    A = 3.0 - C
    return A * math.pi / (2 * a) + B * math.pi / (4 * a ** 3) + C * math.pi / (2 * c)


# ---------------------------------------------------------------- exact discretisation

def discretise(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact (Phi, Qd) of dz = A z dt + B dW over a step h (Van Loan 1978)."""
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = B @ B.T
    M[n:, n:] = A.T
    from scipy import linalg  # lazy: scipy, optional heavy (the scenario schema loads without it)
    E = linalg.expm(M * h)
    Phi = E[n:, n:].T
    Qd = Phi @ E[:n, n:]
    return Phi, 0.5 * (Qd + Qd.T)


def stationary_covariance(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """P with A P + P A^T + B B^T = 0."""
    from scipy import linalg  # lazy: scipy, optional heavy (as above)
    P = linalg.solve_continuous_lyapunov(A, -(B @ B.T))
    return 0.5 * (P + P.T)


def _cholesky_last_row(S: np.ndarray) -> np.ndarray:
    return np.linalg.cholesky(S)[-1]


@functools.lru_cache(maxsize=128)
def _cascade_coefficients(a_bytes: bytes, b_bytes: bytes, n: int, m: int, h: float):
    """(Phi, L, L0) rows, each from its leading subsystem (cached: a build with the same
    parameters, e.g. another seed, reuses them; kept on disk by ftcbed.fdm.array_cache, so
    that a process that finds them there imports no scipy; keyed by this file's sha256,
    so that an edit of the code computing them misses)."""
    Phi, L, L0 = cached_arrays("dryden-cascade", (a_bytes, b_bytes, n, m, repr(h)),
                               ((n, n),) * 3,
                               lambda: _compute_coefficients(a_bytes, b_bytes, n, m, h),
                               libraries=("scipy", "numpy"), sources=(__file__,))
    for X in (Phi, L, L0):
        X.setflags(write=False)
    return Phi, L, L0


def _compute_coefficients(a_bytes: bytes, b_bytes: bytes, n: int, m: int, h: float):
    """(Phi, L, L0) computed (scipy.linalg's expm and Lyapunov solve, numpy's Cholesky)."""
    A = np.frombuffer(a_bytes).reshape(n, n)
    B = np.frombuffer(b_bytes).reshape(n, m)
    Phi = np.zeros((n, n))
    L = np.zeros((n, n))
    L0 = np.zeros((n, n))
    for i in range(n):
        Ai, Bi = A[:i + 1, :i + 1], B[:i + 1]
        Phi_i, Q_i = discretise(Ai, Bi, h)
        Phi[i, :i + 1] = Phi_i[i]
        L[i, :i + 1] = _cholesky_last_row(Q_i)
        L0[i, :i + 1] = _cholesky_last_row(stationary_covariance(Ai, Bi))
    # expm of a lower-triangular matrix is lower triangular: nothing above is kept.
    return Phi, L, L0


class ExactCascade:
    """Exact sampled realisation of a lower-triangular linear SDE on a uniform grid.

    Row i of (Phi, L, L0) comes from the leading (i+1)-state subsystem, so the first k
    states do not depend on any state appended after them, to the last bit.
    """

    def __init__(self, A: np.ndarray, B: np.ndarray, h: float):
        A = np.ascontiguousarray(A, dtype=float)
        B = np.ascontiguousarray(np.asarray(B, dtype=float).reshape(A.shape[0], -1))
        if np.any(np.triu(A, 1) != 0.0):
            raise ValueError("A must be lower triangular (a cascade)")
        self.n, self.h = A.shape[0], float(h)
        self.Phi, self.L, self.L0 = _cascade_coefficients(
            A.tobytes(), B.tobytes(), A.shape[0], B.shape[1], float(h))

    def run(self, eps: np.ndarray) -> np.ndarray:
        """States z[0..N] (shape (N+1, n)) from standard normals eps (shape (N+1, n)):
        z[0] = L0 eps[0] (stationary start), z[k+1] = Phi z[k] + L eps[k+1]."""
        return CascadeStream(self).next_block(eps)


def rows_dot(X: np.ndarray, v: np.ndarray) -> np.ndarray:
    """X @ v (X: (m, k), v: (k,)) with the same bits for every row whatever m is: numpy
    computes a one-row product as a plain dot and more rows with BLAS's gemv (which may
    fuse multiply-adds), so one row is computed as two."""
    if X.shape[0] == 1:
        return (np.concatenate([X, X]) @ v)[:1]
    return X @ v


def first_order_recursion(g: np.ndarray, a: float, z: float) -> tuple[list, float]:
    """(y, z_end) of y[k] = a y[k-1] + g[k] (g: shape (m,)) from the state z = a y[-1]:
    the bits of `scipy.signal.lfilter([1.0], [1.0, -a], g, zi=[z])`, whose loop (direct
    form II transposed, b padded to [1.0, 0.0]) is y = z + b0 x, z = x b1 - y a1, with
    b1 = 0.0 and a1 = -a, written here as it is (x*0.0 - y*(-a) is a*y but for the sign
    of a zero). A plain loop over Python floats: no scipy.signal import (docs/speed.md)."""
    a1 = -float(a)
    z = float(z)
    y_all: list[float] = []
    append = y_all.append
    for x in g.tolist():
        y = z + 1.0 * x
        z = x * 0.0 - y * a1
        append(y)
    return y_all, z


class CascadeStream:
    """An ExactCascade run a block of grid points at a time: `next_block(eps)` gives the
    states of the next eps.shape[0] points (the first block starts at z[0] = L0 eps[0]).
    The state carried across blocks (the last z and each row's filter state) makes the
    blocks, concatenated, the numbers of one `ExactCascade.run` over the whole grid, bit
    for bit; `state` / `restore` save and resume it."""

    def __init__(self, cascade: ExactCascade):
        self.c = cascade
        self._z_last: np.ndarray | None = None     # z of the last point given
        self._zf: list = [None] * cascade.n        # each row's recursion state after it

    @property
    def state(self) -> tuple:
        return (None if self._z_last is None else self._z_last.copy(), list(self._zf))

    def restore(self, state: tuple) -> None:
        z, zf = state
        self._z_last, self._zf = (None if z is None else z.copy()), list(zf)

    def next_block(self, eps: np.ndarray) -> np.ndarray:
        """States (shape (m, n)) of the next m = eps.shape[0] points from their standard
        normals eps (m, n)."""
        c = self.c
        eps = np.asarray(eps, dtype=float)
        m = eps.shape[0]
        z = np.empty((m, c.n))
        if m == 0:
            return z
        last = self._z_last             # None: this is the first block
        for i in range(c.n):
            a = c.Phi[i, i]
            if last is None:   # z[0] = L0 eps[0]; the steps from eps[1:]
                z0 = float(c.L0[i, :i + 1] @ eps[0, :i + 1])
                z[0, i] = z0
                steps, prev, zi, out = eps[1:], z[:-1], a * z0, z[1:, i]
            else:
                steps, zi, out = eps, self._zf[i], z[:, i]
                prev = np.concatenate([last[None, :], z[:-1]])
            if steps.shape[0] == 0:
                self._zf[i] = zi
                continue
            g = rows_dot(steps[:, :i + 1], c.L[i, :i + 1])
            for j in range(i):
                if c.Phi[i, j] != 0.0:
                    g = g + c.Phi[i, j] * prev[:, j]
            out[:], self._zf[i] = first_order_recursion(g, a, zi)
        self._z_last = z[-1].copy()
        return z


# ---------------------------------------------------------------- Dryden systems

SQRT3 = math.sqrt(3.0)


def u_system(sigma_mps: float, length_m: float, airspeed_mps: float):
    """(A, B, C): u = C z."""
    a = airspeed_mps / length_m
    A = np.array([[-a]])
    B = np.array([[math.sqrt(2.0 * a)]])
    C = np.array([sigma_mps])
    return A, B, C


def vw_system(sigma_mps: float, length_m: float, airspeed_mps: float):
    """(A, B, C) of the second-order v or w filter: v = C z (MIL-F-8785C length)."""
    a = airspeed_mps / length_m
    A = np.array([[-a, 0.0], [a, -a]])
    B = np.array([[math.sqrt(2.0 * a)], [0.0]])
    C = (sigma_mps / math.sqrt(2.0)) * np.array([SQRT3, 1.0 - SQRT3])
    return A, B, C


def append_lag_of_derivative(A: np.ndarray, B: np.ndarray, C: np.ndarray, gain: float,
                             tau_s: float):
    """Append y' = (-y + gain * (C z)') / tau_s: y = gain s/(1 + tau s) (C z).
    (C z)' = C A z + C B eta, so the new row is exact (no differencing)."""
    n = A.shape[0]
    A2 = np.zeros((n + 1, n + 1))
    A2[:n, :n] = A
    A2[n, :n] = gain * (C @ A) / tau_s
    A2[n, n] = -1.0 / tau_s
    B2 = np.zeros((n + 1, B.shape[1]))
    B2[:n] = B
    B2[n] = gain * (C @ B) / tau_s
    return A2, B2


def append_lag(A: np.ndarray, B: np.ndarray, C: np.ndarray, gain: float, tau_s: float):
    """Append y' = (-y + gain * C z) / tau_s: y = gain/(1 + tau s) (C z)."""
    n = A.shape[0]
    A2 = np.zeros((n + 1, n + 1))
    A2[:n, :n] = A
    A2[n, :n] = gain * C / tau_s
    A2[n, n] = -1.0 / tau_s
    B2 = np.zeros((n + 1, B.shape[1]))
    B2[:n] = B
    return A2, B2


def q_time_constant_s(wingspan_m: float, airspeed_mps: float) -> float:
    """tau_q = 4 b / (pi V) of the pitch-rate gust filter."""
    return 4.0 * wingspan_m / (math.pi * airspeed_mps)


def standard_normals(rng: np.random.Generator, n_points: int, n_cols: int) -> np.ndarray:
    """(n_points, n_cols) standard normals, row by row: a longer grid extends a shorter
    one (the first rows are the same draws)."""
    return rng.standard_normal((n_points, n_cols))


def realise(A: np.ndarray, B: np.ndarray, h: float,
            eps_blocks: Sequence[np.ndarray]) -> np.ndarray:
    """States of the cascade (A, B) on the grid, the columns of eps taken in order from
    `eps_blocks` (so states 0..k-1 use their own streams whatever is appended)."""
    eps = np.concatenate([np.asarray(e, dtype=float).reshape(e.shape[0], -1)
                          for e in eps_blocks], axis=1)
    if eps.shape[1] != A.shape[0]:
        raise ValueError("need one noise column per state")
    return ExactCascade(A, B, h).run(eps)
