"""Sensor physics: what the controller measures instead of the plant's exact state.

A `SensorSuite(config, seed, control_period_s)` sits between the plant and the controller:
once per control tick, `measure(t_s, truth)` returns a copy of the plant's `Observation`
with the measured fields replaced by their measurements (`dataclasses.replace`); every
other field stays the truth. Metrics are computed on the truth; the record keeps both
(ftcbed.flight.record.MEASURED_COLUMNS: `meas_<field>`). No `sensors:` section: no suite,
records bit-identical to a run without this module.

Signals (keys of `SensorsConfig`, named like the Observation fields they replace, so every
number of a sensor is in the key's unit): gamma_rad (`direct` or from GNSS velocity),
alpha_rad, q_rad_s, theta_rad, airspeed_mps, altitude_m, elevator_rad.
The error chain of one sensor at control tick k: a first-order lag (exact per tick);
sampling at rate_hz (a divisor of the control rate) with bias, turn-on bias, random walk,
white noise, a Gauss-Markov error, dropouts and quantisation; sample and hold; a transport
delay of delay_ticks. Sensor faults (bias, drift, noise, stuck, loss) act at the sample
ticks. Every error source of every sensor has its own generator
(`np.random.SeedSequence([seed, SENSOR_STREAM_ID, sensor, source])`): changing a sensor
never changes the wind or another sensor's draws. The equations, presets from real parts
and their sources: docs/sensors.md.
"""
from __future__ import annotations

import difflib
import math
from collections import deque
from dataclasses import dataclass, field, fields, replace
from typing import Literal, Optional

import numpy as np

from ftcbed.fdm.plant import Observation

#: the smallest quantisation step (resolution) of a sensor, in its unit: below it s / step
#: overflows for the values a flight holds
MIN_RESOLUTION = 1.0e-12
SENSOR_STREAM_ID = 0x5E550  # separates sensor streams from every other user of the seed
SIGNALS = ("gamma_rad", "alpha_rad", "q_rad_s", "theta_rad", "airspeed_mps", "altitude_m",
           "elevator_rad")
_ANGLES = {"gamma_rad", "alpha_rad", "theta_rad", "elevator_rad"}
# one generator per error source (fixed numbering: adding a source never renumbers)
_SRC = {"noise": 0, "walk": 1, "turn_on": 2, "dropout": 3, "fault_noise": 4,
        "gnss_h": 5, "gnss_v": 6, "markov": 7}
SignalName = Literal["gamma_rad", "alpha_rad", "q_rad_s", "theta_rad", "airspeed_mps",
                     "altitude_m", "elevator_rad"]


@dataclass(frozen=True, slots=True)
class SensorSpec:
    """One sensor's error model; a field left out (None) takes the preset's value (no
    preset: a perfect sensor, 0 / control rate). Units: the signal's (the key's) unit."""

    enabled: Optional[bool] = None          # false: the controller gets the truth
    noise_sigma: Optional[float] = None     # white noise, per-sample sigma
    noise_density: Optional[float] = None   # or: one-sided density, unit/sqrt(Hz)
    bias: Optional[float] = None            # constant offset
    bias_sigma: Optional[float] = None      # random turn-on offset (per seed), sigma
    random_walk: Optional[float] = None     # bias random walk, unit/sqrt(s)
    markov_sigma: Optional[float] = None    # first-order Gauss-Markov error, sigma
    markov_tau_s: Optional[float] = None    # and its correlation time, s
    lag_s: Optional[float] = None           # first-order time constant, s (0: none)
    delay_ticks: Optional[int] = None       # transport delay, control ticks
    resolution: Optional[float] = None      # quantisation step (0: none)
    rate_hz: Optional[float] = None         # update rate (sample and hold)
    dropout_prob: Optional[float] = None    # probability that a sample is lost
    source: Optional[Literal["direct", "gnss_velocity"]] = None  # gamma_rad only
    velocity_sigma_mps: Optional[float] = None  # gnss_velocity: per-axis sigma, m/s

    def __post_init__(self):
        for name in ("noise_sigma", "noise_density", "bias", "bias_sigma", "random_walk",
                     "markov_sigma", "markov_tau_s", "lag_s", "resolution", "rate_hz",
                     "dropout_prob", "velocity_sigma_mps"):
            v = getattr(self, name)
            if v is None:
                continue
            if not math.isfinite(v):
                raise ValueError(f"{name}: must be finite, got {v!r}")
            if name != "bias" and v < 0.0:
                raise ValueError(f"{name}: must be >= 0, got {v:g}")
        if self.noise_sigma is not None and self.noise_density is not None:
            raise ValueError("noise_density: give noise_sigma or noise_density, not both")
        if self.resolution is not None and 0.0 < self.resolution < MIN_RESOLUTION:
            raise ValueError(f"resolution: {self.resolution:g} is below {MIN_RESOLUTION:g} of the "
                             "signal's unit (a step that small cannot be computed with; 0 "
                             "turns quantisation off)")
        if self.rate_hz is not None and not self.rate_hz > 0.0:
            raise ValueError(f"rate_hz: must be > 0, got {self.rate_hz:g}")
        if self.dropout_prob is not None and not self.dropout_prob < 1.0:
            raise ValueError(f"dropout_prob: must be in [0, 1), got {self.dropout_prob:g}")
        if self.delay_ticks is not None and not 0 <= self.delay_ticks <= 10_000:
            raise ValueError(f"delay_ticks: must be in [0, 10000], got {self.delay_ticks}")
        if self.markov_tau_s is not None and not self.markov_tau_s > 0.0:
            raise ValueError(f"markov_tau_s: must be > 0, got {self.markov_tau_s:g}")
        if self.lag_s is not None and self.lag_s > 100.0:
            raise ValueError(f"lag_s: implausible (> 100 s), got {self.lag_s:g}")


@dataclass(frozen=True, slots=True)
class SensorModel:
    """A sensor's resolved parameters (preset + overrides), all set."""

    enabled: bool = False
    noise_sigma: float = 0.0
    noise_density: float = 0.0
    bias: float = 0.0
    bias_sigma: float = 0.0
    random_walk: float = 0.0
    markov_sigma: float = 0.0
    markov_tau_s: Optional[float] = None
    lag_s: float = 0.0
    delay_ticks: int = 0
    resolution: float = 0.0
    rate_hz: Optional[float] = None         # None: every control tick
    dropout_prob: float = 0.0
    source: str = "direct"
    velocity_sigma_mps: float = 0.0

    def sample_sigma(self, rate_hz: float) -> float:
        """Per-sample white-noise sigma at sample rate rate_hz."""
        if self.noise_density > 0.0:
            return self.noise_density * math.sqrt(0.5 * rate_hz)
        return self.noise_sigma


_D = math.radians
# Presets from real parts; every number and its source: docs/sensors.md ("Presets").
PRESETS: dict[str, dict[str, dict]] = {
    # every sensor on, no error: the sensor layer itself must then be neutral
    "perfect": {s: {} for s in SIGNALS},
    # ADIS16470 IMU gyro, u-blox M8 GNSS velocity (gamma), SDP31 pitot airspeed,
    # AS5048A hinge/vane encoders, MS5611 barometer, attitude from the AHRS
    "adis16470_m8": {
        "q_rad_s": {"noise_density": _D(0.008),
                    "random_walk": _D(8.0 / 3600.0) * math.sqrt(3.0 / 100.0),
                    "resolution": _D(0.1)},
        "gamma_rad": {"source": "gnss_velocity", "velocity_sigma_mps": 0.05, "rate_hz": 10.0},
        "alpha_rad": {"resolution": _D(360.0 / 16384.0), "bias_sigma": _D(0.05), "lag_s": 0.02},
        "theta_rad": {"noise_sigma": _D(0.1), "bias_sigma": _D(0.2)},
        "airspeed_mps": {"bias_sigma": 0.2 / (1.112 * 25.0),
                         "resolution": (1.0 / 60.0) / (1.112 * 25.0)},
        "altitude_m": {"noise_sigma": 0.1, "rate_hz": 50.0},
        "elevator_rad": {"resolution": _D(360.0 / 16384.0), "bias_sigma": _D(0.05)},
    },
}
# the same parts with gamma from a GNSS/INS navigation solution at the control rate: the
# M8's velocity accuracy as a slowly varying (Gauss-Markov) error, not white noise
PRESETS["adis16470_ins"] = dict(PRESETS["adis16470_m8"], gamma_rad={
    "markov_sigma": 0.05 / 25.0, "markov_tau_s": 10.0})


def register_preset(name: str, signals: dict[str, dict]) -> None:
    """Add a preset: signal key -> SensorSpec fields (ValueError if the name is taken, a
    signal is unknown or a value is invalid). Its numbers' sources are the caller's to
    document."""
    if name in PRESETS:
        raise ValueError(f"sensor preset {name!r} is already registered")
    for s, vals in signals.items():
        if s not in SIGNALS:
            raise ValueError(f"{s}: not a sensed signal ({', '.join(SIGNALS)})")
        try:
            SensorSpec(**vals)
        except (TypeError, ValueError) as e:
            raise ValueError(f"{s}.{e}") from None
    PRESETS[name] = {s: dict(v) for s, v in signals.items()}


@dataclass(frozen=True, slots=True)
class SensorFaultEvent:
    """One sensor fault (module docstring). magnitude in the sensor's unit (drift: per s;
    noise: sigma per sample); stuck and loss take none. mode: loss only (stale | nan)."""

    sensor: SignalName
    kind: Literal["bias", "drift", "stuck", "noise", "loss"]
    start_s: float
    end_s: Optional[float] = None
    magnitude: Optional[float] = None
    mode: Optional[Literal["stale", "nan"]] = None

    def __post_init__(self):
        for name in ("start_s", "end_s", "magnitude"):
            v = getattr(self, name)
            if v is not None and not math.isfinite(v):
                raise ValueError(f"{name}: must be finite, got {v!r}")
        if self.start_s < 0:
            raise ValueError(f"start_s: must be >= 0, got {self.start_s:g}")
        if self.end_s is not None and not self.end_s > self.start_s:
            raise ValueError(f"end_s: {self.end_s:g} s is not after start_s ({self.start_s:g} s)")
        needs = self.kind in ("bias", "drift", "noise")
        if needs and self.magnitude is None:
            raise ValueError(f"magnitude: required for kind {self.kind!r}")
        if not needs and self.magnitude is not None:
            raise ValueError(f"magnitude: kind {self.kind!r} takes none")
        if self.kind == "noise" and self.magnitude < 0.0:
            raise ValueError(f"magnitude: a noise sigma must be >= 0, got {self.magnitude:g}")
        if self.mode is not None and self.kind != "loss":
            raise ValueError(f"mode: only for kind 'loss', not {self.kind!r}")
        if self.kind == "loss" and self.mode is None:
            object.__setattr__(self, "mode", "stale")
        m = self.magnitude
        if self.sensor in _ANGLES and m is not None and self.kind in ("bias", "noise") \
                and abs(m) > 0.5:
            raise ValueError(f"magnitude: {m:g} rad ({math.degrees(m):.0f} deg) on {self.sensor}: "
                             f"is it in degrees? ({m:g} deg = {math.radians(m):.4f} rad)")

    @property
    def end(self) -> float:
        return math.inf if self.end_s is None else self.end_s

    def active(self, t_s: float) -> bool:
        return self.start_s <= t_s < self.end


@dataclass(frozen=True, slots=True)
class SensorsConfig:
    """The scenario's `sensors:` section. preset: a set of real parts (docs/sensors.md);
    each signal key overrides that signal's parameters; faults: sensor fault events.
    Without a preset only the signals given (with enabled not false) are sensed."""

    preset: Optional[str] = None
    gamma_rad: SensorSpec = field(default_factory=SensorSpec)
    alpha_rad: SensorSpec = field(default_factory=SensorSpec)
    q_rad_s: SensorSpec = field(default_factory=SensorSpec)
    theta_rad: SensorSpec = field(default_factory=SensorSpec)
    airspeed_mps: SensorSpec = field(default_factory=SensorSpec)
    altitude_m: SensorSpec = field(default_factory=SensorSpec)
    elevator_rad: SensorSpec = field(default_factory=SensorSpec)
    faults: tuple[SensorFaultEvent, ...] = ()

    def __post_init__(self):
        if self.preset is not None and self.preset not in PRESETS:
            close = difflib.get_close_matches(self.preset, list(PRESETS), 1, 0.6)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ValueError(f"preset: unknown {self.preset!r}{hint} (known: "
                             f"{', '.join(PRESETS)}; ftcbed.fdm.sensors.register_preset adds one)")
        for s in SIGNALS:
            spec: SensorSpec = getattr(self, s)
            gnss_keys = (spec.source, spec.velocity_sigma_mps)
            if s != "gamma_rad" and any(v is not None for v in gnss_keys):
                bad = "source" if spec.source is not None else "velocity_sigma_mps"
                raise ValueError(f"{s}.{bad}: only for gamma_rad")
            if s in _ANGLES:
                for name in ("noise_sigma", "bias", "bias_sigma"):
                    v = getattr(spec, name)
                    if v is not None and abs(v) > 0.5:
                        raise ValueError(f"{s}.{name}: {v:g} rad ({math.degrees(v):.0f} deg): "
                                         f"is it in degrees? ({v:g} deg = "
                                         f"{math.radians(v):.4f} rad)")
        models = self.models()
        for s, m in models.items():
            if m.enabled and m.markov_sigma > 0.0 and m.markov_tau_s is None:
                raise ValueError(f"{s}.markov_tau_s: required with markov_sigma")
        for i, e in enumerate(self.faults):
            if not models[e.sensor].enabled:
                raise ValueError(f"faults.{i}.sensor: {e.sensor} is not sensed (no preset, "
                                 f"no {e.sensor} section, or enabled: false)")
        _check_fault_conflicts(self.faults)

    def models(self) -> dict[str, SensorModel]:
        """Every signal's resolved model (preset, then this file's overrides)."""
        base = PRESETS[self.preset] if self.preset is not None else {}
        out = {}
        for s in SIGNALS:
            spec: SensorSpec = getattr(self, s)
            vals = dict(base.get(s, {}))
            enabled = s in base
            given = {f.name: getattr(spec, f.name) for f in fields(SensorSpec)
                     if getattr(spec, f.name) is not None}
            if given:
                enabled = True
            if "noise_sigma" in given:        # an override replaces the preset's noise
                vals.pop("noise_density", None)
            if "noise_density" in given:
                vals.pop("noise_sigma", None)
            vals.update(given)
            enabled = vals.pop("enabled", enabled) and enabled
            out[s] = SensorModel(enabled=bool(enabled), **vals)
        return out

    def sensed(self) -> tuple[str, ...]:
        """The signals the controller gets measured (the others stay the truth)."""
        return tuple(s for s, m in self.models().items() if m.enabled)

    def check_rates(self, control_rate_hz: float, duration_s: float) -> None:
        """What needs the scenario's clock (ValueError 'signal.field: ...')."""
        for s, m in self.models().items():
            if not m.enabled or m.rate_hz is None:
                continue
            n = control_rate_hz / m.rate_hz
            if m.rate_hz > control_rate_hz * (1 + 1e-12) or abs(n - round(n)) > 1e-9:
                raise ValueError(f"{s}.rate_hz: {m.rate_hz:g} Hz must divide the control rate "
                                 f"({control_rate_hz:g} Hz) a whole number of times: sensors "
                                 "are sampled at control ticks")
        for i, e in enumerate(self.faults):
            if e.start_s >= duration_s:
                raise ValueError(f"faults.{i}.start_s: the fault starts at {e.start_s:g} s, not "
                                 f"before the run ends (duration_s = {duration_s:g} s)")


def _check_fault_conflicts(events: tuple[SensorFaultEvent, ...]) -> None:
    """Reject overlapping events one sensor cannot take at once: two of the same kind, or
    stuck / loss (the output is frozen) overlapping any other event on that sensor."""
    for j, b in enumerate(events):
        for i in range(j):
            a = events[i]
            if a.sensor != b.sensor or not (a.start_s < b.end and b.start_s < a.end):
                continue
            if a.kind == b.kind:
                raise ValueError(f"faults.{j}: a second {b.kind} fault on {b.sensor} overlaps "
                                 f"faults.{i}")
            if {a.kind, b.kind} & {"stuck", "loss"}:
                raise ValueError(f"faults.{j}: {b.kind} overlaps faults.{i} ({a.kind}) on "
                                 f"{b.sensor}: a frozen output takes no other fault")


class _Sensor:
    """One signal's chain (module docstring), stepped once per control tick."""

    def __init__(self, signal: str, model: SensorModel, seed: int, index: int,
                 control_period_s: float, faults: tuple[SensorFaultEvent, ...]):
        self.signal = signal
        self.m = model
        self.dt = control_period_s
        rate = model.rate_hz if model.rate_hz is not None else 1.0 / control_period_s
        self.every = max(1, int(round(1.0 / (rate * control_period_s))))
        self.ts = self.every * control_period_s           # sample period, s
        self.sigma = model.sample_sigma(1.0 / self.ts)
        self.walk_step = model.random_walk * math.sqrt(self.ts)
        self.phi = math.exp(-self.ts / model.markov_tau_s) if model.markov_tau_s else 0.0
        self.markov_step = model.markov_sigma * math.sqrt(1.0 - self.phi * self.phi)
        self.a_lag = 1.0 - math.exp(-control_period_s / model.lag_s) if model.lag_s > 0 else 1.0
        self.faults = faults
        self._seeds = [np.random.SeedSequence([seed, SENSOR_STREAM_ID, index, j])
                       for j in range(len(_SRC))]
        self.reset()

    def reset(self) -> None:
        self.rng = [np.random.default_rng(s) for s in self._seeds]
        m = self.m
        self.b0 = m.bias + (m.bias_sigma * float(self.rng[_SRC["turn_on"]].standard_normal())
                            if m.bias_sigma > 0 else 0.0)
        self.walk = 0.0
        self.markov = (m.markov_sigma * float(self.rng[_SRC["markov"]].standard_normal())
                       if m.markov_sigma > 0 else 0.0)
        self.y: float | None = None
        self.held = math.nan
        self.line: deque[float] = deque(maxlen=m.delay_ticks + 1)

    def step(self, k: int, t_s: float, x: float, gnss_v: tuple[float, float] | None) -> float:
        if self.y is None or self.a_lag == 1.0:     # no lag: exactly the truth
            self.y = x
        else:
            self.y += self.a_lag * (x - self.y)
        if k % self.every == 0:
            self._sample(t_s, gnss_v)
        self.line.append(self.held)
        return self.line[0]

    def _sample(self, t_s: float, gnss_v) -> None:
        m = self.m
        rng = self.rng
        first = not self.line and math.isnan(self.held)
        frozen = None
        extra = 0.0
        for e in self.faults:
            if not e.active(t_s):
                continue
            if e.kind == "bias":
                extra += e.magnitude
            elif e.kind == "drift":
                extra += e.magnitude * (t_s - e.start_s)
            elif e.kind == "noise":
                extra += e.magnitude * float(rng[_SRC["fault_noise"]].standard_normal())
            else:
                frozen = e
        s = self.y + self.b0 + self.walk + self.markov + extra
        if self.walk_step > 0.0:
            self.walk += self.walk_step * float(rng[_SRC["walk"]].standard_normal())
        if self.markov_step > 0.0:
            self.markov = self.phi * self.markov \
                + self.markov_step * float(rng[_SRC["markov"]].standard_normal())
        if self.sigma > 0.0:
            s += self.sigma * float(rng[_SRC["noise"]].standard_normal())
        if gnss_v is not None and m.velocity_sigma_mps > 0.0:
            vh, vz = gnss_v
            nh = m.velocity_sigma_mps * float(rng[_SRC["gnss_h"]].standard_normal())
            nz = m.velocity_sigma_mps * float(rng[_SRC["gnss_v"]].standard_normal())
            s += math.atan2(vz + nz, vh + nh) - math.atan2(vz, vh)
        if m.resolution > 0.0:
            s = m.resolution * round(s / m.resolution)
        dropped = m.dropout_prob > 0.0 and float(rng[_SRC["dropout"]].random()) < m.dropout_prob
        if frozen is not None and not first:
            if frozen.kind == "loss" and frozen.mode == "nan":
                self.held = math.nan
            # stuck / stale loss: keep the last sample
            return
        if dropped and not first:
            return
        self.held = s


class SensorSuite:
    """All sensed signals of a scenario. measure(t_s, truth) once per control tick, at
    t_s = k * control_period_s, k = 0, 1, 2, ... (reset() starts again at k = 0)."""

    def __init__(self, config: SensorsConfig, seed: int, control_period_s: float):
        if not control_period_s > 0.0:
            raise ValueError("control_period_s: must be > 0")
        self.config = config
        self.dt = control_period_s
        models = config.models()
        self.signals = tuple(s for s in SIGNALS if models[s].enabled)
        self._sensors = {s: _Sensor(s, models[s], seed, SIGNALS.index(s), control_period_s,
                                    tuple(e for e in config.faults if e.sensor == s))
                         for s in self.signals}
        self.reset()

    def reset(self) -> None:
        for s in self._sensors.values():
            s.reset()

    def measure(self, t_s: float, truth: Observation) -> Observation:
        k = int(round(t_s / self.dt))
        out = {}
        for name, sensor in self._sensors.items():
            gnss = None
            if name == "gamma_rad" and sensor.m.source == "gnss_velocity":
                gnss = (truth.groundspeed_mps, truth.climb_rate_mps)
            out[name] = sensor.step(k, t_s, getattr(truth, name), gnss)
        return replace(truth, **out)
