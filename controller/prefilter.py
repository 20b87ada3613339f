"""Reference prefilters for gamma_d.

first_order: the paper's (55), x1c' = w (y_d - x1c) with w = 5 rad/s. Its derivative
  jumps at a reference step, and filter (37) turns that into an elevator spike.
second_order: critically damped, x1c'' = w^2 (y_d - x1c) - 2 w x1c'; x1c' is
  continuous, so a step gives no spike.

Both are discretised exactly for a reference held over the control period (ZOH): the
kernel `prefilter_update` (with `prefilter_step`, `prefilter_output`), on the named state
`PrefilterState`. `Prefilter` runs that same kernel for a law written in Python
(controller/pid.py); `prefilter_series` runs it over a whole command series in one kernel
call (the common reference of the metrics, ftcbed.scenario.reference).
"""
from __future__ import annotations

import math
from typing import Literal

import numpy as np

from ftcbed.controller.record import allocate, get, put, record
from ftcbed.fdm.jit import enabled, kernel

PrefilterKind = Literal["first_order", "second_order"]


@record
class PrefilterState:
    """x: x1c (rad); v: x1c' (rad/s, second_order only); u_prev: the reference y_d held
    over the period now ending (rad)."""

    x: float
    v: float
    u_prev: float


@record
class PrefilterParams:
    """second_order: 1 for the second-order prefilter, 0 for (55); w: bandwidth, rad/s."""

    second_order: int
    w: float


def check_kind(kind: str, bandwidth_rad_s: float) -> None:
    """ValueError naming the key for an unknown kind or a bandwidth <= 0."""
    if kind not in ("first_order", "second_order"):
        raise ValueError(f"prefilter: unknown kind {kind!r}")
    if not bandwidth_rad_s > 0.0:
        raise ValueError("prefilter_bandwidth_rad_s: must be > 0")


def prefilter_params(rec, kind: PrefilterKind, bandwidth_rad_s: float) -> None:
    """Fill a PrefilterParams record."""
    check_kind(kind, bandwidth_rad_s)
    put(rec, "second_order", int(kind == "second_order"))
    put(rec, "w", bandwidth_rad_s)


def derivative(kind: PrefilterKind, w: float, y_d: float, x: float, v: float) -> tuple[float, float]:
    """Continuous-time right-hand side (x', v') for a reference y_d (for ODE solvers)."""
    if kind == "first_order":
        return w * (y_d - x), 0.0
    return v, w * w * (y_d - x) - 2.0 * w * v


class Prefilter:
    """The prefilter for a law written in Python: its state record and the kernel
    `prefilter_update`, as the backstepping tick runs them."""

    __slots__ = ("kind", "w", "_state", "_params", "_started", "_k")

    def __init__(self, kind: PrefilterKind = "first_order", bandwidth_rad_s: float = 5.0):
        check_kind(kind, bandwidth_rad_s)
        self.kind = kind
        self.w = bandwidth_rad_s
        self.reset()

    def reset(self) -> None:
        # a law written in Python keeps this part's state in Python records and runs the
        # kernel's Python source (a compiled kernel's `py_func`; its callees stay compiled)
        self._k = getattr(prefilter_update, "py_func", prefilter_update)
        self._state = allocate(PrefilterState, False)
        self._params = allocate(PrefilterParams, False)
        prefilter_params(self._params[0], self.kind, self.w)
        self._started = False

    @property
    def x(self) -> float:
        """x1c after the last update, rad."""
        return float(get(self._state[0], "x"))

    @property
    def v(self) -> float:
        """x1c' state after the last update (second_order), rad/s."""
        return float(get(self._state[0], "v"))

    def update(self, y_d: float, dt_s: float, x0: float) -> tuple[float, float]:
        """Advance over the last period (input held at the previous y_d), return (x1c, x1c')
        with the derivative evaluated at the new input y_d; the first update starts at
        x1c = x0 at rest."""
        out = self._k(self._state[0], self._params[0], y_d, x0, dt_s, self._started)
        self._started = True
        return out

    def derivative(self, y_d: float, x: float, v: float) -> tuple[float, float]:
        """Continuous-time right-hand side (x', v') for a reference y_d (for ODE solvers)."""
        return derivative(self.kind, self.w, y_d, x, v)


@kernel
def prefilter_step(second_order, w, x, v, u, dt_s):
    """(55), or its critically damped second-order version: advance (x1c, x1c') over one
    period with the input u held (exact ZOH). Returns (x, v); v stays as given for the
    first-order filter."""
    ew = math.exp(-w * dt_s)
    if not second_order:
        return u + (x - u) * ew, v
    e0, v0 = x - u, v
    c = v0 + w * e0
    return u + (e0 + c * dt_s) * ew, (v0 - w * c * dt_s) * ew


@kernel
def prefilter_output(second_order, w, y_d, x, v):
    """(x1c, x1c') with the derivative at the new input y_d."""
    if not second_order:
        return x, w * (y_d - x)
    return x, v


@kernel
def prefilter_update(pre, pp, y_d, x0, dt_s, started):
    """Advance the prefilter (state pre: PrefilterState, parameters pp) over the last period
    with the previous y_d held, then take the new y_d. The first tick starts at x1c = x0
    at rest. Returns (x1c, x1c')."""
    second = pp.second_order != 0
    if not started:
        pre.x, pre.v = x0, 0.0
    else:
        pre.x, pre.v = prefilter_step(second, pp.w, pre.x, pre.v, pre.u_prev, dt_s)
    pre.u_prev = y_d
    return prefilter_output(second, pp.w, y_d, pre.x, pre.v)


@kernel
def prefilter_run(pre, pp, y_d, x0, dt_s, out):
    """`prefilter_update` over the commands y_d[0], y_d[1], ... (rad; a float64 array, or a
    list of floats for Python kernels) from rest at x0 (rad), held dt_s (s) each: x1c
    into out[k] (rad, shape (N,)). pre, pp: one-record PrefilterState / PrefilterParams
    (`allocate`). Stops before the first non-finite command; returns how many it took."""
    n = 0
    for k in range(len(y_d)):
        y = y_d[k]
        if not math.isfinite(y):
            break
        out[k] = prefilter_update(pre[0], pp[0], y, x0, dt_s, k > 0)[0]
        n += 1
    return n


def prefilter_series(y_d, kind: PrefilterKind, bandwidth_rad_s: float, x0: float,
                     dt_s: float) -> np.ndarray:
    """x1c (rad, shape (N,)) of the prefilter `kind` (bandwidth rad/s) fed the commands y_d
    (rad, shape (N,)), each held dt_s (s), started at rest at x0 (rad): what
    `Prefilter.update` gives for each in turn, the same bits, in one kernel call
    (`prefilter_run`). NaN from the first non-finite command on."""
    check_kind(kind, bandwidth_rad_s)
    y = np.ascontiguousarray(y_d, dtype=np.float64)
    out = np.full(y.shape, np.nan)
    compiled = enabled()
    pre, pp = allocate(PrefilterState, compiled), allocate(PrefilterParams, compiled)
    prefilter_params(pp[0], kind, bandwidth_rad_s)
    # compiled: the array itself; Python kernels: Python floats (float arithmetic, the same bits)
    prefilter_run(pre, pp, y if compiled else y.tolist(), float(x0), float(dt_s), out)
    return out
