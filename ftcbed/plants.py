"""Plant selection: the plant registry's built-in entries and the factory.

Built-ins (`ftcbed.registry.PLANTS`):
- jsbsim: the aircraft flown by JSBSim (ftcbed.fdm.jsbsim.plant.JSBSimPlant);
- ideal:  the paper's three-state model of the same airframe (ftcbed.fdm.ideal.IdealPlant).
A plug-in plant is `plant.name: "module:Class"` (or an entry point of the group
`ftcbed.plants`), built as `Class(setup, params)` with a `PlantSetup`; it must meet the
`ftcbed.fdm.plant.Plant` protocol (ftcbed.testing.check_plant). docs/extending.md.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ftcbed.registry import PLANTS, Entry, RegistryError  # noqa: F401


@dataclass(frozen=True)
class PlantSetup:
    """What a plant is built from: aircraft name, plant rate (Hz), JSBSim's own turbulence
    settings (None: none) and the scenario's plant section (ftcbed.scenario.schema.PlantSpec)."""

    aircraft: str
    sim_rate_hz: float
    native_turbulence: dict | None = None
    spec: Any = None


def _jsbsim(setup: PlantSetup, params=None):
    from ftcbed.fdm.jsbsim.plant import JSBSimPlant
    act = setup.spec.actuators.to_fdm() if setup.spec is not None else None
    return JSBSimPlant(setup.aircraft, setup.sim_rate_hz, native_turbulence=setup.native_turbulence,
                       **({"actuators": act} if act is not None else {}))


def _ideal(setup: PlantSetup, params=None):
    from ftcbed.fdm.ideal import IdealPlant
    ps = setup.spec
    return IdealPlant(setup.aircraft, setup.sim_rate_hz, ps.speed_model, ps.elevator_limits,
                      actuators=ps.actuators.to_fdm())


for _e in (
    # (the native aircraft also has lateral_commands: the built plant's own capabilities)
    Entry("jsbsim", _jsbsim, capabilities=frozenset({"actuator_dynamics", "native_turbulence",
                                                     "elevator_limits", "six_dof",
                                                     "engine_commands", "lateral_faults"}),
          description="the aircraft flown by JSBSim (6-DOF, faults inside its FCS)"),
    Entry("ideal", _ideal, capabilities=frozenset({"paper56_terms"}),
          description="the paper's model (1)-(3) of the same airframe"),
):
    PLANTS.register(_e)
PLANT_NAMES = PLANTS.builtin_names()


def build_plant(name: str, setup: PlantSetup, params=None):
    """The plant `name` (built-in or plug-in) for `setup`."""
    entry = PLANTS.get(name)
    if entry.builtin:
        return entry.factory(setup, params)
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
