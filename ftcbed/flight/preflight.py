"""Pre-flight checks: what a scenario asks of its plant and law, checked before either is
built.

    check_plant_axes(scenario)          # `run`, `validate` and `campaign`, before anything flies
    check_axes(scenario, targets, plant_capabilities, law_capabilities, plant_name)
    check_elevator_unit(scenario)       # (check_plant_axes and ftcbed.flight.assemble call it)

`check_axes` is the one rule (a fault on a target the plant lacks, a law's commands the
plant does not take). `check_plant_axes` applies it to the plant as its registry entry and
its factory's optional `axes(setup)` say it will be (ftcbed.plants: the jsbsim plant's from
the resolved aircraft, ftcbed.fdm.jsbsim.axes), so it imports no JSBSim, builds no FDM and
trims nothing; `ftcbed.flight.assemble` applies it again to the plant it built.
`check_elevator_unit` refuses the angle-valued elevator keys (all of them at once, one line
each) of an aircraft whose elevator is a normalised position with no angle (the T38:
docs/aircraft.md, 3a).
"""
from __future__ import annotations

from ftcbed.fdm.faults import FAULT_KINDS, LONGITUDINAL_TARGETS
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
    check_elevator_unit(scenario)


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


#: plant.actuators.elevator's keys in degrees (ftcbed.scenario.schema.ElevatorServoSpec)
ELEVATOR_ANGLE_KEYS = ("min_deg", "max_deg", "rate_limit_deg_s")


def check_elevator_unit(scenario) -> None:
    """PlantError 'key: ...' (one line per key, every such key at once, joined by newlines)
    when the scenario's aircraft has an elevator with no angle, only a normalised position
    (Aircraft.elevator_unit "norm", flown as 1 rad per unit), and the scenario gives that
    elevator a value in an angle unit: one of
    plant.actuators.elevator's ELEVATOR_ANGLE_KEYS, or the magnitude of an elevator fault
    whose kind has an `angle_unit` (bias in rad, runaway in rad/s). Either plant: the ideal model
    of such an aircraft has the same elevator. Reads the resolved aircraft; flies nothing."""
    from ftcbed.fdm.jsbsim.aircraft import AircraftError, is_native, locate, resolve_aircraft  # lazy: module builds no aircraft at import
    servo = scenario.plant.actuators.elevator
    given = [k for k in ELEVATOR_ANGLE_KEYS if getattr(servo, k) is not None]
    angular = [(i, e) for i, e in enumerate(scenario.faults)
               if e.target == "elevator" and FAULT_KINDS[e.kind].angle_unit]
    if not given and not angular:
        return
    try:
        origin, _, xml = locate(scenario.plant.aircraft)
        if origin == "project" and is_native(xml):
            return
        ac = resolve_aircraft(scenario.plant.aircraft)
    except AircraftError:
        return                          # the aircraft's own error is the plant's to give
    if ac.elevator_unit != "norm":
        return
    travel = f"{ac.elevator.min_rad:+.3g} .. {ac.elevator.max_rad:+.3g}" if ac.elevator else "?"
    what = (f"the {ac.name}'s elevator is a normalised position ({travel}, flown as 1 rad "
            "per unit), not an angle")
    lines = []
    for k in given:
        instead = ("leave it out: the aircraft's own actuator limits the rate; no "
                   "norm-valued rate key is offered" if k == "rate_limit_deg_s" else
                   "leave it out for the aircraft's own travel, or narrow the travel by a "
                   "fraction with a position_limit fault (magnitude in (0, 1])")
        lines.append(f"plant.actuators.elevator.{k}: {what}: a value in deg has no "
                     f"meaning for it; {instead}")
    plain = sorted(k for k, info in FAULT_KINDS.items()
                   if "elevator" in info.targets and not info.angle_unit)
    for i, e in angular:
        lines.append(f"faults.{i}.magnitude: {what}: an elevator {e.kind} in "
                     f"{FAULT_KINDS[e.kind].angle_unit} has no meaning for it and no "
                     f"norm-valued {e.kind} is offered; the elevator faults with no angle: "
                     f"{', '.join(plain)} (fractions, a direction, or no magnitude)")
    raise PlantError("\n".join(lines))
