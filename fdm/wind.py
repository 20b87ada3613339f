"""Wind fields for the plants: steady wind, shear, Dryden turbulence, discrete gusts and
the paper's additive wind disturbances (56).

`build_wind_field(config, seed=..., duration_s=..., airspeed_mps=..., altitude_m=...)`
returns a `WindField`; the runner calls `field.sample(t_s)` once per plant step and
passes the `ftcbed.fdm.plant.WindSample` to `plant.step`. Everything random is realised at
build time on the generator's own grid (`turbulence.rate_hz`), so the realisation does
not depend on the plant's step; `sample` interpolates linearly between grid points.
Conventions, formulas and proofs: docs/wind.md. Spectral model: fdm/dryden.py.

Frames and signs (docs/wind.md "Conventions"):
- wind_ned_mps is the velocity of the air mass in NED; SteadyWind.from_deg is the
  meteorological direction the wind blows FROM (0 = from the north gives north < 0).
- Turbulence u, v, w are along the flight path axes of level flight at the nominal
  heading (u forward, v right, w down) and are rotated to NED with that heading.
- gust_pqr_rad_s: the aerodynamics see body rates minus these; q_g = -dw_g/dx.
"""
from __future__ import annotations

import bisect
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Callable, Literal, Optional

import numpy as np

from ftcbed.fdm import dryden
from ftcbed.fdm.jsbsim.catalog import add_entry
from ftcbed.fdm.plant import CALM, WindSample

FT_M = dryden.FT_M

# Presets: W20 (wind at 20 ft, low-altitude intensity) and the exceedance-table row
# (medium/high-altitude intensity), MIL-F-8785C 3.7.2.1 / fig. 7, as used with JSBSim.
PRESETS: dict[str, tuple[float, int]] = {
    "light": (25.0 * FT_M, 3),       # 15 kt, P(exceed) = 1e-2
    "moderate": (50.0 * FT_M, 4),    # 30 kt, 1e-3
    "severe": (75.0 * FT_M, 6),      # 45 kt, 1e-5
}

GRID_MARGIN_S = 1.0  # the grid extends this far past duration_s
_STREAMS = {"u": 0, "v": 1, "w": 2, "q": 3, "paper_x": 4, "paper_h": 5}
_N_STREAMS = 8       # fixed: adding a component never renumbers the others


def _finite(name: str, value: float) -> None:
    if not math.isfinite(value):
        raise ValueError(f"{name}: must be finite, got {value!r}")


# =============================================================== configuration

@dataclass(frozen=True, slots=True)
class SteadyWind:
    """Mean wind. speed_mps: horizontal speed (at shear.reference_height_m if a shear is
    given); from_deg: direction the wind blows FROM, degrees clockwise from north
    (meteorological); vertical_mps: vertical air velocity, up positive."""

    speed_mps: float = 0.0
    from_deg: float = 0.0
    vertical_mps: float = 0.0

    def __post_init__(self):
        _finite("speed_mps", self.speed_mps)
        _finite("from_deg", self.from_deg)
        _finite("vertical_mps", self.vertical_mps)
        if self.speed_mps < 0.0:
            raise ValueError(f"speed_mps: must be >= 0 (use from_deg for the direction), "
                             f"got {self.speed_mps}")
        if self.speed_mps > 100.0:
            raise ValueError(f"speed_mps: implausible (> 100 m/s), got {self.speed_mps}")
        if abs(self.vertical_mps) > 50.0:
            raise ValueError(f"vertical_mps: implausible (|.| > 50 m/s), got {self.vertical_mps}")

    def ned_mps(self, scale: float = 1.0) -> tuple[float, float, float]:
        """Air-mass velocity in NED, horizontal part multiplied by `scale` (shear)."""
        d = math.radians(self.from_deg)
        s = self.speed_mps * scale
        return (-s * math.cos(d), -s * math.sin(d), -self.vertical_mps)


@dataclass(frozen=True, slots=True)
class ShearConfig:
    """Horizontal wind speed against height above ground h (the direction is kept):
    power_law: speed(h) = speed_mps (h / reference_height_m)^exponent (0 for h <= 0);
    linear:    speed(h) = speed_mps + gradient_mps_per_m (h - reference_height_m),
               clipped at 0."""

    kind: Literal["power_law", "linear"] = "power_law"
    reference_height_m: float = 20.0 * FT_M
    exponent: float = 1.0 / 7.0
    gradient_mps_per_m: float = 0.0

    def __post_init__(self):
        _finite("reference_height_m", self.reference_height_m)
        _finite("exponent", self.exponent)
        _finite("gradient_mps_per_m", self.gradient_mps_per_m)
        if self.reference_height_m <= 0.0:
            raise ValueError(f"reference_height_m: must be > 0, got {self.reference_height_m}")
        if not 0.0 <= self.exponent <= 1.0:
            raise ValueError(f"exponent: must be in [0, 1], got {self.exponent}")
        if self.kind == "power_law" and self.gradient_mps_per_m != 0.0:
            raise ValueError("gradient_mps_per_m: only for kind 'linear'")

    def factor(self, height_m: float, speed_mps: float) -> float:
        """speed(h) / speed_mps (1 if speed_mps == 0)."""
        if self.kind == "power_law":
            return (height_m / self.reference_height_m) ** self.exponent if height_m > 0 else 0.0
        if speed_mps == 0.0:
            return 1.0
        return max(0.0, speed_mps + self.gradient_mps_per_m
                   * (height_m - self.reference_height_m)) / speed_mps


@dataclass(frozen=True, slots=True)
class TurbulenceConfig:
    """Continuous turbulence (Dryden spectra, MIL-F-8785C).

    source: 'dryden' (this module, exact discretisation on its own grid),
      'jsbsim_milspec' / 'jsbsim_tustin' (JSBSim's own generators, turb-type 3 / 4: the
      wind field then carries no turbulence and exposes `native_turbulence` for the
      JSBSim plant; the ideal model gets none).
    Intensity: either `intensity` (a preset) or both `w20_mps` (wind at 20 ft, sets the
      low-altitude intensity sigma_w = 0.1 W20) and `severity` (1..7, row of the
      exceedance table, sets the medium/high-altitude intensity).
    form: nomenclature of the scale lengths (the Dryden spectra are the same).
    rate_hz: the generator's own grid (dryden). pitch_rate_gust: also realise q_g
      (dryden; off by default because JSBSim cannot take an injected rotational gust,
      so only the ideal model would feel it). wingspan_m: for q_g (None: the value
      passed to build_wind_field from the airframe).
    start_s, fade_in_s (dryden): no turbulence before start_s, then a 1-cosine ramp of
      the (stationary) realisation from 0 to full over fade_in_s (0: a step), so that a
      flight trimmed in calm air does not meet a full-sigma gust at its first step.
    """

    source: Literal["dryden", "jsbsim_milspec", "jsbsim_tustin"] = "dryden"
    form: Literal["mil-f-8785c", "mil-hdbk-1797"] = "mil-f-8785c"
    intensity: Optional[Literal["light", "moderate", "severe"]] = None
    w20_mps: Optional[float] = None
    severity: Optional[int] = None
    rate_hz: float = 200.0
    pitch_rate_gust: bool = False
    wingspan_m: Optional[float] = None
    start_s: float = 0.0
    fade_in_s: float = 0.0

    def __post_init__(self):
        for name in ("start_s", "fade_in_s"):
            _finite(name, getattr(self, name))
            if getattr(self, name) < 0.0:
                raise ValueError(f"{name}: must be >= 0, got {getattr(self, name)}")
        if self.intensity is not None:
            if self.w20_mps is not None or self.severity is not None:
                raise ValueError("intensity: give either intensity or w20_mps and severity, "
                                 "not both")
        elif self.w20_mps is None or self.severity is None:
            missing = "w20_mps" if self.w20_mps is None else "severity"
            raise ValueError(f"{missing}: required when no intensity preset is given "
                             "(give intensity, or both w20_mps and severity)")
        if self.w20_mps is not None:
            _finite("w20_mps", self.w20_mps)
            if not 0.0 <= self.w20_mps <= 60.0:
                raise ValueError(f"w20_mps: must be in [0, 60] m/s, got {self.w20_mps}")
        if self.severity is not None and self.severity not in dryden.EXCEEDANCE_SIGMA_FPS:
            raise ValueError(f"severity: must be an integer 1..7 (exceedance probability "
                             f"2e-1 .. 1e-6), got {self.severity}")
        _finite("rate_hz", self.rate_hz)
        if not 1.0 <= self.rate_hz <= 10000.0:
            raise ValueError(f"rate_hz: must be in [1, 10000], got {self.rate_hz}")
        if self.source != "dryden":
            for name, bad in (("pitch_rate_gust", self.pitch_rate_gust),
                              ("start_s", self.start_s != 0.0),
                              ("fade_in_s", self.fade_in_s != 0.0)):
                if bad:
                    raise ValueError(f"{name}: only for source 'dryden' (JSBSim runs its own "
                                     "turbulence, q_g included, from the start)")
        if self.wingspan_m is not None:
            _finite("wingspan_m", self.wingspan_m)
            if not 0.0 < self.wingspan_m <= 100.0:
                raise ValueError(f"wingspan_m: must be in (0, 100] m, got {self.wingspan_m}")

    @property
    def resolved(self) -> tuple[float, int]:
        """(w20_mps, severity) after the preset."""
        if self.intensity is not None:
            return PRESETS[self.intensity]
        return float(self.w20_mps), int(self.severity)


@dataclass(frozen=True, slots=True)
class DiscreteGust:
    """A 1-cosine discrete gust (MIL-F-8785C 3.7.4), analytic in time.

    Give exactly one of length_m (spatial, converted with the nominal airspeed: frozen
    field) or duration_s. shape 'pulse': v = A/2 (1 - cos(2 pi (t - start)/T)) for
    start <= t <= start + T, peak A at start + T/2, 0 elsewhere (length = the whole
    pulse, twice the 'gust gradient'); shape 'ramp': MIL-F-8785C's half cycle,
    v = A/2 (1 - cos(pi (t - start)/T)) rising over T, then held at A.
    axis: 'u', 'v', 'w' flight-path axes (forward, right, down) at the nominal heading,
    or 'north', 'east', 'down'; amplitude_mps is signed along the axis (an updraft is
    axis 'w' or 'down' with amplitude < 0).
    """

    start_s: float
    amplitude_mps: float
    axis: Literal["u", "v", "w", "north", "east", "down"] = "w"
    length_m: Optional[float] = None
    duration_s: Optional[float] = None
    shape: Literal["pulse", "ramp"] = "pulse"

    def __post_init__(self):
        _finite("start_s", self.start_s)
        _finite("amplitude_mps", self.amplitude_mps)
        if self.start_s < 0.0:
            raise ValueError(f"start_s: must be >= 0, got {self.start_s}")
        if abs(self.amplitude_mps) > 50.0:
            raise ValueError(f"amplitude_mps: implausible (> 50 m/s), got {self.amplitude_mps}")
        if (self.length_m is None) == (self.duration_s is None):
            raise ValueError("length_m: give exactly one of length_m and duration_s")
        for name in ("length_m", "duration_s"):
            v = getattr(self, name)
            if v is not None:
                _finite(name, v)
                if v <= 0.0:
                    raise ValueError(f"{name}: must be > 0, got {v}")


@dataclass(frozen=True, slots=True)
class SineTerm:
    """amplitude_mps * sin(2 pi frequency_hz t + phase_deg)."""

    amplitude_mps: float
    frequency_hz: float
    phase_deg: float = 0.0

    def __post_init__(self):
        _finite("amplitude_mps", self.amplitude_mps)
        _finite("frequency_hz", self.frequency_hz)
        _finite("phase_deg", self.phase_deg)
        if self.frequency_hz < 0.0:
            raise ValueError(f"frequency_hz: must be >= 0, got {self.frequency_hz}")


@dataclass(frozen=True, slots=True)
class Paper56Signal:
    """One wind component of the paper's (56), m/s: offset + sum of sines (analytic
    derivative) + optionally a Dryden component (u filter for the horizontal, w filter
    for the vertical component) passed through a first-order smoother of time constant
    smoothing_s; the derivative is the smoother's exact state derivative (a Dryden
    velocity itself has no derivative: its spectrum falls as 1/w^2)."""

    offset_mps: float = 0.0
    sines: tuple[SineTerm, ...] = ()
    turbulence: Optional[TurbulenceConfig] = None
    smoothing_s: float = 0.5

    def __post_init__(self):
        _finite("offset_mps", self.offset_mps)
        _finite("smoothing_s", self.smoothing_s)
        if not 0.0 < self.smoothing_s <= 100.0:
            raise ValueError(f"smoothing_s: must be in (0, 100] s, got {self.smoothing_s}")
        if self.turbulence is not None and self.turbulence.source != "dryden":
            raise ValueError("turbulence: the paper56 components need source 'dryden'")


@dataclass(frozen=True, slots=True)
class Paper56Config:
    """The paper's additive wind disturbances (56), driven by a horizontal component
    w_x (along the flight path, tailwind positive) and a vertical one w_h (up positive):
    dgamma = w_h', dalpha = w_h'/V - w_x'/V, dq = w_x' (the paper's V = 30; None: the
    nominal airspeed)."""

    horizontal: Paper56Signal = field(default_factory=Paper56Signal)
    vertical: Paper56Signal = field(default_factory=Paper56Signal)
    airspeed_mps: Optional[float] = None

    def __post_init__(self):
        if self.airspeed_mps is not None:
            _finite("airspeed_mps", self.airspeed_mps)
            if self.airspeed_mps <= 0.0:
                raise ValueError(f"airspeed_mps: must be > 0, got {self.airspeed_mps}")


@dataclass(frozen=True, slots=True)
class WindConfig:
    """The scenario's `wind:` section.

    model 'none': calm (no other section may be given). 'physical': steady + shear +
    turbulence + discrete gusts, all in WindSample.wind_ned_mps / gust_pqr_rad_s.
    'paper56': the paper's (56) in WindSample.paper_delta (ideal model only); steady,
    shear, turbulence and gusts may be added and stay physical.
    """

    model: Literal["none", "physical", "paper56"] = "none"
    steady: SteadyWind = field(default_factory=SteadyWind)
    shear: Optional[ShearConfig] = None
    turbulence: Optional[TurbulenceConfig] = None
    gusts: tuple[DiscreteGust, ...] = ()
    paper56: Optional[Paper56Config] = None

    def __post_init__(self):
        if self.model == "none":
            given = [n for n, v in (("steady", self.steady != SteadyWind()),
                                    ("shear", self.shear is not None),
                                    ("turbulence", self.turbulence is not None),
                                    ("gusts", bool(self.gusts)),
                                    ("paper56", self.paper56 is not None)) if v]
            if given:
                raise ValueError(f"model: 'none' (calm) but {', '.join(given)} given; "
                                 "use model 'physical' or 'paper56'")
        if self.shear is not None and self.steady.speed_mps == 0.0:
            # both kinds scale the steady speed: with 0 there would be no wind at any height
            raise ValueError(f"steady.speed_mps: 0, but a {self.shear.kind} shear scales the "
                             "steady wind (speed_mps is its speed at shear.reference_height_m): "
                             "the shear would give no wind at any height; set steady.speed_mps "
                             "or remove shear")
        if self.model == "physical" and self.paper56 is not None:
            raise ValueError("paper56: only with model 'paper56'")
        if self.model == "paper56" and self.paper56 is None:
            raise ValueError("paper56: required with model 'paper56'")
        rates = [self.turbulence.rate_hz] if self.turbulence is not None and \
            self.turbulence.source == "dryden" else []
        if self.model == "paper56" and self.paper56 is not None:
            rates += [s.turbulence.rate_hz for s in (self.paper56.horizontal, self.paper56.vertical)
                      if s.turbulence is not None]
        if len(set(rates)) > 1:
            raise ValueError("turbulence: all Dryden components must share one rate_hz, got "
                             + ", ".join(f"{r:g}" for r in rates) + " Hz")


# =============================================================== wind fields

class WindField(ABC):
    """What the runner samples. sample(t_s) -> WindSample must be cheap (every step)."""

    native_turbulence: Optional[dict] = None
    duration_s: float = math.inf

    @abstractmethod
    def sample(self, t_s: float, altitude_m: Optional[float] = None) -> WindSample:
        """The wind at time t_s (the plant step's start); altitude_m (height above
        ground, optional) is used by a shear."""

    def constant_sample(self) -> Optional[WindSample]:
        """The one WindSample this field gives at every time and altitude, None if it
        varies (the loop then samples it every plant step)."""
        return None

    @abstractmethod
    def series(self, t_s) -> dict[str, np.ndarray]:
        """Arrays for records and plots at times t_s (1-D): at least 't_s',
        'wind_ned_mps' (N,3), 'gust_pqr_rad_s' (N,3), 'paper_delta' (N,3), what `sample`
        returns at those times bit for bit (signed zeros included: a batched record is
        rebuilt from it, tests/test_wind_sample.py)."""


def series_of_samples(field: WindField, t_s) -> dict[str, np.ndarray]:
    """`WindField.series` built from `field.sample` at each time of t_s (1-D), for fields
    whose samples are the definition (a replay, a grid interpolated in time)."""
    t = np.asarray(t_s, dtype=float).reshape(-1)
    rows = [field.sample(float(x)) for x in t]
    return {"t_s": t,
            "wind_ned_mps": np.array([r.wind_ned_mps for r in rows]).reshape(-1, 3),
            "gust_pqr_rad_s": np.array([r.gust_pqr_rad_s for r in rows]).reshape(-1, 3),
            "paper_delta": np.array([r.paper_delta for r in rows]).reshape(-1, 3)}


# =============================================================== wind components

@dataclass(frozen=True)
class WindComponent:
    """One kind of wind a scenario can hold. present(config) -> bool: whether a WindConfig
    holds it; needs: the plant capabilities it needs to act as specified (a plant without
    them gets a note, or the fallback); fallback: what a plant without them flies instead
    ('' = nothing); description: for notes and docs."""

    name: str
    present: Callable[["WindConfig"], bool]
    needs: frozenset = frozenset()
    fallback: str = ""
    description: str = ""


WIND_COMPONENTS: dict[str, WindComponent] = {}


def register_wind_component(c: WindComponent) -> WindComponent:
    """Add a wind component (ValueError if the name is taken)."""
    return add_entry(WIND_COMPONENTS, c, "wind component")


def components_of(config: "WindConfig") -> list[WindComponent]:
    """The registered components a WindConfig holds, in registration order."""
    return [c for c in WIND_COMPONENTS.values() if c.present(config)]


def _turb(source):
    return lambda w: w.turbulence is not None and w.turbulence.source == source


for _c in (
    WindComponent("steady", lambda w: w.steady.speed_mps != 0.0, description="steady wind"),
    WindComponent("shear", lambda w: w.shear is not None, description="wind shear"),
    WindComponent("turbulence.dryden", _turb("dryden"),
                  description="Dryden turbulence realised by ftcbed (every plant flies it)"),
    WindComponent("turbulence.jsbsim_milspec", _turb("jsbsim_milspec"),
                  needs=frozenset({"native_turbulence"}),
                  description="JSBSim's own Milspec turbulence"),
    WindComponent("turbulence.jsbsim_tustin", _turb("jsbsim_tustin"),
                  needs=frozenset({"native_turbulence"}),
                  description="JSBSim's own Tustin turbulence"),
    WindComponent("gusts", lambda w: bool(w.gusts), description="discrete gusts"),
    WindComponent("paper56", lambda w: w.model == "paper56", needs=frozenset({"paper56_terms"}),
                  fallback="physical",
                  description="the paper's (56) additive terms"),
):
    register_wind_component(_c)


class SumWind:
    """Several wind fields acting together (e.g. the scenario's field plus a component of
    your own): sample() and series() are the sums; native turbulence and info are the
    first field's."""

    def __init__(self, *fields):
        if not fields:
            raise ValueError("SumWind needs at least one field")
        self.fields = fields
        self.native_turbulence = getattr(fields[0], "native_turbulence", None)
        self.info = getattr(fields[0], "info", {})
        self.duration_s = min(getattr(f, "duration_s", math.inf) for f in fields)

    def sample(self, t_s: float, altitude_m: Optional[float] = None) -> WindSample:
        ss = [f.sample(t_s, altitude_m) for f in self.fields]
        return WindSample(*(tuple(sum(v) for v in zip(*(getattr(s, k) for s in ss)))
                            for k in ("wind_ned_mps", "gust_pqr_rad_s", "paper_delta")))

    def series(self, t_s) -> dict[str, np.ndarray]:
        parts = [f.series(t_s) for f in self.fields]
        out = dict(parts[0])
        for k in ("wind_ned_mps", "gust_pqr_rad_s", "paper_delta"):
            out[k] = sum(np.asarray(p[k], dtype=float) for p in parts)
        return out


class CalmWind(WindField):
    """No wind at all."""

    def __init__(self, duration_s: float = math.inf):
        self.duration_s = duration_s
        self.native_turbulence = None
        self.info: dict = {"model": "none"}

    def sample(self, t_s: float, altitude_m: Optional[float] = None) -> WindSample:
        return CALM

    def constant_sample(self) -> WindSample:
        return CALM

    def series(self, t_s) -> dict[str, np.ndarray]:
        t = np.asarray(t_s, dtype=float).reshape(-1)
        z = np.zeros((t.size, 3))
        return {"t_s": t, "wind_ned_mps": z, "gust_pqr_rad_s": z.copy(), "paper_delta": z.copy()}


@dataclass(frozen=True, slots=True)
class _Gust:
    start_s: float
    end_s: float
    omega: float          # rad/s of the cosine
    ramp: bool
    half_ned: tuple[float, float, float]  # amplitude/2 * unit axis in NED

    def factor(self, t: float) -> float:
        """0..2 multiplier of half_ned at time t."""
        if t < self.start_s:
            return 0.0
        if t <= self.end_s:
            return 1.0 - math.cos(self.omega * (t - self.start_s))
        return 2.0 if self.ramp else 0.0

    def factors(self, t: np.ndarray) -> np.ndarray:
        """`factor` at each time of t (the same arithmetic, element by element)."""
        c = np.zeros(t.size)
        inside = (t >= self.start_s) & (t <= self.end_s)
        arg = (self.omega * (t[inside] - self.start_s)).tolist()
        c[inside] = 1.0 - np.fromiter(map(math.cos, arg), float, len(arg))
        if self.ramp:
            c[t > self.end_s] = 2.0
        return c


class SyntheticWind(WindField):
    """A wind field synthesised from a WindConfig (see build_wind_field).

    Grid channels (turbulence in NED, q_g, the paper's Dryden terms) come from a
    `_Grid`, which realises them a segment of grid points at a time as they are asked
    for (memory does not grow with the flight); `sample` holds one window of them as
    Python lists and interpolates linearly: with x = t * rate_hz, i = int(x),
    f = x - i: y = y[i] + f * (y[i+1] - y[i]). Analytic parts (steady, shear, gusts,
    sines) are evaluated at t exactly. Sum order: steady + grid + gusts.
    """

    def __init__(self):
        self.native_turbulence = None
        self.duration_s = 0.0
        self.info: dict = {}
        self._steady = (0.0, 0.0, 0.0)
        self._steady_cfg = SteadyWind()
        self._shear: Optional[ShearConfig] = None
        self._rate = 1.0
        self._n_grid = 0
        self._t_max = 0.0
        self._grid: Optional[_Grid] = None
        # the window of the grid `sample` reads (points _wlo .. _wlo + SEGMENT), as lists
        self._wb = -1
        self._wlo = 0
        self._seg = 1                    # the grid's segment length (points)
        self._turb: Optional[tuple[list, list, list]] = None
        self._q: Optional[list] = None
        self._pd: Optional[tuple[list, list, list]] = None
        self._gusts: tuple[_Gust, ...] = ()
        # paper56 analytic sines: (amp, omega, phase) lists for x and h, and 1/V
        self._paper = False
        self._px_sines: tuple = ()
        self._ph_sines: tuple = ()
        self._inv_v = 0.0
        self._px_offset = 0.0
        self._ph_offset = 0.0
        self._has_grid = False

    def _window(self, b: int) -> None:
        """Make grid window b (points b*SEGMENT .. b*SEGMENT + SEGMENT) the one `sample`
        reads."""
        w = self._grid.window(b)
        self._turb = (w["tn"].tolist(), w["te"].tolist(), w["td"].tolist()) \
            if "tn" in w else None
        self._q = w["q"].tolist() if "q" in w else None
        self._pd = (w["p0"].tolist(), w["p1"].tolist(), w["p2"].tolist()) \
            if "p0" in w else None
        self._wb, self._wlo = b, b * self._seg

    def grid_values(self, name: str) -> np.ndarray:
        """The whole grid of one channel (n_grid,): 'turbulence_uvw_{u,v,w}_mps', 'q_g_rad_s',
        'paper_{x,h}_dryden_mps', 'paper_{x,h}_dryden_rate_mps2' (for analysis and tests:
        it holds the whole grid, which a flight never does)."""
        if self._grid is None:
            raise KeyError(name)
        return self._grid.values(name)

    def constant_sample(self) -> Optional[WindSample]:
        """A steady wind alone (no grid, gust, paper56 sine or shear) is constant."""
        if self._has_grid or self._gusts or self._paper or self._shear is not None:
            return None
        return self.sample(0.0)

    # ---- hot path
    def sample(self, t_s: float, altitude_m: Optional[float] = None) -> WindSample:
        """WindSample at t_s in [0, duration_s + margin]. altitude_m (optional, height
        above ground): evaluate the shear there instead of at the nominal altitude."""
        if not 0.0 <= t_s <= self._t_max:
            raise ValueError(f"t_s: {t_s} outside the generated wind [0, {self._t_max}] s")
        n, e, d = self._steady
        if altitude_m is not None and self._shear is not None:
            n, e, d = self._steady_cfg.ned_mps(
                self._shear.factor(altitude_m, self._steady_cfg.speed_mps))
        qg = 0.0
        dg = da = dq = 0.0
        if self._has_grid:
            x = t_s * self._rate
            i = int(x)
            if i >= self._n_grid - 1:
                i = self._n_grid - 2
            f = x - i
            if i // self._seg != self._wb:
                self._window(i // self._seg)
            i -= self._wlo
            j = i + 1
            if self._turb is not None:
                tn, te, td = self._turb
                a = tn[i]
                n = n + (a + f * (tn[j] - a))
                a = te[i]
                e = e + (a + f * (te[j] - a))
                a = td[i]
                d = d + (a + f * (td[j] - a))
            if self._q is not None:
                a = self._q[i]
                qg = a + f * (self._q[j] - a)
            if self._pd is not None:
                p0, p1, p2 = self._pd
                a = p0[i]
                dg = a + f * (p0[j] - a)
                a = p1[i]
                da = a + f * (p1[j] - a)
                a = p2[i]
                dq = a + f * (p2[j] - a)
        for g in self._gusts:
            if t_s >= g.start_s:
                k = g.factor(t_s)
                if k != 0.0:
                    hn, he, hd = g.half_ned
                    n += k * hn
                    e += k * he
                    d += k * hd
        if self._paper:
            wxd = 0.0
            for amp, om, ph in self._px_sines:
                wxd += amp * om * math.cos(om * t_s + ph)
            whd = 0.0
            for amp, om, ph in self._ph_sines:
                whd += amp * om * math.cos(om * t_s + ph)
            # (same arithmetic as _sines: keep them in step)
            dg = dg + whd
            da = da + (whd - wxd) * self._inv_v
            dq = dq + wxd
        return WindSample((n, e, d), (0.0, qg, 0.0), (dg, da, dq))

    @staticmethod
    def _sines(terms, t: float) -> tuple[float, float]:
        """(sum of sines, its derivative) at t, the arithmetic of sample()."""
        v = 0.0
        d = 0.0
        for amp, om, ph in terms:
            v += amp * math.sin(om * t + ph)
            d += amp * om * math.cos(om * t + ph)
        return v, d

    # ---- vectorised
    @staticmethod
    def _sines_v(terms, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(sum of sines, its derivative) at each time of t: `_sines`' arithmetic element
        by element (math.sin / math.cos, the same operations in the same order), so equal
        to it to the last bit."""
        v = np.zeros(t.size)
        d = np.zeros(t.size)
        for amp, om, ph in terms:
            arg = (om * t + ph).tolist()
            v = v + amp * np.fromiter(map(math.sin, arg), float, t.size)
            d = d + amp * om * np.fromiter(map(math.cos, arg), float, t.size)
        return v, d

    def series(self, t_s, altitude_m=None) -> dict[str, np.ndarray]:
        t = np.asarray(t_s, dtype=float).reshape(-1)
        if t.size and (t.min() < 0.0 or t.max() > self._t_max):
            raise ValueError(f"t_s: outside the generated wind [0, {self._t_max}] s")
        N = t.size
        steady = np.empty((N, 3))
        if altitude_m is not None and self._shear is not None:
            h = np.broadcast_to(np.asarray(altitude_m, dtype=float), t.shape)
            for k in range(N):
                steady[k] = self._steady_cfg.ned_mps(
                    self._shear.factor(float(h[k]), self._steady_cfg.speed_mps))
        else:
            steady[:] = self._steady
        turb = np.zeros((N, 3))
        qg = np.zeros(N)
        pd = np.zeros((N, 3))
        out: dict[str, np.ndarray] = {"t_s": t}
        has_turb = False
        if self._grid is not None:
            x = t * self._rate
            i = x.astype(np.int64)
            i = np.minimum(i, self._n_grid - 2)
            f = x - i
            g = self._grid.interpolate(i, f)
            if "tn" in g:
                turb[:, 0], turb[:, 1], turb[:, 2] = g.pop("tn"), g.pop("te"), g.pop("td")
                has_turb = True
            if "q" in g:
                qg = g.pop("q")
            if "p0" in g:
                pd[:, 0], pd[:, 1], pd[:, 2] = g.pop("p0"), g.pop("p1"), g.pop("p2")
            out.update(g)
        # analytic parts with the scalar arithmetic of sample(), element by element:
        # series(t)[k] == sample(t[k]) to the last bit, signed zeros included: sample adds
        # the turbulence only when the grid holds it (-0.0 + 0.0 would be +0.0)
        wind = steady + turb if has_turb else steady.copy()
        gust = np.zeros((N, 3))
        for gu in self._gusts:
            hn, he, hd = gu.half_ned
            c = gu.factors(t)
            on = c != 0.0
            for col, half in enumerate((hn, he, hd)):
                wind[on, col] += c[on] * half
                gust[on, col] += c[on] * half
        if self._paper:
            sx = self._sines_v(self._px_sines, t)
            sh_ = self._sines_v(self._ph_sines, t)
            wxd, whd = sx[1], sh_[1]
            pd[:, 0] = pd[:, 0] + whd
            pd[:, 1] = pd[:, 1] + (whd - wxd) * self._inv_v
            pd[:, 2] = pd[:, 2] + wxd
            out["paper_wind_x_mps"] = (self._px_offset + sx[0]
                                       + out.pop("paper_x_dryden_mps", 0.0))
            out["paper_wind_h_mps"] = (self._ph_offset + sh_[0]
                                       + out.pop("paper_h_dryden_mps", 0.0))
            out["paper_wind_x_rate_mps2"] = sx[1] + out.pop("paper_x_dryden_rate_mps2", 0.0)
            out["paper_wind_h_rate_mps2"] = sh_[1] + out.pop("paper_h_dryden_rate_mps2", 0.0)
        if "turbulence_uvw_u_mps" in out:
            out["turbulence_uvw_mps"] = np.column_stack(
                [out.pop("turbulence_uvw_u_mps"), out.pop("turbulence_uvw_v_mps"),
                 out.pop("turbulence_uvw_w_mps")])
        out["wind_ned_mps"] = wind
        out["gust_pqr_rad_s"] = np.column_stack([np.zeros(N), qg, np.zeros(N)])
        out["paper_delta"] = pd
        out["steady_ned_mps"] = steady
        out["turbulence_ned_mps"] = turb
        out["discrete_gust_ned_mps"] = gust
        return out


def _fade(k: np.ndarray, rate: float, start_s: float, fade_s: float) -> np.ndarray:
    """Envelope at grid points k (t = k / rate): 0 before start_s,
    (1 - cos(pi (t - start)/fade))/2 over fade_s, then 1."""
    t = k / rate
    if fade_s <= 0.0:
        return (t >= start_s).astype(float)
    x = np.clip((t - start_s) / fade_s, 0.0, 1.0)
    return 0.5 * (1.0 - np.cos(np.pi * x))


def _fade_rate(k: np.ndarray, rate: float, start_s: float, fade_s: float) -> np.ndarray:
    """d/dt of `_fade` (1/s) at grid points k: (pi / (2 fade)) sin(pi (t - start)/fade)
    inside the fade, 0 elsewhere (a step, fade_s = 0, has no finite rate: 0 is returned)."""
    t = k / rate
    if fade_s <= 0.0:
        return np.zeros(k.size)
    x = (t - start_s) / fade_s
    inside = (x > 0.0) & (x < 1.0)
    return np.where(inside, 0.5 * np.pi / fade_s * np.sin(np.pi * np.clip(x, 0.0, 1.0)), 0.0)


def build_wind_field(config: WindConfig, *, seed: int, duration_s: float,
                     airspeed_mps: float, altitude_m: float, heading_rad: float = 0.0,
                     wingspan_m: Optional[float] = None) -> WindField:
    """Realise `config` for one flight.

    seed: root of numpy SeedSequence sub-streams (u, v, w, q, paper x, paper h each
    its own spawned child, fixed indices). duration_s: the grid covers
    [0, duration_s + 1 s]. airspeed_mps, altitude_m (above ground), heading_rad: the
    nominal flight condition used for the spectra (frozen turbulence), the scale
    lengths and intensities, and the flight-path -> NED rotation. wingspan_m: b for
    the pitch-rate gust (from the airframe; turbulence.wingspan_m overrides).
    """
    if not isinstance(config, WindConfig):
        raise TypeError("config must be a WindConfig")
    for name, v in (("duration_s", duration_s), ("airspeed_mps", airspeed_mps),
                    ("altitude_m", altitude_m), ("heading_rad", heading_rad)):
        _finite(name, float(v))
    if duration_s <= 0.0:
        raise ValueError(f"duration_s: must be > 0, got {duration_s}")
    if airspeed_mps <= 0.0:
        raise ValueError(f"airspeed_mps: must be > 0, got {airspeed_mps}")
    if seed < 0:
        raise ValueError(f"seed: must be >= 0, got {seed}")
    if config.model == "none":
        return CalmWind(duration_s)

    wf = SyntheticWind()
    wf.duration_s = float(duration_s)
    wf._steady_cfg = config.steady
    wf._shear = config.shear
    scale = 1.0 if config.shear is None else config.shear.factor(altitude_m, config.steady.speed_mps)
    wf._steady = config.steady.ned_mps(scale)
    ch, sh = math.cos(heading_rad), math.sin(heading_rad)
    info: dict = {"model": config.model, "seed": seed, "airspeed_mps": airspeed_mps,
                  "altitude_m": altitude_m, "heading_rad": heading_rad,
                  "steady_ned_mps": list(wf._steady)}

    # gusts (analytic)
    gusts = []
    for g in config.gusts:
        T = g.duration_s if g.duration_s is not None else g.length_m / airspeed_mps
        axis = {"u": (ch, sh, 0.0), "v": (-sh, ch, 0.0), "w": (0.0, 0.0, 1.0),
                "north": (1.0, 0.0, 0.0), "east": (0.0, 1.0, 0.0), "down": (0.0, 0.0, 1.0)}[g.axis]
        half = 0.5 * g.amplitude_mps
        om = (math.pi if g.shape == "ramp" else 2.0 * math.pi) / T
        gusts.append(_Gust(g.start_s, g.start_s + T, om, g.shape == "ramp",
                           (half * axis[0], half * axis[1], half * axis[2])))
    wf._gusts = tuple(sorted(gusts, key=lambda x: x.start_s))

    streams = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(_N_STREAMS)]
    turb = config.turbulence
    paper = config.paper56 if config.model == "paper56" else None
    rates = []
    if turb is not None and turb.source == "dryden":
        rates.append(turb.rate_hz)
    if paper is not None:
        for s in (paper.horizontal, paper.vertical):
            if s.turbulence is not None:
                rates.append(s.turbulence.rate_hz)
    if len(set(rates)) > 1:
        raise ValueError("turbulence: all Dryden components must share one rate_hz")
    if rates:
        rate = float(rates[0])
        n_grid = int(math.ceil((duration_s + GRID_MARGIN_S) * rate)) + 1
        wf._rate, wf._n_grid = rate, n_grid
        wf._t_max = (n_grid - 1) / rate
        h = 1.0 / rate
    else:
        rate = n_grid = h = None
        wf._t_max = duration_s + GRID_MARGIN_S
    sources: list = []        # the grid's cascades: (ExactCascade, ((generator, columns), ...))
    turb_part = None
    paper_parts: list = []

    if turb is not None:
        w20, sev = turb.resolved
        if turb.source == "dryden":
            par = dryden.dryden_parameters(altitude_m, w20, sev, turb.form)
            info["dryden"] = {k: getattr(par, k) for k in par.__slots__}
            Lu, Lv, Lw = par.spectral_lengths_m
            A, B, Cu = dryden.u_system(par.sigma_u_mps, Lu, airspeed_mps)
            sources.append((dryden.ExactCascade(A, B, h), ((streams[_STREAMS["u"]], 1),)))
            A, B, Cv = dryden.vw_system(par.sigma_v_mps, Lv, airspeed_mps)
            sources.append((dryden.ExactCascade(A, B, h), ((streams[_STREAMS["v"]], 2),)))
            A, B, Cw = dryden.vw_system(par.sigma_w_mps, Lw, airspeed_mps)
            noise_w: tuple = ((streams[_STREAMS["w"]], 2),)
            if turb.pitch_rate_gust:
                b = turb.wingspan_m if turb.wingspan_m is not None else wingspan_m
                if b is None:
                    raise ValueError("turbulence: pitch_rate_gust needs the wingspan: set "
                                     "turbulence.wingspan_m or pass wingspan_m= (airframe)")
                tq = dryden.q_time_constant_s(b, airspeed_mps)
                A, B = dryden.append_lag_of_derivative(A, B, Cw, -1.0 / airspeed_mps, tq)
                noise_w += ((streams[_STREAMS["q"]], 1),)
                info["dryden"]["wingspan_m"] = b
                info["dryden"]["sigma_q_rad_s"] = dryden.sigma_q_rad_s(
                    par.sigma_w_mps, Lw, airspeed_mps, b)
            sources.append((dryden.ExactCascade(A, B, h), noise_w))
            fade = (turb.start_s, turb.fade_in_s) \
                if turb.start_s > 0.0 or turb.fade_in_s > 0.0 else None
            if fade is not None:
                info["dryden"]["start_s"], info["dryden"]["fade_in_s"] = fade
            turb_part = _TurbulencePart(len(sources) - 3, Cu, Cv, Cw, turb.pitch_rate_gust,
                                        fade, ch, sh)
        else:
            wf.native_turbulence = {"type": "milspec" if turb.source == "jsbsim_milspec" else "tustin",
                                    "severity": sev, "w20_mps": w20}
            info["native_turbulence"] = dict(wf.native_turbulence)

    if paper is not None:
        v_paper = paper.airspeed_mps if paper.airspeed_mps is not None else airspeed_mps
        wf._paper = True
        wf._inv_v = 1.0 / v_paper
        wf._px_sines = tuple((s.amplitude_mps, 2.0 * math.pi * s.frequency_hz,
                              math.radians(s.phase_deg)) for s in paper.horizontal.sines)
        wf._ph_sines = tuple((s.amplitude_mps, 2.0 * math.pi * s.frequency_hz,
                              math.radians(s.phase_deg)) for s in paper.vertical.sines)
        wf._px_offset = paper.horizontal.offset_mps
        wf._ph_offset = paper.vertical.offset_mps
        info["paper56_airspeed_mps"] = v_paper
        for name, sig, stream, is_h in (("x", paper.horizontal, "paper_x", False),
                                        ("h", paper.vertical, "paper_h", True)):
            if sig.turbulence is None:
                continue
            w20, sev = sig.turbulence.resolved
            par = dryden.dryden_parameters(altitude_m, w20, sev, sig.turbulence.form)
            Lu, Lv, Lw = par.spectral_lengths_m
            if is_h:   # w filter (down positive) -> smoothed w_h (up positive)
                A, B, C = dryden.vw_system(par.sigma_w_mps, Lw, airspeed_mps)
                A2, B2 = dryden.append_lag(A, B, C, -1.0, sig.smoothing_s)
            else:
                A, B, C = dryden.u_system(par.sigma_u_mps, Lu, airspeed_mps)
                A2, B2 = dryden.append_lag(A, B, C, 1.0, sig.smoothing_s)
            sources.append((dryden.ExactCascade(A2, B2, h),
                            ((streams[_STREAMS[stream]], A2.shape[0]),)))
            tb = sig.turbulence
            # the component fades in like the physical turbulence does: w = e(t) s(t),
            # w' = e'(t) s(t) + e(t) s'(t), both exact on the grid
            fade = (tb.start_s, tb.fade_in_s) if tb.start_s > 0.0 or tb.fade_in_s > 0.0 else None
            paper_parts.append(_PaperPart(name, len(sources) - 1, C, is_h, sig.smoothing_s,
                                          fade, v_paper))
            info[f"paper56_{name}_dryden"] = {k: getattr(par, k) for k in par.__slots__}
    if sources:
        wf._grid = _Grid(n_grid, rate, sources, turb_part, tuple(paper_parts))
        wf._seg = wf._grid.seg
    wf._has_grid = wf._grid is not None
    wf.info = info
    return wf


_SEGMENT = 4096      # grid points realised at a time (_Grid)
_ZERO3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class _TurbulencePart:
    """How the grid's turbulence channels are made from the u, v, w cascades (sources
    first .. first + 2): u = z_u C_u, v = z_v C_v, w = z_w C_w (q_g: the w cascade's
    third state), faded in by fade = (start_s, fade_in_s) or None, rotated to NED with
    the heading's (cos, sin)."""

    first: int
    Cu: np.ndarray
    Cv: np.ndarray
    Cw: np.ndarray
    pitch: bool
    fade: Optional[tuple[float, float]]
    ch: float
    sh: float


@dataclass(frozen=True)
class _PaperPart:
    """How one (56) Dryden term is made from its cascade (source): the smoothed velocity
    (last state) and its exact rate (raw - smooth) / smoothing_s, raw = +-z C; is_h: the
    vertical one (w filter, up positive)."""

    name: str
    source: int
    C: np.ndarray
    is_h: bool
    smoothing_s: float
    fade: Optional[tuple[float, float]]
    v_paper: float


class _Grid:
    """The grid channels of a SyntheticWind, realised SEGMENT grid points at a time: each
    cascade (ftcbed.fdm.dryden.CascadeStream) and each noise generator carries its state
    from one segment to the next, and the state at every segment start is kept, so a
    segment asked for again is realised again with the same bits; the noise is drawn in
    the order of one draw of the whole grid, so the channels are, to the last bit, those
    of the whole grid realised at once. At most CACHE segments are held.

    Channels: 'tn', 'te', 'td' (turbulence NED, m/s), 'q' (q_g, rad/s), 'p0'..'p2' (the
    (56) Dryden terms' sum in paper_delta) and the named ones of `grid_values`."""

    SEGMENT = _SEGMENT
    CACHE = 3

    def __init__(self, n_grid: int, rate: float, sources: list,
                 turbulence: Optional[_TurbulencePart], papers: tuple):
        self.n_grid, self.rate = n_grid, rate
        self.seg = self.SEGMENT                 # fixed for this grid
        self._noise = [noise for _, noise in sources]
        self._streams = [dryden.CascadeStream(c) for c, _ in sources]
        self._turbulence, self._papers = turbulence, papers
        self._saved = [self._state()]           # the state at each segment start reached
        self._cache: dict[int, dict[str, np.ndarray]] = {}

    def _state(self) -> list:
        return [(st.state, [g.bit_generator.state for g, _ in noise])
                for st, noise in zip(self._streams, self._noise)]

    def _restore(self, state: list) -> None:
        for st, noise, (s, gs) in zip(self._streams, self._noise, state):
            st.restore(s)
            for (g, _), gstate in zip(noise, gs):
                g.bit_generator.state = gstate

    def segment(self, s: int) -> dict[str, np.ndarray]:
        """Channels of grid points s*SEGMENT .. min((s+1)*SEGMENT, n_grid) - 1."""
        got = self._cache.get(s)
        if got is not None:
            return got
        k = min(s, len(self._saved) - 1)
        self._restore(self._saved[k])
        while True:
            lo = k * self.seg
            hi = min(lo + self.seg, self.n_grid)
            zs = [st.next_block(np.concatenate([g.standard_normal((hi - lo, c))
                                                for g, c in noise], axis=1))
                  for st, noise in zip(self._streams, self._noise)]
            if k + 1 == len(self._saved) and hi < self.n_grid:
                self._saved.append(self._state())
            if k == s:
                break
            k += 1
        got = self._channels(zs, np.arange(lo, hi))
        if len(self._cache) >= self.CACHE:
            del self._cache[next(iter(self._cache))]
        self._cache[s] = got
        return got

    def window(self, b: int) -> dict[str, np.ndarray]:
        """Channels of grid points b*SEGMENT .. b*SEGMENT + SEGMENT (one point of the next
        segment, for the interpolation), or to the grid's end."""
        a = self.segment(b)
        if (b + 1) * self.seg >= self.n_grid:
            return a
        nxt = self.segment(b + 1)
        return {k: np.concatenate([v, nxt[k][:1]]) for k, v in a.items()}

    def values(self, name: str) -> np.ndarray:
        """One channel over the whole grid (SyntheticWind.grid_values)."""
        name = {"q_g_rad_s": "q"}.get(name, name)
        n_seg = -(-self.n_grid // self.seg)
        return np.concatenate([self.segment(s)[name] for s in range(n_seg)])

    def interpolate(self, i: np.ndarray, f: np.ndarray) -> dict[str, np.ndarray]:
        """Every channel at grid positions i + f (i <= n_grid - 2, 0 <= f <= 1):
        y[i] + f (y[i+1] - y[i])."""
        out: dict[str, np.ndarray] = {}
        seg = i // self.seg
        for b in np.unique(seg).tolist():
            sel = seg == b
            w = self.window(b)
            k = i[sel] - b * self.seg
            fk = f[sel]
            for name, y in w.items():
                a = y[k]
                out.setdefault(name, np.empty(i.size))[sel] = a + fk * (y[k + 1] - a)
        return out

    def _channels(self, zs: list, k: np.ndarray) -> dict[str, np.ndarray]:
        """The channels at grid points k from the cascades' states zs there."""
        out: dict[str, np.ndarray] = {}
        T, rate = self._turbulence, self.rate
        if T is not None:
            zw = zs[T.first + 2]
            u = dryden.rows_dot(zs[T.first], T.Cu)
            v = dryden.rows_dot(zs[T.first + 1], T.Cv)
            w = dryden.rows_dot(zw[:, :2], T.Cw) if T.pitch else dryden.rows_dot(zw, T.Cw)
            q = zw[:, 2] if T.pitch else None
            if T.fade is not None:
                env = _fade(k, rate, *T.fade)
                u, v, w = u * env, v * env, w * env
                if q is not None:
                    q = q * env
            out.update(tn=T.ch * u - T.sh * v, te=T.sh * u + T.ch * v, td=w,
                       turbulence_uvw_u_mps=u, turbulence_uvw_v_mps=v,
                       turbulence_uvw_w_mps=w)
            if q is not None:
                out["q"] = q
        if self._papers:
            pd = [np.zeros(k.size) for _ in range(3)]
            for P in self._papers:
                z = zs[P.source]
                n = z.shape[1]
                raw = dryden.rows_dot(z[:, :n - 1], P.C) * (-1.0 if P.is_h else 1.0)
                smooth = z[:, n - 1]
                rate_ = (raw - smooth) / P.smoothing_s  # exact derivative of the smoother state
                if P.fade is not None:
                    env = _fade(k, rate, *P.fade)
                    env_rate = _fade_rate(k, rate, *P.fade)
                    smooth, rate_ = env * smooth, env_rate * smooth + env * rate_
                out[f"paper_{P.name}_dryden_mps"] = smooth
                out[f"paper_{P.name}_dryden_rate_mps2"] = rate_
                if P.is_h:
                    pd[0] += rate_
                    pd[1] += rate_ / P.v_paper
                else:
                    pd[1] -= rate_ / P.v_paper
                    pd[2] += rate_
            out.update(p0=pd[0], p1=pd[1], p2=pd[2])
        return out


class ReplayWind(WindField):
    """A wind field replaying a recorded series (e.g. the total wind JSBSim applied,
    Observation.wind_ned_mps, and its atmosphere/{p,q,r}-turb-rad_sec) into the ideal
    model. Between records: 'linear' interpolation or 'previous' (zero-order hold).
    Before the first record the first value is held; past the last one the last value
    is held for one record interval, beyond that sample() raises."""

    def __init__(self, t_s, wind_ned_mps, gust_pqr_rad_s=None, paper_delta=None,
                 interpolation: Literal["linear", "previous"] = "linear"):
        t = np.asarray(t_s, dtype=float).reshape(-1)
        if t.size < 2 or not np.all(np.diff(t) > 0.0) or not np.all(np.isfinite(t)):
            raise ValueError("t_s: need at least 2 finite, strictly increasing times")
        def arr(a, name):
            if a is None:
                return np.zeros((t.size, 3))
            a = np.asarray(a, dtype=float)
            if a.shape != (t.size, 3) or not np.all(np.isfinite(a)):
                raise ValueError(f"{name}: must be finite, shape ({t.size}, 3), got {a.shape}")
            return a
        self._w = arr(wind_ned_mps, "wind_ned_mps")
        self._g = arr(gust_pqr_rad_s, "gust_pqr_rad_s")
        self._p = arr(paper_delta, "paper_delta")
        if interpolation not in ("linear", "previous"):
            raise ValueError("interpolation: 'linear' or 'previous'")
        self._linear = interpolation == "linear"
        self._t = t.tolist()
        self._rows = [(tuple(map(float, self._w[k])), tuple(map(float, self._g[k])),
                       tuple(map(float, self._p[k]))) for k in range(t.size)]
        self._t0, self._t1 = self._t[0], self._t[-1]
        self._t_max = self._t1 + (self._t[-1] - self._t[-2])
        self.duration_s = self._t1
        self.native_turbulence = None
        self.info = {"model": "replay", "interpolation": interpolation, "n": t.size}

    def sample(self, t_s: float, altitude_m: Optional[float] = None) -> WindSample:
        if t_s <= self._t0:
            return WindSample(*self._rows[0])
        if t_s >= self._t1:
            if t_s > self._t_max:
                raise ValueError(f"t_s: {t_s} beyond the recorded wind (ends {self._t1} s)")
            return WindSample(*self._rows[-1])
        k = bisect.bisect_right(self._t, t_s) - 1
        r0 = self._rows[k]
        if not self._linear:
            return WindSample(*r0)
        r1 = self._rows[k + 1]
        f = (t_s - self._t[k]) / (self._t[k + 1] - self._t[k])
        return WindSample(*(tuple(a + f * (b - a) for a, b in zip(v0, v1))
                            for v0, v1 in zip(r0, r1)))

    def series(self, t_s) -> dict[str, np.ndarray]:
        return series_of_samples(self, t_s)


def paper56_as_physical(field: "WindField", *, duration_s: float, heading_rad: float = 0.0,
                        rate_hz: float = 1000.0) -> "Paper56Physical":
    """The wind the paper's (56) stands for, as a physical wind for a plant that flies
    real aerodynamics (JSBSim), which ignores `paper_delta`.

    omega_x (paper_wind_x_mps) is taken as the along-track air-mass velocity (a
    tailwind positive) and omega_h (paper_wind_h_mps) as the vertical one (updraft
    positive); they are added to the field's own physical wind and rotated to NED with
    the heading. Sampled on a grid of rate_hz (linear interpolation between points:
    the (56) signals are smooth sines or smoothed Dryden, so 1 kHz is exact to well
    below 1e-6 m/s). paper_delta is zero in the result. The grid is evaluated a block at a
    time as the flight reaches it (Paper56Physical): memory does not grow with the flight.
    """
    return Paper56Physical(field, duration_s=duration_s, heading_rad=heading_rad,
                           rate_hz=rate_hz)


class Paper56Physical(WindField):
    """paper56_as_physical's field: the same samples as a ReplayWind (linear) of the grid
    t_k = min(k / rate_hz, the field's _t_max), k = 0..n-1 (n = ceil(duration_s rate_hz) + 2),
    of the physical wind, built BLOCK grid intervals at a time from field.series (which is
    elementwise in t, so a block holds the numbers the whole grid would): one block is held
    at a time, so memory and set-up time do not grow with the flight."""

    BLOCK = 4096

    def __init__(self, field: "WindField", *, duration_s: float, heading_rad: float,
                 rate_hz: float):
        self._field, self._rate = field, float(rate_hz)
        self._cos, self._sin = math.cos(heading_rad), math.sin(heading_rad)
        self._n = int(math.ceil(duration_s * rate_hz)) + 2
        self._cap = getattr(field, "_t_max", duration_s)
        probe = field.series(np.zeros(1))
        if "paper_wind_x_mps" not in probe:
            raise ValueError("model: paper56_as_physical needs a paper56 wind field")
        t_last = min((self._n - 1) / self._rate, self._cap)
        t_prev = min((self._n - 2) / self._rate, self._cap)
        if not t_last > t_prev:
            raise ValueError("t_s: need at least 2 finite, strictly increasing times")
        self._t0, self._t1 = 0.0, t_last
        self._t_max = t_last + (t_last - t_prev)
        self.duration_s = t_last
        self.native_turbulence = None
        self.info = {"model": "replay", "interpolation": "linear", "n": self._n}
        self._block = -1
        self._bt: list = []
        self._cols: tuple = ()          # the block's wind (n, e, d) and gust (p, q, r) lists

    def _load(self, b: int) -> None:
        """Grid points b*BLOCK .. b*BLOCK + BLOCK (one shared with the next block)."""
        lo = b * self.BLOCK
        hi = min(lo + self.BLOCK, self._n - 1) + 1
        t = np.minimum(np.arange(lo, hi) / self._rate, self._cap)
        s = self._field.series(t)
        wx, wh = s["paper_wind_x_mps"], s["paper_wind_h_mps"]
        w = np.array(s["wind_ned_mps"], dtype=float).reshape(-1, 3)
        w[:, 0] += wx * self._cos
        w[:, 1] += wx * self._sin
        w[:, 2] -= wh
        g = np.asarray(s["gust_pqr_rad_s"], dtype=float).reshape(-1, 3)
        if not (np.all(np.isfinite(w)) and np.all(np.isfinite(g))):
            raise ValueError("wind_ned_mps: must be finite")
        self._bt = t.tolist()
        self._cols = tuple(w[:, c].tolist() for c in range(3)) + \
            tuple(g[:, c].tolist() for c in range(3))
        self._block = b

    def _row(self, k: int):
        b = min(k // self.BLOCK, (self._n - 2) // self.BLOCK)
        if b != self._block:
            self._load(b)
        j = k - b * self.BLOCK
        c = self._cols
        return ((c[0][j], c[1][j], c[2][j]), (c[3][j], c[4][j], c[5][j]), _ZERO3)

    def sample(self, t_s: float, altitude_m: Optional[float] = None) -> WindSample:
        if t_s <= self._t0:
            return WindSample(*self._row(0))
        if t_s >= self._t1:
            if t_s > self._t_max:
                raise ValueError(f"t_s: {t_s} beyond the recorded wind (ends {self._t1} s)")
            return WindSample(*self._row(self._n - 1))
        bt = self._bt
        if not (self._block >= 0 and bt[0] <= t_s < bt[-1]):
            b = min(int(t_s * self._rate) // self.BLOCK, (self._n - 2) // self.BLOCK)
            if self._block >= 0 and t_s >= bt[-1] and b <= self._block:
                b = self._block + 1            # the next block (a time at a block's end)
            self._load(b)
            while t_s < self._bt[0]:
                self._load(self._block - 1)
            while t_s >= self._bt[-1]:
                self._load(self._block + 1)
            bt = self._bt
        j = bisect.bisect_right(bt, t_s) - 1
        k = j + 1
        f = (t_s - bt[j]) / (bt[k] - bt[j])
        # ReplayWind's interpolation, a + f (b - a) per component, written out; paper_delta
        # is zero (0 + f * 0 = 0)
        wn, we, wd, gp, gq, gr = self._cols
        a = wn[j]
        n = a + f * (wn[k] - a)
        a = we[j]
        e = a + f * (we[k] - a)
        a = wd[j]
        d = a + f * (wd[k] - a)
        a = gp[j]
        p = a + f * (gp[k] - a)
        a = gq[j]
        q = a + f * (gq[k] - a)
        a = gr[j]
        r = a + f * (gr[k] - a)
        return WindSample((n, e, d), (p, q, r), _ZERO3)

    def series(self, t_s) -> dict[str, np.ndarray]:
        return series_of_samples(self, t_s)
