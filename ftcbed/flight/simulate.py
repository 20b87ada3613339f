"""The flight loop: the only owner of time, and the only loop that flies anything.

    record = simulate(plant, controller, reference, wind_field, faults, initial,
                      sim_rate_hz=1000, control_rate_hz=100, duration_s=40)

`ftcbed run`, `compare` (wind replay included), `campaign`, the live MAVLink stream, the
benchmarks and the baseline tuning all fly through this function, which is the controller
driving a `FlightStepper` (the tick, `step(command)` over one control period; ftcbed.gym
drives the same stepper with an agent's commands); `ftcbed.flight.assemble`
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
import signal
import time
import traceback
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from ftcbed.fdm.faults import FaultEvent, FaultSchedule
from ftcbed.controller.base import NO_DIAGNOSTICS
from ftcbed.fdm.plant import NOMINAL, Command, InitialCondition, Observation
from ftcbed.fdm.units import G0_MPS2
from ftcbed.flight.guard import Interrupted, PluginFailure, describe  # noqa: F401 (Interrupted re-exported)
from ftcbed.flight.record import ExitStatus  # noqa: F401 (how a flight ended; re-exported)
from ftcbed.flight.record import (CHUNK_ROWS, ColumnSpool, Record, RunMeta, read_rows,
                                  record_columns)
from ftcbed.flight.rows import RowBuffer as _RowBuffer
from ftcbed.provenance import provenance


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
    # normal load factor n = -f_z / g0 (body z specific force, Observation.accel_body_mps2;
    # 1 in level flight): overload above load_factor_max or below load_factor_min (g).
    # Off (+-inf) unless the scenario's envelope sets them (docs/scenarios.md)
    load_factor_max: float = math.inf
    load_factor_min: float = -math.inf

    def check(self, o: Observation) -> ExitStatus | None:
        """The exit status this observation forces, None inside the envelope."""
        code = exit_code(o.gamma_rad, o.alpha_rad, o.q_rad_s, o.theta_rad, o.airspeed_mps,
                         o.altitude_m, o.on_ground, self.ground_altitude_m,
                         self.alpha_stall_rad, self.airspeed_min_mps, self.airspeed_max_mps,
                         self.gamma_max_rad, self.rate_max_rad_s, o.accel_body_mps2[2],
                         self.load_factor_max, self.load_factor_min)
        return EXIT_CODES[code] if code else None

    def limits(self) -> tuple:
        """The limits in exit_code's order (ground, alpha, airspeed min and max, gamma,
        rate, load factor max and min), for a caller that checks many states
        (ftcbed.flight.batch)."""
        return (self.ground_altitude_m, self.alpha_stall_rad, self.airspeed_min_mps,
                self.airspeed_max_mps, self.gamma_max_rad, self.rate_max_rad_s,
                self.load_factor_max, self.load_factor_min)


#: exit_code's codes: 0 inside the envelope, else EXIT_CODES[code]
EXIT_CODES = (None, ExitStatus.DIVERGED, ExitStatus.GROUND_IMPACT, ExitStatus.OVERSPEED,
              ExitStatus.STALL, ExitStatus.OVERLOAD)


def exit_code(g, al, q, th, v, h, on_ground, ground_m, alpha_stall_rad, v_min, v_max,
              gamma_max_rad, rate_max_rad_s, fz_mps2, n_max, n_min):
    """The Envelope's check on floats (the one copy: Envelope.check calls it as Python,
    ftcbed.flight.batch compiles it): 0 inside, else an index of EXIT_CODES (1 diverged,
    2 ground impact, 3 overspeed, 4 stall, 5 overload). fz_mps2: the body-z specific
    force (m/s^2, down +); the load factor -fz_mps2 / G0_MPS2 against n_max, n_min."""
    fin = math.isfinite
    # a finite sum has no NaN or infinite term (the six checks only when it is not)
    if not fin(g + al + q + th + v + h) and not (
            fin(g) and fin(al) and fin(q) and fin(th) and fin(v) and fin(h)):
        return 1
    if h <= ground_m or on_ground:
        return 2
    if v > v_max:
        return 3
    if abs(al) > alpha_stall_rad or v < v_min:
        return 4
    n = -fz_mps2 / G0_MPS2
    if n > n_max or n < n_min:
        return 5
    if abs(g) > gamma_max_rad or abs(q) > rate_max_rad_s:
        return 1
    return 0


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
    scenario: Mapping | None = None
    plant_name: str = ""
    plant_capabilities: tuple = ()
    controller_name: str = ""
    controller_params: Mapping | None = None
    controller_capabilities: tuple = ()
    controller_diagnostics: tuple | None = None
    notes: tuple = ()
    elevator_limits_enforced: bool = True
    telemetry: Mapping | None = None
    aircraft: str = "aerosonde"


class _Tick:
    """The values one record row is read from (see ftcbed.flight.record.Column.get)."""

    __slots__ = ("t", "obs", "cmd", "diag", "ref", "wind", "fault", "seen")
    t: float                  # s
    obs: Observation          # the plant's true state
    seen: Observation         # what the law sees (obs through the sensors)
    cmd: Any                  # the law's Command
    diag: Mapping             # the law's diagnostics
    ref: Any                  # the reference's value at t
    wind: Any                 # the WindSample
    fault: Any                # the fault state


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


def _check_period(controller, control_rate_hz: float) -> None:
    period = getattr(controller, "period_s", None)
    if period is None:
        raise SimulationError(f"controller {getattr(controller, 'name', controller)!r} has no "
                              "period_s: a controller states the control period it was built for")
    want = 1.0 / control_rate_hz
    if not abs(float(period) - want) <= 1e-9 * want:
        raise SimulationError(f"controller {getattr(controller, 'name', '?')!r} was built for a "
                              f"{period:g} s period, the loop's control period is {want:g} s")


class FlightStepper:
    """One flight stepped one control period at a time: the loop's tick, whoever drives it
    (`simulate` with a controller, ftcbed.gym with an agent).

        stepper = FlightStepper(plant, reference, wind_field, faults, initial,
                                sim_rate_hz=1000, control_rate_hz=100, duration_s=40)
        tick = stepper.reset()        # tick.t, .obs (truth), .seen (measured), .ref at t = 0
        while stepper.step(command_for(tick)) is None:
            pass                      # the same `tick` now holds the next control time
        record = stepper.finish()

    step(command, diagnostics): the row of the current tick (its observation, this command,
    the diagnostics, reference, wind, fault state) is recorded and handed to the sinks, the
    envelope checked (and the command's finiteness); an ExitStatus ends the flight there
    (COMPLETED at the last tick, t = duration_s). Otherwise the control period's plant steps
    are flown (faults, wind, sub-steps: the module docstring) and None returned, `tick`
    then at the next control time (its reference and, with sensors, measurement).
    Arguments as `simulate`'s; SimulationError if the parts do not fit.
    """

    def __init__(self, plant, reference: Callable[[float], Any], wind_field,
                 faults: FaultSchedule | Sequence[FaultEvent], initial: InitialCondition, *,
                 sim_rate_hz: float, control_rate_hz: float, duration_s: float,
                 envelope: Envelope = Envelope(), seed: int = 0,
                 sinks: Iterable[Callable[[dict], None]] = (),
                 progress: Callable[[float, float], None] | None = None,
                 sensors=None, spool_dir=None):
        ratio = sim_rate_hz / control_rate_hz
        if not (ratio >= 1.0 and abs(ratio - round(ratio)) < 1e-9):
            raise SimulationError(f"control_rate_hz {control_rate_hz:g} does not divide "
                                  f"sim_rate_hz {sim_rate_hz:g}")
        if abs(plant.dt_s * sim_rate_hz - 1.0) > 1e-9:
            raise SimulationError(f"plant {getattr(plant, 'name', '?')!r} steps {plant.dt_s:g} s, "
                                  f"the loop's plant step is {1.0 / sim_rate_hz:g} s")
        self.plant, self.reference, self.wind_field = plant, reference, wind_field
        self.schedule = faults if isinstance(faults, FaultSchedule) \
            else FaultSchedule(tuple(faults))
        self.initial, self.envelope, self.seed, self.sensors = initial, envelope, seed, sensors
        self.sim_rate_hz, self.control_rate_hz = sim_rate_hz, control_rate_hz
        self.duration_s = duration_s
        self.steps_per_control = int(round(ratio))
        self.n_ticks = int(round(duration_s * control_rate_hz))
        self.sinks, self.progress, self.spool_dir = tuple(sinks), progress, spool_dir
        self.tick = _Tick()
        self.status: ExitStatus | None = None   # set when the flight has ended
        self.n_rec = 0                          # rows recorded
        self._send = None

    def reset(self) -> "_Tick":
        """Start the flight (the plant's reset with the seed, sensors reset, an empty
        record): the tick at t = 0."""
        if self.sensors is not None:
            self.sensors.reset()
        # a plug-in plant's n_engines is checked when built (ftcbed.flight.guard)
        columns = record_columns(self.sensors.signals if self.sensors is not None else (),
                                 getattr(self.plant, "n_engines", 1))
        widths = {c.name: c.width for c in columns}
        rows = self.n_ticks + 1
        self.store = _Arrays(widths, rows) if self.spool_dir is None \
            else ColumnSpool(widths, self.spool_dir)
        self.rec = _RowBuffer(columns, self.store)
        self.status, self.n_rec = None, 0
        self.t0 = time.perf_counter()
        gen = self._ticks(self.plant.reset(self.initial, self.seed))
        self._send = gen.send
        next(gen)
        return self.tick

    def step(self, command, diagnostics=NO_DIAGNOSTICS) -> ExitStatus | None:
        """Record this tick with `command` (an ftcbed.fdm.plant.Command) and fly one control
        period: None, or the ExitStatus that ended the flight (see the class docstring)."""
        if self.status is not None or self._send is None:
            raise SimulationError("step() on a flight that has ended (or before reset())")
        self.tick.diag = diagnostics
        return self._send(command)

    def record_ticks(self, ticks, n_rows: int, status: ExitStatus) -> None:
        """Record rows 0..n_rows-1 of a flight flown elsewhere (ftcbed.flight.batch) at once,
        after `reset`: `ticks` holds the tick's attributes (t, obs, seen, cmd, diag, ref,
        wind, fault) over all rows (ftcbed.flight.rows.RowBuffer.put_columns); the flight
        ended with `status`. `finish` then makes its Record."""
        self.rec.put_columns(ticks, n_rows)
        self.n_rec, self.status = n_rows, status

    def outside_envelope(self) -> ExitStatus | None:
        """The exit status the current tick's state forces (None: inside the Envelope);
        the next `step` ends the flight with it."""
        return self.envelope.check(self.tick.obs)

    def at_end(self) -> bool:
        """Whether the current tick is the last one (t = duration_s)."""
        return self.n_rec == self.n_ticks

    def _ticks(self, obs):
        """The loop's tick as a generator: prepares each control tick, yields None, is sent
        the command, then records, checks and flies the period; yields the ExitStatus that
        ends the flight."""
        plant, reference, wind_field = self.plant, self.reference, self.wind_field
        schedule, sensors, sinks, progress = self.schedule, self.sensors, self.sinks, self.progress
        control_rate_hz, duration_s, rec = self.control_rate_hz, self.duration_s, self.rec
        change_times = schedule.change_times()
        varying = schedule.varying_intervals()  # re-evaluate every step only inside these
        m = self.steps_per_control
        rate = self.sim_rate_hz
        n_ticks = self.n_ticks
        fault = NOMINAL
        fault_until = -math.inf   # the schedule's state stays the same until then (constant_until)
        plant.apply_faults(fault)
        wind = wind_field.sample(0.0)
        # a field that is the same at every time and altitude is sampled once (the same
        # object every step, so a plant that skips unchanged inputs skips it)
        steady = getattr(wind_field, "constant_sample", None)
        steady = steady() if steady is not None else None
        sample_wind = wind_field.sample
        advance, step = plant.advance, plant.step
        # optional: advance_steps(command, wind, n) == n x advance(command, wind), for the
        # sub-steps of a tick in which neither the fault nor the wind changes
        advance_steps = getattr(plant, "advance_steps", None)
        n_changes = len(change_times)
        next_change_t = change_times[0] if n_changes else math.inf
        # a reference that says how long its value holds (ReferenceSignal) is evaluated
        # again only when that time is reached: the same object in between
        ref_hold = getattr(reference, "constant_until", None)
        ref_until = -math.inf
        next_change = 0
        last_progress = -1.0
        tick = self.tick
        isfinite = math.isfinite
        m1, substeps = m - 1, range(m)
        check = self.envelope.check
        for k in range(n_ticks + 1):
            t = k / control_rate_hz
            if t >= ref_until:
                ref = reference(t)
                ref_until = ref_hold(t) if ref_hold is not None else -math.inf
            seen = obs if sensors is None else sensors.measure(t, obs)
            tick.t, tick.obs, tick.ref, tick.wind, tick.fault, tick.seen = \
                t, obs, ref, wind, fault, seen
            cmd = yield None                     # the driver's command for this tick
            tick.cmd = cmd
            rec.put(k, tick)
            self.n_rec = k + 1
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
            if status is None and k == n_ticks:
                status = ExitStatus.COMPLETED
            if status is not None:
                self.status = status
                yield status
                return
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

    def finish(self, exit_status: ExitStatus | None = None, *, controller=None,
               context: RunContext | None = None, interrupted_by: str | None = None,
               error: str | None = None, failed_at_s: float | None = None):
        """The `ftcbed.flight.record.Record` of the rows flown. exit_status: how the flight
        ended (None: the stepper's own, or `interrupted` with meta.partial for a flight
        stopped before its end); controller: the law that flew (its name and
        fixed_time_bound_s go into the meta); failed_at_s: the tick (s) at which the law
        failed, its row not recorded: meta.exit_time_s (None: the last recorded tick)."""
        store, n_rec, plant, ctx = self.store, self.n_rec, self.plant, context or RunContext()
        partial = interrupted_by is not None
        if exit_status is None:
            exit_status = self.status
            if exit_status is None:
                exit_status, partial = ExitStatus.INTERRUPTED, True
        self.rec.flush(n_rec)
        wall = time.perf_counter() - self.t0
        # paper_wind_mps (declared without a getter) from the wind field, a chunk of rows at
        # a time (series(t)[k] is sample(t[k]): the chunks do not change it)
        recorded = store.columns(n_rec)
        for lo in range(0, n_rec, CHUNK_ROWS):
            t_chunk = read_rows(recorded, "t_s", lo, lo + CHUNK_ROWS)
            store.write("paper_wind_mps", lo, _paper_wind(self.wind_field, t_chunk))
        arrays = store.columns(n_rec)
        exit_time = float(read_rows(arrays, "t_s", n_rec - 1, n_rec)[0]) if n_rec else 0.0
        if failed_at_s is not None:
            exit_time = float(failed_at_s)
        try:
            trim = plant.trim_command()
        except PluginFailure as e:
            trim = Command(math.nan, math.nan)
            if error is None:
                exit_status, error = ExitStatus(e.status), e.line(None)
        except Exception:
            if n_rec:
                raise
            trim = Command(math.nan, math.nan)   # a plant whose reset failed has no trim
        af = getattr(plant, "af", None)
        limits = [getattr(af, "elevator_min_rad", math.nan),
                  getattr(af, "elevator_max_rad", math.nan)]
        bound = getattr(controller, "fixed_time_bound_s", None)
        sensors, schedule = self.sensors, self.schedule
        meta = RunMeta(
            plant=ctx.plant_name or getattr(plant, "name", "?"),
            controller=ctx.controller_name or getattr(controller, "name", "?"),
            exit_status=exit_status.value, exit_time_s=exit_time,
            duration_s=float(self.duration_s), sim_rate_hz=float(self.sim_rate_hz),
            control_rate_hz=float(self.control_rate_hz), seed=int(self.seed),
            scenario_name=ctx.scenario_name, scenario_description=ctx.scenario_description,
            scenario_sha256=ctx.scenario_sha256, scenario=dict(ctx.scenario or {}),
            controller_params=dict(ctx.controller_params or {}),
            controller_capabilities=list(ctx.controller_capabilities),
            controller_diagnostics=None if ctx.controller_diagnostics is None
            else list(ctx.controller_diagnostics),
            fixed_time_bound_s=float(bound) if bound is not None else None,
            plant_capabilities=list(ctx.plant_capabilities),
            fault_events=[e.to_dict() for e in schedule.events],
            sensed_signals=list(sensors.signals) if sensors is not None else [],
            sensor_fault_events=[dataclasses.asdict(e) for e in sensors.config.faults]
            if sensors is not None else [],
            notes=list(ctx.notes), elevator_limits_rad=limits,
            lateral_limits_rad={k: [float(lo), float(hi)] for k, (lo, hi) in
                                getattr(plant, "lateral_limits_rad", {}).items()},
            elevator_limits_enforced=bool(ctx.elevator_limits_enforced),
            trim={"elevator_rad": trim.elevator_cmd_rad, "throttle": trim.throttle_cmd},
            telemetry=dict(ctx.telemetry or {}), versions=_versions(ctx.aircraft, plant),
            wall_time_s=wall, partial=partial, interrupted_by=interrupted_by,
            error=error)
        return Record(arrays, meta)


def simulate(plant, controller, reference: Callable[[float], Any], wind_field,
             faults: FaultSchedule | Sequence[FaultEvent], initial: InitialCondition, *,
             sim_rate_hz: float, control_rate_hz: float, duration_s: float,
             envelope: Envelope = Envelope(), seed: int = 0,
             sinks: Iterable[Callable[[dict], None]] = (),
             progress: Callable[[float, float], None] | None = None,
             context: RunContext | None = None, sensors=None, spool_dir=None,
             after_loop: Callable[[], None] | None = None):
    """Fly one flight and return its `ftcbed.flight.record.Record`: the controller driving
    a `FlightStepper` tick by tick.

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
    refuses them. after_loop(): called once the loop has ended, before the record is finished
    (ftcbed.flight.interrupts.AfterFlightSignals.arm).
    """
    stepper = FlightStepper(plant, reference, wind_field, faults, initial,
                            sim_rate_hz=sim_rate_hz, control_rate_hz=control_rate_hz,
                            duration_s=duration_s, envelope=envelope, seed=seed, sinks=sinks,
                            progress=progress, sensors=sensors, spool_dir=spool_dir)
    _check_period(controller, control_rate_hz)
    exit_status = None
    interrupted_by = None
    error = None
    failed_at = None         # the tick at which the law failed (its row is not recorded)
    update, step = controller.update, stepper.step
    t = 0.0
    try:       # a guarded plug-in's failure (ftcbed.flight.guard) ends the flight named
        tick = stepper.reset()
        controller.reset()
        status = None
        while status is None:
            t = tick.t
            try:
                cmd = update(t, tick.seen, tick.ref)
                cmd.elevator_cmd_rad, cmd.throttle_cmd  # noqa: B018 (a Command, not something else)
            except PluginFailure as e:
                exit_status, error, failed_at = ExitStatus(e.status), e.line(t), t
                break
            except (OverflowError, ZeroDivisionError, ValueError):
                # the law blew up on a runaway state: the flight has diverged
                exit_status = ExitStatus.DIVERGED
                break
            except Exception as e:   # a bug in the law: end the flight, keep what flew, say so
                exit_status, failed_at = ExitStatus.CONTROLLER_ERROR, t
                error = _controller_error(controller, t, e)
                break
            status = step(cmd, controller.diagnostics)
    except KeyboardInterrupt as e:   # Ctrl-C / SIGTERM: keep what flew, marked partial
        interrupted_by = signal.Signals(getattr(e, "signum", signal.SIGINT)).name
        exit_status = ExitStatus.INTERRUPTED
    except PluginFailure as e:       # a guarded plug-in plant (or the law's diagnostics)
        exit_status, error = ExitStatus(e.status), e.line(t)
    except (ArithmeticError, ValueError) as e:   # e.g. the plant's math on a runaway state
        if isinstance(e, ValueError) and "math domain error" not in str(e):
            raise
        exit_status = ExitStatus.DIVERGED
        error = f"the flight's arithmetic failed at t={t:.2f} s: {describe(e)}"
    if after_loop is not None:
        after_loop()
    return stepper.finish(exit_status, controller=controller, context=context,
                          interrupted_by=interrupted_by, error=error, failed_at_s=failed_at)


def _versions(aircraft: str, plant) -> dict:
    """The record's `versions` (ftcbed.provenance)."""
    return provenance(aircraft)


def _controller_error(controller, t: float, e: Exception) -> str:
    """One line: which law raised what at which time, and where in its code."""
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
