"""Lateral-directional laws: the bank / heading hold with yaw damper as a law of its own, and
the composition that lets a longitudinal law fly with one (`FullAxis`).

A lateral law is an object with `reset()` and
`update(t_s, observation, reference) -> (aileron_cmd_rad, rudder_cmd_rad)` (each None: the
plant's own hold flies that surface), built as `Class(setup, params)` like a controller.
`FullAxis(longitudinal, lateral)` is a Controller whose Command carries the longitudinal
law's elevator and throttle and the lateral law's aileron and rudder; it has the
`lateral_commands` capability (a plant without it refuses the flight, exit 2).

LateralHold (the built-in `hold`): the plant's hold inside JSBSim's FCS as a law, the same
steps (ftcbed.fdm.lateral_hold.LAW, the one statement of the law, which also generates
aircraft/systems/ftcbed_lateral.xml) evaluated at the control rate on the observation, the
bank command replaced by the reference's bank_cmd_rad when it gives one. Its gains
(LateralGains) default to the Aerosonde's, ftcbed.fdm.lateral_hold.GAINS.
Signs are JSBSim's: + aileron rolls right, + rudder yaws left (so k_r > 0 damps yaw).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ftcbed.fdm import lateral_hold
from ftcbed.fdm.plant import LATERAL_COMMANDS, Command


def _aerosonde(name: str):
    """A LateralGains field defaulting to the Aerosonde's value in lateral_hold.GAINS (read
    when the gains are made, so GAINS is the one place of the number)."""
    return field(default_factory=lambda: lateral_hold.aerosonde(name))


@dataclass(frozen=True)
class LateralGains:
    """Gains of LateralHold (ftcbed.fdm.lateral_hold.GAINS: the property and unit of each):
    k_phi rad aileron per rad bank error, k_p rad per rad/s of roll rate, k_psi rad bank per
    rad heading error, phi_max_rad the bank limit, k_r rad rudder per rad/s of yaw rate,
    ki_phi_1_s rad aileron per rad s of bank error, max_cmd_rad the clip of the integral and
    of each command (1e9: none)."""

    k_phi: float = _aerosonde("k_phi")
    k_p: float = _aerosonde("k_p")
    k_psi: float = _aerosonde("k_psi")
    phi_max_rad: float = _aerosonde("phi_max_rad")
    k_r: float = _aerosonde("k_r")
    ki_phi_1_s: float = _aerosonde("ki_phi_1_s")
    max_cmd: float = _aerosonde("max_cmd")

    def __post_init__(self):
        for g in lateral_hold.GAINS:
            v = getattr(self, g.field)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{g.field}: must be finite and >= 0, got {v!r}")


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
    h = lateral_hold      # the hold's heading loop (its first steps)
    return h.evaluate({h.HEADING_REF: heading, h.PSI: psi_rad, h.P + "k-psi": k_psi,
                       h.P + "phi-max-rad": phi_max_rad, h.P + "phi-min-rad": -phi_max_rad},
                      until=h.PHI_CMD)[h.PHI_CMD]


class LateralHold:
    """The bank / heading hold with yaw damper (module docstring), as a lateral law."""

    Params = LateralGains
    name = "hold"

    def __init__(self, setup, params: LateralGains | None = None):
        self.params = params or LateralGains()
        self.period_s = setup.period_s
        self._gains = lateral_hold.gain_values(self.params)
        self.reset()

    def reset(self) -> None:
        self._integral = 0.0

    def update(self, t_s: float, obs, reference) -> tuple[float, float]:
        h = lateral_hold
        heading = getattr(reference, "heading_cmd_rad", math.nan)
        bank = getattr(reference, "bank_cmd_rad", math.nan)
        given = bank if math.isfinite(bank) else (None if math.isfinite(heading) else 0.0)
        out = h.evaluate({**self._gains, h.HEADING_REF: heading, h.DT: self.period_s,
                          h.INTEGRAL: self._integral, h.PSI: obs.psi_rad, h.PHI: obs.phi_rad,
                          h.P_RATE: obs.p_rad_s, h.R_RATE: obs.r_rad_s},
                         None if given is None else {h.PHI_CMD: given})
        self._integral = out[h.INTEGRAL]
        return out[h.AILERON], out[h.RUDDER]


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
