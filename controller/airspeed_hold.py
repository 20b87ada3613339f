"""Airspeed hold on throttle: PI with clamping anti-windup.

The paper assumes V constant; on a real airframe the throttle must hold it.
throttle = trim + kp e + ki * integral(e), e = V_cmd - V (m/s), clipped to [0, 1];
the integrator starts at the observed (trim) throttle and stops integrating while
the output is saturated in the direction of the error.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class AirspeedHoldGains:
    kp_per_mps: float = 0.08
    ki_per_m: float = 0.04  # 1/(m/s * s)

    def __post_init__(self):
        if self.kp_per_mps < 0 or self.ki_per_m < 0:
            raise ValueError("kp_per_mps: gains must be >= 0")


class AirspeedHold:
    __slots__ = ("gains", "integral", "_started")

    def __init__(self, gains: AirspeedHoldGains = AirspeedHoldGains()):
        self.gains = gains
        self.reset()

    def reset(self) -> None:
        self.integral = 0.0
        self._started = False

    def update(self, airspeed_cmd_mps: float, airspeed_mps: float, throttle_now: float,
               dt_s: float) -> float:
        """Throttle command in [0, 1]."""
        if not self._started:
            self.integral = throttle_now
            self._started = True
        from ftcbed.controller import kernels
        self.integral, out = kernels.hold_step(self.integral, airspeed_cmd_mps, airspeed_mps,
                                               dt_s, self.gains.kp_per_mps, self.gains.ki_per_m)
        return out
