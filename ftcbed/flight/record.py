"""The run record: its columns, declared once, and the `Record` that holds them.

`COLUMNS` is the one declaration of what a flight records: name (unit in the name), width
(1: shape (N,); k: shape (N, k)), unit, meaning and source (time, truth, command,
reference, controller, fault, wind). The flight loop (ftcbed.flight.simulate) fills exactly these
columns, `Record.save`/`Record.load` write and read them (record.npz: float64 arrays plus
a JSON `meta` string), and the docs table in docs/record.md is generated from them
(`python -m ftcbed.flight.record` prints it; a test keeps the two equal), and so is its meta
table from RunMeta's declared fields (`python -m ftcbed.flight.record --meta`).

`Record` is a read-only mapping column name -> ndarray (one row per control tick, t = 0
included) with `meta` (a `RunMeta`), so every consumer (metrics, plots, telemetry,
comparisons) reads `record["gamma_rad"]`, `record.meta.plant` or `record.meta["plant"]`.

Memory of long runs: a Record holds its columns in RAM (arrays) or on disk (`ColumnFiles`:
float64 data in files, a column read when it is asked for and not kept). A flight with an
output folder records into a `ColumnSpool` (one anonymous file per column, a block of rows
appended at a time), and record.npz is written from the columns in chunks of CHUNK_ROWS
rows (`save_record`; uncompressed .npy members, as np.savez writes them), so neither
writing nor reading a record ever holds all of it. `Record.open` reads an npz lazily (each
uncompressed member is a byte range of the file); `read_rows(columns, name, lo, hi)` gives
rows lo..hi-1 of one column of either kind.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import sys
import tempfile
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum
from operator import attrgetter
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np

from ftcbed.fdm.sensors import SIGNALS


class ExitStatus(str, Enum):
    """How a flight ended."""

    COMPLETED = "completed"
    DIVERGED = "diverged"          # non-finite state or command, runaway attitude/rates
    GROUND_IMPACT = "ground_impact"
    STALL = "stall"
    OVERSPEED = "overspeed"
    OVERLOAD = "overload"          # normal load factor beyond the envelope's limits
    INTERRUPTED = "interrupted"    # stopped by SIGINT / SIGTERM: the record is partial
    CONTROLLER_ERROR = "controller_error"  # the law raised or returned no Command (meta.error)
    PLANT_ERROR = "plant_error"    # a plug-in plant raised or broke its protocol (meta.error)

    @property
    def ok(self) -> bool:
        return self is ExitStatus.COMPLETED


class RecordError(ValueError):
    """A file is not a readable ftcbed record."""


@dataclass(frozen=True)
class Column:
    """One recorded signal. get(tick) -> float or sequence of `width` floats, from the
    tick's time `t`, truth `obs`, what the controller measured `seen` (the truth without
    sensors), command `cmd`, controller diagnostics `diag`, raw reference `ref`, wind
    sample `wind` and fault state `fault` (None: filled after the flight). Declared as an attribute path of the tick ("obs.gamma_rad": `path`, and get
    is operator.attrgetter of it) or as a function of the tick (path None). whole: the
    function also takes a tick whose values hold every row (arrays over the rows, as
    ftcbed.flight.rows.RowBuffer.put_columns gives it) and returns every row's value at
    once (a path always does); False: it is called row by row there."""

    name: str
    width: int
    unit: str
    meaning: str
    source: str
    get: Callable[[Any], Any] | str | None = None
    components: tuple[str, ...] = ()
    path: str | None = field(default=None, init=False, compare=False)
    whole: bool = False

    def __post_init__(self):
        if isinstance(self.get, str):
            object.__setattr__(self, "path", self.get)
            object.__setattr__(self, "get", attrgetter(self.get))

    @property
    def shape(self) -> str:
        return "(N,)" if self.width == 1 else f"(N, {self.width})"


def _wind_ned(k):
    # the wind the plant applied (JSBSim reports its total, native turbulence included);
    # the sampled field's wind where the plant reports none
    w = k.obs.wind_ned_mps
    return w if any(w) else k.wind.wind_ned_mps


def _or_nan(v) -> float:
    return math.nan if v is None else v


def _aileron_cmd(k):
    return _or_nan(k.cmd.aileron_cmd_rad)


def _rudder_cmd(k):
    return _or_nan(k.cmd.rudder_cmd_rad)


def _aileron(k):
    return k.obs.extra.get("aileron_rad", math.nan)


def _rudder(k):
    return k.obs.extra.get("rudder_rad", math.nan)


_D = ("d1 (rad/s)", "d2 (rad/s)", "d3 (rad/s^2)")
COLUMNS: tuple[Column, ...] = (
    Column("t_s", 1, "s", "time of the control tick (k / control_rate_hz)", "time", "t"),
    Column("gamma_rad", 1, "rad", "flight-path angle (inertial)", "truth", "obs.gamma_rad"),
    Column("alpha_rad", 1, "rad", "angle of attack (air-relative)", "truth", "obs.alpha_rad"),
    Column("q_rad_s", 1, "rad/s", "pitch rate", "truth", "obs.q_rad_s"),
    Column("theta_rad", 1, "rad", "pitch attitude", "truth", "obs.theta_rad"),
    Column("phi_rad", 1, "rad", "bank angle", "truth", "obs.phi_rad"),
    Column("psi_rad", 1, "rad", "heading", "truth", "obs.psi_rad"),
    Column("p_rad_s", 1, "rad/s", "roll rate", "truth", "obs.p_rad_s"),
    Column("r_rad_s", 1, "rad/s", "yaw rate", "truth", "obs.r_rad_s"),
    Column("beta_rad", 1, "rad", "sideslip", "truth", "obs.beta_rad"),
    Column("gamma_cmd_rad", 1, "rad", "raw flight-path command y_d (before the prefilter)",
           "reference", "ref.gamma_cmd_rad"),
    Column("gamma_ref_rad", 1, "rad", "prefiltered reference x1c (NaN: the law has none)",
           "controller", "diag.gamma_ref_rad"),
    Column("airspeed_mps", 1, "m/s", "true airspeed", "truth", "obs.airspeed_mps"),
    Column("airspeed_cmd_mps", 1, "m/s", "airspeed the throttle loop holds", "reference",
           "ref.airspeed_cmd_mps"),
    Column("groundspeed_mps", 1, "m/s", "horizontal ground speed", "truth",
           "obs.groundspeed_mps"),
    Column("climb_rate_mps", 1, "m/s", "vertical speed, up positive", "truth",
           "obs.climb_rate_mps"),
    Column("altitude_m", 1, "m", "altitude above sea level", "truth", "obs.altitude_m"),
    Column("north_m", 1, "m", "north of the start point", "truth", "obs.north_m"),
    Column("east_m", 1, "m", "east of the start point", "truth", "obs.east_m"),
    Column("latitude_deg", 1, "deg", "geodetic latitude", "truth", "obs.latitude_deg"),
    Column("longitude_deg", 1, "deg", "longitude", "truth", "obs.longitude_deg"),
    Column("elevator_cmd_rad", 1, "rad", "elevator command delta_e0 (before faults)", "command",
           "cmd.elevator_cmd_rad"),
    Column("elevator_rad", 1, "rad", "elevator surface the air sees (after faults, actuator)",
           "truth", "obs.elevator_rad"),
    Column("throttle_cmd", 1, "1", "throttle command in [0, 1] (before faults)", "command",
           "cmd.throttle_cmd"),
    Column("throttle", 1, "1", "applied throttle in [0, 1]", "truth", "obs.throttle"),
    Column("thrust_n", 1, "N", "thrust", "truth", "obs.thrust_n"),
    Column("aileron_cmd_rad", 1, "rad", "aileron command of a law that flies the lateral axis "
           "(+ rolls right; NaN: the plant's own lateral hold flies it)", "command", _aileron_cmd, whole=True),
    Column("rudder_cmd_rad", 1, "rad", "rudder command of a law that flies the lateral axis "
           "(+ yaws left; NaN: the plant's own hold)", "command", _rudder_cmd, whole=True),
    Column("aileron_rad", 1, "rad", "aileron surface the air sees (JSBSim's fcs/aileron-pos-rad, "
           "a wrapped aircraft's left aileron; NaN: a plant without one)", "truth", _aileron, whole=True),
    Column("rudder_rad", 1, "rad", "rudder surface the air sees (fcs/rudder-pos-rad; NaN: none)",
           "truth", _rudder, whole=True),
    Column("heading_cmd_rad", 1, "rad", "heading a lateral law holds (the initial heading unless "
           "reference.heading_deg)", "reference", "ref.heading_cmd_rad"),
    Column("bank_cmd_rad", 1, "rad", "bank command of reference.bank_deg (NaN: none: the "
           "heading is held)", "reference", "ref.bank_cmd_rad"),
    Column("sideslip_cmd_rad", 1, "rad", "sideslip a lateral law holds (reference.sideslip_deg; "
           "0: coordinated)", "reference", "ref.sideslip_cmd_rad"),
    Column("x2d_rad", 1, "rad", "virtual control x2d before filter (37) (NaN: none)",
           "controller", "diag.x2d_rad"),
    Column("x3d_rad_s", 1, "rad/s", "virtual control x3d before filter (44) (NaN: none)",
           "controller", "diag.x3d_rad_s"),
    Column("fault_elevator_effectiveness", 1, "1", "elevator effectiveness p1 in force",
           "fault", "fault.elevator_effectiveness"),
    Column("fault_elevator_bias_rad", 1, "rad", "elevator bias b_f1 in force", "fault",
           "fault.elevator_bias_rad"),
    Column("fault_throttle_effectiveness", 1, "1", "throttle effectiveness in force", "fault",
           "fault.throttle_effectiveness"),
    Column("accel_body_mps2", 3, "m/s^2", "specific force in body axes (x fwd, y right, z down)",
           "truth", "obs.accel_body_mps2", ("x", "y", "z")),
    Column("d_true", 3, "rad/s, rad/s, rad/s^2",
           "true lumped disturbances of the paper's model (6), d_i = x_i' - f_i - g_i x_{i+1}",
           "truth", "obs.d_true", _D),
    Column("d_hat", 3, "rad/s, rad/s, rad/s^2", "observer estimates of d (NaN: no observer)",
           "controller", "diag.d_hat", _D),
    Column("p_hat", 3, "rad/s, rad/s, rad/s^2", "adaptive disturbance bounds (NaN: none)",
           "controller", "diag.p_hat", ("p1", "p2", "p3")),
    Column("z", 3, "rad, rad, rad/s", "backstepping errors z1..z3 (NaN: none)", "controller",
           "diag.z", ("z1", "z2", "z3")),
    Column("y", 2, "rad, rad/s", "filter errors y2, y3 (NaN: none)", "controller",
           "diag.y", ("y2", "y3")),
    Column("wind_ned_mps", 3, "m/s", "air-mass velocity the plant applied, NED (from the north: "
           "north < 0)", "wind", _wind_ned, ("north", "east", "down")),
    Column("gust_pqr_rad_s", 3, "rad/s", "rotational gust (p_g, q_g, r_g)", "wind",
           "wind.gust_pqr_rad_s", ("p", "q", "r")),
    Column("paper_delta", 3, "rad/s, rad/s, rad/s^2", "the paper's (56) additive terms "
           "(dgamma, dalpha, dq) of the sampled wind", "wind", "wind.paper_delta",
           ("dgamma", "dalpha", "dq")),
    Column("paper_wind_mps", 2, "m/s", "the (56) wind signals (w_x along track, w_h up); "
           "zero unless the wind model is paper56", "wind", None, ("x", "h")),
)


def measured_column(signal: str) -> str:
    """The record column of a measured signal (fdm/sensors.py): `meas_` + the truth's."""
    return f"meas_{signal}"


def _measured_columns() -> tuple[Column, ...]:
    truth = {c.name: c for c in COLUMNS}
    return tuple(Column(measured_column(s), 1, truth[s].unit, f"{truth[s].meaning}, as the "
                        "controller measured it (only in records of scenarios with a "
                        "`sensors:` section, one column per sensed signal)", "measured")
                 for s in SIGNALS)


# what the controller measured, next to the truth of the same name (docs/sensors.md)
MEASURED_COLUMNS: tuple[Column, ...] = _measured_columns()

#: the per-engine columns, one of each for every engine i = 0..n-1 of a plant with several
#: engines (plant.n_engines > 1; absent from a single-engine or ideal record, whose
#: throttle_cmd / throttle / thrust_n are the one engine's): `<i>` stands for i
ENGINE_COLUMN_TEMPLATES: tuple[Column, ...] = (
    Column("engine<i>_throttle_cmd", 1, "1", "engine i's throttle command in [0, 1] before "
           "its fault: the law's own (Command.engine_throttle_cmds[i]) or the shared "
           "throttle_cmd (only in records of plants with several engines)", "command"),
    Column("engine<i>_throttle", 1, "1", "engine i's applied throttle in [0, 1], after the "
           "shared and its own faults (JSBSim's ftcbed/engine<i>/applied-norm; only with "
           "several engines)", "truth"),
    Column("engine<i>_thrust_n", 1, "N", "engine i's thrust (JSBSim's propulsion/engine[i]/"
           "thrust-lbs; only with several engines)", "truth"),
)


def _engine_cmd(i: int):
    def get(k):
        e = k.cmd.engine_throttle_cmds
        return k.cmd.throttle_cmd if e is None else e[i]
    return get


def _engine_extra(key: str):
    return lambda k: k.obs.extra.get(key, math.nan)


def engine_columns(n_engines: int) -> tuple[Column, ...]:
    """The per-engine columns of a plant with `n_engines` (ENGINE_COLUMN_TEMPLATES for each
    engine, engine 0 first; () for one engine)."""
    if n_engines <= 1:
        return ()
    out = []
    for i in range(n_engines):
        for c in ENGINE_COLUMN_TEMPLATES:
            name = c.name.replace("<i>", str(i))
            get = _engine_cmd(i) if c.source == "command" else _engine_extra(name)
            out.append(dataclasses.replace(c, name=name,
                                           meaning=c.meaning.replace("engine i", f"engine {i}"),
                                           get=get))
    return tuple(out)


def engine_count(names) -> int:
    """How many engines a record's columns describe (0: no per-engine columns)."""
    n = 0
    while f"engine{n}_thrust_n" in names:
        n += 1
    return n


COLUMN_BY_NAME: dict[str, Column] = {c.name: c for c in COLUMNS + MEASURED_COLUMNS}


def record_columns(sensed_signals: tuple[str, ...] = (), n_engines: int = 1) -> tuple[Column, ...]:
    """The columns of a flight's record, in their order: COLUMNS (the truth), the measured
    column of each sensed signal (what the controller measured: the tick's `seen`
    Observation) and the per-engine columns of a plant with `n_engines`."""
    return (COLUMNS
            + tuple(dataclasses.replace(COLUMN_BY_NAME[measured_column(sig)], get=f"seen.{sig}")
                    for sig in sensed_signals)
            + engine_columns(n_engines))


def column_of(name: str) -> Column | None:
    """The declaration of a column by name (a per-engine one's from its template), None for
    an undeclared one."""
    c = COLUMN_BY_NAME.get(name)
    if c is not None:
        return c
    m = re.fullmatch(r"engine(\d+)_(.+)", name)
    if m:
        return next((t for t in engine_columns(int(m.group(1)) + 2) if t.name == name), None)
    return None


def unit_of(name: str) -> str:
    """The declared unit of a column ('' for an undeclared one)."""
    c = column_of(name)
    return c.unit if c else ""


def markdown_table() -> str:
    """The record table of docs/record.md, generated from COLUMNS."""
    lines = ["| column | shape | unit | source | meaning |", "|---|---|---|---|---|"]
    for c in COLUMNS + MEASURED_COLUMNS + ENGINE_COLUMN_TEMPLATES:
        comp = f" Components: {', '.join(c.components)}." if c.components else ""
        lines.append(f"| `{c.name}` | {c.shape} | {c.unit} | {c.source} | {c.meaning}.{comp} |")
    return "\n".join(lines)


# ------------------------------------------------------------------ meta

def _meta(default=dataclasses.MISSING, *, factory=dataclasses.MISSING, unit: str = "",
          meaning: str):
    """A RunMeta field with its declared unit ('' for none) and meaning (docs/record.md's
    meta table is generated from them, `meta_markdown_table`)."""
    return field(default=default, default_factory=factory,
                 metadata={"unit": unit, "meaning": meaning})


@dataclass
class RunMeta(Mapping):
    """What a record says about its flight (JSON in record.npz). Also readable as a
    mapping (`meta["plant"]`, `meta.get(...)`) with the keys of `to_dict()`. Every field
    declares its unit and meaning (`dataclasses.fields(RunMeta)[i].metadata`); `extra`
    holds the keys written next to them (`aircraft`, by ftcbed.flight.assemble.Flight.fly) and
    the keys of a saved record this version does not know.
    """

    plant: str = _meta("?", meaning="the plant that flew: `jsbsim`, `ideal` or a plug-in "
                       "`module:Class`")
    controller: str = _meta("?", meaning="the law that flew: a built-in name or `module:Class`")
    exit_status: str = _meta("completed", meaning="how the flight ended: completed, diverged, "
                             "ground_impact, stall, overspeed, overload, interrupted (SIGINT / "
                             "SIGTERM) or controller_error (`ftcbed.flight.record.ExitStatus`)")
    exit_time_s: float = _meta(0.0, unit="s", meaning="time of the last recorded tick; for a "
                               "controller that failed, the tick at which its method was "
                               "called, the time its error names (that tick's row is not "
                               "recorded)")
    duration_s: float = _meta(0.0, unit="s", meaning="the scenario's duration")
    sim_rate_hz: float = _meta(0.0, unit="Hz", meaning="plant integration rate")
    control_rate_hz: float = _meta(0.0, unit="Hz", meaning="controller rate (one record row "
                                   "per tick)")
    seed: int = _meta(0, meaning="the scenario's random seed (wind, sensor noise)")
    scenario_name: str = _meta("", meaning="the scenario's name")
    scenario_description: str = _meta("", meaning="the scenario's description")
    scenario_sha256: str = _meta("", meaning="sha256 of the resolved scenario")
    scenario: dict = _meta(factory=dict, meaning="the fully resolved scenario")
    controller_params: dict = _meta(factory=dict, meaning="the law's parameters (dict of its "
                                    "parameter dataclass)")
    controller_capabilities: list = _meta(factory=list, meaning="what the law declares "
                                          "(e.g. observer, fixed_time_bound)")
    controller_diagnostics: list | None = _meta(None, meaning="the Diagnostics fields the law "
                                                "declares it reports (its `diagnostics_fields`): "
                                                "the .tlog and the live stream send the named "
                                                "values of these only; null in records made "
                                                "before it was recorded (then all are sent)")
    fixed_time_bound_s: float | None = _meta(None, unit="s", meaning="the law's fixed-time "
                                             "convergence bound, only for laws that declare "
                                             "one (the proposed law's Theorem 12), else null")
    plant_capabilities: list = _meta(factory=list, meaning="what the plant can model (e.g. "
                                     "six_dof, actuator_dynamics)")
    fault_events: list = _meta(factory=list, meaning="every field of every fault event: "
                               "target, kind, start_s, end_s, ramp_s, magnitude, period_s, duty")
    sensed_signals: list = _meta(factory=list, meaning="the signals the controller measured "
                                 "(docs/sensors.md); empty without a `sensors:` section")
    sensor_fault_events: list = _meta(factory=list, meaning="every field of every sensor "
                                      "fault event; empty without a `sensors:` section")
    notes: list = _meta(factory=list, meaning="what the plant cannot model of the scenario")
    elevator_limits_rad: list = _meta(factory=lambda: [math.nan, math.nan], unit="rad",
                                      meaning="elevator travel [min, max] of the aircraft "
                                      "(NaN where the plant declares none)")
    lateral_limits_rad: dict = _meta(factory=dict, unit="rad", meaning="travel [min, max] "
                                     "of the surfaces the record's aileron_rad and rudder_rad "
                                     "show, by name (`aileron`, `rudder`); empty where the "
                                     "plant declares none (the ideal model)")
    elevator_limits_enforced: bool = _meta(True, meaning="whether the plant clips the elevator "
                                           "to those limits")
    trim: dict = _meta(factory=dict, unit="rad, 1", meaning="the trim the flight started from: "
                       "elevator_rad, throttle (in [0, 1])")
    telemetry: dict = _meta(factory=dict, unit="UTC, deg, m", meaning="the .tlog's start time "
                            "and origin: start_time_utc, origin_lat_deg, origin_lon_deg, "
                            "origin_alt_m")
    versions: dict = _meta(factory=dict, meaning="Python, packages, git commit (`+dirty` when "
                           "the checkout had uncommitted changes), aircraft XML "
                           "sha256, and `kernels`: `numba <version>` when the run's kernels "
                           "were compiled, `python` when they ran as Python (docs/cli.md "
                           "\"Compiled kernels\")")
    wall_time_s: float | None = _meta(None, unit="s", meaning="wall-clock time of the flight")
    partial: bool = _meta(False, meaning="the flight was cut short by a signal (the record "
                          "holds what flew until then)")
    interrupted_by: str | None = _meta(None, meaning="the signal that cut it short: `SIGINT` "
                                       "or `SIGTERM`; null for a flight not interrupted")
    error: str | None = _meta(None, meaning="what the law raised, and where, when the exit "
                              "status is controller_error; else null")
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "extra"}
        d.update(self.extra)
        return d

    @classmethod
    def from_dict(cls, d: Mapping) -> "RunMeta":
        """Meta of a saved record; keys this version does not know are kept in `extra`."""
        names = {f.name for f in dataclasses.fields(cls)} - {"extra"}
        known = {k: v for k, v in d.items() if k in names}
        return cls(**known, extra={k: v for k, v in d.items() if k not in names})

    # read-only mapping view (the JSON keys)
    def __getitem__(self, key):
        return self.to_dict()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.to_dict())

    def __len__(self) -> int:
        return len(self.to_dict())

    __hash__ = None  # type: ignore[assignment]  # mutable: unhashable


def meta_markdown_table() -> str:
    """The meta table of docs/record.md, generated from RunMeta's declared fields."""
    json_type = {"str": "string", "float": "number", "int": "integer", "bool": "boolean",
                 "dict": "object", "list": "array", "None": "null"}
    lines = ["| key | JSON type | unit | meaning |", "|---|---|---|---|"]
    for f in dataclasses.fields(RunMeta):
        if f.name != "extra":
            kind = " or ".join(json_type[t] for t in f.type.split(" | "))
            lines.append(f"| `{f.name}` | {kind} | {f.metadata['unit']} | "
                         f"{f.metadata['meaning']}. |")
    return "\n".join(lines)


# ------------------------------------------------------------------ the record

CHUNK_ROWS = 65536      # rows per chunk when a record is written or read in pieces


class RecordWriteError(OSError):
    """A record could not be written to disk during the flight (disk full, unwritable):
    the CLI reports it as an output error (exit 3)."""


def _read_into(fd: int, out: np.ndarray, offset: int) -> None:
    """Fill the contiguous array `out` with the bytes of file `fd` from `offset`."""
    if out.size == 0:
        return
    view = memoryview(out.reshape(-1)).cast("B")  # type: ignore[arg-type]  # numpy's stubs: ndarray is a Buffer on Python >= 3.12 only
    done = 0
    while done < view.nbytes:
        n = os.preadv(fd, [view[done:]], offset + done)
        if n <= 0:
            raise RecordError("a record file ends before its data (truncated?)")
        done += n


class ColumnFiles(Mapping):
    """Columns whose float64 data lies in files: name -> (open file, byte offset, shape),
    C order, native little-endian float64. `cols[name]` reads the column (a new array
    each time: nothing is kept), `read_rows(name, lo, hi)` a row range of it, `shape_of`
    its shape without reading it. The files stay readable while this object lives (open
    descriptors: a rename or unlink of their paths does not matter)."""

    on_disk = True

    def __init__(self, spans: Mapping[str, tuple[Any, int, tuple[int, ...]]]):
        self._spans = dict(spans)

    def __getitem__(self, name: str) -> np.ndarray:
        f, off, shape = self._spans[name]
        out = np.empty(shape, dtype=np.float64)
        _read_into(f.fileno(), out, off)
        return out

    def read_rows(self, name: str, lo: int, hi: int) -> np.ndarray:
        """Rows lo..hi-1 (clipped to the column) as a new array."""
        f, off, shape = self._spans[name]
        lo, hi = max(0, lo), min(shape[0], hi)
        hi = max(lo, hi)
        row = 8 * int(np.prod(shape[1:], dtype=np.int64))
        out = np.empty((hi - lo,) + tuple(shape[1:]), dtype=np.float64)
        _read_into(f.fileno(), out, off + lo * row)
        return out

    def shape_of(self, name: str) -> tuple[int, ...]:
        return tuple(self._spans[name][2])

    def __iter__(self) -> Iterator[str]:
        return iter(self._spans)

    def __len__(self) -> int:
        return len(self._spans)


def read_rows(columns: Mapping, name: str, lo: int, hi: int) -> np.ndarray:
    """Rows lo..hi-1 of column `name` of a Record, ColumnFiles or dict of arrays, without
    reading the rest of a column that is on disk."""
    reader = getattr(columns, "read_rows", None)
    if reader is not None:
        return reader(name, lo, hi)
    return np.asarray(columns[name])[max(0, lo):max(0, hi)]


def shape_of(columns: Mapping, name: str) -> tuple[int, ...]:
    """The shape of column `name` without reading a column that is on disk."""
    sh = getattr(columns, "shape_of", None)
    return sh(name) if sh is not None else tuple(np.shape(columns[name]))


class ColumnSpool:
    """Where a flight's rows go when it records to disk: one anonymous file per column
    (created in `folder`, unlinked at once, so nothing is left behind whatever happens),
    rows appended a block at a time (`write`). `columns()` -> the ColumnFiles of what was
    written. An OSError (disk full, unwritable folder) is raised as RecordWriteError."""

    def __init__(self, widths: Mapping[str, int], folder: str | Path):
        self.folder = Path(folder)
        self.widths = dict(widths)
        self.rows = dict.fromkeys(self.widths, 0)
        self._files: dict[str, Any] = {}
        try:
            for name in self.widths:
                self._files[name] = tempfile.TemporaryFile(dir=self.folder, prefix=".ftcbed-col-")
        except OSError as e:
            self.close()
            raise self._error(e) from None

    def _error(self, e: OSError) -> RecordWriteError:
        err = RecordWriteError(f"could not write the record to {self.folder}/: "
                               f"{e.strerror or type(e).__name__}")
        err.errno = e.errno
        return err

    def write(self, name: str, start: int, values: np.ndarray) -> None:
        """Write rows start..start+len(values)-1 of column `name` (at most the rows written
        so far: writing a block again, after an interrupt cut it short, is harmless)."""
        if start > self.rows[name]:
            raise ValueError(f"column {name}: rows from {start} after {self.rows[name]} rows")
        data = np.ascontiguousarray(values, dtype=np.float64)
        if data.size == 0:
            return
        view = memoryview(data.reshape(-1)).cast("B")  # type: ignore[arg-type]  # numpy's stubs: ndarray is a Buffer on Python >= 3.12 only
        fd = self._files[name].fileno()
        offset = start * 8 * self.widths[name]
        try:
            done = 0
            while done < view.nbytes:
                done += os.pwrite(fd, view[done:], offset + done)
        except OSError as e:
            raise self._error(e) from None
        self.rows[name] = max(self.rows[name], start + len(data))

    def columns(self, n_rows: int | None = None) -> ColumnFiles:
        """The columns written (their first n_rows rows: default all)."""
        return ColumnFiles({name: (f, 0, (self.rows[name] if n_rows is None else n_rows,)
                                   + ((self.widths[name],) if self.widths[name] > 1 else ()))
                            for name, f in self._files.items()})

    def close(self) -> None:
        for f in self._files.values():
            f.close()


class Record(Mapping):
    """A flight's columns (mapping name -> float64 ndarray, N rows) and its `meta`. The
    columns are in RAM (a dict of arrays) or on disk (`ColumnFiles`: each read when asked
    for; module docstring)."""

    def __init__(self, arrays: Mapping[str, np.ndarray], meta: RunMeta | Mapping):
        self._a = arrays if isinstance(arrays, ColumnFiles) else dict(arrays)
        self.meta: RunMeta = meta if isinstance(meta, RunMeta) else RunMeta.from_dict(meta)
        # {'metrics', 'files'} once `ftcbed.fly(..., out=)` wrote the run's outputs, else None
        self.outputs: dict | None = None

    # mapping of columns
    def __getitem__(self, name: str) -> np.ndarray:
        return self._a[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._a)

    def __len__(self) -> int:
        return len(self._a)

    @property
    def on_disk(self) -> bool:
        """The columns are read from files when asked for (not held in RAM)."""
        return isinstance(self._a, ColumnFiles)

    @property
    def arrays(self) -> Mapping[str, np.ndarray]:
        """The columns: a plain dict, or the ColumnFiles of a record on disk."""
        return self._a

    def read_rows(self, name: str, lo: int, hi: int) -> np.ndarray:
        """Rows lo..hi-1 of a column (only those are read from a record on disk)."""
        return read_rows(self._a, name, lo, hi)

    def shape_of(self, name: str) -> tuple[int, ...]:
        return shape_of(self._a, name)

    @property
    def n_rows(self) -> int:
        return int(self.shape_of("t_s")[0]) if "t_s" in self._a else 0

    @property
    def exit_status(self) -> ExitStatus:
        return ExitStatus(self.meta.exit_status)

    @property
    def wall_time_s(self) -> float | None:
        return self.meta.wall_time_s

    def columns(self) -> tuple[Column, ...]:
        """The declarations of the columns this record holds (undeclared ones, e.g. from a
        newer version, get an empty unit)."""
        out = []
        for k in self._a:
            sh = self.shape_of(k)
            out.append(column_of(k) or Column(k, 1 if len(sh) == 1 else sh[1], "", "",
                                              "unknown"))
        return tuple(out)

    def save(self, path: str | Path) -> Path:
        """Write record.npz atomically (temp file in the same folder, then rename)."""
        return save_record(path, self._a, self.meta.to_dict())

    @classmethod
    def load(cls, path: str | Path) -> "Record":
        """Read a record.npz into RAM (RecordError with a clear message if it is not one)."""
        arrays, meta = load_record(path)
        return cls(arrays, meta)

    @classmethod
    def open(cls, path: str | Path) -> "Record":
        """A record.npz on disk: its columns read from the file when asked for (memory:
        the columns in use, not the record). A compressed archive is read into RAM."""
        arrays, meta = load_record(path, lazy=True)
        return cls(arrays, meta)

    def to_pandas(self):
        """A pandas DataFrame indexed by t_s (the index only: reset_index() gives it back
        as a column), one column per scalar and per vector
        component (`d_hat.d1 (rad/s)`-style names become `d_hat_0`...). Needs pandas
        (not a dependency of ftcbed)."""
        try:
            import pandas as pd  # lazy: pandas, optional heavy
        except ImportError:
            raise ImportError("Record.to_pandas needs pandas (pip install pandas)") from None
        cols = {}
        for name in self._a:
            a = self._a[name]
            if a.ndim == 1:
                cols[name] = a
            else:
                c = COLUMN_BY_NAME.get(name)
                comps = c.components if c and len(c.components) == a.shape[1] else \
                    tuple(str(i) for i in range(a.shape[1]))
                for i, comp in enumerate(comps):
                    cols[f"{name}.{comp.split(' ')[0]}"] = a[:, i]
        df = pd.DataFrame(cols)
        df.attrs["meta"] = self.meta.to_dict()
        return df.set_index("t_s")             # t_s the index only (not also a column)


def save_record(path: str | Path, arrays: Mapping[str, np.ndarray], meta: Mapping) -> Path:
    """Write columns + meta as record.npz atomically (temp file, then rename), mode 0644.
    An uncompressed npz as np.savez writes it (float64 .npy members, then `meta`, a JSON
    string), written a chunk of CHUNK_ROWS rows at a time: a record on disk (ColumnFiles)
    is copied without being held in RAM."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = meta.to_dict() if isinstance(meta, RunMeta) else dict(meta)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".npz.tmp")
    os.close(fd)
    try:
        with open(tmp, "wb") as f, zipfile.ZipFile(f, "w", zipfile.ZIP_STORED,
                                                     allowZip64=True) as zf:
            for name in arrays:
                shape = shape_of(arrays, name)
                with zf.open(name + ".npy", "w", force_zip64=True) as m:
                    np.lib.format.write_array_header_1_0(
                        m, {"descr": np.lib.format.dtype_to_descr(np.dtype(np.float64)),
                            "fortran_order": False, "shape": tuple(shape)})
                    for lo in range(0, shape[0], CHUNK_ROWS):
                        chunk = read_rows(arrays, name, lo, lo + CHUNK_ROWS)
                        m.write(np.ascontiguousarray(chunk, dtype=np.float64).data)
            with zf.open("meta.npy", "w", force_zip64=True) as m:
                np.lib.format.write_array(m, np.array(json.dumps(meta, sort_keys=True,
                                                                 default=str)))
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def _npz_columns(path: Path, names) -> ColumnFiles | None:
    """The uncompressed float64 members `names` of an npz as ColumnFiles (None if one is
    compressed or not plain C-order float64: read those into RAM)."""
    f = open(path, "rb")
    spans = {}
    try:
        with zipfile.ZipFile(f) as zf:
            for name in names:
                zi = zf.getinfo(name + ".npy")
                if zi.compress_type != zipfile.ZIP_STORED:
                    return None
                f.seek(zi.header_offset)
                local = f.read(30)              # the member's local header: its data follows
                start = zi.header_offset + 30 + int.from_bytes(local[26:28], "little") \
                    + int.from_bytes(local[28:30], "little")
                f.seek(start)
                version = np.lib.format.read_magic(f)
                read = np.lib.format.read_array_header_1_0 if version == (1, 0) \
                    else np.lib.format.read_array_header_2_0
                shape, fortran, dtype = read(f)
                if fortran or dtype != np.dtype("<f8") or len(shape) not in (1, 2):
                    return None
                spans[name] = (f, f.tell(), tuple(shape))
    except Exception:
        f.close()
        raise
    if spans or not names:
        return ColumnFiles(spans)
    return None


def _not_npz_reason(path: Path) -> str | None:
    """Why a file cannot be an .npz record, from its first bytes (None: it may be one)."""
    try:
        with open(path, "rb") as f:
            head = f.read(512)
    except OSError as e:
        return f"cannot read it: {e.strerror}"
    if head.startswith(b"PK\x03\x04") or head.startswith(b"PK\x05\x06"):
        return None                                   # a zip archive, as .npz files are
    if not head:
        return "it is empty"
    if head.startswith(b"\x93NUMPY"):
        return "it is a single .npy array, not an .npz archive"
    try:
        head.decode("utf-8")
    except UnicodeDecodeError as e:
        if e.start < len(head) - 3:            # not a character cut at the 512-byte edge
            return "it is not a zip archive"
    return "it is a text file"


def load_record(path: str | Path, lazy: bool = False) -> tuple[Mapping[str, np.ndarray], dict]:
    """Read a record; RecordError with a clear message if it is not one. lazy: the
    columns as ColumnFiles over the file when its members are uncompressed (else arrays)."""
    path = Path(path)
    if path.is_dir():
        raise RecordError(f"{path}: is a folder, not a record (give FOLDER/record.npz)")
    if not path.is_file():
        raise RecordError(f"{path}: no such file")
    why = _not_npz_reason(path)
    if why is not None:
        raise RecordError(f"{path}: not an ftcbed record (not an npz file: {why})")
    try:
        with np.load(path, allow_pickle=False) as z:
            if not hasattr(z, "files"):
                raise RecordError(f"{path}: not an ftcbed record (a single array, not an .npz)")
            names = [k for k in z.files if k != "meta"]
            arrays: Mapping[str, np.ndarray] | None = _npz_columns(path, names) if lazy else None
            if arrays is None:
                arrays = {k: z[k] for k in names}
            if "meta" not in z.files:
                raise RecordError(f"{path}: not an ftcbed record (no meta)")
            meta = json.loads(str(z["meta"]))
    except RecordError:
        raise
    except Exception as e:  # zipfile/numpy/json errors: all mean "not a record"
        why = str(e)
        if "allow_pickle" in why or "pickle" in why.lower():
            why = "not an .npz archive (is it a text file?)"
        raise RecordError(f"{path}: not an ftcbed record ({why})") from None
    if "t_s" not in arrays:
        raise RecordError(f"{path}: not an ftcbed record (no t_s)")
    return arrays, meta


if __name__ == "__main__":
    # docs/record.md's tables: the columns; with --meta, the meta keys
    print(meta_markdown_table() if sys.argv[1:] == ["--meta"] else markdown_table())
