"""Lateral-directional laws: the bank / heading hold with yaw damper as a law of its own, and
the composition that lets a longitudinal law fly with one (`FullAxis`).

A lateral law is an object with `reset()` and
`update(t_s, observation, reference) -> (aileron_cmd_rad, rudder_cmd_rad)` (each None: the
plant's own hold flies that surface), built as `Class(setup, params)` like a controller.
`FullAxis(longitudinal, lateral)` is a Controller whose Command carries the longitudinal
law's elevator and throttle and the lateral law's aileron and rudder; it has the
`lateral_commands` capability (a plant without it refuses the flight, exit 2).

LateralHold (the built-in `hold`): the structure of the plant's hold inside JSBSim's FCS
(aircraft/systems/ftcbed_lateral.xml), computed at the control rate from the observation:

    e_psi   = wrap(psi_ref - psi)                                        (rad)
    phi_cmd = clip(k_psi e_psi, +-phi_max)   (or the reference's bank command, if given)
    aileron = k_phi (phi_cmd - phi) - k_p p + integral,  integral' = ki_phi (phi_cmd - phi)
    rudder  = k_r r                                                      (yaw damper)

Signs are JSBSim's: + aileron rolls right, + rudder yaws left (so k_r > 0 damps yaw).
Defaults: the Aerosonde's gains of ftcbed_fcs.xml (docs/aircraft.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ftcbed.fdm.plant import LATERAL_COMMANDS, Command


@dataclass(frozen=True)
class LateralGains:
    """Gains of LateralHold: k_phi rad aileron per rad bank error, k_p rad per rad/s of roll
    rate, k_psi rad bank per rad heading error, phi_max_rad the bank limit, k_r rad rudder
    per rad/s of yaw rate, ki_phi_1_s rad aileron per rad s of bank error."""

    k_phi: float = 0.2
    k_p: float = 0.02
    k_psi: float = 1.0
    phi_max_rad: float = 0.35
    k_r: float = 0.1
    ki_phi_1_s: float = 0.0

    def __post_init__(self):
        for name in ("k_phi", "k_p", "k_psi", "phi_max_rad", "k_r", "ki_phi_1_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name}: must be finite and >= 0, got {v!r}")


def wrap_rad(a: float) -> float:
    """The angle a in (-pi, pi] (rad)."""
    return math.atan2(math.sin(a), math.cos(a))


def bank_command_rad(reference, psi_rad: float, k_psi: float, phi_max_rad: float) -> float:
    """The bank a lateral law flies (rad): the reference's bank_cmd_rad when it gives one,
    else k_psi x the heading error to its heading_cmd_rad, clipped to +-phi_max_rad."""
    bank = getattr(reference, "bank_cmd_rad", math.nan)
    if math.isfinite(bank):
        return bank
    heading = getattr(reference, "heading_cmd_rad", math.nan)
    if not math.isfinite(heading):
        return 0.0
    return min(max(k_psi * wrap_rad(heading - psi_rad), -phi_max_rad), phi_max_rad)


class LateralHold:
    """The bank / heading hold with yaw damper (module docstring), as a lateral law."""

    Params = LateralGains
    name = "hold"

    def __init__(self, setup, params: LateralGains | None = None):
        self.params = params or LateralGains()
        self.period_s = setup.period_s
        self.reset()

    def reset(self) -> None:
        self._integral = 0.0

    def update(self, t_s: float, obs, reference) -> tuple[float, float]:
        g = self.params
        e_phi = bank_command_rad(reference, obs.psi_rad, g.k_psi, g.phi_max_rad) - obs.phi_rad
        self._integral += g.ki_phi_1_s * e_phi * self.period_s
        return g.k_phi * e_phi - g.k_p * obs.p_rad_s + self._integral, g.k_r * obs.r_rad_s


class FullAxis:
    """A Controller: `longitudinal`'s elevator and throttle, `lateral`'s aileron and rudder
    (module docstring). Its diagnostics, period and name are the longitudinal law's (the
    name joined with the lateral law's)."""

    def __init__(self, longitudinal, lateral):
        self.longitudinal, self.lateral = longitudinal, lateral
        self.period_s = longitudinal.period_s
        self.name = f"{longitudinal.name}+{getattr(lateral, 'name', type(lateral).__name__)}"
        self.params = getattr(longitudinal, "params", None)
        self.capabilities = frozenset(getattr(longitudinal, "capabilities", ())) | {
            LATERAL_COMMANDS}
        bound = getattr(longitudinal, "fixed_time_bound_s", None)
        if bound is not None:
            self.fixed_time_bound_s = bound

    def reset(self) -> None:
        self.longitudinal.reset()
        self.lateral.reset()

    def update(self, t_s: float, obs, reference) -> Command:
        c = self.longitudinal.update(t_s, obs, reference)
        aileron, rudder = self.lateral.update(t_s, obs, reference)
        return Command(c.elevator_cmd_rad, c.throttle_cmd,
                       None if aileron is None else float(aileron),
                       None if rudder is None else float(rudder), c.engine_throttle_cmds)

    @property
    def diagnostics(self):
        return self.longitudinal.diagnostics
