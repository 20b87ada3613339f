"""`WorkerVectorEnv`: num_envs Gymnasium environments in `workers` processes, each worker
holding a block of about num_envs / workers of them and stepping its whole block per
message (EnvPool's and SB3's SubprocVecEnv-with-several-envs-per-process design). The cost
of a process boundary (the pipe's round trip, pickling, the wake-up, Gymnasium's
per-environment messages and info aggregation in the parent) is paid once per worker and
vector step instead of once per environment; docs/rl.md gives the figures.

    envs = gymnasium.make_vec("ftcbed/Residual-v0", num_envs=16, workers=2, info="minimal",
                              scenario="scenarios/paper-calm.yaml", plant="jsbsim")
    envs = WorkerVectorEnv([lambda: FlightEnv(...)] * 16, workers=2)    # any Gymnasium envs

The results are those of Gymnasium's `AsyncVectorEnv` over the same env_fns (its default
shared memory) bit for bit: the autoreset modes (next-step by default, same-step, disabled
with reset(options={"reset_mask": ...})), the seeds (an int s seeds sub-environment i with
s + i), the infos (each worker aggregates its block with Gymnasium's own
`VectorEnv._add_info`; the parent joins the blocks in order), call / get_attr / set_attr.
The actions go to the workers through shared memory (a Box action space and an ndarray of
its dtype; other actions are pickled into the step message); the observations, rewards,
terminations and truncations come back through shared memory, and each worker's reply is
one pipe message a step: its block's infos. An exception in a worker is raised in the
parent (its type and message; the worker's traceback as a note), a worker's death as a
RuntimeError at the next call; either closes the vector env (every worker joined).
Pickling: each sub-environment is pickled in its worker (FlightEnv pickles as its
arguments and the actions since reset) and rebuilt in new workers, with the autoreset
flags and the last observations.
"""
from __future__ import annotations

import multiprocessing
import os
import pickle
import traceback
from copy import deepcopy
from functools import partial
from typing import Any, Callable, Sequence

import gymnasium
import numpy as np
from gymnasium.error import AlreadyPendingCallError, ClosedEnvironmentError, NoAsyncCallError
from gymnasium.spaces import Box
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import (CloudpickleWrapper, batch_space, create_shared_memory,
                                    iterate, read_from_shared_memory)

from ftcbed.gym.env import FlightEnv

#: seconds close() waits for a worker to exit before terminating it
CLOSE_TIMEOUT_S = 10.0
#: the step message: the actions are in the shared action buffer
STEP = b"s"


def blocks(num_envs: int, workers: int) -> list[tuple[int, int]]:
    """The sub-environments [lo, hi) of each worker: contiguous, sizes differing by one at
    most (the first num_envs % workers blocks one larger). ValueError unless
    1 <= workers <= num_envs."""
    if not 1 <= workers <= num_envs:
        raise ValueError(f"workers: {workers}, expected 1 ... num_envs ({num_envs})")
    size, extra = divmod(num_envs, workers)
    out, lo = [], 0
    for w in range(workers):
        hi = lo + size + (w < extra)
        out.append((lo, hi))
        lo = hi
    return out


class _Block(VectorEnv):
    """What Gymnasium's `VectorEnv._add_info` needs of its vector env (num_envs): a worker
    aggregates its block's infos with Gymnasium's own code."""

    def __init__(self, num_envs: int):
        self.num_envs = num_envs


def join_infos(parts: Sequence[dict], sizes: Sequence[int]) -> dict:
    """The infos of consecutive blocks, each aggregated by `VectorEnv._add_info` over its
    own sub-environments (sizes[b] of them), as one `_add_info` over all of them gives: the
    keys in the order they first appear, each array created from the first block holding the
    key (its dtype and shape; zeros, or None for objects) and the masks `_key` joined."""
    n = int(sum(sizes))
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    keys: list[str] = []
    for part in parts:                    # _add_info inserts each key, then its mask
        for k in list(part)[::2]:
            if k not in keys:
                keys.append(k)
    out: dict[str, Any] = {}
    for k in keys:
        held = [(b, part[k]) for b, part in enumerate(parts) if k in part]
        first = held[0][1]
        if k != "final_obs" and isinstance(first, dict):
            subs = [parts[b].get(k, {}) for b in range(len(parts))]
            array: Any = join_infos(subs, sizes)
        else:
            if first.dtype == object:
                array = np.full(n, None, dtype=object)
            else:
                array = np.zeros((n, *first.shape[1:]), dtype=first.dtype)
            for b, a in held:
                array[offsets[b]:offsets[b + 1]] = a
        mask = np.zeros(n, dtype=np.bool_)
        for b, _ in held:
            mask[offsets[b]:offsets[b + 1]] = parts[b][f"_{k}"]
        out[k], out[f"_{k}"] = array, mask
    return out


def _put(view, index: int, value) -> None:
    """Write one sub-environment's observation into the shared batch `view` (an ndarray, or
    the dict / tuple of them `read_from_shared_memory` gives for Dict / Tuple spaces)."""
    if isinstance(view, np.ndarray):
        view[index] = value
    elif isinstance(view, dict):
        for k, v in view.items():
            _put(v, index, value[k])
    else:
        for v, x in zip(view, value):
            _put(v, index, x)


def _shared_flags(ctx, n: int):
    """Shared memory for n rewards (float64) and n terminated, truncated flags (bool)."""
    return ctx.RawArray("b", n * 10)


def _flag_views(buf, n: int):
    raw = np.frombuffer(buf, dtype=np.uint8)
    return (raw[:8 * n].view(np.float64), raw[8 * n:9 * n].view(np.bool_),
            raw[9 * n:10 * n].view(np.bool_))


def _worker(lo: int, hi: int, env_fns, pipe, parent_pipe, obs_memory, flag_memory,
            action_memory, num_envs: int, spaces, autoreset_mode: AutoresetMode) -> None:
    """Hold sub-environments lo .. hi-1 and serve the parent's commands until "close" (the
    message STEP: step with the actions in action_memory; else a pickled (command, data));
    an exception is sent to the parent as ("error", ...), then the worker exits."""
    observation_space, action_space = spaces
    parent_pipe.close()
    envs: list = []
    try:
        envs = [fn() for fn in env_fns.fn]
        obs = read_from_shared_memory(observation_space, obs_memory, n=num_envs)
        shared_actions: Any = None if action_memory is None else \
            read_from_shared_memory(action_space, action_memory, n=num_envs)[lo:hi]  # type: ignore[index]
        rewards, terminations, truncations = _flag_views(flag_memory, num_envs)
        autoreset = [False] * len(envs)
        block = _Block(len(envs))
        while True:
            message = pipe.recv_bytes()
            if message == STEP:                    # a copy per env, as a pipe gives
                command, data = "step", [row.copy() for row in shared_actions]
            else:
                command, data = pickle.loads(message)
            if command == "step":
                infos: dict = {}
                for j, env in enumerate(envs):     # Gymnasium's _async_worker, per env
                    i = lo + j
                    if autoreset_mode == AutoresetMode.NEXT_STEP:
                        if autoreset[j]:
                            observation, info = env.reset()
                            reward, terminated, truncated = 0, False, False
                        else:
                            observation, reward, terminated, truncated, info = env.step(data[j])
                        autoreset[j] = terminated or truncated
                    elif autoreset_mode == AutoresetMode.SAME_STEP:
                        observation, reward, terminated, truncated, info = env.step(data[j])
                        if terminated or truncated:
                            reset_observation, reset_info = env.reset()
                            info = {"final_info": info, "final_obs": observation,
                                    **reset_info}
                            observation = reset_observation
                    else:
                        observation, reward, terminated, truncated, info = env.step(data[j])
                    _put(obs, i, observation)
                    rewards[i], terminations[i], truncations[i] = \
                        reward, terminated, truncated
                    infos = block._add_info(infos, info, j)
                pipe.send(("ok", infos))
            elif command == "reset":
                seeds, mask, options = data
                infos = {}
                for j, env in enumerate(envs):
                    if mask is not None and not mask[j]:
                        continue                   # Gymnasium's "reset-noop": info {}
                    observation, info = env.reset(seed=seeds[j], options=options)
                    _put(obs, lo + j, observation)
                    autoreset[j] = False
                    infos = block._add_info(infos, info, j)
                pipe.send(("ok", infos))
            elif command == "call":
                name, args, kwargs = data
                out = []
                for env in envs:
                    attr = env.get_wrapper_attr(name)
                    out.append(attr(*args, **kwargs) if callable(attr) else attr)
                pipe.send(("ok", out))
            elif command == "set":
                name, values = data
                for env, value in zip(envs, values):
                    env.set_wrapper_attr(name, value)
                pipe.send(("ok", None))
            elif command == "spaces":
                pipe.send(("ok", [(e.observation_space, e.action_space) for e in envs]))
            elif command == "getstate":
                pipe.send(("ok", ([pickle.dumps(e) for e in envs], list(autoreset))))
            elif command == "setstate":
                autoreset = list(data)
                pipe.send(("ok", None))
            elif command == "close":
                pipe.send(("ok", None))
                break
            else:
                raise RuntimeError(f"unknown command {command!r}")
    except (KeyboardInterrupt, Exception) as exc:
        trace = traceback.format_exc()
        try:
            payload = pickle.dumps(exc)
        except Exception:                          # an exception that does not pickle
            payload = pickle.dumps(RuntimeError(f"{type(exc).__name__}: {exc}"))
        try:
            pipe.send(("error", (payload, trace)))
        except (BrokenPipeError, OSError):
            pass
    finally:
        for env in envs:
            env.close()


class WorkerVectorEnv(VectorEnv):
    """See the module docstring. env_fns: functions making the sub-environments (in the
    workers); workers: processes (1 ... num_envs; None: min(num_envs, usable cores));
    copy: return copies of the shared observation buffer (as AsyncVectorEnv); context: the
    multiprocessing start method (None: the default); autoreset_mode: as AsyncVectorEnv."""

    def __init__(self, env_fns: Sequence[Callable[[], gymnasium.Env]], workers: int | None = None,
                 *, copy: bool = True, context: str | None = None, daemon: bool = True,
                 autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP):
        self.env_fns = list(env_fns)
        self.num_envs = len(self.env_fns)
        if workers is None:
            workers = min(self.num_envs, len(os.sched_getaffinity(0)))
        self.workers = int(workers)
        self.blocks = blocks(self.num_envs, self.workers)
        self.copy, self.context, self.daemon = copy, context, daemon
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        dummy = self.env_fns[0]()          # the spaces, as AsyncVectorEnv takes them
        self.metadata = dict(dummy.metadata, autoreset_mode=self.autoreset_mode)
        self.render_mode = dummy.render_mode
        self.single_observation_space = dummy.observation_space
        self.single_action_space = dummy.action_space
        dummy.close()
        del dummy
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._start(self.env_fns)

    def _start(self, env_fns) -> None:
        """Shared memory, then one worker per block (env_fns: a function per sub-env)."""
        ctx: Any = multiprocessing.get_context(self.context)
        obs_memory = create_shared_memory(self.single_observation_space, n=self.num_envs,
                                          ctx=ctx)
        flag_memory = _shared_flags(ctx, self.num_envs)
        action_memory = None
        self._actions: Any = None
        if isinstance(self.single_action_space, Box):
            action_memory = create_shared_memory(self.single_action_space, n=self.num_envs,
                                                 ctx=ctx)
            self._actions = read_from_shared_memory(self.single_action_space, action_memory,
                                                    n=self.num_envs)
        self._sizes = [hi - lo for lo, hi in self.blocks]
        self.observations = read_from_shared_memory(self.single_observation_space, obs_memory,
                                                    n=self.num_envs)
        self._rewards, self._terminations, self._truncations = _flag_views(flag_memory,
                                                                          self.num_envs)
        self.pipes, self.processes = [], []
        self._pending: str | None = None
        for w, (lo, hi) in enumerate(self.blocks):
            parent, child = ctx.Pipe()
            p = ctx.Process(target=_worker, name=f"Worker<{type(self).__name__}>-{w}",
                            args=(lo, hi, CloudpickleWrapper(env_fns[lo:hi]), child, parent,
                                  obs_memory, flag_memory, action_memory, self.num_envs,
                                  (self.single_observation_space, self.single_action_space),
                                  self.autoreset_mode),
                            daemon=self.daemon)
            p.start()
            child.close()
            self.pipes.append(parent)
            self.processes.append(p)
        spaces = [s for block in self._command("spaces") for s in block]
        for k, (o, a) in enumerate(spaces):
            if o != self.single_observation_space or a != self.single_action_space:
                self.close(terminate=True)
                raise RuntimeError(f"sub-environment {k}'s spaces {o}, {a} differ from the "
                                   f"first's {self.single_observation_space}, "
                                   f"{self.single_action_space}")

    # -- messages -------------------------------------------------------------------
    def _ready(self) -> None:
        """Raise unless a call can be sent (open, none pending): every public call checks
        this before it touches the shared buffers, so a refused call changes nothing."""
        if self.closed:
            raise ClosedEnvironmentError(f"{type(self).__name__} is closed")
        if self._pending is not None:
            raise AlreadyPendingCallError(f"a {self._pending!r} call is pending",
                                          self._pending)

    def _send(self, command: str, data_per_worker: Sequence | None = None) -> None:
        self._ready()
        # every message pickled before any is sent: one that does not pickle sends nothing
        messages = [STEP if data_per_worker is STEP else pickle.dumps(
            (command, None if data_per_worker is None else data_per_worker[w]))
            for w in range(self.workers)]
        for w, (pipe, message) in enumerate(zip(self.pipes, messages)):
            try:
                pipe.send_bytes(message)
            except OSError:                        # the worker is gone (its pipe closed)
                self.processes[w].join(1.0)
                code = self.processes[w].exitcode
                self.close(terminate=True)
                raise RuntimeError(f"{self._where(w)} died (exit code {code})") from None
        self._pending = command

    def _where(self, w: int) -> str:
        lo, hi = self.blocks[w]
        return f"worker {w} (sub-environments {lo} ... {hi - 1})"

    def _receive(self, command: str) -> list:
        """Every worker's reply to `command`; a worker's exception (or its death) closes
        this vector env and is raised here."""
        if self.closed:
            raise ClosedEnvironmentError(f"{type(self).__name__} is closed")
        if self._pending != command:
            raise NoAsyncCallError(f"no {command!r} call is pending", command)
        self._pending = None
        replies, error = [], None
        for w, pipe in enumerate(self.pipes):
            try:
                status, payload = pipe.recv()
            except (EOFError, ConnectionError):
                self.processes[w].join(1.0)
                status, payload = "died", self.processes[w].exitcode
            if status == "ok":
                replies.append(payload)
            elif error is None:
                error = (w, status, payload)
        if error is not None:
            w, status, payload = error
            self.close(terminate=True)
            where = self._where(w)
            if status == "died":
                raise RuntimeError(f"{where} died (exit code {payload})")
            exc, trace = pickle.loads(payload[0]), payload[1]
            exc.add_note(f"raised in {where}:\n{trace}")
            raise exc
        return replies

    def _command(self, command: str, data_per_worker: Sequence | None = None) -> list:
        self._send(command, data_per_worker)
        return self._receive(command)

    # -- the vector env ---------------------------------------------------------------
    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict | None = None):
        """As AsyncVectorEnv.reset: seed None, an int s (sub-env i seeded s + i) or one per
        sub-env; options["reset_mask"] (bool, (num_envs,)) resets only those sub-envs."""
        if seed is None:
            seeds: list = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: {len(seeds)} seeds for num_envs={self.num_envs}")
        mask = None
        if options is not None and "reset_mask" in options:
            options = dict(options)
            mask = options.pop("reset_mask")
            if not isinstance(mask, np.ndarray) or mask.shape != (self.num_envs,) \
                    or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(f"options['reset_mask']: a bool array of shape "
                                 f"({self.num_envs},) with a True value, got {mask!r}")
        data = [(seeds[lo:hi], None if mask is None else mask[lo:hi], options)
                for lo, hi in self.blocks]
        parts = self._command("reset", data)
        infos = join_infos(parts, [hi - lo for lo, hi in self.blocks])
        return (deepcopy(self.observations) if self.copy else self.observations), infos

    def step(self, actions):
        self.step_async(actions)
        return self.step_wait()

    def step_async(self, actions) -> None:
        """Send each worker its block of the actions (the step's results: step_wait)."""
        self._ready()                              # before the shared action buffer
        data: Any
        a = self._actions
        if a is not None and isinstance(actions, np.ndarray) and actions.dtype == a.dtype \
                and actions.shape == a.shape:
            a[...] = actions                       # the shared buffer (same dtype, exact)
            data = STEP
        elif isinstance(self.single_action_space, Box) and isinstance(actions, np.ndarray):
            data = [actions[lo:hi] for lo, hi in self.blocks]
        else:
            items = list(iterate(self.action_space, actions))
            data = [items[lo:hi] for lo, hi in self.blocks]
        self._send("step", data)

    def step_wait(self):
        """(observations, rewards, terminations, truncations, infos) of the step sent."""
        parts = self._receive("step")
        infos = parts[0] if self.workers == 1 else join_infos(parts, self._sizes)
        obs = self.observations
        if self.copy:
            obs = obs.copy() if isinstance(obs, np.ndarray) else deepcopy(obs)
        return (obs,
                self._rewards.copy(), self._terminations.copy(), self._truncations.copy(),
                infos)

    def call(self, name: str, *args, **kwargs) -> tuple:
        """Call (or read) `name` of every sub-environment: a tuple, one result each."""
        if name in ("reset", "step", "close"):
            raise ValueError(f"call({name!r}): use {name}() itself")
        return tuple(r for block in self._command("call", [(name, args, kwargs)] * self.workers)
                     for r in block)

    def get_attr(self, name: str) -> tuple:
        return self.call(name)

    def set_attr(self, name: str, values) -> None:
        """Set `name` on every sub-environment: one value for all, or a list / tuple of one
        per sub-environment."""
        if not isinstance(values, (list, tuple)):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise ValueError(f"set_attr: {len(values)} values for num_envs={self.num_envs}")
        self._command("set", [(name, list(values[lo:hi])) for lo, hi in self.blocks])

    def render(self):
        return self.call("render")

    @property
    def np_random_seed(self) -> tuple:  # type: ignore[override]  # as AsyncVectorEnv
        return self.get_attr("np_random_seed")

    @property  # type: ignore[misc]  # read-only, as AsyncVectorEnv's
    def np_random(self) -> tuple:  # type: ignore[override]
        return self.get_attr("np_random")

    def close_extras(self, timeout: float | None = CLOSE_TIMEOUT_S, terminate: bool = False,
                     **kwargs) -> None:
        """Ask each worker to close its sub-environments and exit; a worker that does not
        within `timeout` seconds (or every worker, with terminate) is terminated. Every
        worker is joined: none outlives close()."""
        pending, self._pending = self._pending, None
        if pending is not None and not terminate:      # the replies of the pending call
            for pipe in self.pipes:
                try:
                    if pipe.poll(timeout):
                        pipe.recv()
                except (EOFError, ConnectionError, OSError):
                    pass
        for pipe in self.pipes if not terminate else ():
            try:
                pipe.send_bytes(pickle.dumps(("close", None)))
            except (BrokenPipeError, OSError):
                pass
        for pipe, p in zip(self.pipes, self.processes):
            if not terminate:
                try:
                    if pipe.poll(timeout):
                        pipe.recv()
                except (EOFError, ConnectionError, OSError):
                    pass
                p.join(timeout)
            if p.is_alive():
                p.terminate()
            p.join()
            pipe.close()

    def __getstate__(self) -> dict:
        """Each sub-environment pickled in its worker, the autoreset flags and the last
        observations (a worker env that cannot pickle raises its error here)."""
        if self._pending is not None:
            raise RuntimeError(f"pickling {type(self).__name__} while a {self._pending!r} "
                               "call is pending")
        states = self._command("getstate")
        return {"envs": [e for s in states for e in s[0]],
                "autoreset": [f for s in states for f in s[1]],
                "observations": deepcopy(self.observations), "workers": self.workers,
                "copy": self.copy, "context": self.context, "daemon": self.daemon,
                "autoreset_mode": self.autoreset_mode, "metadata": self.metadata,
                "render_mode": self.render_mode,
                "spaces": (self.single_observation_space, self.single_action_space)}

    def __setstate__(self, state: dict) -> None:
        self.num_envs, self.workers = len(state["envs"]), state["workers"]
        self.blocks = blocks(self.num_envs, self.workers)
        self.copy, self.context, self.daemon = state["copy"], state["context"], state["daemon"]
        self.autoreset_mode, self.metadata = state["autoreset_mode"], state["metadata"]
        self.render_mode = state["render_mode"]
        self.single_observation_space, self.single_action_space = state["spaces"]
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.closed = False
        self.env_fns = [_Unpickle(b) for b in state["envs"]]
        self._start(self.env_fns)
        _assign(self.observations, state["observations"])
        self._command("setstate", [state["autoreset"][lo:hi] for lo, hi in self.blocks])

    def __del__(self) -> None:
        if not getattr(self, "closed", True) and hasattr(self, "processes"):
            self.close(terminate=True)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(num_envs={self.num_envs}, workers={self.workers})"


class _Unpickle:
    """An env_fn rebuilding a sub-environment from its pickle."""

    def __init__(self, data: bytes):
        self.data = data

    def __call__(self):
        return pickle.loads(self.data)


def _assign(view, value) -> None:
    """Copy a batch of observations into the shared buffer `view` (as `_put`, every row)."""
    if isinstance(view, np.ndarray):
        view[...] = value
    elif isinstance(view, dict):
        for k, v in view.items():
            _assign(v, value[k])
    else:
        for v, x in zip(view, value):
            _assign(v, x)


def make_vector(env_id: str, num_envs: int = 1, workers: int | None = None, *,
                copy: bool = True, context: str | None = None,
                autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                **env_kwargs) -> VectorEnv:
    """The vector env `gymnasium.make_vec(env_id, num_envs, **keywords)` gives for ftcbed's
    Flight-v0 and Residual-v0: without `workers`, Gymnasium's SyncVectorEnv of
    `gymnasium.make(env_id, **env_kwargs)` (as make_vec's "sync" mode: one process, the
    fastest for small batches, docs/rl.md); with workers=W, a WorkerVectorEnv of W worker
    processes. copy, autoreset_mode: either's; context: the WorkerVectorEnv's only."""
    n = int(num_envs)
    if workers is None:
        if context is not None:
            raise ValueError(f"context={context!r}: a start method for worker processes, "
                             "only with workers=W")
        return gymnasium.vector.SyncVectorEnv([partial(gymnasium.make, env_id, **env_kwargs)] * n,
                                              copy=copy, autoreset_mode=autoreset_mode)
    return WorkerVectorEnv([partial(FlightEnv, **env_kwargs)] * n, workers,
                           copy=copy, context=context, autoreset_mode=autoreset_mode)


#: the vector entry points registered for ftcbed/Flight-v0 and ftcbed/Residual-v0
make_flight_vector = partial(make_vector, "ftcbed/Flight-v0")
make_residual_vector = partial(make_vector, "ftcbed/Residual-v0")


__all__ = ["WorkerVectorEnv", "blocks", "join_infos", "make_vector", "make_flight_vector",
           "make_residual_vector"]
