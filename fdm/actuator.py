"""A plant behind an elevator actuator: JSBSim's elevator path for a plant that has none.

    plant = ElevatorActuator(IdealPlant(...), tau_s=0.05, rate_max_rad_s=..., min_rad, max_rad)

Per plant step, as aircraft/systems/ftcbed_fcs.xml does inside JSBSim: the elevator fault of
the FaultState (stuck, zero, hard-over, runaway, else p1 u0 + b) -> first-order lag tau (exact at the
plant step: x += (u - x)(1 - exp(-dt/tau))) -> rate limit (rate_max x the fault's rate
scale) -> clip at the travel (x the fault's limit scale). The inner plant gets the surface as its elevator command and
only the throttle part of the fault. Its observation is passed on with d_true referred
to the controller's COMMAND u0, as the paper's lumped d3 is: d3 + g3 (surface - u0).
"""
from __future__ import annotations

import dataclasses
import math

from ftcbed.fdm.paper_model import model_terms
from ftcbed.fdm.plant import NOMINAL, Command, FaultState, InitialCondition, Observation


class ElevatorActuator:
    """Wraps a Plant (see the module docstring); itself a Plant."""

    def __init__(self, inner, tau_s: float, rate_max_rad_s: float, min_rad: float, max_rad: float):
        if not (tau_s >= 0 and rate_max_rad_s > 0 and min_rad < max_rad):
            raise ValueError("tau_s >= 0, rate_max_rad_s > 0 and min_rad < max_rad expected")
        self.inner = inner
        self.name = f"{inner.name}+actuator"
        self.dt_s = inner.dt_s
        self.tau_s, self.rate_max_rad_s = tau_s, rate_max_rad_s
        self.min_rad, self.max_rad = min_rad, max_rad
        self._lag = 1.0 - math.exp(-self.dt_s / tau_s) if tau_s > 0 else 1.0
        self._fault = NOMINAL
        self._de = 0.0
        self._u0 = 0.0

    @property
    def af(self):
        """The inner plant's airframe (an identified one exists only after its reset)."""
        return getattr(self.inner, "af", None)

    @property
    def aircraft(self):
        return getattr(self.inner, "aircraft", None)

    @property
    def capabilities(self) -> frozenset:
        return frozenset(getattr(self.inner, "capabilities", ())) | {"actuator_dynamics",
                                                                     "elevator_limits"}

    def reset(self, initial_condition: InitialCondition, seed: int) -> Observation:
        obs = self.inner.reset(initial_condition, seed)
        self._fault = NOMINAL
        self.inner.apply_faults(NOMINAL)
        self._de = obs.elevator_rad
        self._u0 = obs.elevator_rad
        return obs

    def apply_faults(self, fault: FaultState) -> None:
        self._fault = fault
        # the inner plant keeps only the throttle part
        self.inner.apply_faults(dataclasses.replace(
            NOMINAL, throttle_effectiveness=fault.throttle_effectiveness,
            throttle_bias=fault.throttle_bias, throttle_stuck=fault.throttle_stuck))

    def trim_command(self) -> Command:
        return self.inner.trim_command()

    def _surface(self, u0: float) -> float:
        f = self._fault
        if f.elevator_stuck:
            return self._de
        r = self.rate_max_rad_s * f.elevator_rate_limit_scale * self.dt_s
        if f.elevator_zero:
            u = 0.0
        elif f.elevator_hardover:
            u = self.max_rad if f.elevator_hardover > 0 else self.min_rad
        elif f.elevator_runaway_rate_rad_s:
            # as in the FCS: driven to +-1 rad through a rate limit of abs(rate)
            u = math.copysign(1.0, f.elevator_runaway_rate_rad_s)
            r = abs(f.elevator_runaway_rate_rad_s) * self.dt_s
        else:
            u = f.elevator_effectiveness * u0 + f.elevator_bias_rad
        step = (u - self._de) * self._lag
        s = f.elevator_limit_scale           # reduced position limits (1 = nominal)
        return min(max(self._de + max(-r, min(r, step)), self.min_rad * s), self.max_rad * s)

    def advance(self, command: Command, wind) -> None:
        self._de = self._surface(command.elevator_cmd_rad)
        self._u0 = command.elevator_cmd_rad
        self.inner.advance(Command(self._de, command.throttle_cmd), wind)

    def step(self, command: Command, wind) -> Observation:
        self._de = self._surface(command.elevator_cmd_rad)
        self._u0 = command.elevator_cmd_rad
        o = self.inner.step(Command(self._de, command.throttle_cmd), wind)
        mt = model_terms(o.gamma_rad, o.alpha_rad, o.q_rad_s, o.airspeed_mps, o.rho_kgm3,
                         o.thrust_n, self.af)
        d = o.d_true
        return dataclasses.replace(o, d_true=(d[0], d[1], d[2] + mt.g3 * (o.elevator_rad - self._u0)))
