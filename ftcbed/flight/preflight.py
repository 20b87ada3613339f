"""Pre-flight checks: what a scenario asks of its plant and law, checked before either is
built.

    check_plant_axes(scenario)          # `run`, `validate` and `campaign`, before anything flies
    check_axes(scenario, targets, plant_capabilities, law_capabilities, plant_name)

`check_axes` is the one rule (a fault on a target the plant lacks, a law's commands the
plant does not take). `check_plant_axes` applies it to the plant as its registry entry and
its factory's optional `axes(setup)` say it will be (ftcbed.plants: the jsbsim plant's from
the resolved aircraft, ftcbed.fdm.jsbsim.axes), so it imports no JSBSim, builds no FDM and
trims nothing; `ftcbed.flight.assemble` applies it again to the plant it built.
"""
from __future__ import annotations

from ftcbed.fdm.faults import LONGITUDINAL_TARGETS
from ftcbed.fdm.plant import ENGINE_COMMANDS, LATERAL_COMMANDS, LATERAL_FAULTS, PlantError
from ftcbed.plants import PLANTS, PlantSetup
from ftcbed.registry import CONTROLLERS


def check_plant_axes(scenario, plant_name: str | None = None) -> None:
    """check_axes before flying: the plant `plant_name` (None: the scenario's) as its
    registry entry and its factory's `axes(setup)` (ftcbed.plants: the jsbsim plant's from
    the resolved aircraft) say it will be, the law's capabilities from its entry (and
    lateral_commands with a `controller.lateral` law: ftcbed.controllers.build_controller
    flies the pair as a FullAxis). Builds and trims nothing. PlantError (one line,
    'faults.0.target: ...'); RegistryError."""
    name = plant_name or scenario.plant.name
    entry = PLANTS.get(name)
    caps, targets = entry.capabilities, None
    axes = getattr(entry.load(), "axes", None)
    if axes is not None:
        caps, targets = axes(PlantSetup(scenario.plant.aircraft, scenario.sim_rate_hz, None,
                                        scenario.plant))
    law = CONTROLLERS.get(scenario.controller.name).capabilities
    if scenario.controller.lateral is not None:
        law = law | {LATERAL_COMMANDS}
    check_axes(scenario, targets, frozenset(caps), frozenset(law), name)


def check_axes(scenario, targets, capabilities: frozenset, controller_capabilities: frozenset,
               plant_name: str) -> None:
    """PlantError (one line) when the scenario needs what the plant does not have: a fault
    on a target beyond elevator and throttle (aileron, rudder, engine[i]) without the
    `lateral_faults` capability or on a target not in `targets` (the plant's
    `fault_targets`; None: not known); a law with the `lateral_commands` or
    `engine_commands` capability on a plant without it."""
    for i, e in enumerate(scenario.faults):
        if e.target in LONGITUDINAL_TARGETS:
            continue
        if LATERAL_FAULTS not in capabilities:
            raise PlantError(f"faults.{i}.target: the {plant_name} plant is longitudinal: it "
                             f"has no {e.target} (lateral and engine faults need a 6-DOF "
                             "plant: plant.name jsbsim)")
        if targets is not None and e.target not in targets:
            raise PlantError(f"faults.{i}.target: the {scenario.plant.aircraft} has no "
                             f"{e.target} (its targets: {', '.join(sorted(targets))})")
    for cap, what in ((LATERAL_COMMANDS, "aileron and rudder"),
                      (ENGINE_COMMANDS, "per-engine throttle")):
        if cap in controller_capabilities and cap not in capabilities:
            raise PlantError(f"controller: the law commands the {what}, which the "
                             f"{plant_name} plant does not take ({cap}; the ideal model is "
                             "longitudinal)")


def check_powered_flight(scenario) -> None:
    """PlantError 'initial.gamma_deg: ...' when the scenario trims a wrapped aircraft that
    has no powered flight (no engine, or engines the wrapper found without usable thrust:
    ftcbed.fdm.jsbsim.aircraft.Aircraft.unpowered) at gamma_deg >= 0: with no thrust a
    steady flight descends (gamma < 0). Known from the resolved aircraft, without a trim; a
    rocket glider (whose engines are not lit) is known only to the trim."""
    from ftcbed.fdm.jsbsim.aircraft import is_native, locate, resolve_aircraft  # lazy: module builds no aircraft at import
    ic = scenario.initial
    if ic.start != "trim" or ic.gamma_deg < 0.0:
        return
    origin, _, xml = locate(scenario.plant.aircraft)
    if origin == "project" and is_native(xml):
        return
    ac = resolve_aircraft(scenario.plant.aircraft)
    why = "it has no engine" if ac.n_engines == 0 else ac.unpowered
    if why:
        raise PlantError(f"initial.gamma_deg: the {ac.name} has no powered flight ({why}): it "
                         f"trims only on its glide, gamma < 0, not at {ic.gamma_deg:g} deg "
                         f"(`ftcbed aircraft identify {scenario.plant.aircraft} --airspeed-mps "
                         f"{ic.airspeed_mps:g} --altitude-m {ic.altitude_m:g}` states the glide "
                         "angle)")
