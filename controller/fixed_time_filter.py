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

The step is the kernel `filter_step` (with `implicit_euler_error`, `filter_h`) in
controller/kernels.py, on a filter's named state `FilterState` and its parameters
`FilterParams` (the fractional law's first-order filters use the same two records).
"""
from __future__ import annotations

from dataclasses import dataclass

from ftcbed.controller import kernels
from ftcbed.controller.record import fill, put, record
from ftcbed.controller.variants import FILTER_FIRST_ORDER, FILTER_METHODS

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
        """Right-hand side magnitude h(y), xc/s (the kernel ftcbed.controller.kernels.filter_h)."""
        return kernels.filter_h(y, self.k1, self.k2, self.k3, self.eps)

    def dh(self, y: float) -> float:
        """h'(y), 1/s."""
        return kernels.filter_dh(y, self.k1, self.k2, self.k3, self.eps)

    def slope_at_zero(self) -> float:
        """Linearised pole magnitude h'(0) = k1^2/eps + k3 (1/s)."""
        return kernels.filter_slope_at_zero(self.k1, self.k3, self.eps)


def implicit_euler_error(a: float, dt_s: float, g: FilterGains) -> float:
    """Solve y + dt h(y) = a for y (the filter error after one implicit Euler step).

    a = xc_{k-1} - xd_k. The root is unique, has the sign of a and |y| <= |a|.
    Newton's method kept inside a shrinking bracket [lo, hi] (bisection when a Newton
    step leaves it), started from the larger of the linear-region and saturated-region
    solutions; stops at round-off (relative change <= 4 ulp).
    """
    return kernels.implicit_euler_error(a, dt_s, g.k1, g.k2, g.k3, g.eps)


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
