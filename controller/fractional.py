"""Conventional fixed-time dynamic-surface backstepping with fractional powers (the
paper's ref. [21] class), on the same strict-feedback model (5)-(6) as the proposed law.

Errors z1 = x1 - x1c, z2 = x2 - x2c, z3 = x3 - x3c, sig(z)^a = |z|^a sign(z), 0 < a < 1 < b:

    x2d = [ -f1 - d1_hat - k11 sig_eps(z1)^a - k12 sig(z1)^b - k13 z1 + x1c' ] / g1
    x3d =   -f2 - d2_hat - k21 sig_eps(z2)^a - k22 sig(z2)^b - k23 z2 + x2c' - g1 z1
    u0  = [ -f3 - d3_hat - k31 sig_eps(z3)^a - k32 sig(z3)^b - k33 z3 + x3c' - z2 ] / g3

(g2 = 1, f2 = -gamma' as in controller/proposed.py), with first-order dynamic-surface
filters tau2 x2c' = x2d - x2c, tau3 x3c' = x3d - x3c, each stepped by one implicit Euler
step per tick. sig_eps is |z|^a sign(z) with a C1 odd quadratic patch on |z| < eps
(`sig_frac`: finite slope (2 - a) eps^(a-1) at 0; eps = 0 is the raw power). Why the patch,
and why only the z-subsystem is fixed-time: docs/baselines.md ("How
controller/fractional.py works").

The kernels: `fractional_alpha`, `fractional_q`, `fractional_elevator` (with `sig_frac`,
`sig_pow`), chained by `fractional_tick` between the steps both backstepping laws share
(controller/backstepping.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ftcbed.controller.actuator_model import ActuatorParams
from ftcbed.controller.airspeed_hold import AirspeedHoldGains
from ftcbed.controller.backstepping import ObserverBackstepping, tick_commit, tick_observe
from ftcbed.controller.fixed_time_filter import filter_params, filter_update
from ftcbed.controller.model import ModelParams
from ftcbed.controller.observer import ObserverGains
from ftcbed.controller.prefilter import PrefilterKind
from ftcbed.controller.record import fill, get, record_of
from ftcbed.controller.sign_observer import SignObserverGains
from ftcbed.controller.variants import OBSERVER_INPUTS
from ftcbed.fdm.jit import kernel


@kernel
def sig_frac(z, a, eps):
    """|z|^a sign(z) with the C1 quadratic patch on |z| < eps (see the module docstring)."""
    az = abs(z)
    if az >= eps:
        return math.copysign(az ** a, z) if az > 0.0 else 0.0
    return (2.0 - a) * eps ** (a - 1.0) * z + (a - 1.0) * eps ** (a - 2.0) * z * az


@kernel
def dsig_frac(z, a, eps):
    """d/dz of `sig_frac` (inf at z = 0 when eps = 0 and a < 1)."""
    az = abs(z)
    if az >= eps:
        if az > 0.0:
            return a * az ** (a - 1.0)
        return math.inf if a < 1.0 else (1.0 if a == 1.0 else 0.0)
    return (2.0 - a) * eps ** (a - 1.0) + 2.0 * (a - 1.0) * eps ** (a - 2.0) * az


@kernel
def sig_pow(z, b):
    """|z|^b sign(z), b > 1 (C1, no patch needed)."""
    return math.copysign(abs(z) ** b, z)


@kernel
def fractional_alpha(z1, f1, g1, d1, x1c_dot, k11, k12, k13, a, b, eps_z1):
    """x2d of the fractional law, rad."""
    return (-f1 - d1 - k11 * sig_frac(z1, a, eps_z1) - k12 * sig_pow(z1, b)
            - k13 * z1 + x1c_dot) / g1


@kernel
def fractional_q(z1, z2, f2, g1, d2, x2c_dot, k21, k22, k23, a, b, eps_z2):
    """x3d of the fractional law, rad/s (g2 = 1)."""
    return (-f2 - d2 - k21 * sig_frac(z2, a, eps_z2) - k22 * sig_pow(z2, b)
            - k23 * z2 + x2c_dot - g1 * z1)


@kernel
def fractional_elevator(z2, z3, f3, g3, d3, x3c_dot, k31, k32, k33, a, b, eps_z3):
    """u0 of the fractional law, rad (g2 = 1)."""
    return (-f3 - d3 - k31 * sig_frac(z3, a, eps_z3) - k32 * sig_pow(z3, b)
            - k33 * z3 + x3c_dot - z2) / g3


@dataclass(frozen=True, slots=True)
class FractionalGains:
    """Gains of the fractional-power law. k_i1: sig^a gains, k_i2: sig^b gains, k_i3:
    linear gains (units: per-channel powers of rad, rad/s); tau2, tau3: filter time
    constants (s); eps_z*: widths of the small-|z| patch. Defaults: tuned by
    bench/tune_baselines.py (docs/baselines.md)."""

    k11: float = 0.0331
    k12: float = 0.0331
    k13: float = 0.229
    k21: float = 0.202
    k22: float = 0.202
    k23: float = 7.22
    k31: float = 0.249
    k32: float = 0.249
    k33: float = 6.95
    a: float = 0.9
    b: float = 1.14
    eps_z1: float = 0.005
    eps_z2: float = 0.005
    eps_z3: float = 0.01
    tau2: float = 0.122
    tau3: float = 0.287

    def __post_init__(self):
        for name in self.__slots__:
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f"{name}: must be a finite number, got {v!r}")
        for name in ("k11", "k12", "k13", "k21", "k22", "k23", "k31", "k32", "k33"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"{name}: must be >= 0, got {getattr(self, name)}")
        if not 0.0 < self.a < 1.0:
            raise ValueError(f"a: the fractional exponent must be in (0, 1), got {self.a}")
        if not self.b > 1.0:
            raise ValueError(f"b: the high exponent must be > 1, got {self.b}")
        for name in ("eps_z1", "eps_z2", "eps_z3"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"{name}: patch width must be >= 0 (0 = unpatched), "
                                 f"got {getattr(self, name)}")
        for name in ("tau2", "tau3"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name}: filter time constant must be > 0 s")

    def fixed_time_bound_s(self) -> float:
        """Lemma 3 bound of the z-subsystem alone (d_hat = d, no filter errors), s:
        V' <= -mu1 V^al - mu2 V^be, al = (1+a)/2, be = (1+b)/2, mu1 = 2^al min k_i1,
        mu2 = 3^(1-be) 2^be min k_i2; T <= 1/(mu1 (1-al)) + 1/(mu2 (be-1)).
        Not a bound of the closed loop (the first-order filters are not fixed-time)."""
        al, be = 0.5 * (1.0 + self.a), 0.5 * (1.0 + self.b)
        k1 = min(self.k11, self.k21, self.k31)
        k2 = min(self.k12, self.k22, self.k32)
        if k1 <= 0.0 or k2 <= 0.0:
            return math.inf
        mu1 = 2.0 ** al * k1
        mu2 = 3.0 ** (1.0 - be) * 2.0 ** be * k2
        return 1.0 / (mu1 * (1.0 - al)) + 1.0 / (mu2 * (be - 1.0))


@dataclass(frozen=True, slots=True)
class FractionalConfig:
    """Everything the fractional law needs besides the airframe."""

    gains: FractionalGains = field(default_factory=FractionalGains)
    observer_kind: str = "adaptive"  # "adaptive" (the paper's (14)-(16)), "sign", "none"
    observer: ObserverGains = field(default_factory=ObserverGains)
    sign_observer: SignObserverGains = field(default_factory=SignObserverGains)
    prefilter: PrefilterKind = "first_order"
    prefilter_bandwidth_rad_s: float = 5.0
    airspeed_hold: AirspeedHoldGains = field(default_factory=AirspeedHoldGains)
    observer_input: str = "command"   # command | actuator_model | surface_sensor
    actuator: ActuatorParams | None = None  # the servo model's numbers (actuator_model)

    def __post_init__(self):
        if self.observer_kind not in ("adaptive", "sign", "none"):
            raise ValueError(f"observer_kind: unknown {self.observer_kind!r} (adaptive, sign, none)")
        if self.observer_input not in OBSERVER_INPUTS:
            raise ValueError(f"observer_input: unknown {self.observer_input!r} "
                             f"({', '.join(OBSERVER_INPUTS)})")


#: the law's gains as the tick reads them (FractionalGains' fields: `law.k11`, `law.a`)
FractionalLaw = record_of(FractionalGains, name="FractionalLaw")


class FractionalController(ObserverBackstepping):
    """Digital fractional-power fixed-time DSC backstepping at a fixed control period."""

    name = "fractional"
    law_record = FractionalLaw
    tick_name = "fractional_tick"

    def __init__(self, params: ModelParams, config: FractionalConfig = FractionalConfig(),
                 dt_s: float = 0.01):
        """observer_kind 'none' runs the adaptive observer with its output unused."""
        self.config = config
        super().__init__(
            params, dt_s,
            config.sign_observer if config.observer_kind == "sign" else config.observer,
            config.prefilter, config.prefilter_bandwidth_rad_s, config.airspeed_hold,
            config.observer_kind != "none", config.observer_input, config.actuator)

    def fill_law(self, p, law) -> None:
        g = self.config.gains
        filter_params(get(p, "filter2"), None, tau_s=g.tau2)
        filter_params(get(p, "filter3"), None, tau_s=g.tau3)
        fill(law, g)


@kernel
def fractional_tick(st, p, law, x1, x2, x3, v, rho, elevator_rad, throttle, gamma_cmd_rad,
                    airspeed_cmd_mps):
    """One control tick of the fractional-power law: its three virtual laws with the
    first-order filters between `tick_observe` and `tick_commit`; arguments and result as
    ftcbed.controller.proposed.proposed_tick (law: the FractionalLaw record)."""
    started = st.started != 0
    thr, f1, g1, f3, g3, gdot_model, d1, d2, d3, x1c, x1c_dot = tick_observe(
        st, p, x1, x2, x3, v, rho, elevator_rad, throttle, gamma_cmd_rad, airspeed_cmd_mps)
    z1 = x1 - x1c
    x2d = fractional_alpha(z1, f1, g1, d1, x1c_dot, law.k11, law.k12, law.k13, law.a, law.b,
                           law.eps_z1)
    x2c, x2c_dot = filter_update(st.filter2, p.filter2, x2d, p.dt_s, started)
    z2 = x2 - x2c
    x3d = fractional_q(z1, z2, -gdot_model, g1, d2, x2c_dot, law.k21, law.k22, law.k23,
                       law.a, law.b, law.eps_z2)
    x3c, x3c_dot = filter_update(st.filter3, p.filter3, x3d, p.dt_s, started)
    z3 = x3 - x3c
    u0 = fractional_elevator(z2, z3, f3, g3, d3, x3c_dot, law.k31, law.k32, law.k33, law.a,
                             law.b, law.eps_z3)
    return tick_commit(st, p, x1, x2, x3, v, rho, elevator_rad, thr, gdot_model, u0, x1c,
                       x1c_dot, z1, z2, z3, x2d, x3d)


@kernel
def fractional_tick_one(states, params, laws, x1, x2, x3, v, rho, elevator_rad, throttle,
                        gamma_cmd_rad, airspeed_cmd_mps):
    """`fractional_tick` on item 0 of record arrays."""
    return fractional_tick(states[0], params[0], laws[0], x1, x2, x3, v, rho, elevator_rad,
                           throttle, gamma_cmd_rad, airspeed_cmd_mps)
