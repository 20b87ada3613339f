"""The `Controller` protocol: what the runner calls at each control tick.

Controllers are pure computation: no I/O, no clock of their own (the runner
passes t_s), no jsbsim. State lives in the controller object and is cleared by
`reset()`; the first `update` after a reset initialises filters at their inputs.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

from ftcbed.fdm.plant import Command, Observation, fast_constructor

if TYPE_CHECKING:                                  # annotations only
    from ftcbed.controller.model import ModelParams
    from ftcbed.controller.prefilter import PrefilterKind


@dataclass(frozen=True, slots=True)
class Reference:
    """Raw reference at a control tick (before any prefilter).

    gamma_cmd_rad: the commanded flight-path angle y_d, rad.
    airspeed_cmd_mps: the airspeed the throttle loop holds, m/s.
    heading_cmd_rad: the heading a lateral law holds, rad (NaN: none given).
    bank_cmd_rad: a bank command, rad, in place of the heading hold (NaN: none).
    sideslip_cmd_rad: the sideslip a lateral law holds, rad (0: coordinated).
    """

    gamma_cmd_rad: float
    airspeed_cmd_mps: float
    heading_cmd_rad: float = float("nan")
    bank_cmd_rad: float = float("nan")
    sideslip_cmd_rad: float = 0.0


NAN = float("nan")
NAN3: tuple[float, float, float] = (NAN, NAN, NAN)


@dataclass(frozen=True, slots=True)
class Diagnostics:
    """Controller internals at the last update (rad-based SI). Every field is optional:
    NaN (the default) where a law has no such internal.

    gamma_ref_rad / gamma_ref_dot_rad_s: prefiltered reference x1c and its derivative.
    d_hat: estimated lumped disturbances (3,); p_hat: adaptive bounds (3,).
    z: backstepping errors z1..z3 (3,); y: filter errors y2, y3 (2,).
    x2d_rad, x3d_rad_s: virtual controls before the filters.
    extra: any further named floats of the law (not recorded).
    """

    gamma_ref_rad: float = NAN
    gamma_ref_dot_rad_s: float = NAN
    d_hat: tuple[float, float, float] = NAN3
    p_hat: tuple[float, float, float] = NAN3
    z: tuple[float, float, float] = NAN3
    y: tuple[float, float] = (NAN, NAN)
    x2d_rad: float = NAN
    x3d_rad_s: float = NAN
    extra: dict = field(default_factory=dict)


NO_DIAGNOSTICS = Diagnostics()
#: the Diagnostics fields a law can declare it reports (its `diagnostics_fields`: the
#: record columns and named values of the others stay NaN / are not sent)
REPORTABLE_DIAGNOSTICS: frozenset = frozenset(
    f for f in Diagnostics.__dataclass_fields__ if f != "extra")
#: Diagnostics(*values) with every field given in order (gamma_ref_rad ... extra), built fast
#: (ftcbed.fdm.plant.fast_constructor): for a controller's `diagnostics` asked every tick
new_diagnostics = fast_constructor(Diagnostics)


@runtime_checkable
class Controller(Protocol):
    """What the flight loop drives. name: what flew (for outputs). period_s: the control
    period the law was built for (s); the loop refuses a controller whose period is not
    its control period. Optional: `fixed_time_bound_s` (float) for laws that have one.
    """

    name: str
    period_s: float

    def reset(self) -> None:
        """Forget all internal state."""

    def update(self, t_s: float, observation: Observation, reference: Reference) -> Command:
        """One control tick at time t_s (s). Returns elevator and throttle commands."""

    @property
    def diagnostics(self) -> Diagnostics:
        """Internals after the last update."""


@dataclass(frozen=True, slots=True)
class ControllerSetup:
    """What a controller is built from besides its own parameters (given by ftcbed to
    every law, built-in or plug-in).

    period_s: the control period, s. model: the paper's model parameters of the airframe
    (ftcbed.controller.model.ModelParams; declared by the aircraft or identified from it).
    elevator_min_rad / elevator_max_rad: surface travel; elevator_tau_s, elevator_rate_max_rad_s:
    the actuator's first-order lag and rate limit (NaN when the plant has none).
    prefilter, prefilter_bandwidth_rad_s: the scenario's reference prefilter.
    airspeed_hold: the throttle loop's gains (ftcbed.controller.airspeed_hold.AirspeedHoldGains).
    trim_point: the JSBSim trim of a wrapped aircraft at the scenario's condition
    (ftcbed.fdm.jsbsim.trim.TrimPoint: alpha, elevator, throttle, method, residuals); None
    for the native Aerosonde and the ideal model's own aircraft.
    linear_model: a callable `linear_model(full=False)` giving the linear model of JSBSim's
    aircraft at the scenario's trim (ftcbed.fdm.jsbsim.linearize.LinearModel: A, B, named
    states and inputs with units; longitudinal, or with full=True all six degrees of freedom
    and the radian aileron and rudder commands), computed on the first call (it flies
    JSBSim); for the scenario's aircraft, native or wrapped, whichever plant flies it.
    """

    period_s: float
    model: ModelParams
    elevator_min_rad: float
    elevator_max_rad: float
    elevator_tau_s: float = NAN
    elevator_rate_max_rad_s: float = NAN
    prefilter: PrefilterKind = "first_order"
    prefilter_bandwidth_rad_s: float = 5.0
    airspeed_hold: object = None
    trim_point: object = None
    linear_model: object = None
