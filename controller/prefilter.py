"""Reference prefilters for gamma_d.

first_order: the paper's (55), x1c' = w (y_d - x1c) with w = 5 rad/s. Its derivative
  jumps at a reference step, and filter (37) turns that into an elevator spike.
second_order: critically damped, x1c'' = w^2 (y_d - x1c) - 2 w x1c'; x1c' is
  continuous, so a step gives no spike.

Both are discretised exactly for a reference held over the control period (ZOH).
"""
from __future__ import annotations

from typing import Literal

PrefilterKind = Literal["first_order", "second_order"]


class Prefilter:
    """State x1c (rad) and, for second_order, x1c' (rad/s)."""

    __slots__ = ("kind", "w", "x", "v", "_u_prev", "_started")

    def __init__(self, kind: PrefilterKind = "first_order", bandwidth_rad_s: float = 5.0):
        if kind not in ("first_order", "second_order"):
            raise ValueError(f"prefilter: unknown kind {kind!r}")
        if not bandwidth_rad_s > 0.0:
            raise ValueError("prefilter_bandwidth_rad_s: must be > 0")
        self.kind = kind
        self.w = bandwidth_rad_s
        self.reset()

    def reset(self) -> None:
        self.x = 0.0
        self.v = 0.0
        self._u_prev = 0.0
        self._started = False

    def start(self, x0: float) -> None:
        """Start at x1c = x0 at rest (called on the first tick with the measured gamma)."""
        self.x, self.v, self._started = x0, 0.0, True

    def update(self, y_d: float, dt_s: float, x0: float) -> tuple[float, float]:
        """Advance over the last period (input held at the previous y_d), return (x1c, x1c')
        with the derivative evaluated at the new input y_d."""
        from ftcbed.controller import kernels
        second = self.kind == "second_order"
        if not self._started:
            self.start(x0)
        else:
            self.x, self.v = kernels.prefilter_step(second, self.w, self.x, self.v,
                                                    self._u_prev, dt_s)
        self._u_prev = y_d
        return kernels.prefilter_output(second, self.w, y_d, self.x, self.v)

    def derivative(self, y_d: float, x: float, v: float) -> tuple[float, float]:
        """Continuous-time right-hand side (x', v') for a reference y_d (for ODE solvers)."""
        w = self.w
        if self.kind == "first_order":
            return w * (y_d - x), 0.0
        return v, w * w * (y_d - x) - 2.0 * w * v
