"""The flight loop: the only owner of time, and the only loop that flies anything.

    record = simulate(plant, controller, reference, wind_field, faults, initial,
                      sim_rate_hz=1000, control_rate_hz=100, duration_s=40)

`ftcbed run`, `compare` (wind replay included), `campaign`, the live MAVLink stream, the
benchmarks and the baseline tuning all fly through this function; `ftcbed.flight.assemble`
builds its arguments from a scenario. Per control tick k (t = k / control_rate_hz,
t = 0 included): reference -> [sensors: measured = sensors.measure(t, truth)] ->
controller.update(t, measured (or the truth without sensors), reference) -> one record
row (the columns declared in ftcbed.flight.record.COLUMNS, plus MEASURED_COLUMNS of the sensed
signals; the envelope and the metrics read the truth) -> sinks -> envelope check; then
steps_per_control plant steps, each with the fault state and the wind sample of its own
start time (exact grid times (k m + j) / sim_rate_hz, the same for every plant rate); in a
tick where neither changes, a plant's optional `advance_steps(cmd, wind, m - 1)` flies the
sub-steps in one call (the same numbers as m - 1 `advance` calls).
The flight ends early with an `ExitStatus` when the state leaves the `Envelope`, the law
raises an arithmetic error or returns a non-finite command (diverged), or raises anything
else (controller_error, with meta.error saying what and where; a plug-in runs behind
ftcbed.flight.guard, whose failures name their status: controller_error, plant_error or
diverged); what was recorded is kept. A
KeyboardInterrupt (Ctrl-C, or SIGTERM delivered as `Interrupted` by the CLI) ends it too:
the record of what flew is returned with exit status `interrupted` and meta.partial.
"""
from __future__ import annotations

import dataclasses
import math
import struct
import time
from dataclasses import dataclass
from enum import Enum
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from ftcbed.fdm.faults import FaultEvent, FaultSchedule
from ftcbed.fdm.plant import NOMINAL, Command, InitialCondition, Observation
from ftcbed.flight.guard import PluginFailure, describe


class ExitStatus(str, Enum):
    """How a flight ended."""

    COMPLETED = "completed"
    DIVERGED = "diverged"          # non-finite state or command, runaway attitude/rates
    GROUND_IMPACT = "ground_impact"
    STALL = "stall"
    OVERSPEED = "overspeed"
    INTERRUPTED = "interrupted"    # stopped by SIGINT / SIGTERM: the record is partial
    CONTROLLER_ERROR = "controller_error"  # the law raised or returned no Command (meta.error)
    PLANT_ERROR = "plant_error"    # a plug-in plant raised or broke its protocol (meta.error)

    @property
    def ok(self) -> bool:
        return self is ExitStatus.COMPLETED


@dataclass(frozen=True, slots=True)
class Envelope:
    """Limits that end a flight (SI). Ground impact: altitude at or below ground_altitude_m
    (above sea level), or the plant reports contact with the terrain (Observation.on_ground:
    JSBSim's gear or contact points, whose terrain is at sea level)."""

    ground_altitude_m: float = 0.0
    alpha_stall_rad: float = math.radians(25.0)
    airspeed_min_mps: float = 10.0
    airspeed_max_mps: float = 50.0
    gamma_max_rad: float = math.radians(60.0)
    rate_max_rad_s: float = 10.0

    def check(self, o: Observation) -> ExitStatus | None:
        """The exit status this observation forces, None inside the envelope."""
        fin = math.isfinite
        g, al, q, v, h = o.gamma_rad, o.alpha_rad, o.q_rad_s, o.airspeed_mps, o.altitude_m
        th = o.theta_rad
        # a finite sum has no NaN or infinite term (the six checks only when it is not)
        if not fin(g + al + q + th + v + h) and not (
                fin(g) and fin(al) and fin(q) and fin(th) and fin(v) and fin(h)):
            return ExitStatus.DIVERGED
        if h <= self.ground_altitude_m or o.on_ground:
            return ExitStatus.GROUND_IMPACT
        if v > self.airspeed_max_mps:
            return ExitStatus.OVERSPEED
        if abs(al) > self.alpha_stall_rad or v < self.airspeed_min_mps:
            return ExitStatus.STALL
        if abs(g) > self.gamma_max_rad or abs(q) > self.rate_max_rad_s:
            return ExitStatus.DIVERGED
        return None


class Interrupted(KeyboardInterrupt):
    """SIGTERM (or another signal) delivered as an interrupt; signum names it."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


class SimulationError(ValueError):
    """The parts given to simulate() do not fit together (e.g. the controller's period is
    not the control period)."""


@dataclass(frozen=True)
class RunContext:
    """What a record says about where its flight came from (filled by ftcbed.flight.assemble):
    the scenario, notes, telemetry origin; simulate() adds what it knows itself."""

    scenario_name: str = ""
    scenario_description: str = ""
    scenario_sha256: str = ""
    scenario: Mapping = None
    plant_name: str = ""
    plant_capabilities: tuple = ()
    controller_name: str = ""
    controller_params: Mapping = None
    controller_capabilities: tuple = ()
    notes: tuple = ()
    elevator_limits_enforced: bool = True
    telemetry: Mapping = None
    aircraft: str = "aerosonde"


class _Tick:
    """The values one record row is read from (see ftcbed.flight.record.Column.get)."""

    __slots__ = ("t", "obs", "cmd", "diag", "ref", "wind", "fault", "seen")


class _Arrays:
    """Where the rows go in RAM: column arrays of `rows` rows (NaN until written)."""

    def __init__(self, widths: Mapping[str, int], rows: int):
        self.a = {name: np.full(rows, np.nan) if w == 1 else np.full((rows, w), np.nan)
                  for name, w in widths.items()}

    def write(self, name: str, start: int, values: np.ndarray) -> None:
        self.a[name][start:start + len(values)] = values

    def columns(self, n_rows: int) -> dict:
        """The columns' first n_rows rows (views)."""
        return {k: v[:n_rows] for k, v in self.a.items()}


class _RowBuffer:
    """Record rows, written per tick into a block of BLOCK rows and handed to the column
    sink (`_Arrays` in RAM, or an ftcbed.flight.record.ColumnSpool on disk) a block at a time.
    A row is one `struct.pack_into` of its floats into the block, its arguments read from
    the tick by a function generated once from the column declarations (`source`:
    `k_obs.gamma_rad` for the path "obs.gamma_rad", `*k_obs.d_true` for a vector,
    `get_i(k)` for a column declared as a function). A float64 is packed as itself, so the
    columns hold what `a[name][k] = column.get(tick)` gives, bit for bit."""

    BLOCK = 1024

    def __init__(self, columns, sink):
        self.sink = sink
        self.columns = [c for c in columns if c.get is not None]
        self.order = [c.name for c in columns]
        self.nan = {c.name: np.full(c.width, np.nan) for c in columns if c.get is None}
        self.slots: dict[str, tuple[int, int]] = {}   # column -> [lo, hi) in a block row
        env: dict = {}
        heads: dict[str, str] = {}                   # tick attribute -> local name
        args = []
        lo = 0
        for i, c in enumerate(self.columns):
            if c.path is not None:
                parts = c.path.split(".")
                if not all(p.isidentifier() for p in parts):
                    raise ValueError(f"column {c.name}: path {c.path!r} is not an attribute path")
                expr = (f"{heads.setdefault(parts[0], 'k_' + parts[0])}."
                        f"{'.'.join(parts[1:])}") if len(parts) > 1 else f"k.{parts[0]}"
            else:
                env[f"get_{i}"] = c.get
                expr = f"get_{i}(k)"
            args.append(expr if c.width == 1 else "*" + expr)
            self.slots[c.name] = (lo, lo + c.width)
            lo += c.width
        self.row_bytes = 8 * lo
        self.block = np.full((self.BLOCK, lo), np.nan)
        env["pack"] = struct.Struct(f"@{lo}d").pack_into
        self.source = ("def put_row(block, offset, k):\n"
                       + "".join(f"    {v} = k.{h}\n" for h, v in heads.items())
                       + f"    pack(block, offset, {', '.join(args)})\n")
        exec(self.source, env)   # noqa: S102 (generated from the declarations above only)
        self._put_row = env["put_row"]
        self.start = 0  # row of a that block[0] will go to

    def put(self, k: int, tick) -> None:
        i = k - self.start
        if i == self.BLOCK:
            self.flush(k)
            i = 0
        try:
            self._put_row(self.block, i * self.row_bytes, tick)
        except struct.error:
            raise ValueError(self._bad_value(tick)) from None

    def _bad_value(self, tick) -> str:
        """Which column of this tick is not `width` floats (the packing refused the row)."""
        for c in self.columns:
            v = c.get(tick)
            try:
                vals = (v,) if c.width == 1 else tuple(v)
                ok = len(vals) == c.width and all(isinstance(float(x), float) for x in vals)
            except (TypeError, ValueError):
                ok = False
            if not ok:
                return (f"record column {c.name}: expected {c.width} float"
                        f"{'s' if c.width > 1 else ''}, got {v!r}")
        return "a record row could not be written"

    def flush(self, n_rows: int) -> None:
        """Hand the block's rows start..n_rows-1 to the sink, column by column."""
        s, n = self.start, n_rows - self.start
        if n > 0:
            write, b = self.sink.write, self.block
            for name, (lo, hi) in self.slots.items():
                write(name, s, b[:n, lo] if hi - lo == 1 else b[:n, lo:hi])
        self.start = n_rows

    def row(self, k: int) -> dict:
        """Row k (just put) as a dict column -> value, as the sinks get it."""
        r = self.block[k - self.start]
        out = {}
        for name in self.order:
            sl = self.slots.get(name)
            if sl is None:
                v = self.nan[name]
                out[name] = v[0] if v.size == 1 else v.copy()
            else:
                lo, hi = sl
                out[name] = r[lo] if hi - lo == 1 else r[lo:hi].copy()
        return out


def _check_period(controller, control_rate_hz: float) -> None:
    period = getattr(controller, "period_s", None)
    if period is None:
        raise SimulationError(f"controller {getattr(controller, 'name', controller)!r} has no "
                              "period_s: a controller states the control period it was built for")
    want = 1.0 / control_rate_hz
    if not abs(float(period) - want) <= 1e-9 * want:
        raise SimulationError(f"controller {getattr(controller, 'name', '?')!r} was built for a "
                              f"{period:g} s period, the loop's control period is {want:g} s")


def simulate(plant, controller, reference: Callable[[float], Any], wind_field,
             faults: FaultSchedule | Sequence[FaultEvent], initial: InitialCondition, *,
             sim_rate_hz: float, control_rate_hz: float, duration_s: float,
             envelope: Envelope = Envelope(), seed: int = 0,
             sinks: Iterable[Callable[[dict], None]] = (),
             progress: Callable[[float, float], None] | None = None,
             context: RunContext | None = None, sensors=None, spool_dir=None):
    """Fly one flight and return its `ftcbed.flight.record.Record`.

    plant: an ftcbed.fdm.plant.Plant built at sim_rate_hz; controller: a ftcbed.controller.base.Controller
    whose period_s is 1/control_rate_hz; reference(t_s) -> ftcbed.controller.base.Reference (the
    raw command); wind_field: an ftcbed.fdm.wind.WindField; faults: a FaultSchedule (or events);
    initial: where the flight starts; seed: the plant's reset seed (JSBSim's own turbulence).
    sinks: callables given each record row as a dict (live telemetry); progress(t_s,
    duration_s) about every simulated second. SimulationError if the parts do not fit.
    sensors: an ftcbed.fdm.sensors.SensorSuite (None: the controller reads the plant's state).
    spool_dir: record to disk (an ftcbed.flight.record.ColumnSpool of anonymous files in that
    folder; RAM: a block of rows) and return a Record on disk (None: arrays in RAM).
    Rows and values are the same either way. ftcbed.flight.record.RecordWriteError if the disk
    refuses them.
    """
    from ftcbed.flight.record import (CHUNK_ROWS, COLUMN_BY_NAME, COLUMNS, ColumnSpool, Record,
                               RunMeta, measured_column, read_rows)

    ratio = sim_rate_hz / control_rate_hz
    if not (ratio >= 1.0 and abs(ratio - round(ratio)) < 1e-9):
        raise SimulationError(f"control_rate_hz {control_rate_hz:g} does not divide "
                              f"sim_rate_hz {sim_rate_hz:g}")
    if abs(plant.dt_s * sim_rate_hz - 1.0) > 1e-9:
        raise SimulationError(f"plant {getattr(plant, 'name', '?')!r} steps {plant.dt_s:g} s, "
                              f"the loop's plant step is {1.0 / sim_rate_hz:g} s")
    _check_period(controller, control_rate_hz)
    schedule = faults if isinstance(faults, FaultSchedule) else FaultSchedule(tuple(faults))
    sinks = tuple(sinks)
    ctx = context or RunContext()

    change_times = schedule.change_times()
    varying = schedule.varying_intervals()  # re-evaluate every step only inside these
    m = int(round(ratio))
    rate = sim_rate_hz
    n_ticks = int(round(duration_s * control_rate_hz))
    rows = n_ticks + 1
    columns = COLUMNS
    if sensors is not None:
        sensors.reset()
        # what the controller measured: the tick's `seen` Observation, after the truth
        columns += tuple(dataclasses.replace(COLUMN_BY_NAME[measured_column(sig)],
                                             get=f"seen.{sig}") for sig in sensors.signals)
    widths = {c.name: c.width for c in columns}
    store = _Arrays(widths, rows) if spool_dir is None else ColumnSpool(widths, spool_dir)
    rec = _RowBuffer(columns, store)

    t0 = time.perf_counter()
    fault = NOMINAL
    fault_until = -math.inf   # the schedule's state stays the same until then (constant_until)
    try:                      # a guarded plug-in's failure (ftcbed.flight.guard) ends it named
        controller.reset()
        obs = plant.reset(initial, seed)
        plant.apply_faults(fault)
        failed = None
    except PluginFailure as e:
        failed, rows = e, 0
    wind = wind_field.sample(0.0)
    # a field that is the same at every time and altitude is sampled once (the same object
    # every step, so a plant that skips unchanged inputs skips it)
    steady = getattr(wind_field, "constant_sample", None)
    steady = steady() if steady is not None else None
    sample_wind = wind_field.sample
    advance, step = plant.advance, plant.step
    # optional: advance_steps(command, wind, n) == n x advance(command, wind), for the
    # sub-steps of a tick in which neither the fault nor the wind changes
    advance_steps = getattr(plant, "advance_steps", None)
    n_changes = len(change_times)
    next_change_t = change_times[0] if n_changes else math.inf
    # a reference that says how long its value holds (ftcbed.scenario.reference.ReferenceSignal) is
    # evaluated again only when that time is reached: the same object in between
    ref_hold = getattr(reference, "constant_until", None)
    ref_until = -math.inf
    exit_status = ExitStatus.COMPLETED
    next_change = 0
    last_progress = -1.0
    n_rec = 0
    tick = _Tick()
    interrupted_by = None
    error = None if failed is None else failed.line(0.0)
    if failed is not None:
        exit_status = ExitStatus(failed.status)
    isfinite = math.isfinite
    m1, substeps = m - 1, range(m)
    check = envelope.check
    t = 0.0
    try:
        for k in range(rows):
            t = k / control_rate_hz
            if t >= ref_until:
                ref = reference(t)
                ref_until = ref_hold(t) if ref_hold is not None else -math.inf
            seen = obs if sensors is None else sensors.measure(t, obs)
            try:
                cmd = controller.update(t, seen, ref)
                cmd.elevator_cmd_rad, cmd.throttle_cmd      # a Command, not something else
            except PluginFailure as e:
                exit_status, error = ExitStatus(e.status), e.line(t)
                break
            except (OverflowError, ZeroDivisionError, ValueError):
                # the law blew up on a runaway state: the flight has diverged
                exit_status = ExitStatus.DIVERGED
                break
            except Exception as e:   # a bug in the law: end the flight, keep what flew, say so
                exit_status = ExitStatus.CONTROLLER_ERROR
                error = _controller_error(controller, t, e)
                break
            tick.t, tick.obs, tick.cmd, tick.diag = t, obs, cmd, controller.diagnostics
            tick.ref, tick.wind, tick.fault, tick.seen = ref, wind, fault, seen
            rec.put(k, tick)
            n_rec = k + 1
            if sinks:
                row = rec.row(k)
                for sink in sinks:
                    sink(row)
            if progress is not None and t - last_progress >= 1.0:
                last_progress = t
                progress(t, duration_s)
            status = check(obs)
            if status is None and not (isfinite(cmd.elevator_cmd_rad)
                                       and isfinite(cmd.throttle_cmd)):
                status = ExitStatus.DIVERGED
            if status is not None:
                exit_status = status
                break
            if k == n_ticks:
                break
            base = k * m
            # the plant steps of this tick start at (base + j) / rate, j = 0..m-1 (exact grid
            # times, the same for every plant rate); the fault schedule is looked at only
            # when a change time or a varying interval falls among them (the times grow
            # with j, so the last one decides; a varying fault not before the time its
            # state holds to), the wind sampled only when it varies
            t_last = (base + m1) / rate
            per_step = steady is None or next_change_t <= t_last + 1e-12 or (
                varying and t_last >= fault_until
                and any(lo <= t_last and base / rate < hi for lo, hi in varying))
            if not per_step:
                wind = steady
                if advance_steps is not None:    # a quiet tick: its sub-steps in one call
                    if m1:
                        advance_steps(cmd, wind, m1)
                    obs = step(cmd, wind)
                    continue
            for j in substeps:
                if per_step:
                    tp = (base + j) / rate
                    if next_change_t <= tp + 1e-12:
                        while next_change < n_changes and change_times[next_change] <= tp + 1e-12:
                            next_change += 1
                            fault = schedule.state_at(tp)
                            plant.apply_faults(fault)
                        next_change_t = change_times[next_change] if next_change < n_changes \
                            else math.inf
                    if varying and tp >= fault_until and any(lo <= tp < hi for lo, hi in varying):
                        new = schedule.state_at(tp)
                        fault_until = schedule.constant_until(tp)
                        if new != fault:
                            fault = new
                            plant.apply_faults(fault)
                    # shear at the last known altitude
                    wind = steady if steady is not None else sample_wind(tp, obs.altitude_m)
                if j < m1:
                    advance(cmd, wind)
                else:
                    obs = step(cmd, wind)
    except KeyboardInterrupt as e:   # Ctrl-C / SIGTERM: keep what flew, marked partial
        import signal as _signal
        interrupted_by = _signal.Signals(getattr(e, "signum", _signal.SIGINT)).name
        exit_status = ExitStatus.INTERRUPTED
    except PluginFailure as e:       # a guarded plug-in plant (or the law's diagnostics)
        exit_status, error = ExitStatus(e.status), e.line(t)
    except (ArithmeticError, ValueError) as e:   # e.g. the plant's math on a runaway state
        if isinstance(e, ValueError) and "math domain error" not in str(e):
            raise
        exit_status = ExitStatus.DIVERGED
        error = f"the flight's arithmetic failed at t={t:.2f} s: {describe(e)}"
    rec.flush(n_rec)
    wall = time.perf_counter() - t0
    # paper_wind_mps (declared without a getter) from the wind field, a chunk of rows at a
    # time (series(t)[k] is sample(t[k]): the chunks do not change it)
    recorded = store.columns(n_rec)
    for lo in range(0, n_rec, CHUNK_ROWS):
        t_chunk = read_rows(recorded, "t_s", lo, lo + CHUNK_ROWS)
        store.write("paper_wind_mps", lo, _paper_wind(wind_field, t_chunk))
    arrays = store.columns(n_rec)
    exit_time = float(read_rows(arrays, "t_s", n_rec - 1, n_rec)[0]) if n_rec else 0.0
    try:   # (a plant whose reset failed has no trim)
        trim = plant.trim_command() if failed is None else Command(math.nan, math.nan)
    except PluginFailure as e:
        trim = Command(math.nan, math.nan)
        if error is None:
            exit_status, error = ExitStatus(e.status), e.line(None)
    af = getattr(plant, "af", None)
    limits = [getattr(af, "elevator_min_rad", math.nan), getattr(af, "elevator_max_rad", math.nan)]
    bound = getattr(controller, "fixed_time_bound_s", None)
    meta = RunMeta(
        plant=ctx.plant_name or getattr(plant, "name", "?"),
        controller=ctx.controller_name or getattr(controller, "name", "?"),
        exit_status=exit_status.value, exit_time_s=exit_time, duration_s=float(duration_s),
        sim_rate_hz=float(sim_rate_hz), control_rate_hz=float(control_rate_hz), seed=int(seed),
        scenario_name=ctx.scenario_name, scenario_description=ctx.scenario_description,
        scenario_sha256=ctx.scenario_sha256, scenario=dict(ctx.scenario or {}),
        controller_params=dict(ctx.controller_params or {}),
        controller_capabilities=list(ctx.controller_capabilities),
        fixed_time_bound_s=float(bound) if bound is not None else None,
        plant_capabilities=list(ctx.plant_capabilities),
        fault_events=[e.to_dict() for e in schedule.events],
        sensed_signals=list(sensors.signals) if sensors is not None else [],
        sensor_fault_events=[dataclasses.asdict(e) for e in sensors.config.faults]
        if sensors is not None else [],
        notes=list(ctx.notes), elevator_limits_rad=limits,
        elevator_limits_enforced=bool(ctx.elevator_limits_enforced),
        trim={"elevator_rad": trim.elevator_cmd_rad, "throttle": trim.throttle_cmd},
        telemetry=dict(ctx.telemetry or {}), versions=_versions(ctx.aircraft, plant),
        wall_time_s=wall, partial=interrupted_by is not None, interrupted_by=interrupted_by,
        error=error)
    return Record(arrays, meta)


def _versions(aircraft: str, plant) -> dict:
    """The record's `versions` (ftcbed.provenance), with `plant_reads` for a plant that says
    how it reads its state (the JSBSim plant's `reads`: "direct" or "bindings")."""
    from ftcbed.provenance import provenance
    out = provenance(aircraft)
    reads = getattr(plant, "reads", None)
    if isinstance(reads, str):
        out["plant_reads"] = reads
    return out


def _controller_error(controller, t: float, e: Exception) -> str:
    """One line: which law raised what at which time, and where in its code."""
    import traceback
    frames = traceback.extract_tb(e.__traceback__)
    at = f" ({frames[-1].filename}:{frames[-1].lineno})" if frames else ""
    what = f"{type(e).__name__}: {e}"
    if isinstance(e, AttributeError) and ("elevator_cmd_rad" in str(e) or "throttle_cmd" in str(e)):
        what = f"update() must return an ftcbed.fdm.plant.Command, got something else ({e})"
    return f"controller {getattr(controller, 'name', '?')!r} at t = {t:g} s: {what}{at}"


def _paper_wind(wind_field, t: np.ndarray) -> np.ndarray:
    """The (56) wind signals (w_x along track, w_h up) behind paper_delta, for figures:
    from the paper56 field itself or from the one a physical replay was made of."""
    src = getattr(wind_field, "paper_source", None) or wind_field
    if t.size and (getattr(src, "info", None) or {}).get("model") == "paper56":
        ser = src.series(t)
        return np.column_stack([ser["paper_wind_x_mps"], ser["paper_wind_h_mps"]])
    return np.zeros((t.size, 2))
