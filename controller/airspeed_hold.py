"""Airspeed hold on throttle: PI with clamping anti-windup.

The paper assumes V constant; on a real airframe the throttle must hold it.
throttle = trim + kp e + ki * integral(e), e = V_cmd - V (m/s), clipped to [0, 1];
the integrator starts at the observed (trim) throttle and stops integrating while
the output is saturated in the direction of the error.

The step is the kernel `hold_update` (with `hold_step`), on the named state `HoldState`;
`AirspeedHold` runs that same kernel for a law written in Python.
"""
from __future__ import annotations

from dataclasses import dataclass

from ftcbed.controller.record import allocate, fill, record, record_of
from ftcbed.fdm.jit import kernel


@dataclass(frozen=True, slots=True)
class AirspeedHoldGains:
    kp_per_mps: float = 0.08
    ki_per_m: float = 0.04  # 1/(m/s * s)

    def __post_init__(self):
        if self.kp_per_mps < 0 or self.ki_per_m < 0:
            raise ValueError("kp_per_mps: gains must be >= 0")


#: the hold's gains as the kernels read them (AirspeedHoldGains' fields)
HoldGains = record_of(AirspeedHoldGains, name="HoldGains")


@record
class HoldState:
    """integral: the PI's integrator (throttle, in [0, 1] while unsaturated)."""

    integral: float


class AirspeedHold:
    """The airspeed hold for a law written in Python (controller/pid.py, plug-ins): its state
    record and the kernel `hold_update`, as the backstepping tick runs them."""

    __slots__ = ("gains", "_state", "_params", "_started", "_k")

    def __init__(self, gains: AirspeedHoldGains = AirspeedHoldGains()):
        self.gains = gains
        self.reset()

    def reset(self) -> None:
        # a law written in Python keeps this part's state in Python records and runs the
        # kernel's Python source (a compiled kernel's `py_func`; its callees stay compiled)
        self._k = getattr(hold_update, "py_func", hold_update)
        self._state = allocate(HoldState, False)
        self._params = allocate(HoldGains, False)
        fill(self._params[0], self.gains)
        self._started = False

    def update(self, airspeed_cmd_mps: float, airspeed_mps: float, throttle_now: float,
               dt_s: float) -> float:
        """Throttle command in [0, 1]; the first update starts the integrator at
        throttle_now."""
        out = self._k(self._state[0], self._params[0], airspeed_cmd_mps, airspeed_mps,
                      throttle_now, dt_s, self._started)
        self._started = True
        return out


@kernel
def hold_step(integral, airspeed_cmd_mps, airspeed_mps, dt_s, kp, ki):
    """PI with clamping anti-windup. Returns (integral, throttle in [0, 1])."""
    e = airspeed_cmd_mps - airspeed_mps
    raw = integral + kp * e
    cand = integral + ki * e * dt_s
    if not ((raw >= 1.0 and e > 0) or (raw <= 0.0 and e < 0)):
        integral = cand
    out = integral + kp * e
    return integral, (0.0 if out < 0.0 else 1.0 if out > 1.0 else out)


@kernel
def hold_update(h, hg, airspeed_cmd_mps, airspeed_mps, throttle_now, dt_s, started):
    """The airspeed hold (state h: HoldState, gains hg) over one tick; its integrator
    starts at throttle_now. Returns the throttle command in [0, 1]."""
    if not started:
        h.integral = throttle_now
    h.integral, thr = hold_step(h.integral, airspeed_cmd_mps, airspeed_mps, dt_s,
                                hg.kp_per_mps, hg.ki_per_m)
    return thr
