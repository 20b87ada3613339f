"""The paper's proposed controller: adaptive-bound disturbance observer (14)-(16),
fixed-time dynamic-surface backstepping (30), (36), (43) with filters (37), (44),
reference prefilter (55), plus an airspeed hold on throttle.

Errors z1 = x1 - x1c, z2 = x2 - x2c, z3 = x3 - x3c; g2 = 1 and
f2 = -gamma' taken as the model value -(f1 + g1 x2 + d_hat1) (docs/reference/paper-spec.md).

The law's equations are the kernels `proposed_alpha` (30), `proposed_q` (36) and
`proposed_elevator` (43); `proposed_tick` chains them with the filters (37), (44) between
the steps both backstepping laws share (controller/backstepping.py: `tick_observe`,
`tick_commit`). `virtual_alpha`, `virtual_q` and `elevator_law` are the same equations
with a `ProposedGains` (for Python callers: the continuous reference, the tests).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ftcbed.controller.actuator_model import ActuatorParams
from ftcbed.controller.airspeed_hold import AirspeedHoldGains
from ftcbed.controller.backstepping import ObserverBackstepping, tick_commit, tick_observe
from ftcbed.controller.fixed_time_filter import METHODS, FilterGains, filter_params, filter_update
from ftcbed.controller.model import ModelParams
from ftcbed.controller.observer import ObserverGains
from ftcbed.controller.prefilter import PrefilterKind
from ftcbed.controller.record import fill, get, record_of
from ftcbed.controller.sign_observer import SignObserverGains
from ftcbed.controller.smooth_sign import sat
from ftcbed.controller.variants import OBSERVER_INPUTS
from ftcbed.fdm.jit import kernel


@dataclass(frozen=True, slots=True)
class ProposedGains:
    """The paper's gains (54) as defaults. Names follow the paper (k11 .. kf33)."""

    k11: float = 0.1
    k12: float = 0.1
    k13: float = 0.2
    k21: float = 0.1
    k22: float = 0.1
    k23: float = 0.7
    k31: float = 0.1
    k32: float = 0.1
    k33: float = 0.4
    eps_z1: float = 0.01
    eps_z2: float = 0.01
    eps_z3: float = 0.01
    kf21: float = 10.0
    kf22: float = 1.0
    kf23: float = 10.0
    eps_y2: float = 0.1
    kf31: float = 1.0
    kf32: float = 0.001
    kf33: float = 10.0
    eps_y3: float = 0.0001

    def __post_init__(self):
        for name in self.__slots__:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ValueError(f"{name}: must be a finite number > 0, got {v!r}")

    @property
    def filter2(self) -> FilterGains:
        return FilterGains(self.kf21, self.kf22, self.kf23, self.eps_y2)

    @property
    def filter3(self) -> FilterGains:
        return FilterGains(self.kf31, self.kf32, self.kf33, self.eps_y3)

    def fixed_time_bound_s(self) -> float:
        """Theorem 12's settling bound 2/mu3 + 1/nu4 (Lemma 3, exponents 1/2 and 2), s."""
        mu3 = math.sqrt(2.0) * min(self.k11, self.k21, self.k31, self.kf21, self.kf31)
        mu4 = 4.0 * min(self.k12, self.k22, self.k32, self.kf22, self.kf32)
        return 2.0 / mu3 + 1.0 / mu4


@dataclass(frozen=True, slots=True)
class ProposedConfig:
    """Everything the proposed controller needs besides the airframe."""

    gains: ProposedGains = field(default_factory=ProposedGains)
    observer: ObserverGains = field(default_factory=ObserverGains)
    prefilter: PrefilterKind = "first_order"
    prefilter_bandwidth_rad_s: float = 5.0
    airspeed_hold: AirspeedHoldGains = field(default_factory=AirspeedHoldGains)
    use_observer: bool = True  # False: d_hat = 0 (ablation)
    observer_input: str = "command"   # command | actuator_model | surface_sensor
    actuator: ActuatorParams | None = None  # the servo model's numbers (actuator_model)
    #: how filters (37), (44) are stepped (fixed_time_filter.METHODS): implicit_euler (the
    #: design) or forward_euler (the stiffness demonstration)
    filter_method: str = "implicit_euler"

    def __post_init__(self):
        if self.filter_method not in METHODS:
            raise ValueError(f"filter_method: unknown {self.filter_method!r} ({', '.join(METHODS)})")
        if self.observer_input not in OBSERVER_INPUTS:
            raise ValueError(f"observer_input: unknown {self.observer_input!r} "
                             f"({', '.join(OBSERVER_INPUTS)})")


@kernel
def proposed_alpha(z1, f1, g1, d1, x1c_dot, k11, k12, k13, eps_z1, kf23):
    """(30): the virtual angle of attack x2d, rad."""
    return (-f1 - d1 - k11 * sat(z1, k11, eps_z1) - k12 * z1 ** 3.0
            - (0.5 * k13 + g1 * g1 / (2.0 * kf23)) * z1 + x1c_dot) / g1


@kernel
def proposed_q(z1, z2, f2, g1, d2, x2c_dot, k21, k22, k23, eps_z2, kf33):
    """(36): the virtual pitch rate x3d, rad/s (g2 = 1)."""
    return (-f2 - d2 - k21 * sat(z2, k21, eps_z2) - k22 * z2 ** 3.0
            - (0.5 * k23 + 1.0 / (2.0 * kf33)) * z2 + x2c_dot - g1 * z1)


@kernel
def proposed_elevator(z2, z3, f3, g3, d3, x3c_dot, k31, k32, k33, eps_z3):
    """(43): the elevator command u0, rad (g2 = 1)."""
    return (-f3 - d3 - k31 * sat(z3, k31, eps_z3) - k32 * z3 ** 3.0
            - k33 * z3 + x3c_dot - z2) / g3


def virtual_alpha(z1: float, f1: float, g1: float, d1: float, x1c_dot: float,
                  g: ProposedGains) -> float:
    """x2d of (30), rad, with the gains g: x2d = (-f1 - d1 - k11 sat(z1; k11, eps_z1)
    - k12 z1^3 - (k13/2 + g1^2/(2 kf23)) z1 + x1c') / g1."""
    return proposed_alpha(z1, f1, g1, d1, x1c_dot, g.k11, g.k12, g.k13, g.eps_z1, g.kf23)


def virtual_q(z1: float, z2: float, f2: float, g1: float, d2: float, x2c_dot: float,
              g: ProposedGains) -> float:
    """x3d of (36), rad/s (g2 = 1), with the gains g: -f2 - d2 - k21 sat(z2; k21, eps_z2)
    - k22 z2^3 - (k23/2 + 1/(2 kf33)) z2 + x2c' - g1 z1."""
    return proposed_q(z1, z2, f2, g1, d2, x2c_dot, g.k21, g.k22, g.k23, g.eps_z2, g.kf33)


def elevator_law(z2: float, z3: float, f3: float, g3: float, d3: float, x3c_dot: float,
                 g: ProposedGains) -> float:
    """u0 of (43), rad (g2 = 1), with the gains g: (-f3 - d3 - k31 sat(z3; k31, eps_z3)
    - k32 z3^3 - k33 z3 + x3c' - z2) / g3."""
    return proposed_elevator(z2, z3, f3, g3, d3, x3c_dot, g.k31, g.k32, g.k33, g.eps_z3)


#: the law's gains as the tick reads them (ProposedGains' fields: `law.k11`)
ProposedLaw = record_of(ProposedGains, name="ProposedLaw")


class ProposedController(ObserverBackstepping):
    """Digital implementation of the paper's controller at a fixed control period."""

    name = "proposed"
    law_record = ProposedLaw
    tick_name = "proposed_tick"

    def __init__(self, params: ModelParams, config: ProposedConfig = ProposedConfig(),
                 dt_s: float = 0.01, observer: SignObserverGains | None = None):
        """observer: SignObserverGains to run the sign observer instead of the paper's
        adaptive-bound one (default: config.observer on the three channels)."""
        self.config = config
        super().__init__(
            params, dt_s, observer if observer is not None else config.observer,
            config.prefilter, config.prefilter_bandwidth_rad_s, config.airspeed_hold,
            config.use_observer, config.observer_input, config.actuator)

    @property
    def fixed_time_bound_s(self) -> float:
        """Theorem 12's settling bound 2/mu3 + 1/mu4 of these gains, s."""
        return self.config.gains.fixed_time_bound_s()

    def fill_law(self, p, law) -> None:
        g = self.config.gains
        filter_params(get(p, "filter2"), self.config.filter_method, g.filter2)
        filter_params(get(p, "filter3"), self.config.filter_method, g.filter3)
        fill(law, g)


@kernel
def proposed_tick(st, p, law, x1, x2, x3, v, rho, elevator_rad, throttle, gamma_cmd_rad,
                  airspeed_cmd_mps):
    """One control tick of the proposed law: the fixed-time DSC steps (30) -> (37) ->
    (36) -> (44) -> (43) between `tick_observe` and `tick_commit`. st: BacksteppingState
    (updated in place), p: BacksteppingParams, law: the ProposedLaw record. x1, x2, x3 =
    gamma, alpha, q (rad, rad, rad/s); v airspeed (m/s); rho (kg/m^3); elevator_rad,
    throttle: the observed surface and throttle. Returns (elevator command rad, throttle
    command in [0, 1], `tick_diagnostics(st)` of this tick)."""
    started = st.started != 0
    thr, f1, g1, f3, g3, gdot_model, d1, d2, d3, x1c, x1c_dot = tick_observe(
        st, p, x1, x2, x3, v, rho, elevator_rad, throttle, gamma_cmd_rad, airspeed_cmd_mps)
    z1 = x1 - x1c
    x2d = proposed_alpha(z1, f1, g1, d1, x1c_dot, law.k11, law.k12, law.k13, law.eps_z1,
                         law.kf23)
    x2c, x2c_dot = filter_update(st.filter2, p.filter2, x2d, p.dt_s, started)
    z2 = x2 - x2c
    x3d = proposed_q(z1, z2, -gdot_model, g1, d2, x2c_dot, law.k21, law.k22, law.k23,
                     law.eps_z2, law.kf33)
    x3c, x3c_dot = filter_update(st.filter3, p.filter3, x3d, p.dt_s, started)
    z3 = x3 - x3c
    u0 = proposed_elevator(z2, z3, f3, g3, d3, x3c_dot, law.k31, law.k32, law.k33, law.eps_z3)
    return tick_commit(st, p, x1, x2, x3, v, rho, elevator_rad, thr, gdot_model, u0, x1c,
                       x1c_dot, z1, z2, z3, x2d, x3d)


@kernel
def proposed_tick_one(states, params, laws, x1, x2, x3, v, rho, elevator_rad, throttle,
                      gamma_cmd_rad, airspeed_cmd_mps):
    """`proposed_tick` on item 0 of record arrays (a record array crosses into compiled
    code faster than a single record)."""
    return proposed_tick(states[0], params[0], laws[0], x1, x2, x3, v, rho, elevator_rad,
                         throttle, gamma_cmd_rad, airspeed_cmd_mps)
