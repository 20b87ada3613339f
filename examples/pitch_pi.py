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

`design: model` places the gains from the aircraft's model at the first observation
(model_gains below) instead of taking kp, ki_per_s, kq_s: the same law on an airliner
whose elevator moves the nose 30 times less than the Aerosonde's.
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
    design: str = "fixed"          # "fixed": the gains above; "model": model_gains

    def __post_init__(self):
        for name in ("kp", "ki_per_s", "kq_s", "bandwidth_rad_s"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name}: must be >= 0, got {getattr(self, name)}")
        if self.design not in ("fixed", "model"):
            raise ValueError(f"design: 'fixed' or 'model', got {self.design!r}")


SP_DAMPING = 0.7        # the alpha-q pair with the rate feedback
OUTER_DAMPING = 0.8     # the gamma-integral pair
OUTER_SHARE = 0.25      # the gamma pair's frequency: this share of the alpha-q pair's, at most Za


def model_gains(model, airspeed_mps: float, density_kgm3: float) -> tuple[float, float, float]:
    """(kp, ki_per_s, kq_s) placing the poles of the short-period model with this law.

    M_de, M_a, M_q (1/s^2 per rad, 1/s^2, 1/s) and Za = qbar S CLalpha / (m V) (1/s) at the
    airspeed: gamma' = Za alpha, alpha' = q - Za alpha, q' = M_a alpha + M_q q + M_de u,
    I' = e. With b = |M_de| and D = -M_q + b kq the closed loop is
        s^4 + (Za + D) s^3 + (Za D - M_a) s^2 + b Za kp s + b Za ki.
    kq sets the alpha-q pair's damping to SP_DAMPING (never below 0); the polynomial is
    then split as (s^2 + a1 s + a0)(s^2 + 2 z w s + w^2) with the gamma pair at
    w = min(Za, OUTER_SHARE w_sp), z = OUTER_DAMPING, which gives kp and ki.
    """
    m = model
    qbar_pa = 0.5 * density_kgm3 * airspeed_mps ** 2
    k = qbar_pa * m.wing_area_m2 * m.chord_m / m.iyy_kgm2
    b = abs(k * m.Cmde)
    ma = k * m.Cmalpha
    mq = k * m.chord_m / (2.0 * airspeed_mps) * m.Cmq
    za = qbar_pa * m.wing_area_m2 * m.CLalpha / (m.mass_kg * airspeed_mps)
    # (Za + D)^2 = 4 z^2 (Za D - M_a): the larger root D, at least -M_q (kq >= 0)
    z2 = SP_DAMPING ** 2
    bq, cq = 2.0 * za - 4.0 * z2 * za, za * za + 4.0 * z2 * ma
    disc = max(bq * bq - 4.0 * cq, 0.0)
    d = max((-bq + math.sqrt(disc)) / 2.0, -mq)
    kq = (d + mq) / b
    c3, c2 = za + d, za * d - ma
    if not (b > 0 and za > 0 and c2 > 0):
        raise ValueError(f"pitch_pi design: model: no placement (M_de {-b:.3g}, Za {za:.3g}, "
                         f"alpha-q stiffness {c2:.3g} 1/s^2: statically unstable beyond the "
                         "rate feedback)")
    w = min(za, OUTER_SHARE * math.sqrt(c2))
    while True:             # the slow pair lowered until the fast one is a real pair
        b1, b0 = 2.0 * OUTER_DAMPING * w, w * w
        a1 = c3 - b1
        a0 = c2 - b0 - a1 * b1
        if a1 > 0 and a0 > 0:
            break
        w *= 0.8
    kp = (a1 * b0 + a0 * b1) / (b * za)
    ki = a0 * b0 / (b * za)
    return kp, ki, kq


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
        self._model = setup.model
        self._gains = (self.params.kp, self.params.ki_per_s, self.params.kq_s)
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
            if p.design == "model":
                from ftcbed.fdm.jsbsim.airframe import atmosphere_density_kgm3
                self._gains = model_gains(self._model, obs.airspeed_mps,
                                          atmosphere_density_kgm3(obs.altitude_m))
        else:                                      # exact discretisation of the prefilter
            self._x1c += (ref.gamma_cmd_rad - self._x1c) * (1.0 - math.exp(-p.bandwidth_rad_s * dt))
        e = self._x1c - obs.gamma_rad
        kp, ki, kq = self._gains
        u = self._de_trim - self._sign * (kp * e + ki * self._i) + self._sign * kq * obs.q_rad_s
        if self._lo < u < self._hi:                # integrate only while not saturated
            self._i += e * dt
        de = min(max(u, self._lo), self._hi)
        thr = self._hold.update(ref.airspeed_cmd_mps, obs.airspeed_mps, obs.throttle, dt)
        self._diag = Diagnostics(gamma_ref_rad=self._x1c, z=(-e, math.nan, math.nan))
        return Command(de, thr)

    @property
    def diagnostics(self) -> Diagnostics:
        return self._diag
