"""An example full-axis plug-in for ftcbed: the paper's longitudinal law with a lateral law of
the user's own that rolls with the rudder when the aileron does not answer.

    controller:
      name: proposed                                  # the paper's law flies elevator, throttle
      lateral: {name: "full_axis:RudderAssistLateral", params: {k_phi_rudder: 1.2}}

ftcbed finds `full_axis` next to the scenario file (examples/aileron-stuck-rudder.yaml) and
flies ftcbed.controller.lateral.FullAxis(paper's law, RudderAssistLateral(setup, params)):
the Command then carries aileron_cmd_rad and rudder_cmd_rad, and the plant's own lateral hold
stands aside (only a plant with the `lateral_commands` capability takes it: JSBSim).

Law (JSBSim's signs: + aileron rolls right, + rudder yaws left; phi bank, p, r body rates):
    phi_c   = clip(k_psi wrap(psi_ref - psi), +-phi_max)      (heading -> bank command)
    e       = phi_c - phi,   I' = e
    aileron = k_phi e - k_p p                                 (the hold's roll loop)
    rudder  = k_r r - k_phi_rudder e - ki_rudder I            (yaw damper + roll by sideslip)
The rudder's bank terms use the dihedral effect: a rudder to the right (negative) yaws the
nose right, the sideslip (beta < 0) rolls the aircraft right through Cl_beta < 0. With a
working aileron they only add a little sideslip; with the aileron stuck they are what holds
the wings level (the integral carries the steady rudder the stuck aileron's moment needs).
No fault detection: the same law flies before and after the fault.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ftcbed.controller.lateral import bank_command_rad


@dataclass(frozen=True)
class Params:
    """Gains: k_phi rad aileron per rad bank error, k_p rad per rad/s roll rate, k_psi rad
    bank per rad heading error, phi_max_rad bank limit, k_r rad rudder per rad/s yaw rate,
    k_phi_rudder rad rudder per rad bank error, ki_rudder_1_s rad rudder per rad s, the
    rudder travel rudder_max_rad (the integral stops there)."""

    k_phi: float = 0.2
    k_p: float = 0.02
    k_psi: float = 0.5
    phi_max_rad: float = 0.35
    k_r: float = 0.1
    k_phi_rudder: float = 1.2
    ki_rudder_1_s: float = 0.6
    rudder_max_rad: float = math.radians(25.0)

    def __post_init__(self):
        for name in ("k_phi", "k_p", "k_psi", "phi_max_rad", "k_r", "k_phi_rudder",
                     "ki_rudder_1_s", "rudder_max_rad"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name}: must be finite and >= 0, got {v!r}")


class RudderAssistLateral:
    """Bank / heading hold on aileron and rudder, the rudder rolling by sideslip."""

    Params = Params
    name = "full_axis:RudderAssistLateral"

    def __init__(self, setup, params: Params | None = None):
        self.params = params or Params()
        self.period_s = setup.period_s
        self.reset()

    def reset(self) -> None:
        self._i = 0.0

    def update(self, t_s: float, obs, reference) -> tuple[float, float]:
        g = self.params
        e = bank_command_rad(reference, obs.psi_rad, g.k_psi, g.phi_max_rad) - obs.phi_rad
        aileron = g.k_phi * e - g.k_p * obs.p_rad_s
        rudder = g.k_r * obs.r_rad_s - g.k_phi_rudder * e - g.ki_rudder_1_s * self._i
        if abs(rudder) < g.rudder_max_rad:          # no wind-up against the travel
            self._i += e * self.period_s
        return aileron, max(-g.rudder_max_rad, min(g.rudder_max_rad, rudder))
