"""A model of the elevator actuator inside the controller, driven by the command: what an
observer-based law can feed its observer instead of the command (`observer_input:
actuator_model`, controller/backstepping.py).

The same structure as the JSBSim servo (aircraft/systems/ftcbed_fcs.xml: lag, then rate
limit, then position clip), integrated over each control period in `substeps` equal
sub-steps with the command held: per sub-step h,

    l <- l + (1 - exp(-h/tau)) (u - l)                   (first-order lag, exact)
    p <- clip(p + clip(l - p, -r h, r h), p_min, p_max)  (rate limit, then travel)

The numbers come in through `ActuatorParams` (from the aircraft's servo: tau, rate limit,
travel), never from the aircraft file here. The model knows nothing of a fault: a stuck
or floating surface still looks like a healthy servo to it (docs/baselines.md).

The step is the kernel `actuator_step`; the tick calls `actuator_update` on the named
state `ActuatorState` and the record `ActuatorGains` of `ActuatorParams`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ftcbed.controller.record import record, record_of
from ftcbed.fdm.jit import kernel


@dataclass(frozen=True, slots=True)
class ActuatorParams:
    """Servo numbers of the model: time constant tau_s (s, 0 = none), rate limit (rad/s),
    travel [min_rad, max_rad], sub-steps per control period."""

    tau_s: float
    rate_max_rad_s: float
    min_rad: float
    max_rad: float
    substeps: int = 10

    def __post_init__(self):
        for name in ("tau_s", "rate_max_rad_s", "min_rad", "max_rad"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name}: must be finite")
        if self.tau_s < 0.0:
            raise ValueError(f"tau_s: must be >= 0, got {self.tau_s:g}")
        if not self.rate_max_rad_s > 0.0:
            raise ValueError(f"rate_max_rad_s: must be > 0, got {self.rate_max_rad_s:g}")
        if not self.min_rad < self.max_rad:
            raise ValueError("max_rad: must be above min_rad")
        if self.substeps < 1:
            raise ValueError("substeps: must be >= 1")


#: the servo numbers as the kernels read them (ActuatorParams' fields)
ActuatorGains = record_of(ActuatorParams, name="ActuatorGains")


@record
class ActuatorState:
    """lag: the first-order lag's output; position: the modelled surface, rad."""

    lag: float
    position: float


@kernel
def actuator_step(lag, pos, command_rad, dt_s, tau_s, rate_max_rad_s, min_rad, max_rad, substeps):
    """One control period of the servo model in `substeps` sub-steps. Returns (lag, pos)."""
    h = dt_s / substeps
    a = 1.0 - math.exp(-h / tau_s) if tau_s > 0.0 else 1.0
    dmax = rate_max_rad_s * h
    for _ in range(substeps):
        lag += a * (command_rad - lag)
        pos += min(max(lag - pos, -dmax), dmax)
        pos = min(max(pos, min_rad), max_rad)
    return lag, pos


@kernel
def actuator_update(a, ag, command_rad, dt_s):
    """The servo model (state a: ActuatorState, numbers ag) over one control period with
    the command held. Returns the position at its end, rad."""
    a.lag, a.position = actuator_step(a.lag, a.position, command_rad, dt_s, ag.tau_s,
                                      ag.rate_max_rad_s, ag.min_rad, ag.max_rad, ag.substeps)
    return a.position
