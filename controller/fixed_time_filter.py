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
"""
from __future__ import annotations

from dataclasses import dataclass

from ftcbed.controller.kernel_layout import FILTER_FORWARD_EULER, FILTER_IMPLICIT_EULER

#: what `FixedTimeFilter(method=...)` accepts: the design (implicit Euler) and forward Euler,
#: kept to show in the closed loop why the design needs an implicit step (it chatters:
#: tests/test_closed_loop_ideal.py)
METHODS = ("implicit_euler", "forward_euler")


@dataclass(frozen=True, slots=True)
class FilterGains:
    """Gains (k1, k2, k3, eps) of one filter: kf21, kf22, kf23, eps_y2 for (37)."""

    k1: float
    k2: float
    k3: float
    eps: float

    def h(self, y: float) -> float:
        """Right-hand side magnitude h(y), xc/s (the kernel ftcbed.controller.kernels.filter_h)."""
        from ftcbed.controller import kernels
        return kernels.filter_h(y, self.k1, self.k2, self.k3, self.eps)

    def dh(self, y: float) -> float:
        """h'(y), 1/s."""
        from ftcbed.controller import kernels
        return kernels.filter_dh(y, self.k1, self.k2, self.k3, self.eps)

    def slope_at_zero(self) -> float:
        """Linearised pole magnitude h'(0) = k1^2/eps + k3 (1/s)."""
        from ftcbed.controller import kernels
        return kernels.filter_slope_at_zero(self.k1, self.k3, self.eps)


def implicit_euler_error(a: float, dt_s: float, g: FilterGains) -> float:
    """Solve y + dt h(y) = a for y (the filter error after one implicit Euler step).

    a = xc_{k-1} - xd_k. The root is unique, has the sign of a and |y| <= |a|.
    Newton's method kept inside a shrinking bracket [lo, hi] (bisection when a Newton
    step leaves it), started from the larger of the linear-region and saturated-region
    solutions; stops at round-off (relative change <= 4 ulp).
    """
    from ftcbed.controller import kernels
    return kernels.implicit_euler_error(a, dt_s, g.k1, g.k2, g.k3, g.eps)


class DynamicSurfaceFilter:
    """A digital dynamic-surface filter: state xc follows the input xd; y = xc - xd is
    the filter error. The first update starts at the input (y(0) = 0); each later one
    takes one step with the new input held (the kernel ftcbed.controller.kernels.filter_step).
    Subclasses give `method_code` (kernel_layout.FILTER_*) and `kernel_gains` (4 floats)."""

    __slots__ = ("xc", "xc_dot", "y", "_started")

    @property
    def method_code(self) -> int:
        raise NotImplementedError

    @property
    def kernel_gains(self) -> tuple[float, float, float, float]:
        raise NotImplementedError

    def reset(self) -> None:
        self.xc = 0.0
        self.xc_dot = 0.0
        self.y = 0.0
        self._started = False

    def update(self, xd: float, dt_s: float) -> tuple[float, float]:
        """Take input xd_k; return (xc_k, xc'_k)."""
        if not self._started:
            self._started = True
            self.xc, self.xc_dot, self.y = xd, 0.0, 0.0
            return self.xc, self.xc_dot
        from ftcbed.controller import kernels
        xc, self.xc_dot, self.y, self.xc = kernels.filter_step(
            self.method_code, self.xc, xd, dt_s, *self.kernel_gains)
        return xc, self.xc_dot


class FixedTimeFilter(DynamicSurfaceFilter):
    """The paper's fixed-time filter (37)/(44). State xc (same unit as the input xd).
    method: implicit_euler (the design, above) or forward_euler (xc_k = xc_{k-1} +
    dt xc'_{k-1}: unstable for dt h'(0) > 2, kept for the demonstration of `METHODS`)."""

    __slots__ = ("gains", "method")

    def __init__(self, gains: FilterGains, method: str = "implicit_euler"):
        if method not in METHODS:
            raise ValueError(f"method: unknown {method!r} ({', '.join(METHODS)})")
        self.gains = gains
        self.method = method
        self.reset()

    @property
    def method_code(self) -> int:
        return FILTER_IMPLICIT_EULER if self.method == "implicit_euler" else FILTER_FORWARD_EULER

    @property
    def kernel_gains(self) -> tuple[float, float, float, float]:
        g = self.gains
        return g.k1, g.k2, g.k3, g.eps
