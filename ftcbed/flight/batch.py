"""The batched flight: N aircraft of the ideal model, each flown by the paper's
observer-based backstepping law plus a residual, in one compiled call per control tick.

    batch = IdealBatch(scenario, n=1024)
    batch.start(i, episode_scenario)        # aircraft i: its own seed, wind and faults
    batch.tick(residual)                    # (n, 2) in [-1, 1]: one control period for all
    log = batch.run(log=True)               # or every tick to the end in one compiled call

Each aircraft is the flight `simulate` flies on the ideal plant (the scenario's law, its
tick `ftcbed.controller.proposed.proposed_tick` on its records), from the same kernels
(`ftcbed.fdm.ideal._advance` / `_observe`, `ftcbed.flight.simulate.exit_code`) compiled
together into `batch_tick`, a loop over the aircraft. A residual of zero gives every
aircraft's flight bit for bit as flown alone by `simulate` (tests/test_gym_batch.py); a
residual r adds r x residual_scale x half the elevator travel (throttle: x residual_scale
x 0.5) to the law's command, as ftcbed.gym's Residual-v0 does.

Per aircraft and tick k the order is the stepper's (docs/rl.md, "How ftcbed/flight/batch.py
ticks"). What the batch does not fly (ValueError on start): sensors, a varying fault (ramp,
intermittent), a wind shear, a plant other than the ideal model, a law other than the
proposed one (the fractional law's tick takes another gains record).

`aircraft_tick` is that tick of one aircraft; `batch_tick` calls it for every aircraft (an
agent in the loop), `batch_run` tick after tick for one aircraft, then the next (campaigns,
benchmarks). `threads` > 1: contiguous blocks of aircraft flown in parallel (docs/rl.md).
"""
from __future__ import annotations

import copy
import dataclasses
import math
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ftcbed.controller.proposed import proposed_tick
from ftcbed.fdm import ideal
from ftcbed.fdm.faults import FaultSchedule
from ftcbed.fdm.jit import kernel
from ftcbed.fdm.plant import Observation, new_command, new_observation
from ftcbed.flight import simulate as _sim
from ftcbed.flight.assemble import assemble, scenario_wind_field

#: obs columns: what the law reads and the agent sees of each aircraft
OBS_COLUMNS = ("gamma_rad", "alpha_rad", "q_rad_s", "theta_rad", "airspeed_mps", "altitude_m",
               "rho_kgm3", "elevator_rad", "throttle")
MAX_CHANGES = 8      # fault-state changes per flight the batch holds
FLAT_OBS = 28        # floats of a whole observation (flat_observation; checked at import)
N_DIAG = 16          # floats of the law's diagnostics (flat_diagnostics)
FULL = FLAT_OBS + 2 + N_DIAG   # a `full` log row: observation, command, diagnostics
#: the positions of the arguments of `batch_tick` / `batch_run` that are the same for every
#: aircraft (m, gamma_cmd, v_cmd, lim; batch_run's ticks): not split into blocks
_SHARED = frozenset({5, 12, 13, 16, 24})

_exit_code = kernel(_sim.exit_code)
_advance, _observe, _law = ideal._advance, ideal._observe, proposed_tick


@kernel
def flat_observation(f, thrust, out):
    """`_observe`'s (fields, thrust) as FLAT_OBS floats into out: the Observation's fields
    t_s ... longitude_deg in order (d_true and accel_body_mps2 three each), then thrust_n,
    as `flatten` lays them out (written out for the compiler, which indexes a tuple of
    floats and 3-tuples by constants only; `check_flat_layout` holds the two together at
    import)."""
    out[0], out[1], out[2], out[3], out[4], out[5] = f[0], f[1], f[2], f[3], f[4], f[5]
    out[6], out[7], out[8], out[9], out[10] = f[6], f[7], f[8], f[9], f[10]
    out[11], out[12], out[13] = f[11][0], f[11][1], f[11][2]
    out[14], out[15], out[16], out[17] = f[12], f[13], f[14], f[15]
    out[18], out[19], out[20], out[21] = f[16], f[17], f[18], f[19]
    out[22], out[23], out[24] = f[20][0], f[20][1], f[20][2]
    out[25], out[26], out[27] = f[21], f[22], thrust


@kernel
def flat_diagnostics(d, out):
    """`tick_diagnostics`' tuple as N_DIAG floats into out, in its order."""
    out[0], out[1], out[2] = d[0], d[1], d[2]
    for c in range(3):
        out[3 + c], out[6 + c], out[9 + c] = d[3][c], d[4][c], d[5][c]
    out[12], out[13], out[14], out[15] = d[6][0], d[6][1], d[7], d[8]


@kernel
def aircraft_command(i, lst, lpar, llaw, gamma_cmd, v_cmd, res, scale, obs, cmd, kk, dg):
    """The law at obs[i] (tick kk) plus the residual: cmd[i] = (elevator, throttle), and
    its diagnostics into dg[i] (flat_diagnostics) when dg has columns."""
    o = obs[i]
    u0, thr, diag = _law(lst[i], lpar[i], llaw[i], o[0], o[1], o[2], o[4], o[6], o[7],
                         o[8], gamma_cmd[kk], v_cmd[kk])
    cmd[i, 0] = u0 + scale[i, 0] * res[i, 0]
    cmd[i, 1] = thr + scale[i, 1] * res[i, 1]
    if dg.shape[1] > 0:
        flat_diagnostics(diag, dg[i])


@kernel
def aircraft_tick(i, st, par, flt, wnd, wind, m, chg_step, chg_flt, chg_next, lst, lpar, llaw,
                  gamma_cmd, v_cmd, res, scale, lim, alive, k, obs, cmd, code, obsf, dg):
    """One control tick of aircraft i (alive[i] != 0), in place: the law at obs[i] (tick
    k[i]), the command, m plant steps, the observation of tick k[i] + 1 and its Envelope
    check. Arguments: `batch_tick`'s."""
    n_chg = chg_step.shape[1]
    kk = k[i]
    o = obs[i]
    aircraft_command(i, lst, lpar, llaw, gamma_cmd, v_cmd, res, scale, obs, cmd, kk, dg)
    de = cmd[i, 0]
    th = cmd[i, 1]
    if not (math.isfinite(de) and math.isfinite(th)):
        code[i] = 1
        alive[i] = 0
        return
    sti, pari, flti, wndi = st[i], par[i], flt[i], wnd[i]
    for j in range(m):
        s = kk * m + j
        while chg_next[i] < n_chg and chg_step[i, chg_next[i]] <= s:
            for c in range(flti.shape[0]):
                flti[c] = chg_flt[i, chg_next[i], c]
            chg_next[i] += 1
        for c in range(6):
            wndi[c] = wind[i, s, c]
        _advance(sti, pari, flti, wndi, de, th)
    f, _thrust = _observe(sti, pari, wndi, de)
    o[0], o[1], o[2], o[3], o[4] = f[1], f[2], f[3], f[4], f[5]
    o[5], o[6], o[7], o[8] = f[6], f[8], f[9], f[10]
    if obsf.shape[1] > 0:
        flat_observation(f, _thrust, obsf[i])
    k[i] = kk + 1
    c = _exit_code(f[1], f[2], f[3], f[4], f[5], f[6], False, lim[0], lim[1], lim[2],
                   lim[3], lim[4], lim[5], f[20][2], lim[6], lim[7])
    code[i] = c
    if c != 0 or (kk + 1) * m >= wind.shape[1]:    # out of the envelope, or the end
        alive[i] = 0


@kernel
def batch_tick(st, par, flt, wnd, wind, m, chg_step, chg_flt, chg_next, lst, lpar, llaw,
               gamma_cmd, v_cmd, res, scale, lim, alive, k, obs, cmd, code, obsf, dg):
    """One control tick of every live aircraft i (alive[i] != 0), in place. st, par, flt,
    wnd: the ideal plant's ST, PAR, FLT, WND vectors per aircraft (n, .); wind (n, steps,
    6): the WND values at each plant step; chg_step (n, C) / chg_flt (n, C, 10): the plant
    step of each fault change and the FLT vector from then on, chg_next (n,) the next one;
    lst, lpar, llaw: the law's state, parameters and gains records per aircraft
    (ftcbed.controller.record arrays, as the controller holds one of each); gamma_cmd,
    v_cmd (ticks,): the reference;
    res (n, 2) the residual, scale (n, 2) its scale; lim: the Envelope's limits; k (n,) the
    tick of each aircraft; obs (n, 9) OBS_COLUMNS at tick k (in: the law's input; out: the
    next tick's), cmd (n, 2) the commands flown, code (n,) the exit code (0: flying);
    obsf (n, FLAT_OBS) the whole observation at tick k (flat_observation) and dg (n,
    N_DIAG) the law's diagnostics of its last tick, kept only when they have columns
    (else (n, 0))."""
    for i in range(st.shape[0]):
        if alive[i] != 0:
            aircraft_tick(i, st, par, flt, wnd, wind, m, chg_step, chg_flt, chg_next, lst,
                          lpar, llaw, gamma_cmd, v_cmd, res, scale, lim, alive, k, obs, cmd,
                          code, obsf, dg)


@kernel
def batch_run(st, par, flt, wnd, wind, m, chg_step, chg_flt, chg_next, lst, lpar, llaw,
              gamma_cmd, v_cmd, res, scale, lim, alive, k, obs, cmd, code, obsf, dg, ticks,
              log, full):
    """Up to `ticks` control ticks of every live aircraft with the residual res held, in
    one call: aircraft after aircraft (each flies its ticks while its state is in cache),
    each tick `aircraft_tick`, so aircraft i ends as after `ticks` calls of `batch_tick`.
    log (n, L, 11), L = 0 or more than the last tick: when L > 0, row k[i] of aircraft i
    gets OBS_COLUMNS at tick k[i] and the commands (2) flown from it (NaN: not flown).
    full (n, L, FULL), L = 0 or more than the last tick (obsf, dg with columns): row k of
    aircraft i gets its whole observation (FLAT_OBS floats), the command (2) and the
    law's diagnostics (N_DIAG) of every tick it recorded, the law evaluated once more at
    the tick it ended on (as the flight loop records its last row). Arguments otherwise
    `batch_tick`'s."""
    keep = log.shape[1] > 0
    whole = full.shape[1] > 0
    for i in range(st.shape[0]):
        for _ in range(ticks):
            if alive[i] == 0:
                break
            kk = k[i]
            if keep:
                for c in range(9):
                    log[i, kk, c] = obs[i, c]
            if whole:
                for c in range(FLAT_OBS):
                    full[i, kk, c] = obsf[i, c]
            aircraft_tick(i, st, par, flt, wnd, wind, m, chg_step, chg_flt, chg_next, lst,
                          lpar, llaw, gamma_cmd, v_cmd, res, scale, lim, alive, k, obs, cmd,
                          code, obsf, dg)
            if keep:
                log[i, kk, 9], log[i, kk, 10] = cmd[i, 0], cmd[i, 1]
                if alive[i] == 0 and k[i] > kk:
                    for c in range(9):
                        log[i, kk + 1, c] = obs[i, c]
            if whole:
                _full_row(full, i, kk, cmd, dg)
                if alive[i] == 0 and k[i] > kk:     # the row it ended on: the law once more
                    for c in range(FLAT_OBS):
                        full[i, kk + 1, c] = obsf[i, c]
                    aircraft_command(i, lst, lpar, llaw, gamma_cmd, v_cmd, res, scale, obs,
                                     cmd, kk + 1, dg)
                    _full_row(full, i, kk + 1, cmd, dg)


@kernel
def _full_row(full, i, kk, cmd, dg):
    """The command and diagnostics of aircraft i's tick kk into its `full` row."""
    full[i, kk, FLAT_OBS], full[i, kk, FLAT_OBS + 1] = cmd[i, 0], cmd[i, 1]
    for c in range(N_DIAG):
        full[i, kk, FLAT_OBS + 2 + c] = dg[i, c]


def case_refusal(scenario) -> str | None:
    """Why the batch cannot fly this case of a batch's scenario (one line naming the
    key), None if it can: sensors, a wind shear, a varying fault, more than MAX_CHANGES
    changes of the fault state. What IdealBatch itself refuses (another plant or law, a
    servo) it says when built."""
    if scenario.sensors is not None:
        return "sensors: the batch flies without sensor models"
    if scenario.wind.shear is not None:
        return "wind.shear: the batch samples the wind by time only"
    schedule = FaultSchedule(scenario.faults)
    if schedule.varying_intervals():
        return "faults: the batch holds step faults only (no ramp, intermittent)"
    if len(schedule.change_times()) > MAX_CHANGES:
        return f"faults: at most {MAX_CHANGES} changes of the fault state"
    return None


class IdealBatch:
    """n aircraft of one scenario on the ideal model (see the module docstring).
    scenario: an ftcbed.scenario.schema.Scenario (its plant section's ideal-model settings,
    controller, reference, envelope, rates and duration); residual_scale as Residual-v0's."""

    def __init__(self, scenario, n: int, *, residual_scale: float = 0.25, threads: int = 1):
        if n < 1:
            raise ValueError("n: at least one aircraft")
        self.scenario, self.n, self.threads = scenario, int(n), max(1, int(threads))
        flight = assemble(dataclasses.replace(scenario, faults=()), "ideal")
        plant, ctrl = flight.plant, flight.controller
        if getattr(ctrl, "tick_name", None) != "proposed_tick":
            raise ValueError(f"controller: the batch flies the paper's law (proposed), not "
                             f"{ctrl.name!r}")
        if not hasattr(plant, "_st"):
            el = scenario.plant.actuators.elevator
            given = el.tau_s is not None or el.rate_limit_deg_s is not None
            key, whose = (("plant.actuators.elevator", "the scenario's (plant.actuators.elevator)")
                          if given else ("plant.aircraft", f"the {scenario.plant.aircraft}'s own"))
            raise ValueError(f"{key}: the batch flies the paper's model "
                             f"without a servo, and the ideal model of the "
                             f"{scenario.plant.aircraft} flies behind {whose} elevator servo "
                             "(docs/aircraft.md)")
        obs0 = plant.reset(flight.initial, scenario.seed)
        ctrl.reset()
        self.m = int(round(scenario.sim_rate_hz / scenario.control_rate_hz))
        self.n_ticks = int(round(scenario.duration_s * scenario.control_rate_hz))
        self.n_steps = self.n_ticks * self.m
        self.heading = (math.cos(flight.initial.heading_rad), math.sin(flight.initial.heading_rad))
        self.envelope = flight.envelope
        self.lim = np.array(flight.envelope.limits(), dtype=np.float64)
        t = np.arange(self.n_ticks + 1) / scenario.control_rate_hz
        refs = [flight.reference(float(x)) for x in t]
        self.gamma_cmd = np.array([r.gamma_cmd_rad for r in refs])
        self.v_cmd = np.array([r.airspeed_cmd_mps for r in refs])
        self.t_steps = np.arange(self.n_steps) / scenario.sim_rate_hz
        af = plant.af
        half = 0.5 * (af.elevator_max_rad - af.elevator_min_rad)
        self.scale0 = (float(residual_scale) * half, float(residual_scale) * 0.5)
        # the templates every aircraft starts from (the plant after reset, the law after reset)
        self._st0 = np.array(plant._st, dtype=np.float64)
        self._par0 = np.array(plant._par, dtype=np.float64)
        self._flt0 = np.array(ideal.fault_vector(_sim.NOMINAL), dtype=np.float64)
        # the law's records as the controller holds them after reset (item 0 of record
        # arrays: structured arrays when compiled, lists of records in Python)
        self._lst0, self._lpar0, self._llaw0 = ctrl._st, ctrl._p, ctrl._law
        self._obs0 = np.array([getattr(obs0, c) for c in OBS_COLUMNS], dtype=np.float64)
        self._obsf0 = flat_of(obs0)
        self._ned0 = np.array(obs0.wind_ned_mps, dtype=np.float64)
        self._obs0_full = obs0
        N = self.n
        self.st = np.tile(self._st0, (N, 1))
        self.par = np.tile(self._par0, (N, 1))
        self.flt = np.tile(self._flt0, (N, 1))
        self.wnd = np.zeros((N, 6))
        self.wind = np.zeros((N, self.n_steps, 6))
        self.chg_step = np.full((N, MAX_CHANGES), np.iinfo(np.int64).max, dtype=np.int64)
        self.chg_flt = np.zeros((N, MAX_CHANGES, self._flt0.size))
        self.chg_next = np.zeros(N, dtype=np.int64)
        self.lst = self._records(self._lst0)
        self.lpar = self._records(self._lpar0)
        self.llaw = self._records(self._llaw0)
        self.res = np.zeros((N, 2))
        self.scale = np.tile(np.array(self.scale0), (N, 1))
        self.alive = np.zeros(N, dtype=np.int64)
        self.k = np.zeros(N, dtype=np.int64)
        self.obs = np.tile(self._obs0, (N, 1))
        self.cmd = np.zeros((N, 2))
        self.code = np.zeros(N, dtype=np.int64)
        self.obsf = np.tile(self._obsf0, (N, 1))
        self.dg = np.zeros((N, N_DIAG))
        self.faults = [None] * N
        self.cases: list = [None] * N
        #: wall-clock seconds spent in prepare, start, tick and run (each record's share:
        #: busy_s / n)
        self.busy_s = 0.0

    def prepare(self, scenario, wind_field=None) -> tuple:
        """The arrays of one case (its wind at every plant step, its fault changes), to
        start several aircraft on (`start`) without realising its wind again. wind_field:
        the case's realised field (None: realised here from the scenario)."""
        t0 = time.perf_counter()
        why = case_refusal(scenario)
        if why is not None:
            raise ValueError(why)
        schedule = FaultSchedule(scenario.faults)
        field = scenario_wind_field(scenario) if wind_field is None else wind_field
        ser = field.series(self.t_steps)
        w, pd = ser["wind_ned_mps"], ser["paper_delta"]
        wi = np.empty((self.n_steps, 6))
        ch, sh = self.heading
        wi[:, ideal.W_X] = w[:, 0] * ch + w[:, 1] * sh      # as IdealPlant._hold
        wi[:, ideal.W_UP] = -w[:, 2]
        wi[:, ideal.W_QG] = ser["gust_pqr_rad_s"][:, 1]
        wi[:, ideal.W_DGAMMA], wi[:, ideal.W_DALPHA], wi[:, ideal.W_DQ] = pd.T
        times = schedule.change_times()
        rate = scenario.sim_rate_hz
        steps = np.full(MAX_CHANGES, np.iinfo(np.int64).max, dtype=np.int64)
        flts = np.zeros((MAX_CHANGES, self._flt0.size))
        states = [_sim.NOMINAL]                    # the fault state before each change
        for c, tc in enumerate(times):
            s = max(0, int(math.floor(tc * rate)) - 2)
            while not tc <= s / rate + 1e-12:      # the loop's test at step start s / rate
                s += 1
            steps[c] = s
            states.append(schedule.state_at(s / rate))
            flts[c] = ideal.fault_vector(states[-1])
        self.busy_s += time.perf_counter() - t0
        return wi, steps, flts, schedule, ser, states

    def start(self, i: int, case) -> None:
        """Aircraft i starts the flight of `case`: a scenario (this batch's scenario with
        another seed and faults) or what `prepare` made of one; plant and law reset."""
        case = case if isinstance(case, tuple) else self.prepare(case)
        t0 = time.perf_counter()
        wi, steps, flts, schedule = case[:4]
        self.cases[i] = case
        self.wind[i], self.chg_step[i], self.chg_flt[i] = wi, steps, flts
        self.chg_next[i] = 0
        self.st[i], self.par[i], self.flt[i] = self._st0, self._par0, self._flt0
        self.wnd[i] = 0.0
        self.lst[i] = self._record(self._lst0)
        self.obs[i] = self._obs0
        self.obsf[i] = self._obsf0
        self.k[i], self.code[i], self.alive[i] = 0, 0, 1
        self.res[i] = 0.0
        self.faults[i] = schedule
        self.busy_s += time.perf_counter() - t0

    def _args(self, full: bool = False) -> tuple:
        return (self.st, self.par, self.flt, self.wnd, self.wind, self.m, self.chg_step,
                self.chg_flt, self.chg_next, self.lst, self.lpar, self.llaw, self.gamma_cmd,
                self.v_cmd, self.res, self.scale, self.lim, self.alive, self.k, self.obs,
                self.cmd, self.code) + ((self.obsf, self.dg) if full else (_NONE, _NONE))

    def _call(self, fn, args: tuple) -> None:
        """fn(*args) on all aircraft: in one call, or with threads > 1 on that many
        contiguous blocks of aircraft in parallel (the kernels release the GIL)."""
        if self.threads == 1 or self.n < 2 * self.threads:
            fn(*args)
            return
        pool = getattr(self, "_pool", None)
        if pool is None:
            pool = self._pool = ThreadPoolExecutor(self.threads)
        bounds = np.linspace(0, self.n, self.threads + 1).astype(int)
        jobs = [pool.submit(fn, *[a if j in _SHARED else a[lo:hi]
                                  for j, a in enumerate(args)])
                for lo, hi in zip(bounds[:-1], bounds[1:])]
        for j in jobs:
            j.result()

    def tick(self, residual=None) -> None:
        """One control period of every live aircraft; residual (n, 2) in [-1, 1] (None:
        zero). Afterwards obs, cmd, code, k and alive describe the new tick."""
        t0 = time.perf_counter()
        self._set_residual(residual)
        self._call(batch_tick, self._args())
        self.busy_s += time.perf_counter() - t0

    def run(self, ticks: int | None = None, residual=None, log: bool = False,
            full: bool = False):
        """Up to `ticks` control periods (None: to the end) of every live aircraft with
        `residual` (n, 2) held (None: zero), in one compiled call per block of aircraft
        (`batch_run`): the same flights as that many `tick` calls, without a return to
        Python between ticks (no agent in the loop: campaigns, benchmarks). log: return
        (n, n_ticks + 1, 11) with OBS_COLUMNS and the commands per tick (see `batch_run`;
        rows before the aircraft's current tick or after its end NaN); else None. full:
        return (n, n_ticks + 1, FULL) with every recorded row's whole observation, command
        and diagnostics (`batch_run`'s `full`; `record` makes an aircraft's Record of it)
        instead; both: (log, full)."""
        t0 = time.perf_counter()
        self._set_residual(residual)
        ticks = self.n_ticks if ticks is None else int(ticks)
        out = np.full((self.n, self.n_ticks + 1 if log else 0, 11), np.nan)
        whole = np.full((self.n, self.n_ticks + 1 if full else 0, FULL), np.nan)
        self._call(batch_run, self._args(full) + (ticks, out, whole))
        self.busy_s += time.perf_counter() - t0
        if full:
            return (out, whole) if log else whole
        return out if log else None

    def record(self, i: int, full, flight, spool_dir=None):
        """The `ftcbed.flight.record.Record` of aircraft i's flight (ended), as
        `flight.fly()` records it, bit for bit: `full` is `run(full=True)`'s, flight the
        case's ftcbed.flight.assemble.Flight (the scenario aircraft i was started on), its
        stepper's columns filled from the batch's rows (ftcbed.flight.simulate.
        FlightStepper.record_ticks) and finished as a flown flight is. None: a flight
        the batch cannot end as the loop does (its last command not finite at the
        duration), to fly alone. Its meta.wall_time_s (and so metrics.json's wall time and
        real-time factor) is the aircraft's share of the batch, busy_s / n, plus the time
        of this call."""
        status = self.status(i)
        if status is None:
            raise ValueError(f"aircraft {i} has not ended")
        n_rows = int(self.k[i]) + 1
        rows = full[i, :n_rows]
        if status is _sim.ExitStatus.COMPLETED and not np.isfinite(
                rows[-1, FLAT_OBS:FLAT_OBS + 2]).all():
            return None
        sc = flight.scenario
        stepper = _sim.FlightStepper(
            flight.plant, flight.reference, flight.wind_field, flight.faults, flight.initial,
            sim_rate_hz=sc.sim_rate_hz, control_rate_hz=sc.control_rate_hz,
            duration_s=sc.duration_s, envelope=flight.envelope, seed=sc.seed,
            sensors=flight.sensors, spool_dir=spool_dir)
        stepper.reset()
        stepper.t0 -= self.busy_s / self.n       # the stepper's clock: the share, then this
        stepper.record_ticks(self._ticks(i, rows, flight), n_rows, status)
        return flight.finished(stepper.finish(controller=flight.controller,
                                              context=flight.context))

    def _ticks(self, i: int, rows, flight) -> "_Ticks":
        """Aircraft i's recorded rows as one tick whose attributes hold every row."""
        n = len(rows)
        _, steps, _, _, ser, states = self.cases[i]
        k = np.arange(n)
        # the wind and fault state of tick k > 0 are those of the last plant step of tick
        # k - 1 (step k m - 1); tick 0 has the wind at t = 0 and no fault yet
        widx = np.maximum(k * self.m - 1, 0)
        fidx = np.searchsorted(steps[:len(states) - 1], k * self.m - 1, side="right")
        wind = _Picked(ser, widx)
        ned = np.array(wind.wind_ned_mps)          # the plant reports the wind it holds
        ned[0] = self._ned0
        obs = new_observation(*_unflatten(rows[:, :FLAT_OBS - 1], self._obs0_full), ned, rows[:, FLAT_OBS - 1],
                              False, {})
        cmd = new_command(rows[:, FLAT_OBS], rows[:, FLAT_OBS + 1])
        d = rows[:, FLAT_OBS + 2:]
        diag = flight.controller.diagnostics_of(
            (d[:, 0], d[:, 1], d[:, 2], d[:, 3:6], d[:, 6:9], d[:, 9:12], d[:, 12:14],
             d[:, 14], d[:, 15]))
        t = k / self.scenario.control_rate_hz
        ref = _Stacked([flight.reference(float(x)) for x in t])
        return _Ticks(t, obs, obs, cmd, diag, ref, wind, _Stacked(states, fidx))

    def _set_residual(self, residual) -> None:
        if residual is not None:
            np.clip(residual, -1.0, 1.0, out=self.res)
        else:
            self.res[:] = 0.0

    def _records(self, one):
        """n copies of item 0 of a record array `one` (either form)."""
        if isinstance(one, np.ndarray):
            return np.repeat(one[:1], self.n)
        return [copy.deepcopy(one[0]) for _ in range(self.n)]

    @staticmethod
    def _record(one):
        """A fresh copy of item 0 of `one`, to assign to an item of `_records`."""
        if isinstance(one, np.ndarray):
            return one[0]
        return copy.deepcopy(one[0])

    def status(self, i: int):
        """The ExitStatus of aircraft i (None while it flies; COMPLETED at the duration)."""
        if self.code[i]:
            return _sim.EXIT_CODES[int(self.code[i])]
        return _sim.ExitStatus.COMPLETED if self.k[i] >= self.n_ticks else None

    def __getstate__(self):
        state = dict(self.__dict__)
        state.pop("_pool", None)
        return state


_NONE = np.zeros((0, 0))       # obsf / dg when the whole rows are not kept
#: the Observation fields `_observe` gives, in order (its first 23: t_s ... longitude_deg)
_FIELDS = tuple(f.name for f in dataclasses.fields(Observation))[:23]


def flatten(fields, thrust_n: float) -> np.ndarray:
    """`_observe`'s (fields, thrust) as flat floats: each field in order (a tuple its
    items), then thrust_n (N). The layout `flat_observation` writes and `_unflatten` reads."""
    vals: list = []
    for v in fields:
        vals.extend(v) if isinstance(v, tuple) else vals.append(v)
    return np.array(vals + [thrust_n], dtype=np.float64)


def flat_of(o: Observation) -> np.ndarray:
    """An Observation as `flat_observation` writes one (FLAT_OBS floats)."""
    return flatten([getattr(o, name) for name in _FIELDS], o.thrust_n)


def check_flat_layout(cls=Observation, n_fields: int = len(_FIELDS)) -> None:
    """ValueError unless `flat_observation` lays out the first n_fields fields of the
    dataclass cls (an Observation) and the thrust as `flatten` does, in FLAT_OBS floats:
    each field given a distinct value (a tuple field, as its default, distinct items)."""
    fields, c = [], 1.0
    for fl in dataclasses.fields(cls)[:n_fields]:
        w = len(fl.default) if isinstance(fl.default, tuple) else 0
        fields.append(tuple(c + j for j in range(w)) if w else c)
        c += max(w, 1)
    want = flatten(fields, c)
    got = np.full(FLAT_OBS, np.nan)
    py = getattr(flat_observation, "py_func", flat_observation)
    try:
        py(tuple(fields), c, got)
    except (IndexError, TypeError, ValueError) as e:
        raise ValueError(f"flat_observation: does not fit the {cls.__name__} fields "
                         f"({type(e).__name__}: {e}); write it out again from the dataclass") \
            from None
    if want.size != FLAT_OBS or not np.array_equal(got, want):
        raise ValueError(f"flat_observation: its layout ({FLAT_OBS} floats) is not the "
                         f"{cls.__name__} fields' ({want.size}, `flatten`); write it out again "
                         "from the dataclass")


check_flat_layout()


def _unflatten(a, like: Observation) -> list:
    """`_FIELDS` of flat observations (rows of a, without thrust) as arrays over the rows,
    (n,) for a float of `like`, (n, w) for a tuple of w."""
    out, c = [], 0
    for name in _FIELDS:
        v = getattr(like, name)
        w = len(v) if isinstance(v, tuple) else 1
        out.append(a[:, c] if not isinstance(v, tuple) else a[:, c:c + w])
        c += w
    return out


class _Ticks:
    """A tick (ftcbed.flight.simulate._Tick's attributes) whose values hold every row."""

    def __init__(self, t, obs, seen, cmd, diag, ref, wind, fault):
        self.t, self.obs, self.seen, self.cmd = t, obs, seen, cmd
        self.diag, self.ref, self.wind, self.fault = diag, ref, wind, fault


class _Picked:
    """Rows idx of a mapping of arrays (a wind field's series) as attributes."""

    def __init__(self, arrays, idx):
        self._a, self._idx = arrays, idx

    def __getattr__(self, name):
        try:
            return self._a[name][self._idx]
        except KeyError:
            raise AttributeError(name) from None


class _Stacked:
    """The attributes of objs[idx[k]] over the rows k (idx None: objs row by row)."""

    def __init__(self, objs, idx=None):
        self._objs, self._idx = objs, idx

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)
        v = np.array([getattr(o, name) for o in self._objs], dtype=np.float64)
        return v if self._idx is None else v[self._idx]
