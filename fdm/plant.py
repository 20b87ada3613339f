"""The `Plant` protocol shared by the ideal model and the JSBSim plant.

Everything that crosses this boundary is SI (m, s, kg, rad, N) with the unit in
the field name. Plants never advance time on their own: the runner calls `step`
once per plant step of length `dt_s` (fixed at construction).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

from ftcbed.fdm.fast_construct import fast_constructor

ZERO3: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True, slots=True)
class InitialCondition:
    """Where a flight starts.

    trim=True starts from the plant's trim at (altitude, airspeed, gamma);
    trim=False is the paper's x(0) = 0 (gamma = alpha = q = 0, theta = 0) at that
    altitude and airspeed (JSBSim: trimmed throttle, elevator at its trim value).
    """

    altitude_m: float = 1000.0
    airspeed_mps: float = 25.0
    gamma_rad: float = 0.0
    trim: bool = True
    heading_rad: float = 0.0
    latitude_deg: float = 47.397742
    longitude_deg: float = 8.545594


@dataclass(frozen=True, slots=True)
class Command:
    """Actuator commands from a controller (before any fault).

    elevator_cmd_rad: elevator (rad, trailing edge down +); throttle_cmd: shared throttle of
    every engine in [0, 1]. The lateral and per-engine commands are optional: None leaves the
    axis to the plant (its built-in lateral hold flies aileron and rudder; every engine gets
    throttle_cmd), so a longitudinal law's commands are unchanged. A plant takes them only if
    its capabilities say so (LATERAL_COMMANDS, ENGINE_COMMANDS).
    aileron_cmd_rad: roll command (rad, + rolls right: right aileron trailing edge up);
    rudder_cmd_rad: rudder (rad, + trailing edge left, yaws left);
    engine_throttle_cmds: one throttle in [0, 1] per engine, engine 0 first (tuple).
    """

    elevator_cmd_rad: float
    throttle_cmd: float  # [0, 1]
    aileron_cmd_rad: float | None = None
    rudder_cmd_rad: float | None = None
    engine_throttle_cmds: tuple[float, ...] | None = None

    @property
    def lateral(self) -> bool:
        """True when the command takes over the lateral axis (aileron or rudder given)."""
        return self.aileron_cmd_rad is not None or self.rudder_cmd_rad is not None


#: capability of a plant that takes Command.aileron_cmd_rad / rudder_cmd_rad
LATERAL_COMMANDS = "lateral_commands"
#: capability of a plant that takes Command.engine_throttle_cmds
ENGINE_COMMANDS = "engine_commands"
#: capability of a plant that applies faults to aileron, rudder and engine[i] targets
LATERAL_FAULTS = "lateral_faults"


@dataclass(frozen=True, slots=True)
class WindSample:
    """Wind acting during one plant step.

    wind_ned_mps: velocity of the air mass in NED (steady + gust), m/s, shape (3,).
      A wind *from* the north (headwind when flying north) is wind_ned_mps[0] < 0.
    gust_pqr_rad_s: rotational gust (p_g, q_g, r_g), rad/s; the aerodynamics see
      body rates minus these.
    paper_delta: the paper's (56) additive disturbances (dgamma rad/s, dalpha rad/s,
      dq rad/s^2), added directly to the ideal model's derivatives; the JSBSim plant
      ignores it (it gets the physical wind instead).
    """

    wind_ned_mps: tuple[float, float, float] = ZERO3
    gust_pqr_rad_s: tuple[float, float, float] = ZERO3
    paper_delta: tuple[float, float, float] = ZERO3


CALM = WindSample()


@dataclass(frozen=True, slots=True)
class SurfaceFault:
    """The fault in force on one actuator beyond the elevator and the shared throttle (an
    aileron, the rudder, an engine), with the meaning of FaultState's elevator fields:
    surface (engine throttle) = effectiveness * command + bias (rad for a surface, a fraction
    of full throttle for an engine); stuck: hold; hardover: +1/-1 to that travel limit (an
    engine: full/idle), 0 off; zero: 0 rad (an engine: flame-out, throttle 0);
    rate_limit_scale x the actuator rate limit; runaway_rate_rad_s: drift at this rate
    (rad/s) to a travel limit; limit_scale x both travel limits."""

    effectiveness: float = 1.0
    bias: float = 0.0
    stuck: bool = False
    hardover: int = 0
    zero: bool = False
    rate_limit_scale: float = 1.0
    runaway_rate_rad_s: float = 0.0
    limit_scale: float = 1.0


NO_SURFACE_FAULT = SurfaceFault()


@dataclass(frozen=True, slots=True)
class FaultState:
    """Actuator fault in force during one plant step (the fault model (4)).

    Surface = effectiveness * command + bias, then the actuator (limits, rate).
    stuck: hold the surface where it is; hardover: drive to +1/-1 x limit (0 = off);
    zero: float to 0 rad. rate_limit_scale multiplies the actuator rate limit.
    A negative effectiveness is a control reversal. runaway_rate: the surface drifts from
    where it is at this rate (rad/s, sign = direction) until a travel limit, whatever the
    command; limit_scale in (0, 1] scales both travel limits (reduced position limits).
    """

    elevator_effectiveness: float = 1.0
    elevator_bias_rad: float = 0.0
    elevator_stuck: bool = False
    elevator_hardover: int = 0
    elevator_zero: bool = False
    elevator_rate_limit_scale: float = 1.0
    throttle_effectiveness: float = 1.0
    throttle_bias: float = 0.0
    throttle_stuck: bool = False
    elevator_runaway_rate_rad_s: float = 0.0   # != 0: the surface drifts at this rate
    elevator_limit_scale: float = 1.0          # travel limits x this (reduced position limits)
    # the faults of the other targets ("aileron", "aileron_left", "aileron_right", "rudder",
    # "engine[i]"): (target, SurfaceFault) pairs sorted by target, () when there are none
    surfaces: tuple[tuple[str, SurfaceFault], ...] = ()

    def surface(self, target: str) -> SurfaceFault:
        """The fault in force on `target` (NO_SURFACE_FAULT: none)."""
        for name, f in self.surfaces:
            if name == target:
                return f
        return NO_SURFACE_FAULT


NOMINAL = FaultState()


@dataclass(frozen=True, slots=True)
class Observation:
    """Measured state after a plant step (SI; angles rad, rates rad/s).

    gamma_rad is the inertial flight-path angle, alpha_rad the air-relative angle
    of attack. d_true_* are the true lumped disturbances of the paper's model (6),
    d_i = x_i' - f_i - g_i x_{i+1}, evaluated with the plant's exact derivatives.
    """

    t_s: float
    gamma_rad: float
    alpha_rad: float
    q_rad_s: float
    theta_rad: float
    airspeed_mps: float
    altitude_m: float
    north_m: float
    rho_kgm3: float
    elevator_rad: float
    throttle: float
    d_true: tuple[float, float, float] = ZERO3
    east_m: float = 0.0
    groundspeed_mps: float = 0.0
    climb_rate_mps: float = 0.0
    phi_rad: float = 0.0
    psi_rad: float = 0.0
    beta_rad: float = 0.0
    p_rad_s: float = 0.0
    r_rad_s: float = 0.0
    accel_body_mps2: tuple[float, float, float] = ZERO3  # specific force, body axes
    latitude_deg: float = 0.0
    longitude_deg: float = 0.0
    wind_ned_mps: tuple[float, float, float] = ZERO3
    thrust_n: float = 0.0
    on_ground: bool = False   # a landing-gear or contact point touches the terrain
    extra: dict = field(default_factory=dict)  # plant-specific diagnostics (floats)


# the objects built once per step or tick (ftcbed.fdm.fast_construct: a speed trick with its
# fallback, the dataclass itself)
#: Observation(*values), every field given in order (t_s ... extra): for a plant's step
new_observation = fast_constructor(Observation)
#: Command(elevator_cmd_rad, throttle_cmd[, aileron, rudder, engines]): for a controller's tick
new_command = fast_constructor(Command)
#: FaultState(*values), all 12 fields in order: for ftcbed.fdm.faults.FaultSchedule.state_at
new_fault_state = fast_constructor(FaultState)


class PlantError(RuntimeError):
    """A plant could not be built or initialised (bad aircraft, trim failure...)."""


@runtime_checkable
class Plant(Protocol):
    """A longitudinal flight model stepped by the runner."""

    name: str
    dt_s: float

    def reset(self, initial_condition: InitialCondition, seed: int) -> Observation:
        """Initialise (trim if asked) and return the first observation at t = 0."""

    def apply_faults(self, fault: FaultState) -> None:
        """Set the actuator fault in force from the next step on."""

    def step(self, command: Command, wind: WindSample) -> Observation:
        """Advance one plant step of dt_s under `command` and `wind`."""

    def advance(self, command: Command, wind: WindSample) -> None:
        """Exactly `step` without building an Observation (bit-identical state): the
        runner uses it for all but the last plant step of a control period. A plant may
        also offer `advance_steps(command, wind, n)`, exactly n `advance` calls in one
        (optional, not part of this protocol's checks: the runner looks for it, and
        ftcbed.testing.check_plant holds it equal to advance)."""

    def trim_command(self) -> Command:
        """The trim elevator and throttle found by the last reset."""
