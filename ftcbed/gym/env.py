"""`FlightEnv`: one scenario's flight as a Gymnasium environment, stepped by an agent.

    import gymnasium, ftcbed.gym
    env = gymnasium.make("ftcbed/Flight-v0", scenario="scenarios/paper-calm.yaml", plant="ideal")
    env = gymnasium.make("ftcbed/Residual-v0", scenario=..., plant="jsbsim",
                         faults={"onset_s": [5, 15], "kinds": [{"kind": "effectiveness",
                                                                "magnitude": [0.3, 0.9]}]})

The flight is the one `simulate` flies: ftcbed.flight.assemble builds it and the agent drives
its `ftcbed.flight.simulate.FlightStepper`, one control period per `step`. With mode
"residual" and a zero action the episode's record is the scenario's record bit for bit.

Action (Box [-1, 1], float64), one entry per channel (`action_channels`: elevator first,
then throttle, aileron, rudder, engine[i], or "all" the plant takes): mode "direct": each
mapped onto its travel; mode "residual": the base law's command plus action x
residual_scale x half the travel. Observation (Box, float64): the record columns named in
`observation` (OBSERVATION_DEFAULT). Reward: `ftcbed.flight.reward`. Termination: the
scenario's Envelope (or a non-finite command); truncation at duration_s. reset(seed) draws
the episode's seed and, with `faults=`, its faults. Pickling replays the actions since
reset. The details: docs/rl.md ("How ftcbed/gym/env.py works").
"""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING, Mapping

import gymnasium
import numpy as np

from ftcbed.campaign.fault_suite import SuiteSpec, check_onsets, generate, draw_case
from ftcbed.controller.base import NO_DIAGNOSTICS
from ftcbed.fdm.faults import FaultEvent
from ftcbed.fdm.plant import new_command
from ftcbed.flight.record import COLUMN_BY_NAME
from ftcbed.flight.reward import RewardTerms, reward_terms
from ftcbed.flight.simulate import ExitStatus, FlightStepper
from ftcbed.plants import PlantSetup, build_plant, capabilities_of
from ftcbed.scenario.config import _Tree, from_data
from ftcbed.scenario.schema import Scenario, load_scenario

if TYPE_CHECKING:                    # imported where used (the start-up budget)
    from ftcbed.flight.assemble import Flight
    from ftcbed.flight.simulate import FlightStepper

#: the observation's record columns by default
OBSERVATION_DEFAULT = ("gamma_rad", "alpha_rad", "q_rad_s", "theta_rad", "airspeed_mps",
                       "elevator_rad", "throttle", "gamma_cmd_rad", "airspeed_cmd_mps")
MODES = ("direct", "residual")
#: the longitudinal action channels every plant takes (elevator first, always)
CHANNELS = ("elevator", "throttle")
#: the lateral channels, where the plant takes them (ftcbed.fdm.plant.LATERAL_COMMANDS)
LATERAL_CHANNELS = ("aileron", "rudder")
#: what `info` holds: "full" (t_s, episode_seed, fault, fault_events, gamma_cmd_rad,
#: tracking_error_rad; after a step reward_terms, t_s_before, exit_status at the end) or
#: "minimal" (t_s; exit_status at the end): a vector env aggregates every key of every
#: sub-environment's info in its parent process at each step (docs/rl.md: its cost)
INFO_LEVELS = ("full", "minimal")


def _scenario(scenario):
    if isinstance(scenario, Scenario):
        return scenario
    return load_scenario(Path(scenario))


def fault_distribution(faults):
    """A fault-suite mapping (or SuiteSpec) -> SuiteSpec; None stays None. ConfigError
    naming the key for a bad one (the campaign file's parser)."""
    if faults is None:
        return None
    if isinstance(faults, SuiteSpec):
        return faults
    data = dict(faults)
    data.setdefault("n", 1)
    return from_data(SuiteSpec, data, _Tree("<ftcbed.gym faults>"), ("faults",))


def action_channels(channels, scenario, plant: str | None) -> tuple[str, ...]:
    """The action's channels, checked against what the plant takes: "elevator" first, then
    any of "throttle", "aileron", "rudder" (LATERAL_COMMANDS) and "engine[i]" (one throttle
    per engine, every engine, ENGINE_COMMANDS; not with "throttle"); or "all": every
    channel the plant takes (engine[i] for a multi-engine aircraft, else throttle).
    ValueError naming the channel otherwise."""
    if channels == "all" or (not isinstance(channels, str) and set(channels) - set(CHANNELS)):
        caps, n_eng = _plant_commands(scenario, plant)
    else:
        caps, n_eng = frozenset(), 1
    if channels == "all":
        out = ["elevator"] + ([f"engine[{i}]" for i in range(n_eng)]
                              if "engine_commands" in caps and n_eng > 1 else ["throttle"])
        if "lateral_commands" in caps:
            out += list(LATERAL_CHANNELS)
        return tuple(out)
    channels = (channels,) if isinstance(channels, str) else tuple(channels)
    engines = tuple(f"engine[{i}]" for i in range(n_eng))
    known = CHANNELS + LATERAL_CHANNELS + engines
    if not channels or channels[0] != "elevator" or len(set(channels)) != len(channels):
        raise ValueError(f"channels: 'elevator' first, each channel once, got {channels!r}")
    for c in channels:
        if c not in known and not c.startswith("engine["):
            raise ValueError(f"channels: unknown {c!r} ({', '.join(CHANNELS + LATERAL_CHANNELS)}"
                             f", engine[i], or 'all')")
        if c in LATERAL_CHANNELS and "lateral_commands" not in caps:
            raise ValueError(f"channels: the {plant or scenario.plant.name} plant takes no "
                             f"{c} command for this aircraft (lateral commands: the JSBSim "
                             "plant's native aircraft)")
        if c.startswith("engine[") and (c not in engines or "engine_commands" not in caps):
            raise ValueError(f"channels: {c!r}: the plant takes "
                             + (f"engine[0] ... engine[{n_eng - 1}]" if "engine_commands" in caps
                                else "no per-engine throttle"))
    given = [c for c in channels if c.startswith("engine[")]
    if given and (set(given) != set(engines) or "throttle" in channels):
        raise ValueError(f"channels: one engine[i] per engine ({', '.join(engines)}), "
                         "without 'throttle'")
    return channels


def _plant_commands(scenario, plant: str | None) -> tuple[frozenset, int]:
    """(capabilities, engines) of the plant the scenario builds (built to ask; not reset)."""
    name = plant or scenario.plant.name
    p = build_plant(name, PlantSetup(scenario.plant.aircraft, scenario.sim_rate_hz, None,
                                     scenario.plant))
    return frozenset(capabilities_of(p, name)), int(getattr(p, "n_engines", 1))


def _column_reader(name: str):
    """(head, attribute) a record column is read from in the tick: obs -> the measured
    Observation `seen`, ref, fault. ValueError for a column an observation cannot hold."""
    c = COLUMN_BY_NAME.get(name)
    ok = c is not None and c.width == 1 and isinstance(c.path, str) and \
        c.path.split(".")[0] in ("obs", "ref", "fault")
    if not ok:
        allowed = [k for k, v in COLUMN_BY_NAME.items() if v.width == 1 and isinstance(v.path, str)
                   and v.path.split(".")[0] in ("obs", "ref", "fault")]
        raise ValueError(f"observation: {name!r} is not a scalar record column of the plant, "
                         f"reference or fault state ({', '.join(allowed)})")
    head, _, attr = c.path.partition(".")
    return ("seen" if head == "obs" else head), attr


class FlightEnv(gymnasium.Env):
    """See the module docstring. Arguments: scenario (path or Scenario), plant (name or
    None: the scenario's), mode ("direct" or "residual"), base (the residual's law name),
    channels (`action_channels`; direct mode without throttle holds the trim throttle), observation (record column names), faults (fault-suite mapping,
    None: the scenario's faults), reward (RewardTerms or its keyword mapping; None: the
    scenario's `reward:` section, or the defaults without one),
    residual_scale (fraction of half the travel per unit action), duration_s (None: the
    scenario's), record (keep the episode's Record: `flight_record()`), info (INFO_LEVELS:
    how much `info` holds)."""

    metadata = {"render_modes": []}

    def __init__(self, scenario, plant: str | None = None, *, mode: str = "direct",
                 base: str = "proposed", channels=("elevator",), observation=OBSERVATION_DEFAULT,
                 faults: Mapping | None = None, reward: RewardTerms | Mapping | None = None,
                 residual_scale: float = 0.25, duration_s: float | None = None,
                 record: bool = False, info: str = "full"):
        self._args = dict(scenario=scenario, plant=plant, mode=mode, base=base,
                          channels=channels, observation=observation, faults=faults,
                          reward=reward, residual_scale=residual_scale, duration_s=duration_s,
                          record=record, info=info)
        if mode not in MODES:
            raise ValueError(f"mode: unknown {mode!r} ({', '.join(MODES)})")
        if info not in INFO_LEVELS:
            raise ValueError(f"info: unknown {info!r} ({', '.join(INFO_LEVELS)})")
        self.info_level = info
        sc = _scenario(scenario)
        channels = action_channels(channels, sc, plant)
        if faults is not None:             # the distribution replaces the scenario's faults
            sc = dataclasses.replace(sc, faults=())
        if duration_s is not None:
            try:
                sc = dataclasses.replace(sc, duration_s=float(duration_s))
            except ValueError as exc:      # the scenario's own events must fit the episode
                raise ValueError(f"duration_s={duration_s}: {exc} (the scenario's reference "
                                 "segments and faults must start before the episode ends)") \
                    from None
        self.scenario, self.plant_name, self.mode, self.base = sc, plant, mode, base
        self.channels = channels
        self.readers = tuple(_column_reader(n) for n in observation)
        self.observation_names = tuple(observation)
        self.suite = fault_distribution(faults)
        self._cases = None
        if self.suite is not None:
            check_onsets(self.suite, sc.duration_s)
            fixed = isinstance(faults, Mapping) and "n" in faults
            self._cases = generate(self.suite, sc.duration_s) if fixed else None
        self.terms = reward_terms(reward if reward is not None else sc.reward)
        self.residual_scale = float(residual_scale)
        self.keep_record = record
        self._throttle_index = channels.index("throttle") if "throttle" in channels else None
        eng = [i for i, c in enumerate(channels) if c.startswith("engine[")]
        self._engine_index = tuple(eng) if eng else None
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (len(channels),), np.float64)
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (len(observation),),
                                                      np.float64)
        self.stepper: FlightStepper | None = None
        self.flight: Flight | None = None
        self._actions: list = []
        self._episode_seed: int | None = None

    # -- the episode ----------------------------------------------------------------
    def episode_scenario(self, episode_seed: int):
        """The scenario flown in the episode of this seed: the scenario's seed replaced by
        it and, with a fault distribution, the faults drawn from it."""
        sc = dataclasses.replace(self.scenario, seed=int(episode_seed))
        if self.suite is not None:
            rng = np.random.default_rng([int(episode_seed), 0x6661756C74])
            if self._cases is not None:
                events = self._cases[int(rng.integers(len(self._cases)))]
            else:
                events = draw_case(rng, self.suite, sc.duration_s)
            sc = dataclasses.replace(sc, faults=tuple(FaultEvent(**e) for e in events))
        return sc

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        episode_seed = int(self.np_random.integers(2 ** 31))
        return self._start(episode_seed)

    def _start(self, episode_seed: int):
        from ftcbed.flight.assemble import assemble  # lazy: start-up budget: loads jsbsim only when used
        sc = self.episode_scenario(episode_seed)
        flight = assemble(sc, self.plant_name, self.base if self.mode == "residual" else None)
        self.flight, self._episode_seed, self._actions = flight, episode_seed, []
        flight.controller.reset()
        self.stepper = FlightStepper(
            flight.plant, flight.reference, flight.wind_field, flight.faults, flight.initial,
            sim_rate_hz=sc.sim_rate_hz, control_rate_hz=sc.control_rate_hz,
            duration_s=sc.duration_s, envelope=flight.envelope, seed=sc.seed,
            sensors=flight.sensors)
        self.tick = self.stepper.reset()
        trim = flight.plant.trim_command()
        af = getattr(flight.plant, "af", None)
        lo, hi = af.elevator_min_rad, af.elevator_max_rad
        self._de_mid, self._de_half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        self._lateral = []          # (action index, mid, half) of aileron, rudder (or None)
        for name in LATERAL_CHANNELS:
            if name in self.channels:
                lo, hi = flight.plant.surface_travel_rad(name)
                self._lateral.append((self.channels.index(name), 0.5 * (lo + hi), 0.5 * (hi - lo)))
            else:
                self._lateral.append(None)
        self._trim = trim
        self._fault_seen, self._events = None, [e.to_dict() for e in flight.faults.events]
        self._prev_u = np.zeros(len(self.channels))
        self.status = None
        return self._observe(), self._info()

    def step(self, action):
        if self.stepper is None:
            raise gymnasium.error.ResetNeeded("step() before reset()")
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(len(self.channels)), -1.0, 1.0)
        self._actions.append(a.copy())
        tick, ctrl = self.tick, self.flight.controller
        diag = NO_DIAGNOSTICS
        status = None
        ith, ieng = self._throttle_index, self._engine_index
        if self.mode == "residual":
            try:
                base = ctrl.update(tick.t, tick.seen, tick.ref)
                de = base.elevator_cmd_rad + self.residual_scale * self._de_half * a[0]
                thr = base.throttle_cmd + (self.residual_scale * 0.5 * a[ith]
                                           if ith is not None else 0.0)
                engines = None if ieng is None else tuple(
                    float(base.throttle_cmd + self.residual_scale * 0.5 * a[i]) for i in ieng)
                diag = ctrl.diagnostics
            except (OverflowError, ZeroDivisionError, ValueError):
                status = ExitStatus.DIVERGED       # the base law blew up on a runaway state
        else:
            de = self._de_mid + self._de_half * a[0]
            thr = 0.5 * (a[ith] + 1.0) if ith is not None else self._trim.throttle_cmd
            engines = None if ieng is None else tuple(float(0.5 * (a[i] + 1.0)) for i in ieng)
        t = tick.t
        if status is None:
            ail, rud = (None if m is None else float(m[1] + m[2] * a[m[0]])
                        for m in self._lateral)
            if engines is not None:               # the shared throttle: the engines' mean
                thr = sum(engines) / len(engines)
            # Command(elevator, throttle, aileron, rudder, engine throttles)
            cmd = new_command(float(de), float(thr), ail, rud, engines)
            status = self.stepper.step(cmd, diag)
            if status is None and (self.stepper.outside_envelope() is not None
                                   or self.stepper.at_end()):
                # the next tick ends the flight (envelope or duration): its row recorded
                # with the command held
                status = self.stepper.step(cmd, diag)
        terminated = status is not None and status is not ExitStatus.COMPLETED
        truncated = status is ExitStatus.COMPLETED
        self.status = status
        parts = {k: float(v) for k, v in self.terms.terms(
            self.tick.obs.gamma_rad, self.tick.ref.gamma_cmd_rad, a, self._prev_u,
            self.scenario.control_rate_hz, terminated).items()}
        self._prev_u = a
        info = self._info()
        if self.info_level == "full":
            info["reward_terms"] = parts
            info["t_s_before"] = t
        if status is not None:
            info["exit_status"] = status.value
        return self._observe(), float(sum(parts.values())), terminated, truncated, info

    # -- what the agent sees ----------------------------------------------------------
    def _observe(self) -> np.ndarray:
        tick = self.tick
        return np.array([getattr(getattr(tick, h), a) for h, a in self.readers],
                        dtype=np.float64)

    def _info(self) -> dict:
        tick = self.tick
        if self.info_level == "minimal":
            return {"t_s": tick.t}
        f = tick.fault
        if f is not self._fault_seen:          # a new FaultState: its fields as a dict
            self._fault_seen = f
            self._fault_dict = {k.name: getattr(f, k.name) for k in dataclasses.fields(f)}
        return {"t_s": tick.t, "episode_seed": self._episode_seed,
                "fault": dict(self._fault_dict), "fault_events": self._events,
                "gamma_cmd_rad": tick.ref.gamma_cmd_rad,
                "tracking_error_rad": tick.obs.gamma_rad - tick.ref.gamma_cmd_rad}

    def flight_record(self):
        """The `ftcbed.flight.record.Record` of the episode so far (interrupted while it
        runs; its last row holds the episode's last command)."""
        if self.stepper is None:
            raise gymnasium.error.ResetNeeded("no episode yet")
        return self.stepper.finish(controller=self.flight.controller,
                                   context=self.flight.context)

    # -- pickling: rebuild and replay ---------------------------------------------------
    def __getstate__(self) -> dict:
        return {"args": self._args, "np_random": self._np_random,
                "episode_seed": self._episode_seed, "actions": list(self._actions)}

    def __setstate__(self, state: dict) -> None:
        self.__init__(**state["args"])
        if state["episode_seed"] is not None:
            self._start(state["episode_seed"])
            for a in state["actions"]:
                self.step(a)
        self._np_random = state["np_random"]


__all__ = ["FlightEnv", "INFO_LEVELS", "action_channels", "OBSERVATION_DEFAULT", "fault_distribution"]
