"""Classical cascaded PID flight-path autopilot: the reality check practitioners fly.

Outer loop (flight-path angle -> pitch command), all angles rad:

    e_g      = x1c - gamma                        (x1c: the same prefiltered reference)
    theta_c  = clip(x1c + alpha_0 + kp_g e_g + I_g - kd_g gdot_f, +-theta_lim)

with alpha_0 the angle of attack of the first observation (trim feed-forward) and gdot_f
the measured gamma differentiated and low-passed (derivative on measurement).

Inner loop (pitch attitude with pitch-rate damping -> elevator):

    v*  = kp_t (theta_c - theta) + I_t - kq q,   de0 = clip(de_0 + sign(Cm_de) v*, travel)

with de_0 the elevator of the first observation. Anti-windup: conditional integration
outside, back-calculation inside. The full equations (integrators, the dirty derivative):
docs/baselines.md ("How controller/pid.py works"). Throttle: the same airspeed hold as the
other laws (controller/airspeed_hold.py). Defaults: tuned by bench/tune_baselines.py.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ftcbed.controller.airspeed_hold import AirspeedHold, AirspeedHoldGains
from ftcbed.controller.base import Diagnostics, Reference
from ftcbed.controller.prefilter import Prefilter, PrefilterKind
from ftcbed.fdm.plant import Command, Observation


@dataclass(frozen=True, slots=True)
class PidGains:
    """kp_gamma (rad/rad), ki_gamma (1/s), kd_gamma (s), tau_d_s (s); kp_theta
    (rad elevator/rad), ki_theta (1/s), kq (s), kt (1/s, back-calculation);
    theta_cmd_limit_deg (deg)."""

    kp_gamma: float = 2.44
    ki_gamma: float = 0.104
    kd_gamma: float = 0.415
    tau_d_s: float = 0.05
    kp_theta: float = 1.99
    ki_theta: float = 3.3
    kq: float = 1.02
    kt: float = 1.51
    theta_cmd_limit_deg: float = 30.0

    def __post_init__(self):
        for name in self.__slots__:
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f"{name}: must be a finite number, got {v!r}")
            if v < 0.0:
                raise ValueError(f"{name}: must be >= 0, got {v}")
        if not self.tau_d_s > 0.0:
            raise ValueError("tau_d_s: the derivative filter time constant must be > 0 s")
        if not 2.0 <= self.theta_cmd_limit_deg <= 90.0:
            hint = " (is it in radians?)" if 0.0 < self.theta_cmd_limit_deg < 2.0 else ""
            raise ValueError(f"theta_cmd_limit_deg: must be in [2, 90], got "
                             f"{self.theta_cmd_limit_deg}{hint}")


@dataclass(frozen=True, slots=True)
class PidConfig:
    gains: PidGains = field(default_factory=PidGains)
    prefilter: PrefilterKind = "first_order"
    prefilter_bandwidth_rad_s: float = 5.0
    airspeed_hold: AirspeedHoldGains = field(default_factory=AirspeedHoldGains)


class PidController:
    """Cascaded gamma -> pitch -> elevator PID with trim feed-forward and anti-windup."""

    name = "pid"

    def __init__(self, elevator_min_rad: float, elevator_max_rad: float, cm_de: float,
                 config: PidConfig = PidConfig(), dt_s: float = 0.01):
        if not dt_s > 0.0:
            raise ValueError("dt_s: must be > 0")
        if not elevator_min_rad < elevator_max_rad:
            raise ValueError("elevator_min_rad: must be below elevator_max_rad")
        if cm_de == 0.0 or not math.isfinite(cm_de):
            raise ValueError("cm_de: the elevator must have a (finite) pitch effectiveness")
        if config.gains.kt * dt_s >= 1.0:
            raise ValueError(f"kt: back-calculation gain {config.gains.kt} 1/s is unstable "
                             f"at dt = {dt_s} s (needs kt dt < 1)")
        self.de_min, self.de_max = elevator_min_rad, elevator_max_rad
        self.s = 1.0 if cm_de > 0.0 else -1.0
        self.config = config
        self.dt_s = dt_s
        self.period_s = dt_s
        self._pre = Prefilter(config.prefilter, config.prefilter_bandwidth_rad_s)
        self._hold = AirspeedHold(config.airspeed_hold)
        self.reset()

    def reset(self) -> None:
        self._pre.reset()
        self._hold.reset()
        self.i_gamma = 0.0
        self.i_theta = 0.0
        self.gdot_f = 0.0
        self._gamma_prev = 0.0
        self._alpha0 = 0.0
        self._de0 = 0.0
        self._thr_prev = 0.0
        self._started = False
        nan3 = (math.nan,) * 3
        self._diag = Diagnostics(math.nan, math.nan, nan3, nan3, nan3, (math.nan,) * 2,
                                 math.nan, math.nan)

    @property
    def diagnostics(self) -> Diagnostics:
        return self._diag

    def update(self, t_s: float, observation: Observation, reference: Reference) -> Command:
        o = observation
        g = self.config.gains
        dt = self.dt_s
        if not self._started:
            self._alpha0 = o.alpha_rad
            self._de0 = o.elevator_rad
            self._thr_prev = o.throttle
            self._gamma_prev = o.gamma_rad
        thr = self._hold.update(reference.airspeed_cmd_mps, o.airspeed_mps, self._thr_prev, dt)
        x1c, x1c_dot = self._pre.update(reference.gamma_cmd_rad, dt, o.gamma_rad)
        # derivative on measurement (dirty derivative of the measured gamma)
        if self._started:
            self.gdot_f = (g.tau_d_s * self.gdot_f + (o.gamma_rad - self._gamma_prev)) / (g.tau_d_s + dt)
        self._gamma_prev = o.gamma_rad
        # outer loop
        e_g = x1c - o.gamma_rad
        th_lim = math.radians(g.theta_cmd_limit_deg)
        th_raw = x1c + self._alpha0 + g.kp_gamma * e_g + self.i_gamma - g.kd_gamma * self.gdot_f
        th_c = min(max(th_raw, -th_lim), th_lim)
        # inner loop
        e_t = th_c - o.theta_rad
        v_raw = g.kp_theta * e_t + self.i_theta - g.kq * o.q_rad_s
        de_raw = self._de0 + self.s * v_raw
        de = min(max(de_raw, self.de_min), self.de_max)
        v_sat = self.s * (de - self._de0)
        # anti-windup: back-calculation inside, conditional integration outside
        self.i_theta += dt * (g.ki_theta * e_t + g.kt * (v_sat - v_raw))
        deepens = ((th_raw - th_c) * e_g > 0.0) or ((v_raw - v_sat) * e_g > 0.0)
        if not deepens:
            self.i_gamma += dt * g.ki_gamma * e_g
        self._thr_prev = thr
        self._started = True
        nan = math.nan
        self._diag = Diagnostics(
            gamma_ref_rad=x1c, gamma_ref_dot_rad_s=x1c_dot, d_hat=(nan,) * 3, p_hat=(nan,) * 3,
            z=(o.gamma_rad - x1c, nan, nan), y=(nan, nan),
            x2d_rad=nan, x3d_rad_s=nan,
            extra={"theta_cmd_rad": th_c, "theta_err_rad": th_c - o.theta_rad, "i_gamma_rad": self.i_gamma,
                   "i_theta_rad": self.i_theta, "elevator_saturated": float(de != de_raw)},
        )
        return Command(elevator_cmd_rad=de, throttle_cmd=thr)
