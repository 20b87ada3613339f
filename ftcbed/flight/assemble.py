"""The one builder: a scenario -> the parts of a flight.

    flight = assemble(scenario)                        # the scenario's plant and controller
    flight = assemble(scenario, plant="ideal", controller="pid")
    flight = assemble(scenario, controller=my_controller_object)
    record = flight.fly()                              # = ftcbed.flight.simulate.simulate(...)

Every caller (run, compare, campaign, live MAVLink, bench, tuning, the Python API) builds
its flights here. Wind: the scenario's field is realised once per call unless one is given
(`wind_field=`, e.g. compare's shared field or a replay of another run's wind). A plant
without the `paper56_terms` capability flies the (56) wind as the physical wind it stands
for (ftcbed.fdm.wind.paper56_as_physical); a plant with `native_turbulence` gets JSBSim's own
turbulence settings. What a plant cannot model of the scenario is said in `notes`.
"""
from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any

from ftcbed.controller.base import ControllerSetup
from ftcbed.controller.model import ModelParams
from ftcbed.controllers import build_controller
from ftcbed.fdm.faults import FaultSchedule
from ftcbed.fdm.jsbsim.aircraft import (AircraftError, elevator_unit_note, is_native, locate,
                                        neutral_note, resolve_aircraft)
from ftcbed.fdm.jsbsim.airframe import wingspan_m
from ftcbed.fdm.jsbsim.identify import identify, model_airframe
from ftcbed.fdm.jsbsim.linearize import linearize
from ftcbed.fdm.jsbsim.trim import TrimError, trim_condition
from ftcbed.fdm.plant import InitialCondition, PlantError
from ftcbed.fdm.sensors import SensorSuite
from ftcbed.fdm.wind import (WIND_COMPONENTS, ReplayWind, build_wind_field, components_of,
                             paper56_as_physical)
from ftcbed.flight.guard import guard, needs_guard
from ftcbed.flight.preflight import check_axes, check_elevator_unit
from ftcbed.flight.simulate import Envelope, RunContext, simulate
from ftcbed.plants import PLANTS, PlantSetup, build_plant, capabilities_of, ideal_servo
from ftcbed.registry import CONTROLLERS, diagnostics_fields_of
from ftcbed.scenario.reference import ReferenceSignal


@dataclass
class Flight:
    """Everything simulate() needs, built from one scenario (see the module docstring)."""

    scenario: Any
    plant: Any
    controller: Any
    reference: Any
    wind_field: Any
    faults: FaultSchedule
    initial: InitialCondition
    envelope: Envelope
    context: RunContext
    sensors: Any = None      # ftcbed.fdm.sensors.SensorSuite, None: the controller reads the truth

    @property
    def notes(self) -> tuple[str, ...]:
        return self.context.notes

    def fly(self, sinks=(), progress=None, spool_dir=None, after_loop=None):
        """Fly it: the `ftcbed.flight.record.Record` of the flight (spool_dir: recorded to disk
        there; after_loop: called when the loop ends; ftcbed.flight.simulate.simulate)."""
        sc = self.scenario
        rec = simulate(self.plant, self.controller, self.reference, self.wind_field,
                       self.faults, self.initial, sim_rate_hz=sc.sim_rate_hz,
                       control_rate_hz=sc.control_rate_hz, duration_s=sc.duration_s,
                       envelope=self.envelope, seed=sc.seed, sinks=sinks, progress=progress,
                       context=self.context, sensors=self.sensors,
                       spool_dir=spool_dir, after_loop=after_loop)
        return self.finished(rec)

    def finished(self, rec):
        """The record of this flight with what the flight adds to its meta (the aircraft)."""
        rec.meta.extra["aircraft"] = aircraft_meta(self.scenario, self.plant)
        return rec


def scenario_wind_field(scenario):
    """The scenario's wind field, realised once. ValueError 'wind...: ...' if it cannot be
    built."""
    ic = scenario.initial.initial_condition()
    span = wingspan_m(scenario.plant.aircraft)
    try:
        return build_wind_field(scenario.wind, seed=scenario.seed, duration_s=scenario.duration_s,
                                airspeed_mps=ic.airspeed_mps, altitude_m=ic.altitude_m,
                                heading_rad=ic.heading_rad, wingspan_m=span)
    except ValueError as e:
        head, sep, rest = str(e).partition(":")
        if sep and head.strip() and " " not in head.strip():
            raise ValueError(f"wind.{head.strip()}:{rest}") from None
        raise ValueError(f"wind: {e}") from None


def scenario_for_controller(scenario, name: str | None):
    """The scenario with controller.name = name (so that its record, metrics and
    scenario.yaml describe the law that flew)."""
    if name is None or scenario.controller.name == name:
        return scenario
    cs = scenario.controller
    kw = {"name": name, "params": None}
    if name in CONTROLLERS.builtin_names() and \
            "observer" not in CONTROLLERS.get(name).capabilities:
        kw["observer_kind"] = "adaptive"   # the scenario's observer choice is not this law's
    return dataclasses.replace(scenario, controller=dataclasses.replace(cs, **kw))


def scenario_airframe(scenario):
    """The airframe numbers of the scenario's aircraft for the paper's model: the declared
    ones of a native aircraft (the Aerosonde), else identified from JSBSim at the scenario's
    initial condition (ftcbed.fdm.jsbsim.identify); the scenario's actuator settings included.
    AircraftError (ValueError) / TrimError (RuntimeError) when that cannot be done."""
    ic = scenario.initial
    return model_airframe(scenario.plant.aircraft, ic.airspeed_mps, ic.altitude_m,
                          math.radians(ic.gamma_deg), scenario.plant.actuators.to_fdm(),
                          ic.latitude_deg, ic.longitude_deg)


def aircraft_meta(scenario, plant) -> dict:
    """What flew (record meta "aircraft"): the resolved aircraft (origin, source folder,
    sha256 of its files, wrapped or native) and the model parameters of the paper's model
    (declared for a native aircraft, identified at the trim point otherwise)."""
    try:
        ac = resolve_aircraft(scenario.plant.aircraft)
    except AircraftError:
        return {"spec": scenario.plant.aircraft}
    out = {"spec": scenario.plant.aircraft, "name": ac.name, "origin": ac.origin,
           "source_dir": str(ac.source_dir), "sha256": ac.sha256, "wrapped": ac.wrapped,
           "model_params_source": "declared" if ac.native else "identified"}
    af = getattr(plant, "af", None)
    if af is not None and dataclasses.is_dataclass(af):
        out["model_params"] = {f.name: getattr(af, f.name) for f in dataclasses.fields(af)
                               if f.name != "coefficients"}
    if ac.wrapped:
        ic = scenario.initial
        out["identification"] = identify(
            scenario.plant.aircraft, ic.airspeed_mps, ic.altitude_m, math.radians(ic.gamma_deg),
            scenario.plant.actuators.to_fdm(), ic.latitude_deg, ic.longitude_deg).as_dict()
        out["wrapper_root"] = str(ac.root)
    return out


def controller_setup(scenario, model=None):
    """The ftcbed.controller.base.ControllerSetup of a scenario (its control period, the paper's
    model of its aircraft, surface travel and actuator, prefilter, airspeed hold).
    PlantError 'cannot trim <the condition and its keys>: ...' when the aircraft has no trim
    there (the plant's failure, whichever law asked for the model)."""
    try:
        af = scenario_airframe(scenario)
        linear = _linear_at_trim(scenario)
    except TrimError as exc:
        ic = scenario.initial
        raise PlantError(f"cannot trim {trim_condition(scenario.plant.aircraft, ic.airspeed_mps, ic.altitude_m, math.radians(ic.gamma_deg))}: {exc}") from None
    ref = scenario.reference
    return ControllerSetup(
        period_s=1.0 / scenario.control_rate_hz,
        model=model if model is not None else ModelParams.from_airframe(af),
        elevator_min_rad=af.elevator_min_rad, elevator_max_rad=af.elevator_max_rad,
        elevator_tau_s=af.elevator_tau_s, elevator_rate_max_rad_s=af.elevator_rate_max_rad_s,
        prefilter=ref.prefilter, prefilter_bandwidth_rad_s=ref.prefilter_bandwidth_rad_s,
        airspeed_hold=scenario.controller.airspeed_hold, **linear)


def _linear_at_trim(scenario) -> dict:
    """ControllerSetup's linear_model (either aircraft) and trim_point (a wrapped aircraft;
    the native one's model is declared, and its trim is the plant's own)."""
    ic = scenario.initial

    @functools.lru_cache(maxsize=2)
    def linear_model(full: bool = False):
        return linearize(scenario.plant.aircraft, ic.airspeed_mps, ic.altitude_m,
                         math.radians(ic.gamma_deg), full=full, latitude_deg=ic.latitude_deg,
                         longitude_deg=ic.longitude_deg)

    origin, _, xml = locate(scenario.plant.aircraft)
    if origin == "project" and is_native(xml):
        return {"linear_model": linear_model}
    ident = identify(scenario.plant.aircraft, ic.airspeed_mps, ic.altitude_m,
                     math.radians(ic.gamma_deg), scenario.plant.actuators.to_fdm(),
                     ic.latitude_deg, ic.longitude_deg)
    return {"trim_point": ident.trim, "linear_model": linear_model}


def controller_for(scenario, name: str | None = None):
    """The controller a scenario names (or `name`, with that law's sections of the
    scenario) at the scenario's control period."""
    sc = scenario_for_controller(scenario, name)
    return build_controller(sc.controller, controller_setup(sc))


def plant_notes(scenario, capabilities: frozenset, plant_name: str) -> list[str]:
    """What a plant with these capabilities cannot model of this scenario."""
    notes = []
    for i, e in enumerate(scenario.faults):
        missing = e.info.needs - capabilities
        if missing:
            what = ", ".join(m.replace("_", " ") for m in sorted(missing))
            notes.append(f"faults.{i}: the {plant_name} plant has no {what}, so the {e.kind} "
                         "fault has no effect there")
    turb = scenario.wind.turbulence
    if "six_dof" in capabilities and turb is not None and turb.source == "dryden" \
            and turb.pitch_rate_gust:
        origin, _, xml = locate(scenario.plant.aircraft)
        if not (origin == "project" and is_native(xml)):
            notes.append("wind.turbulence.pitch_rate_gust: a wrapped aircraft's aerodynamics "
                         "read JSBSim's velocities/*-aero-rad_sec, which the rotational gust "
                         f"does not reach: the {plant_name} plant flies without it")
    if "six_dof" in capabilities:
        note = neutral_note(scenario.plant.aircraft)
        if note:
            notes.append(note)
    else:
        notes += _ideal_of_wrapped_notes(scenario, plant_name)
    note = elevator_unit_note(scenario.plant.aircraft)      # either plant: the same columns
    if note:
        notes.append(f"plant.aircraft: {note}")
    for comp in components_of(scenario.wind):
        missing = comp.needs - capabilities
        if not missing or comp.fallback:
            continue                       # acts, or flies its documented fallback
        notes.append(f"wind: {comp.name} ({comp.description}) needs a plant with "
                     f"{', '.join(sorted(m.replace('_', ' ') for m in missing))}: the "
                     f"{plant_name} plant flies without it ('ftcbed compare' replays the realised "
                     "wind of a plant that has it)")
    return notes


def _ideal_of_wrapped_notes(scenario, plant_name: str) -> list[str]:
    """What the ideal model of a wrapped (identified) aircraft shares with its JSBSim plant
    and what it does not: the same surface travel (unless plant.elevator_limits is false) and
    the same elevator servo lag and rate (the aircraft's own, measured from JSBSim, or the
    scenario's plant.actuators.elevator: ftcbed.plants.ideal_servo); not the hysteresis,
    bias or dead time of the aircraft's own actuator, nor the lateral axes."""
    origin, _, xml = locate(scenario.plant.aircraft)
    if origin == "project" and is_native(xml):
        return []
    ac = resolve_aircraft(scenario.plant.aircraft)
    if ac.elevator is None:
        raise AircraftError(f"aircraft {ac.name!r}: no elevator map (a wrapped aircraft has one)")
    e = scenario.plant.actuators.elevator
    lo = e.min_deg if e.min_deg is not None else math.degrees(ac.elevator.min_rad)
    hi = e.max_deg if e.max_deg is not None else math.degrees(ac.elevator.max_rad)
    clip = scenario.plant.elevator_limits is not False
    servo = ideal_servo(scenario.plant.aircraft, scenario.plant.actuators.to_fdm(),
                        scenario.plant.elevator_limits)
    own = ac.elevator_servo
    if servo is None:
        what = "no elevator lag or rate limit (the " + ac.name + "'s servo has none)"
    else:
        tau, rate = servo[0], servo[1]
        src = "the scenario's" if (e.tau_s is not None or e.rate_limit_deg_s is not None) \
            else f"the {ac.name}'s own, measured from JSBSim"
        what = (f"the elevator servo lag {tau:.4g} s" +
                (f" and rate limit {math.degrees(rate):.4g} deg/s" if math.isfinite(rate)
                 else ", no rate limit") + f" ({src})")
    series = ""
    if own is not None and (e.tau_s is not None or e.rate_limit_deg_s is not None) and \
            (own.tau_s > 0 or math.isfinite(own.rate_max_rad_s)):
        series = (f"; on JSBSim the scenario's servo drives the {ac.name}'s own actuator "
                  f"(lag {own.tau_s:.4g} s) in series, the ideal model has the scenario's only")
    return [f"plant.aircraft: the {plant_name} plant flies the {ac.name}'s model identified at "
            "the trim" + (f", its surface clipped at the {ac.name}'s travel {lo:.2f}..{hi:.2f} "
                          "deg as on JSBSim" if clip else ", its surface unclipped "
                          "(plant.elevator_limits: false)")
            + f", {what}{series}; not modelled there: the hysteresis, bias and dead time of the "
            f"{ac.name}'s own actuator, and the lateral axes"]


def assemble(scenario, plant=None, controller=None, *, wind_field=None) -> Flight:
    """Build the flight of `scenario`.

    plant: None (the scenario's plant.name), a registry name, or a Plant object.
    controller: None (the scenario's controller), a registry / 'module:Class' name, or a
    Controller object (its `name` goes into the outputs).
    wind_field: an ftcbed.fdm.wind.WindField to fly instead of the scenario's own realisation.
    Raises PlantError (a plant that cannot be built or trimmed), RegistryError (a plug-in
    that does not resolve), ValueError (a wind field that cannot be built).
    """

    if isinstance(controller, str):
        scenario = scenario_for_controller(scenario, controller)
        controller = None
    if isinstance(plant, str) and plant != scenario.plant.name:
        # the record's meta and OUT/scenario.yaml describe the plant that flew
        scenario = dataclasses.replace(scenario, plant=dataclasses.replace(scenario.plant,
                                                                           name=plant))
    ic = scenario.initial.initial_condition()
    field = wind_field if wind_field is not None else scenario_wind_field(scenario)
    plant_name = plant if isinstance(plant, str) else (
        scenario.plant.name if plant is None else getattr(plant, "name", type(plant).__name__))
    if plant is None or isinstance(plant, str):
        check_elevator_unit(scenario)    # before the plant is built and trimmed
        caps = PLANTS.get(plant_name).capabilities
        setup = PlantSetup(scenario.plant.aircraft, scenario.sim_rate_hz,
                           getattr(field, "native_turbulence", None)
                           if "native_turbulence" in caps else None, scenario.plant)
        plant_obj = build_plant(plant_name, setup)
    else:
        plant_obj = guard(plant, "plant", plant_name) if needs_guard(plant) else plant
    caps = capabilities_of(plant_obj, plant_name)
    p56 = WIND_COMPONENTS["paper56"]
    if p56.present(scenario.wind) and not p56.needs <= caps and not isinstance(field, ReplayWind):
        # a plant with real aerodynamics gets the wind (56) stands for, physically
        physical = paper56_as_physical(field, duration_s=scenario.duration_s,
                                       heading_rad=ic.heading_rad)
        physical.paper_source = field
        field = physical
    if controller is None:
        spec = scenario.controller
        ctrl = build_controller(spec, controller_setup(scenario))
        ctrl_name, params = spec.name, spec.parameters()
        ctrl_caps = CONTROLLERS.get(spec.name).capabilities | frozenset(
            getattr(ctrl, "capabilities", ()))
        ctrl_diag = CONTROLLERS.get(spec.name).diagnostics
    else:
        ctrl = controller
        if needs_guard(ctrl):      # an object of the caller's own: behind the guard too
            ctrl = guard(ctrl, "controller", getattr(ctrl, "name", type(ctrl).__name__))
        ctrl_name = getattr(ctrl, "name", type(ctrl).__name__)
        p = getattr(ctrl, "params", None)
        params = dataclasses.asdict(p) if dataclasses.is_dataclass(p) and not isinstance(p, type) \
            else {}
        ctrl_caps = frozenset(getattr(ctrl, "capabilities", ()))
        ctrl_diag = diagnostics_fields_of(ctrl_name, controller)
    check_axes(scenario, getattr(plant_obj, "fault_targets", None), caps, frozenset(ctrl_caps),
               plant_name)
    ref = scenario.reference
    v_cmd = ref.airspeed_mps if ref.airspeed_mps is not None else ic.airspeed_mps
    tel = scenario.outputs.telemetry
    context = RunContext(
        scenario_name=scenario.name, scenario_description=scenario.description,
        scenario_sha256=scenario.sha256(), scenario=scenario.to_dict(),
        plant_name=plant_name, plant_capabilities=tuple(sorted(caps)),
        controller_name=ctrl_name, controller_params=params,
        controller_capabilities=tuple(sorted(ctrl_caps)),
        controller_diagnostics=tuple(sorted(ctrl_diag)),
        notes=tuple(plant_notes(scenario, caps, plant_name)),
        elevator_limits_enforced="elevator_limits" in caps,
        telemetry={"start_time_utc": tel.start_time_utc,
                   "origin_lat_deg": scenario.initial.latitude_deg,
                   "origin_lon_deg": scenario.initial.longitude_deg, "origin_alt_m": 0.0},
        aircraft=scenario.plant.aircraft)
    sensors = None
    if scenario.sensors is not None:
        sensors = SensorSuite(scenario.sensors, scenario.seed, 1.0 / scenario.control_rate_hz)
    return Flight(scenario=scenario, plant=plant_obj, controller=ctrl,
                  reference=ReferenceSignal(ref, v_cmd, ic.heading_rad), wind_field=field,
                  faults=FaultSchedule(scenario.faults), initial=ic,
                  envelope=scenario.envelope.to_envelope(), context=context, sensors=sensors)
