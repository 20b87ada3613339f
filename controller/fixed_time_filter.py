"""The paper's fixed-time dynamic-surface filters (37) and (44).

    xc' = -h(y),  y = xc - xd,  h(y) = k1 sat(y; k1, eps) + k2 y^3 + k3 y

h is odd and strictly increasing. With the paper's gains the filters are stiff:
h'(0) = k1^2/eps + k3 is 1010 1/s for (37) and 10010 1/s for (44).

Digital integration (documented in docs/controller.md): at each control tick the
new input xd_k is held and the filter is advanced by one implicit (backward) Euler
step,  xc_k = xc_{k-1} - dt h(xc_k - xd_k),  solved exactly (to round-off) by a
safeguarded scalar Newton iteration. Implicit Euler is L-stable, so a 100 Hz
controller neither chatters nor limit-cycles; the derivative the law uses is the
one of the same step, xc'_k = -h(y_k) = (xc_k - xc_{k-1})/dt, bounded by the input
increment. As dt -> 0 it converges to the continuous filter.

The step is the kernel `filter_step` (with `implicit_euler_error`, `filter_h`); the tick
calls `filter_update` on a filter's named state `FilterState` and its parameters
`FilterParams` (the fractional law's first-order filters use the same two records).
"""
from __future__ import annotations

from dataclasses import dataclass

import math

from ftcbed.controller.record import fill, put, record
from ftcbed.controller.smooth_sign import dsat_dz
from ftcbed.controller.variants import (FILTER_FIRST_ORDER, FILTER_FORWARD_EULER,
                                        FILTER_IMPLICIT_EULER, FILTER_METHODS)
from ftcbed.fdm.jit import kernel

#: the fixed-time filter methods (`filter_params`, `ProposedConfig.filter_method`): the design
#: (implicit Euler) and forward Euler,
#: kept to show in the closed loop why the design needs an implicit step (it chatters:
#: tests/test_closed_loop_ideal.py)
METHODS = tuple(FILTER_METHODS)


@dataclass(frozen=True, slots=True)
class FilterGains:
    """Gains (k1, k2, k3, eps) of one filter: kf21, kf22, kf23, eps_y2 for (37)."""

    k1: float
    k2: float
    k3: float
    eps: float

    def h(self, y: float) -> float:
        """Right-hand side magnitude h(y), xc/s (the kernel `filter_h`)."""
        return filter_h(y, self.k1, self.k2, self.k3, self.eps)

    def dh(self, y: float) -> float:
        """h'(y), 1/s."""
        return filter_dh(y, self.k1, self.k2, self.k3, self.eps)

    def slope_at_zero(self) -> float:
        """Linearised pole magnitude h'(0) = k1^2/eps + k3 (1/s)."""
        return filter_slope_at_zero(self.k1, self.k3, self.eps)

    def implicit_euler_error(self, a: float, dt_s: float) -> float:
        """The filter error y after one implicit Euler step from a = xc_{k-1} - xd_k (the
        kernel `implicit_euler_error`)."""
        return implicit_euler_error(a, dt_s, self.k1, self.k2, self.k3, self.eps)


@record
class FilterState:
    """One dynamic-surface filter between ticks: xc (the unit of its input xd), xc' (that
    unit per s), y = xc - xd (the filter error). `xc` is the state the next step starts from
    (forward Euler: already advanced by dt xc')."""

    xc: float
    xc_dot: float
    y: float


@record
class FilterParams:
    """method: FILTER_* (controller/variants.py); k1, k2, k3, eps: the gains of h (FilterGains); tau: the first-order
    filter's time constant, s."""

    method: int
    k1: float
    k2: float
    k3: float
    eps: float
    tau: float


def filter_params(rec, method: str | None, gains: FilterGains | None = None,
                  tau_s: float | None = None) -> None:
    """Fill a FilterParams record: a fixed-time filter (method implicit_euler or
    forward_euler, `METHODS`, with its gains) or, method None, a first-order one (tau_s)."""
    if method is None:
        put(rec, "method", FILTER_FIRST_ORDER)
        put(rec, "tau", tau_s)
        return
    if method not in METHODS:
        raise ValueError(f"method: unknown {method!r} ({', '.join(METHODS)})")
    put(rec, "method", FILTER_METHODS[method])
    fill(rec, gains)


@kernel
def filter_h(y, k1, k2, k3, eps):
    """(37)/(44): xc' = -h(y), h(y) = k1 sat(y; k1, eps) + k2 y^3 + k3 y (xc units per s).
    The sat term is written out as (k1 y) / sqrt(y^2 + w^2), w = eps/k1: the order of the
    reference records' arithmetic (k1 * sat(...) rounds the product differently);
    tests/test_filters.py holds it equal to k1 * smooth_sign.sat to rounding."""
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
    """Solve y + dt h(y) = a for y (the filter error after one implicit Euler step).

    a = xc_{k-1} - xd_k. The root is unique, has the sign of a and |y| <= |a|.
    Newton's method kept inside a shrinking bracket [lo, hi] (bisection when a Newton
    step leaves it), started from the larger of the linear-region and saturated-region
    solutions; stops at round-off (relative change <= 4 ulp).
    """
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
        if abs(y_new - y) <= 4.4e-16 * y:
            y = y_new
            break
        y = y_new
    return s * y


@kernel
def filter_step(method, xc_prev, xd, dt_s, k1, k2, k3, eps):
    """(37)/(44) (method FILTER_IMPLICIT_EULER or FILTER_FORWARD_EULER) or the first-order
    filter tau xc' = xd - xc (FILTER_FIRST_ORDER, k1 = tau in s) over one tick from xc_prev
    with the new input xd held. Returns (xc_k, xc'_k, y_k, the state the next step starts
    from)."""
    if method == FILTER_IMPLICIT_EULER:
        y = implicit_euler_error(xc_prev - xd, dt_s, k1, k2, k3, eps)
        xc = xd + y
        return xc, -filter_h(y, k1, k2, k3, eps), y, xc
    if method == FILTER_FORWARD_EULER:
        y = xc_prev - xd
        xc_dot = -filter_h(y, k1, k2, k3, eps)
        return xc_prev, xc_dot, y, xc_prev + dt_s * xc_dot
    r = dt_s / k1
    xc = (xc_prev + r * xd) / (1.0 + r)
    y = xc - xd
    return xc, -y / k1, y, xc


@kernel
def filter_update(f, fp, xd, dt_s, started):
    """A dynamic-surface filter (state f: FilterState, parameters fp: FilterParams) takes
    the input xd_k: the first tick starts at the input (y = 0). Returns (xc_k, xc'_k)."""
    if not started:
        f.xc, f.xc_dot, f.y = xd, 0.0, 0.0
        return xd, 0.0
    if fp.method == FILTER_IMPLICIT_EULER or fp.method == FILTER_FORWARD_EULER:
        xc, xc_dot, y, nxt = filter_step(fp.method, f.xc, xd, dt_s, fp.k1, fp.k2, fp.k3, fp.eps)
    else:
        xc, xc_dot, y, nxt = filter_step(fp.method, f.xc, xd, dt_s, fp.tau, 0.0, 0.0, 0.0)
    f.xc, f.xc_dot, f.y = nxt, xc_dot, y
    return xc, xc_dot
