"""Reference profiles for the flight-path angle (before the controller's prefilter).

The raw command y_d(t) = initial_deg + the sum of its segments, in degrees, returned
in rad. Segment kinds:
- step:    + value_deg for t >= start_s
- ramp:    + rate_deg_s * (t - start_s), held after end_s
- sine:    + amplitude_deg sin(2 pi (t - start_s)/period_s) for start_s <= t < end_s
- doublet: + amplitude_deg for duration_s, then - amplitude_deg for duration_s
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from ftcbed.controller.base import Reference
from ftcbed.controller.prefilter import prefilter_series


@dataclass(frozen=True, slots=True)
class ReferenceSegment:
    kind: Literal["step", "ramp", "sine", "doublet"]
    start_s: float
    value_deg: float | None = None
    rate_deg_s: float | None = None
    end_s: float | None = None
    amplitude_deg: float | None = None
    period_s: float | None = None
    duration_s: float | None = None

    def __post_init__(self):
        need = {"step": ("value_deg",), "ramp": ("rate_deg_s",),
                "sine": ("amplitude_deg", "period_s"), "doublet": ("amplitude_deg", "duration_s")}
        allowed = set(need[self.kind]) | ({"end_s"} if self.kind in ("ramp", "sine") else set())
        for name in ("value_deg", "rate_deg_s", "end_s", "amplitude_deg", "period_s", "duration_s"):
            v = getattr(self, name)
            if name in need[self.kind] and v is None:
                raise ValueError(f"{name}: required for a {self.kind}")
            if v is not None and name not in allowed:
                raise ValueError(f"{name}: not used by a {self.kind} "
                                 f"(it takes {', '.join(sorted(allowed))})")
        if self.start_s < 0:
            raise ValueError("start_s: must be >= 0")
        if self.end_s is not None and not self.end_s > self.start_s:
            raise ValueError("end_s: must be after start_s")
        for name in ("period_s", "duration_s"):
            v = getattr(self, name)
            if v is not None and not v > 0:
                raise ValueError(f"{name}: must be > 0")

    def value_deg_at(self, t: float) -> float:
        if t < self.start_s:
            return 0.0
        k = self.kind
        if k == "step":
            return self.value_deg
        if k == "ramp":
            te = t if self.end_s is None else min(t, self.end_s)
            return self.rate_deg_s * (te - self.start_s)
        if k == "sine":
            if self.end_s is not None and t >= self.end_s:
                return 0.0
            return self.amplitude_deg * math.sin(2 * math.pi * (t - self.start_s) / self.period_s)
        dt = t - self.start_s
        if dt < self.duration_s:
            return self.amplitude_deg
        if dt < 2 * self.duration_s:
            return -self.amplitude_deg
        return 0.0

    def constant_until(self, t: float) -> float:
        """A time u such that value_deg_at(t') is value_deg_at(t), bit for bit, for every
        t <= t' < u (u <= t: it may change right after t; inf: constant from t on). A
        doublet's switching times are compared through t - start_s, so u stops short of
        them by a margin far above that difference's round-off (1e-9 (1 + t + duration_s)
        s): the loop evaluates the value there again."""
        if t < self.start_s:
            return self.start_s                       # 0 before the segment starts
        k = self.kind
        if k == "step":
            return math.inf
        if k in ("ramp", "sine"):                     # varies until end_s, then held
            return math.inf if self.end_s is not None and t >= self.end_s else t
        dt = t - self.start_s
        margin = 1e-9 * (1.0 + abs(t) + self.duration_s)
        if dt < self.duration_s:
            return self.start_s + self.duration_s - margin
        if dt < 2 * self.duration_s:
            return self.start_s + 2 * self.duration_s - margin
        return math.inf


@dataclass(frozen=True, slots=True)
class ReferenceProfile:
    """gamma command (deg in the file) and the airspeed the throttle holds."""

    initial_deg: float = 0.0
    segments: tuple[ReferenceSegment, ...] = ()
    prefilter: Literal["first_order", "second_order"] = "first_order"
    prefilter_bandwidth_rad_s: float = 5.0
    airspeed_mps: float | None = None  # None: hold the initial airspeed
    # the lateral axis (for a law that flies it, controller.lateral; the plant's own hold
    # keeps the initial heading whatever these say): heading to hold (None: the initial
    # heading), a bank to hold instead (None: none), the sideslip to hold
    heading_deg: float | None = None
    bank_deg: float | None = None
    sideslip_deg: float = 0.0

    def __post_init__(self):
        if not self.prefilter_bandwidth_rad_s > 0:
            raise ValueError("prefilter_bandwidth_rad_s: must be > 0")
        if self.airspeed_mps is not None and not self.airspeed_mps > 0:
            raise ValueError("airspeed_mps: must be > 0")
        if abs(self.initial_deg) > 45:
            raise ValueError("initial_deg: |gamma| > 45 deg is outside this testbed's envelope")
        if self.heading_deg is not None and not -360.0 <= self.heading_deg <= 360.0:
            raise ValueError(f"heading_deg: must be in [-360, 360], got {self.heading_deg:g}")
        if self.bank_deg is not None and not abs(self.bank_deg) <= 60.0:
            raise ValueError(f"bank_deg: |bank| <= 60 deg, got {self.bank_deg:g}")
        if not abs(self.sideslip_deg) <= 20.0:
            raise ValueError(f"sideslip_deg: |sideslip| <= 20 deg, got {self.sideslip_deg:g}")

    def gamma_cmd_rad(self, t_s: float) -> float:
        v = self.initial_deg
        for s in self.segments:
            v += s.value_deg_at(t_s)
        return math.radians(v)

    def constant_until(self, t_s: float) -> float:
        """gamma_cmd_rad(t') is gamma_cmd_rad(t_s), bit for bit, for t_s <= t' < this time
        (every segment's value is: the same sum in the same order; see
        ReferenceSegment.constant_until)."""
        return min((s.constant_until(t_s) for s in self.segments), default=math.inf)


class ReferenceSignal:
    """The raw reference of a flight at a control tick: reference(t_s) ->
    ftcbed.controller.base.Reference(gamma command of `profile`, airspeed_cmd_mps, and the
    lateral references: the profile's heading (else initial_heading_rad), bank, sideslip)."""

    __slots__ = ("profile", "airspeed_cmd_mps", "_lateral")

    def __init__(self, profile: ReferenceProfile, airspeed_cmd_mps: float,
                 initial_heading_rad: float = math.nan):
        self.profile = profile
        self.airspeed_cmd_mps = float(airspeed_cmd_mps)
        p = profile
        self._lateral = (
            math.radians(p.heading_deg) if p.heading_deg is not None else float(initial_heading_rad),
            math.radians(p.bank_deg) if p.bank_deg is not None else math.nan,
            math.radians(p.sideslip_deg))

    def __call__(self, t_s: float):
        return Reference(self.profile.gamma_cmd_rad(t_s), self.airspeed_cmd_mps, *self._lateral)

    def constant_until(self, t_s: float) -> float:
        """self(t') equals self(t_s) for t_s <= t' < this time (the flight loop evaluates the
        reference again only from there; ReferenceProfile.constant_until)."""
        return self.profile.constant_until(t_s)


def common_reference_rad(gamma_cmd_rad, gamma0_rad: float, prefilter: str,
                         bandwidth_rad_s: float, dt_s: float):
    """The reference every law is measured against: the raw command y_d at each control
    tick (gamma_cmd_rad, rad, shape (N,)) through the scenario's prefilter
    (ftcbed.controller.prefilter.prefilter_series, held over dt_s = the control period, s),
    started at rest at gamma0_rad (the flight-path angle as the controller measured it at
    t = 0, rad). Returns x1c, rad, shape (N,): what a built-in law reports as its
    gamma_ref_rad, computed by ftcbed whatever the law reports. A non-finite command ends
    the series (NaN from there on)."""
    return prefilter_series(gamma_cmd_rad, prefilter, bandwidth_rad_s, gamma0_rad, dt_s)
