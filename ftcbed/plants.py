"""Plant selection: the plant registry's built-in entries and the factory.

Built-ins (`ftcbed.registry.PLANTS`, registered like plug-ins, each with its `Params`):
- jsbsim: the aircraft flown by JSBSim (ftcbed.fdm.jsbsim.plant.JSBSimPlant);
- ideal:  the paper's three-state model of the same airframe (ftcbed.fdm.ideal.IdealPlant).
A plug-in plant is `plant.name: "module:Class"` (or an entry point of the group
`ftcbed.plants`), built as `Class(setup, params)` with a `PlantSetup`; it must meet the
`ftcbed.fdm.plant.Plant` protocol (ftcbed.testing.check_plant). docs/extending.md.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from ftcbed.fdm.jsbsim.aircraft import AircraftError, resolve_aircraft
from ftcbed.fdm.jsbsim.axes import aircraft_capabilities, aircraft_fault_targets
from ftcbed.fdm.plant import PlantError
from ftcbed.registry import PLANTS, Entry, RegistryError, entry_of  # noqa: F401


@dataclass(frozen=True)
class PlantSetup:
    """What a plant is built from: aircraft name, plant rate (Hz), JSBSim's own turbulence
    settings (None: none) and the scenario's plant section (ftcbed.scenario.schema.PlantSpec)."""

    aircraft: str
    sim_rate_hz: float
    native_turbulence: dict | None = None
    spec: Any = None


# ------------------------------------------------------------------ the built-in plants
# Each is a factory `plant(setup, params)` with its `Params` dataclass and `capabilities`,
# registered through ftcbed.registry.entry_of exactly as a plug-in class is; a built-in's
# Params are read from the scenario's plant section (fields of the same names).

@dataclass(frozen=True)
class JSBSimParams:
    """actuators: the plant section's elevator/throttle servo overrides
    (ftcbed.scenario.schema.ActuatorsSpec; None: the aircraft's own)."""

    actuators: Any = None


@dataclass(frozen=True)
class IdealParams:
    """speed_model: constant or dynamic airspeed; elevator_limits: clip the elevator to the
    aircraft's travel (None: an identified aircraft yes, the native one no);
    actuators: servo overrides (ftcbed.scenario.schema.ActuatorsSpec)."""

    speed_model: str = "constant"
    elevator_limits: bool | None = None
    actuators: Any = None


def jsbsim(setup: PlantSetup, params: JSBSimParams | None = None):
    """the aircraft flown by JSBSim (6-DOF, faults inside its FCS)"""
    from ftcbed.fdm.jsbsim.plant import JSBSimPlant  # lazy: start-up budget: loads jsbsim only when used
    act = params.actuators.to_fdm() if params is not None and params.actuators is not None \
        else None
    return JSBSimPlant(setup.aircraft, setup.sim_rate_hz, native_turbulence=setup.native_turbulence,
                       **({"actuators": act} if act is not None else {}))


def _jsbsim_axes(setup: PlantSetup) -> tuple[frozenset, frozenset]:
    """The capabilities and fault targets the jsbsim plant of `setup.aircraft` will have,
    from the resolved aircraft (ftcbed.fdm.jsbsim.axes: no JSBSim, no FDM, once the
    wrapper of a foreign aircraft is in its cache)."""
    try:
        ac = resolve_aircraft(setup.aircraft)
    except (AircraftError, RuntimeError) as e:
        raise PlantError(str(e)) from e
    return jsbsim.capabilities | aircraft_capabilities(ac), aircraft_fault_targets(ac)


jsbsim.Params = JSBSimParams
#: a factory's optional `axes(setup) -> (capabilities, fault_targets)`: what its plant will
#: have, known before it is built (ftcbed.flight.preflight.check_plant_axes)
jsbsim.axes = _jsbsim_axes
# (the native aircraft also has lateral_commands: the built plant's own capabilities)
jsbsim.capabilities = frozenset({"actuator_dynamics", "native_turbulence", "elevator_limits",
                                 "six_dof", "engine_commands", "lateral_faults"})
#: the CPU a simulated second costs, relative to this plant at the default rates (the unit)
jsbsim.cost_per_sim_s = 1.0


def ideal(setup: PlantSetup, params: IdealParams | None = None):
    """the paper's model (1)-(3) of the same airframe"""
    from ftcbed.fdm.ideal import IdealPlant  # lazy: start-up budget: loads jsbsim only when used
    p = params if params is not None else IdealParams()
    kw = {"actuators": p.actuators.to_fdm()} if p.actuators is not None else {}
    plant = IdealPlant(setup.aircraft, setup.sim_rate_hz, p.speed_model, p.elevator_limits, **kw)
    servo = ideal_servo(setup.aircraft, p.actuators.to_fdm() if p.actuators is not None else None,
                        p.elevator_limits)
    if servo is None:
        return plant
    from ftcbed.fdm.actuator import ElevatorActuator  # lazy: start-up budget (ideal plant only)
    return ElevatorActuator(plant, *servo)


def ideal_servo(aircraft: str, actuators=None, elevator_limits: bool | None = None):
    """The elevator servo the ideal model of an identified (wrapped) aircraft flies behind,
    as ElevatorActuator's (tau_s, rate_max_rad_s, min_rad, max_rad): the scenario's
    plant.actuators.elevator values where given, else the aircraft's own servo measured from
    JSBSim (ftcbed.fdm.jsbsim.aircraft.measure_elevator_servo) and its travel (unclipped:
    +-inf, with elevator_limits false). None for the native Aerosonde (the paper's model
    keeps the paper's actuator) and for an aircraft whose servo has neither lag nor rate
    limit (the ideal plant's own clip is the travel)."""
    ac = resolve_aircraft(aircraft)
    if ac.native or ac.elevator_servo is None or ac.elevator is None:
        return None
    g = actuators.given() if actuators is not None else {}
    tau = g.get("elevator_tau_s", ac.elevator_servo.tau_s)
    rate = g.get("elevator_rate_max_rad_s", ac.elevator_servo.rate_max_rad_s)
    if not tau > 0 and math.isinf(rate):
        return None
    clip = elevator_limits is not False
    lo = g.get("elevator_min_rad", ac.elevator.min_rad) if clip else -math.inf
    hi = g.get("elevator_max_rad", ac.elevator.max_rad) if clip else math.inf
    return float(tau), float(rate), float(lo), float(hi)


ideal.Params = IdealParams
ideal.capabilities = frozenset({"paper56_terms"})
#: relative to jsbsim's 1.0: an order of magnitude (docs/extending.md cites the bench file)
ideal.cost_per_sim_s = 0.2

for _name, _plant in (("jsbsim", jsbsim), ("ideal", ideal)):
    PLANTS.register(entry_of(_name, _plant, builtin=True))
PLANT_NAMES = PLANTS.builtin_names()


def plant_params(entry, spec):
    """A built-in plant's Params from the scenario's plant section `spec` (its fields of the
    same names; None without a section); None for a plug-in (it takes no params)."""
    if not entry.builtin or entry.spec is None or spec is None:
        return None
    return entry.spec(**{f.name: getattr(spec, f.name) for f in dataclasses.fields(entry.spec)})


def build_plant(name: str, setup: PlantSetup, params=None):
    """The plant `name` (built-in or plug-in) for `setup`, built as
    entry.factory(setup, params) alike (params default: plant_params of setup.spec)."""
    entry = PLANTS.get(name)
    if params is None:
        params = plant_params(entry, setup.spec)
    return entry.build("plant", setup, params)


def capabilities_of(plant, name: str | None = None) -> frozenset:
    """What a plant can do: its own `capabilities` attribute, else its registry entry's."""
    caps = getattr(plant, "capabilities", None)
    if caps is not None:
        return frozenset(caps)
    try:
        return PLANTS.get(name or plant.name).capabilities
    except (RegistryError, AttributeError):
        return frozenset()
