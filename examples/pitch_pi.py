"""An example plug-in controller for ftcbed: a PI law on the flight-path angle with
pitch-rate damping, written as a researcher would write their own law (outside ftcbed).

    controller: {name: "pitch_pi:PitchPI", params: {kp: 4.0, ki_per_s: 2.0, kq_s: 0.5}}

ftcbed finds `pitch_pi` next to the scenario file (examples/pitch-pi.yaml), builds it as
PitchPI(setup, params) with a ftcbed.controller.base.ControllerSetup, and checks `params` through
the `Params` dataclass below (an unknown or mistyped key is a file:line error).

Law (elevator positive trailing edge down = nose down when C_mde < 0):
    x1c' = w (y_d - x1c)                          first-order reference prefilter
    e = x1c - gamma,  I' = e
    delta_e = delta_e_trim - s (kp e + ki I) + s kq q,   s = sign(-C_mde) (+1 usually)
throttle: the airspeed hold ftcbed's laws use (ftcbed.controller.airspeed_hold).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ftcbed.controller.airspeed_hold import AirspeedHold, AirspeedHoldGains
from ftcbed.controller.base import Diagnostics
from ftcbed.fdm.plant import Command


@dataclass(frozen=True)
class Params:
    """Gains: kp rad elevator per rad of gamma error, ki_per_s per rad s, kq_s per rad/s;
    bandwidth_rad_s of the reference prefilter."""

    kp: float = 4.0
    ki_per_s: float = 2.0
    kq_s: float = 0.5
    bandwidth_rad_s: float = 5.0

    def __post_init__(self):
        for name in ("kp", "ki_per_s", "kq_s", "bandwidth_rad_s"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name}: must be >= 0, got {getattr(self, name)}")


class PitchPI:
    """PI on gamma with pitch-rate damping (an ftcbed plug-in example)."""

    Params = Params
    name = "pitch_pi:PitchPI"
    # the Diagnostics fields it fills (the .tlog and the live stream send their named values)
    diagnostics_fields = frozenset({"gamma_ref_rad", "z"})

    def __init__(self, setup, params: Params | None = None):
        self.params = params or Params()
        self.period_s = setup.period_s
        self._sign = 1.0 if setup.model.Cmde < 0 else -1.0
        self._lo, self._hi = setup.elevator_min_rad, setup.elevator_max_rad
        self._hold = AirspeedHold(setup.airspeed_hold or AirspeedHoldGains())
        self.reset()

    def reset(self) -> None:
        self._x1c = None
        self._i = 0.0
        self._de_trim = 0.0
        self._hold.reset()
        self._diag = Diagnostics()

    def update(self, t_s, obs, ref) -> Command:
        p, dt = self.params, self.period_s
        if self._x1c is None:                      # first tick: start at the state
            self._x1c, self._de_trim = obs.gamma_rad, obs.elevator_rad
        else:                                      # exact discretisation of the prefilter
            self._x1c += (ref.gamma_cmd_rad - self._x1c) * (1.0 - math.exp(-p.bandwidth_rad_s * dt))
        e = self._x1c - obs.gamma_rad
        u = self._de_trim - self._sign * (p.kp * e + p.ki_per_s * self._i) + self._sign * p.kq_s * obs.q_rad_s
        if self._lo < u < self._hi:                # integrate only while not saturated
            self._i += e * dt
        de = min(max(u, self._lo), self._hi)
        thr = self._hold.update(ref.airspeed_cmd_mps, obs.airspeed_mps, obs.throttle, dt)
        self._diag = Diagnostics(gamma_ref_rad=self._x1c, z=(-e, math.nan, math.nan))
        return Command(de, thr)

    @property
    def diagnostics(self) -> Diagnostics:
        return self._diag
