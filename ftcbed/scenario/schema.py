"""The scenario schema: one frozen dataclass tree, loaded strictly from YAML.

Documented field by field in docs/scenarios.md. `load_scenario(path, overrides)`
raises `ConfigError` ('file:line: key: what is wrong') for any mistake, all of a file's
mistakes at once (`ConfigError.errors`). `run_estimate(scenario)` is what flying it costs
(record bytes, plant steps), checked by the CLI against MAX_RECORD_BYTES and
MAX_PLANT_STEPS before flying.
"""
from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from ftcbed.controllers import ControllerSpec, resolve_params
from ftcbed.fdm.faults import FaultEvent, check_conflicts
from ftcbed.fdm.jsbsim.aircraft import (Actuators, AircraftError, aircraft_ranges, engine_count,
                                        is_native, locate)
from ftcbed.fdm.jsbsim.load_category import CATEGORIES, WEIGHT_DEPENDENT, aircraft_load_factors
from ftcbed.fdm.plant import InitialCondition
from ftcbed.fdm.sensors import SensorsConfig
from ftcbed.fdm.wind import WindConfig
from ftcbed.flight.metrics import MetricsSpec
from ftcbed.flight.record import record_columns
from ftcbed.flight.reward import RewardTerms
from ftcbed.flight.simulate import Envelope
from ftcbed.outputs.telemetry import TelemetryConfig
from ftcbed.plants import PLANTS, PLANT_NAMES
from ftcbed.registry import CONTROLLERS, RegistryError, add_search_paths
from ftcbed.resources import scenario_file
from ftcbed.scenario.config import (ConfigError, _Tree, apply_override, from_data, load_yaml_file,
                                    parse_yaml)
from ftcbed.scenario.reference import ReferenceProfile


@dataclass(frozen=True, slots=True)
class FlightCondition:
    """Initial flight condition. start: 'trim' (trimmed at gamma_deg) or 'zero' (the
    paper's x(0) = 0: gamma = alpha = q = 0)."""

    altitude_m: float = 1000.0
    airspeed_mps: float = 25.0
    gamma_deg: float = 0.0
    start: Literal["trim", "zero"] = "trim"
    heading_deg: float = 0.0
    latitude_deg: float = 47.397742
    longitude_deg: float = 8.545594

    def __post_init__(self):
        # the aircraft's own range is checked by Scenario (envelope, from plant.aircraft)
        if not 0.0 < self.airspeed_mps <= 300.0:
            raise ValueError(f"airspeed_mps: must be in (0, 300] m/s, got {self.airspeed_mps}")
        if not 30.0 <= self.altitude_m <= 6000.0:
            raise ValueError(f"altitude_m: {self.altitude_m} outside 30-6000 m")
        if abs(self.gamma_deg) > 15.0:
            raise ValueError(f"gamma_deg: |{self.gamma_deg}| > 15 deg cannot be trimmed")
        if not -90.0 <= self.latitude_deg <= 90.0:
            raise ValueError("latitude_deg: must be in [-90, 90]")
        if not -180.0 <= self.longitude_deg <= 180.0:
            raise ValueError("longitude_deg: must be in [-180, 180]")
        if not -360.0 <= self.heading_deg <= 360.0:
            raise ValueError(f"heading_deg: must be in [-360, 360], got {self.heading_deg}")

    def initial_condition(self) -> InitialCondition:
        return InitialCondition(
            altitude_m=self.altitude_m, airspeed_mps=self.airspeed_mps,
            gamma_rad=math.radians(self.gamma_deg), trim=self.start == "trim",
            heading_rad=math.radians(self.heading_deg), latitude_deg=self.latitude_deg,
            longitude_deg=self.longitude_deg)


def _check_range(name: str, v, lo: float, hi: float, hint: str = "") -> None:
    if v is not None and not lo <= v <= hi:
        raise ValueError(f"{name}: must be in [{lo:g}, {hi:g}], got {v}{hint}")


@dataclass(frozen=True, slots=True)
class ElevatorServoSpec:
    """ftcbed's elevator servo (between the fault and the aircraft's own FCS); None = the
    aircraft's (the Aerosonde: ftcbed_fcs.xml; a wrapped aircraft: no lag, no rate limit, its
    own travel, its own actuator behind)."""

    tau_s: float | None = None
    rate_limit_deg_s: float | None = None
    min_deg: float | None = None
    max_deg: float | None = None

    def __post_init__(self):
        _check_range("tau_s", self.tau_s, 0.0, 1.0)
        _check_range("rate_limit_deg_s", self.rate_limit_deg_s, 1.0, 10000.0,
                     " (deg/s: is it in rad/s?)" if self.rate_limit_deg_s is not None
                     and 0 < self.rate_limit_deg_s < 1.0 else "")
        for n in ("min_deg", "max_deg"):
            _check_range(n, getattr(self, n), -60.0, 60.0)
        if self.min_deg is not None and self.max_deg is not None and \
                not self.min_deg < self.max_deg:
            raise ValueError(f"min_deg: {self.min_deg} is not below max_deg {self.max_deg}")


@dataclass(frozen=True, slots=True)
class ThrottleServoSpec:
    """ftcbed's throttle servo (wrapped aircraft only); None = none / [0, 1]."""

    tau_s: float | None = None
    rate_limit_per_s: float | None = None
    min: float | None = None
    max: float | None = None

    def __post_init__(self):
        _check_range("tau_s", self.tau_s, 0.0, 10.0)
        _check_range("rate_limit_per_s", self.rate_limit_per_s, 0.01, 1000.0)
        _check_range("min", self.min, 0.0, 1.0)
        _check_range("max", self.max, 0.0, 1.0)
        if self.min is not None and self.max is not None and not self.min < self.max:
            raise ValueError(f"min: {self.min} is not below max {self.max}")


@dataclass(frozen=True, slots=True)
class ActuatorsSpec:
    """plant.actuators: servo time constant, rate limit, position limits (docs/aircraft.md)."""

    elevator: ElevatorServoSpec = field(default_factory=ElevatorServoSpec)
    throttle: ThrottleServoSpec = field(default_factory=ThrottleServoSpec)

    def to_fdm(self):
        """ftcbed.fdm.jsbsim.aircraft.Actuators in SI."""
        e, t = self.elevator, self.throttle
        def rad(v):
            return None if v is None else math.radians(v)
        return Actuators(elevator_tau_s=e.tau_s, elevator_rate_max_rad_s=rad(e.rate_limit_deg_s),
                         elevator_min_rad=rad(e.min_deg), elevator_max_rad=rad(e.max_deg),
                         throttle_tau_s=t.tau_s, throttle_rate_max_1_s=t.rate_limit_per_s,
                         throttle_min=t.min, throttle_max=t.max)


@dataclass(frozen=True, slots=True)
class PlantSpec:
    """Which plant. speed_model and elevator_limits apply to the ideal model only
    (elevator_limits left out: resolved at load to what flies, True for an identified
    aircraft, clipped as its JSBSim surface is, False for the native Aerosonde: the paper's
    model has no limits; the resolved scenario and its sha256 hold that bool).
    aircraft: a name in the project's aircraft/, a JSBSim bundled aircraft, or a folder path
    (see docs/aircraft.md)."""

    name: str = "jsbsim"
    aircraft: str = "aerosonde"
    speed_model: Literal["constant", "dynamic"] = "constant"
    elevator_limits: bool | None = None
    actuators: ActuatorsSpec = field(default_factory=ActuatorsSpec)

    def __post_init__(self):
        if not PLANTS.is_known_form(self.name):
            raise ValueError(f"name: unknown plant {self.name!r} (built-in: "
                             f"{', '.join(PLANT_NAMES)}; or a plug-in 'module:Class')")
        try:
            origin, _, xml = locate(self.aircraft)
        except AircraftError as e:
            msg = str(e)
            raise ValueError("aircraft: " + (msg[len("aircraft "):] if msg.startswith("aircraft ")
                                             else msg)) from None
        if self.elevator_limits is None:      # the plant's choice (fdm/ideal.py), made here
            native = origin == "project" and is_native(xml)
            object.__setattr__(self, "elevator_limits", not native)


@dataclass(frozen=True, slots=True)
class Outputs:
    """What a run writes besides record.npz and metrics.json."""

    figures: bool = True
    telemetry: TelemetryConfig = field(default_factory=TelemetryConfig)


@dataclass(frozen=True, slots=True)
class EnvelopeSpec:
    """Limits that end a flight early (exit status, exit code 1): ground impact at
    altitude <= ground_altitude_m; stall at |alpha| > alpha_stall_deg or airspeed below
    airspeed_min_mps; overspeed above airspeed_max_mps; diverged at |gamma| >
    gamma_max_deg, |q| > pitch_rate_max_deg_s or any non-finite state/command.
    alpha_stall_deg, airspeed_min_mps, airspeed_max_mps left out (None) come from the aircraft
    (ftcbed.fdm.jsbsim.aircraft.aircraft_ranges: the Aerosonde's 25 deg, 10 and 50 m/s are in its XML).
    Overload: normal load factor (g, 1 in level flight) above load_factor_max or below
    load_factor_min; left out (None): the limit load factors of `category` (one of
    ftcbed.fdm.jsbsim.load_category.CATEGORIES; normal, commuter and transport at
    design_weight_kg, the design maximum take-off mass), else of the aircraft's documented
    category (load_category.BUNDLED_CATEGORIES), else none (military, research, unknown
    aircraft and the Aerosonde: no load limit). load_factor_limits false: no overload check
    whatever the aircraft and category (the envelope before the per-aircraft load limits; a
    suite pins it: ftcbed.benchmark.suite.PINNED_BASE); None or true: the limits above."""

    ground_altitude_m: float = 0.0
    alpha_stall_deg: float | None = None
    airspeed_min_mps: float | None = None
    airspeed_max_mps: float | None = None
    gamma_max_deg: float = 60.0
    pitch_rate_max_deg_s: float = math.degrees(10.0)
    load_factor_max: float | None = None
    load_factor_min: float | None = None
    category: str | None = None
    design_weight_kg: float | None = None
    load_factor_limits: bool | None = None

    def __post_init__(self):
        if not -500.0 <= self.ground_altitude_m <= 5000.0:
            raise ValueError(f"ground_altitude_m: must be in [-500, 5000], got {self.ground_altitude_m}")
        # lower bounds of a few degrees catch a value given in radians by mistake
        for name, lo, hi in (("alpha_stall_deg", 5.0, 90.0), ("gamma_max_deg", 5.0, 90.0),
                             ("pitch_rate_max_deg_s", 5.0, 3600.0)):
            v = getattr(self, name)
            if v is not None and not lo <= v <= hi:
                hint = " (is it in radians?)" if 0.0 < v < lo else ""
                raise ValueError(f"{name}: must be in [{lo:g}, {hi:g}], got {v}{hint}")
        if self.load_factor_max is not None and not 1.0 < self.load_factor_max <= 50.0:
            raise ValueError(f"load_factor_max: must be in (1, 50] g, got {self.load_factor_max}")
        if self.load_factor_min is not None and not -50.0 <= self.load_factor_min < 1.0:
            raise ValueError(f"load_factor_min: must be in [-50, 1) g, got {self.load_factor_min}")
        if self.category is not None and self.category not in CATEGORIES:
            raise ValueError(f"category: {self.category!r} is not one of {list(CATEGORIES)}")
        if self.design_weight_kg is not None:
            if not 1.0 <= self.design_weight_kg <= 1e6:
                raise ValueError(f"design_weight_kg: must be in [1, 1e6] kg, got "
                                 f"{self.design_weight_kg}")
            if self.category not in WEIGHT_DEPENDENT:
                raise ValueError(f"design_weight_kg: only with a category of "
                                 f"{' / '.join(WEIGHT_DEPENDENT)}, got {self.category!r}")
        if self.load_factor_limits is not None and not isinstance(self.load_factor_limits, bool):
            raise ValueError(f"load_factor_limits: true or false, got {self.load_factor_limits!r}")
        if self.load_factor_limits is False and (self.load_factor_max is not None
                                                 or self.load_factor_min is not None):
            raise ValueError("load_factor_limits: false (no load limit) contradicts a given "
                             "load_factor_max / load_factor_min")
        if self.airspeed_min_mps is not None and not self.airspeed_min_mps >= 0.0:
            raise ValueError(f"airspeed_min_mps: must be >= 0, got {self.airspeed_min_mps}")
        if self.airspeed_min_mps is not None and self.airspeed_max_mps is not None and \
                not self.airspeed_max_mps > self.airspeed_min_mps:
            raise ValueError(f"airspeed_max_mps: must be above airspeed_min_mps "
                             f"({self.airspeed_min_mps} m/s), got {self.airspeed_max_mps}")

    def resolved(self, aircraft: str) -> "EnvelopeSpec":
        """These limits with the ones left out taken from the aircraft."""
        if None not in (self.alpha_stall_deg, self.airspeed_min_mps, self.airspeed_max_mps,
                        self.load_factor_max, self.load_factor_min):
            return self
        r = aircraft_ranges(aircraft)
        origin, _, xml = locate(aircraft)
        # ValueError "envelope.category: ..." (a weight-dependent category without its weight)
        lf = aircraft_load_factors(xml.stem if origin == "bundled" else None, self.category,
                                   self.design_weight_kg)
        n_max, n_min = (None, None) if lf is None or self.load_factor_limits is False \
            else lf[:2]                       # load_factor_limits false: no load limit
        return dataclasses.replace(
            self,
            load_factor_max=self.load_factor_max if self.load_factor_max is not None else n_max,
            load_factor_min=self.load_factor_min if self.load_factor_min is not None else n_min,
            alpha_stall_deg=self.alpha_stall_deg if self.alpha_stall_deg is not None
            else math.degrees(r.alpha_stall_rad),
            airspeed_min_mps=self.airspeed_min_mps if self.airspeed_min_mps is not None
            else r.airspeed_min_mps,
            airspeed_max_mps=self.airspeed_max_mps if self.airspeed_max_mps is not None
            else r.airspeed_max_mps)

    def to_envelope(self):
        """The runner's `Envelope` (SI) for these limits (resolved: see Scenario)."""
        return Envelope(ground_altitude_m=self.ground_altitude_m,
                        alpha_stall_rad=math.radians(self.alpha_stall_deg),
                        airspeed_min_mps=self.airspeed_min_mps,
                        airspeed_max_mps=self.airspeed_max_mps,
                        gamma_max_rad=math.radians(self.gamma_max_deg),
                        rate_max_rad_s=math.radians(self.pitch_rate_max_deg_s),
                        load_factor_max=math.inf if self.load_factor_max is None
                        else self.load_factor_max,
                        load_factor_min=-math.inf if self.load_factor_min is None
                        else self.load_factor_min)


_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")


@dataclass(frozen=True, slots=True)
class Scenario:
    name: str
    duration_s: float
    description: str = ""
    seed: int = 0
    sim_rate_hz: float = 1000.0
    control_rate_hz: float = 100.0
    initial: FlightCondition = field(default_factory=FlightCondition)
    reference: ReferenceProfile = field(default_factory=ReferenceProfile)
    controller: ControllerSpec = field(default_factory=ControllerSpec)
    plant: PlantSpec = field(default_factory=PlantSpec)
    wind: WindConfig = field(default_factory=WindConfig)
    faults: tuple[FaultEvent, ...] = ()
    sensors: SensorsConfig | None = None
    envelope: EnvelopeSpec = field(default_factory=EnvelopeSpec)
    outputs: Outputs = field(default_factory=Outputs)
    metrics: MetricsSpec = field(default_factory=MetricsSpec)
    reward: RewardTerms | None = None      # ftcbed.gym's reward (ftcbed.flight.reward)

    def __post_init__(self):
        # the fields with defaults first, then the two required ones (name, duration_s):
        # a rejected field with a default is set back to it and the checks go on (all
        # errors at once, ftcbed.scenario.config), a rejected required field ends them
        if self.seed < 0 or self.seed >= 2 ** 32:
            raise ValueError(f"seed: must be in [0, 2^32), got {self.seed}")
        if not 50.0 <= self.sim_rate_hz <= 20000.0:
            raise ValueError(f"sim_rate_hz: must be in [50, 20000] Hz, got {self.sim_rate_hz}")
        if not 1.0 <= self.control_rate_hz <= self.sim_rate_hz:
            raise ValueError(f"control_rate_hz: must be in [1, sim_rate_hz = {self.sim_rate_hz:g}] "
                             f"Hz, got {self.control_rate_hz}")
        ratio = self.sim_rate_hz / self.control_rate_hz
        if abs(ratio - round(ratio)) > 1e-9:
            raise ValueError(f"control_rate_hz: {self.control_rate_hz:g} Hz does not divide "
                             f"sim_rate_hz {self.sim_rate_hz:g} Hz (the control period must be a "
                             "whole number of plant steps)")
        if not _NAME.match(self.name) or len(self.name) > 80:
            raise ValueError(f"name: {self.name!r} must be a short file-name-safe word (letters, "
                             "digits, '.', '_', '-'): it names the output folder")
        if not 0.0 < self.duration_s <= 3600.0:
            raise ValueError(f"duration_s: must be in (0, 3600] s, got {self.duration_s}")
        ticks = self.duration_s * self.control_rate_hz
        if abs(ticks - round(ticks)) > 1e-6:
            raise ValueError(f"duration_s: {self.duration_s:g} s is not a whole number of "
                             f"control periods ({1.0 / self.control_rate_hz:g} s at "
                             f"control_rate_hz {self.control_rate_hz:g})")
        dur = self.duration_s
        for i, e in enumerate(self.faults):
            if e.start_s >= dur:
                raise ValueError(f"faults.{i}.start_s: the fault starts at {e.start_s:g} s, "
                                 f"not before the run ends (duration_s = {dur:g} s)")
            if e.ramp_s > 0 and e.start_s + e.ramp_s > dur:
                raise ValueError(f"faults.{i}.ramp_s: the ramp ends at {e.start_s + e.ramp_s:g} s, "
                                 f"after the run ends (duration_s = {dur:g} s)")
            if e.period_s is not None and e.period_s * self.sim_rate_hz < 2.0:
                raise ValueError(f"faults.{i}.period_s: {e.period_s:g} s is shorter than two "
                                 f"plant steps (sim_rate_hz = {self.sim_rate_hz:g})")
        check_conflicts(self.faults, "faults")
        kt = self.controller.pid.kt
        if self.controller.name == "pid" and kt / self.control_rate_hz >= 1.0:
            raise ValueError(f"controller.pid.kt: back-calculation gain {kt:g} 1/s is unstable at "
                             f"control_rate_hz {self.control_rate_hz:g} (needs kt / rate < 1)")
        if self.sensors is not None:
            try:
                self.sensors.check_rates(self.control_rate_hz, dur)
            except ValueError as e:
                raise ValueError(f"sensors.{e}") from None
        for i, seg in enumerate(self.reference.segments):
            if seg.start_s >= dur:
                raise ValueError(f"reference.segments.{i}.start_s: the segment starts at "
                                 f"{seg.start_s:g} s, not before the run ends (duration_s = {dur:g} s)")
        for i, g in enumerate(self.wind.gusts):
            if g.start_s >= dur:
                raise ValueError(f"wind.gusts.{i}.start_s: the gust starts at {g.start_s:g} s, "
                                 f"not before the run ends (duration_s = {dur:g} s)")
        try:
            env = self.envelope.resolved(self.plant.aircraft)
        except (AircraftError, RuntimeError) as e:
            raise ValueError(f"plant.aircraft: {e}") from None
        if not env.airspeed_max_mps > env.airspeed_min_mps:
            raise ValueError(f"envelope.airspeed_max_mps: {env.airspeed_max_mps:g} m/s is not above "
                             f"airspeed_min_mps ({env.airspeed_min_mps:g} m/s)")
        object.__setattr__(self, "envelope", env)     # the limits in force, recorded as such
        act = self.plant.actuators
        for path, tau in (("plant.actuators.elevator.tau_s", act.elevator.tau_s),
                          ("plant.actuators.throttle.tau_s", act.throttle.tau_s)):
            if tau is not None and 0.0 < tau < 2.0 / self.sim_rate_hz:
                raise ValueError(f"{path}: {tau:g} s is shorter than two plant steps "
                                 f"(sim_rate_hz = {self.sim_rate_hz:g}): use 0 for no lag")
        if act.throttle != ThrottleServoSpec():
            origin, _, xml = locate(self.plant.aircraft)
            if origin == "project" and is_native(xml):
                raise ValueError(f"plant.actuators.throttle: the {xml.stem}'s own ftcbed_fcs has "
                                 "no throttle servo (the throttle keys are for wrapped aircraft)")
        v0 = self.initial.airspeed_mps
        if not env.airspeed_min_mps < v0 < env.airspeed_max_mps:
            raise ValueError(f"initial.airspeed_mps: {v0:g} m/s is outside the envelope "
                             f"({env.airspeed_min_mps:g}, {env.airspeed_max_mps:g}) m/s: the run "
                             "would end at once")
        vr = self.reference.airspeed_mps
        if vr is not None and not env.airspeed_min_mps < vr < env.airspeed_max_mps:
            raise ValueError(f"reference.airspeed_mps: {vr:g} m/s is outside the envelope "
                             f"({env.airspeed_min_mps:g}, {env.airspeed_max_mps:g}) m/s")
        if not self.initial.altitude_m > env.ground_altitude_m:
            raise ValueError(f"initial.altitude_m: {self.initial.altitude_m:g} m is not above the "
                             f"ground (envelope.ground_altitude_m = {env.ground_altitude_m:g} m)")
        if abs(self.initial.gamma_deg) >= env.gamma_max_deg:
            raise ValueError(f"initial.gamma_deg: beyond envelope.gamma_max_deg "
                             f"({env.gamma_max_deg:g} deg)")
        # the commanded gamma over the whole run must stay inside the envelope (a 60-deg
        # step is a unit slip): steps, ramps and doublets are piecewise linear, so their
        # extremes are at the breakpoints (checked on both sides); a sine is sampled at 64
        # points a period besides
        lim = min(45.0, env.gamma_max_deg)
        dur = self.duration_s
        times = {0.0, dur}
        for seg in self.reference.segments:
            edges = [seg.start_s, seg.end_s]
            if seg.kind == "doublet":
                edges += [seg.start_s + seg.duration_s, seg.start_s + 2 * seg.duration_s]
            for e in edges:
                if e is not None and 0.0 <= e <= dur:
                    times.update((e, max(0.0, e - 1e-9)))
            if seg.kind == "sine":
                end = min(dur, seg.end_s if seg.end_s is not None else dur)
                n = min(100_000, int(64 * (end - seg.start_s) / seg.period_s) + 1)
                times.update(seg.start_s + (end - seg.start_s) * k / n for k in range(n + 1))
        for t in sorted(times):
            g = math.degrees(self.reference.gamma_cmd_rad(t))
            if abs(g) > lim:
                raise ValueError(f"reference.segments: the commanded gamma reaches {g:.3g} deg at "
                                 f"t = {t:.3g} s, beyond {lim:g} deg (45 deg or "
                                 "envelope.gamma_max_deg): is a value in the wrong unit?")

    @property
    def steps_per_control(self) -> int:
        return int(round(self.sim_rate_hz / self.control_rate_hz))

    def to_dict(self) -> dict:
        """Every field as plain data, without the keys added since the reference records
        (ADDED_KEYS) where they are unset: the hash of a scenario that does not use them is
        what it was before they existed."""
        d = dataclasses.asdict(self)
        for path in ADDED_KEYS:
            *parent, key = path
            node = d
            for p in parent:
                node = node[p]
            if node.get(key) is None:
                node.pop(key, None)
        return d

    def sha256(self) -> str:
        """Hash of the fully resolved scenario (defaults and overrides included)."""
        text = json.dumps(self.to_dict(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()


#: optional keys added after the reference records (f0d6839): left out of to_dict when unset
ADDED_KEYS: tuple[tuple[str, ...], ...] = (("reward",), ("envelope", "load_factor_max"),
                                          ("envelope", "load_factor_min"),
                                          ("envelope", "category"),
                                          ("envelope", "design_weight_kg"),
                                          ("envelope", "load_factor_limits"))


def load_scenario(path: str | Path, overrides: tuple[str, ...] = (),
                  seed: int | None = None) -> Scenario:
    """Load and validate a scenario file, then apply `--set key=value` overrides and
    an optional seed (before validation: they are checked like the file). Raises
    ConfigError ('file:line: key: what is wrong'; '--set: key: ...' for an override).
    A bare name without such a file is the packaged scenario (ftcbed.resources.scenario_file)."""
    path = scenario_file(path)
    data, tree = load_yaml_file(path)
    add_search_paths(plugin_search_paths(str(path)))
    return scenario_from_data(data, tree, overrides, seed)


def scenario_from_text(text: str, source: str = "<text>", overrides: tuple[str, ...] = (),
                       seed: int | None = None) -> Scenario:
    """Like load_scenario, from YAML text (errors name `source`)."""
    data, tree = parse_yaml(text, source)
    return scenario_from_data(data, tree, overrides, seed)


def scenario_from_data(data, tree: _Tree, overrides: tuple[str, ...] = (),
                       seed: int | None = None) -> Scenario:
    if data is None:
        raise ConfigError(tree.source, "", "empty scenario file (no keys; see docs/scenarios.md)")
    if not isinstance(data, dict):
        kind = "a list" if isinstance(data, list) else f"a single value ({type(data).__name__})"
        raise ConfigError(tree.where(()), "(top level)",
                          f"a scenario is a mapping of keys (name: ..., duration_s: ...), got {kind}")
    for ov in overrides:
        apply_override(data, tree, ov)
    if seed is not None:
        data["seed"] = seed
        tree.lines[("seed",)] = "--seed"
    sc = from_data(Scenario, data, tree)
    if sc.controller.is_plugin:
        sc = _resolve_plugin_controller(sc, data, tree)
    return sc


def resolved_scenario(base_data, base_tree: _Tree, overrides: tuple[str, ...]):
    """A Scenario from parsed base data (copied) and --set overrides."""
    tree = _Tree(base_tree.source)
    tree.lines = dict(base_tree.lines)
    tree.merged = dict(base_tree.merged)
    return scenario_from_data(copy.deepcopy(base_data), tree, overrides)


def scenario_data(scenario) -> dict:
    """A Scenario as plain JSON-able data (what a RunSpec carries)."""
    return json.loads(json.dumps(scenario.to_dict(), default=str))


def plugin_search_paths(source: str) -> tuple[str, ...]:
    """Where a 'module:Class' plug-in is looked for besides sys.path: the scenario file's
    folder and the working directory."""
    src = Path(source.rpartition(":")[0] if ":" in source and not Path(source).exists()
               else source)
    paths = [str(src.parent.resolve())] if src.parent and src.parent.exists() else []
    return tuple(paths + [os.getcwd()])


def _resolve_plugin_controller(sc: Scenario, data: dict, tree: _Tree) -> Scenario:
    """Import the plug-in law and check its params through its Params dataclass (errors
    'file:line: controller.params.KEY: ...' like every other key)."""
    name = sc.controller.name
    try:
        entry = CONTROLLERS.get(name, plugin_search_paths(tree.source))
    except RegistryError as e:
        raise ConfigError(tree.where(("controller", "name")), "controller.name", str(e)) from None
    raw = (data.get("controller") or {}).get("params")
    try:
        params = resolve_params(entry, raw, lambda cls, r: from_data(
            cls, r, tree, ("controller", "params")))
    except RegistryError as e:
        raise ConfigError(tree.where(("controller", "params")), "controller.params", str(e)) from None
    return dataclasses.replace(sc, controller=dataclasses.replace(sc.controller, params=params))


# ------------------------------------------------------------------ cost of a run

MAX_RECORD_BYTES = 2 << 30        # 2 GiB of record arrays, allocated before the flight
MAX_PLANT_STEPS = 20_000_000      # plant steps a run may take without --force (docs/cli.md)


@dataclass(frozen=True, slots=True)
class RunEstimate:
    """What flying a scenario costs, known before it flies: the record is allocated up
    front as rows x columns float64 (one row per control tick, t = 0 included); the
    plant is stepped plant_steps times."""

    rows: int
    columns: int
    plant_steps: int

    @property
    def record_bytes(self) -> int:
        return self.rows * self.columns * 8

    def text(self) -> str:
        return (f"record {_bytes(self.record_bytes)} ({self.rows:,} rows x {self.columns} "
                f"columns x 8 bytes), {self.plant_steps:,} plant steps")

    def beyond_limits(self, runs: int = 1) -> list[str]:
        """What exceeds MAX_RECORD_BYTES (the records of `runs` runs held at once) or
        MAX_PLANT_STEPS (per run); empty when within both."""
        out = []
        mem = self.record_bytes * runs
        if mem > MAX_RECORD_BYTES:
            what = f"{runs} records" if runs > 1 else "record"
            out.append(f"{what} {_bytes(mem)} > the {_bytes(MAX_RECORD_BYTES)} limit")
        if self.plant_steps > MAX_PLANT_STEPS:
            out.append(f"{self.plant_steps:,} plant steps > the {MAX_PLANT_STEPS:,} limit")
        return out


def _bytes(n: int) -> str:
    for unit, size in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= size:
            v = n / size
            return f"{v:.0f} {unit}" if v >= 100 else f"{v:.3g} {unit}"
    return f"{n} B"


def run_estimate(scenario: Scenario) -> RunEstimate:
    """The RunEstimate of `scenario`; the record's columns are those
    ftcbed.flight.record.record_columns gives ftcbed.flight.simulate (each its width): the
    declared ones, one per sensed signal and, for the jsbsim plant, three per engine of an
    aircraft with several (counted in its model file). Assumed: any other plant has one
    engine (the ideal model has; a plug-in plant's n_engines is known only once built)."""
    ticks = int(round(scenario.duration_s * scenario.control_rate_hz))
    sensed = scenario.sensors.sensed() if scenario.sensors is not None else ()
    n_engines = engine_count(scenario.plant.aircraft) if scenario.plant.name == "jsbsim" else 1
    columns = record_columns(sensed, n_engines)
    return RunEstimate(rows=ticks + 1, columns=sum(c.width for c in columns),
                       plant_steps=ticks * scenario.steps_per_control)
