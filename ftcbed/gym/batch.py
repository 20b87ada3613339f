"""`BatchIdealEnv`: ftcbed.flight.batch.IdealBatch as a native `gymnasium.vector.VectorEnv`:
num_envs aircraft of the ideal model, the paper's law plus the agent's residual, one
compiled call per control tick for all of them.

    envs = gymnasium.make_vec("ftcbed/IdealBatch-v0", num_envs=1024, scenario=..., faults=...)

Each sub-environment is Residual-v0 on the ideal plant with the same keywords: the same
seed gives the same episode (its seed, wind, faults) and, action for action, the same
observations and rewards bit for bit (tests/test_gym_batch.py). Observation: Residual-v0's
default columns (OBSERVATION_DEFAULT); action (num_envs, channels) in [-1, 1]. Autoreset:
Gymnasium's next-step mode (a sub-environment that ended is reset by the following step,
which returns its first observation, reward 0). reset(seed=s): sub-environment i seeded
s + i (or seed[i] for a list). The scenario is flown at its own rates (fast mode: set
sim_rate_hz to the control rate). What the batch cannot fly: ftcbed.flight.batch.
"""
from __future__ import annotations

import gymnasium
import numpy as np
from gymnasium.utils.seeding import np_random
from gymnasium.vector import AutoresetMode

from ftcbed.flight.simulate import EXIT_CODES
from ftcbed.gym.env import OBSERVATION_DEFAULT, FlightEnv, _scenario


def observation(batch) -> np.ndarray:
    """Residual-v0's default observation (OBSERVATION_DEFAULT) of every aircraft of an
    ftcbed.flight.batch.IdealBatch at its current tick, (n, 9)."""
    from ftcbed.flight.batch import OBS_COLUMNS  # lazy: start-up budget: loads jsbsim only when used
    cols = [OBS_COLUMNS.index(c) for c in OBSERVATION_DEFAULT[:7]]
    if OBSERVATION_DEFAULT[7:] != ("gamma_cmd_rad", "airspeed_cmd_mps"):
        raise RuntimeError(f"OBSERVATION_DEFAULT ends {OBSERVATION_DEFAULT[7:]}, this function "
                           "stacks gamma_cmd_rad, airspeed_cmd_mps")
    k = np.minimum(batch.k, batch.n_ticks)
    return np.column_stack([batch.obs[:, cols], batch.gamma_cmd[k], batch.v_cmd[k]])


class BatchIdealEnv(gymnasium.vector.VectorEnv):
    """See the module docstring. Keywords as FlightEnv's (scenario, faults, reward,
    residual_scale, channels, duration_s); threads: blocks of aircraft ticked in parallel."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, *, scenario, faults=None, reward=None,
                 residual_scale: float = 0.25, channels=("elevator",), duration_s=None,
                 threads: int = 1, **ignored):
        from ftcbed.flight.batch import IdealBatch  # lazy: start-up budget: loads jsbsim only when used
        if ignored.keys() - {"plant", "mode"} or ignored.get("plant", "ideal") != "ideal" \
                or ignored.get("mode", "residual") != "residual":
            raise ValueError(f"IdealBatch-v0 flies residual mode on the ideal plant; got "
                             f"{ignored}")
        # the episodes are Residual-v0's: drawn by the same code from the same keywords
        self.proto = FlightEnv(_scenario(scenario), "ideal", mode="residual",
                               channels=channels, faults=faults, reward=reward,
                               residual_scale=residual_scale, duration_s=duration_s)
        sc = self.proto.scenario
        self.num_envs = int(num_envs)
        self.batch = IdealBatch(sc, self.num_envs, residual_scale=residual_scale,
                                threads=threads)
        self.terms = self.proto.terms
        self.n_channels = len(self.proto.channels)
        self.single_action_space = self.proto.action_space
        self.single_observation_space = self.proto.observation_space
        self.action_space = gymnasium.vector.utils.batch_space(self.single_action_space,
                                                               self.num_envs)
        self.observation_space = gymnasium.vector.utils.batch_space(
            self.single_observation_space, self.num_envs)
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._seeds = np.zeros(self.num_envs, dtype=np.int64)
        self._done = np.zeros(self.num_envs, dtype=bool)
        self._prev = np.zeros((self.num_envs, self.n_channels))
        self._res = np.zeros((self.num_envs, 2))
        self.rate = sc.control_rate_hz

    def _start(self, i: int) -> None:
        episode_seed = int(self._rngs[i].integers(2 ** 31))
        self._seeds[i] = episode_seed
        self.batch.start(i, self.proto.episode_scenario(episode_seed))
        self._prev[i] = 0.0

    def _observe(self) -> np.ndarray:
        return observation(self.batch)

    def reset(self, *, seed=None, options=None):
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
        for i, s in enumerate(seeds):
            if s is not None or self._rngs[i] is None:
                self._rngs[i] = np_random(s)[0]     # as gymnasium.Env.reset(seed=s)
            self._start(i)
        self._done[:] = False
        return self._observe(), {"episode_seed": self._seeds.copy()}

    def step(self, actions):
        b = self.batch
        a = np.clip(np.asarray(actions, dtype=np.float64).reshape(self.num_envs,
                                                                  self.n_channels), -1.0, 1.0)
        restart = np.flatnonzero(self._done)
        for i in restart:
            self._start(int(i))
        hold = b.alive[restart].copy()
        b.alive[restart] = 0                      # reset this step: they do not fly yet
        self._res[:, :self.n_channels] = a
        b.tick(self._res)
        b.alive[restart] = hold
        obs = self._observe()
        k = np.minimum(b.k, b.n_ticks)
        terminated = b.code != 0
        truncated = (b.k >= b.n_ticks) & ~terminated
        parts = self.terms.terms(b.obs[:, 0], b.gamma_cmd[k], a, self._prev, self.rate,
                                 terminated)
        reward = parts["tracking"] + parts["effort"] + parts["variation"] + \
            parts["termination"]
        self._prev = a.copy()
        reward[restart] = 0.0
        terminated[restart] = False
        truncated[restart] = False
        self._prev[restart] = 0.0
        self._done = terminated | truncated
        info = {"episode_seed": self._seeds.copy(), "exit_code": b.code.copy(),
                "t_s": k / self.rate,
                "exit_status": np.array([EXIT_CODES[c].value if c else "" for c in b.code])}
        return obs, reward, terminated, truncated, info

    def close_extras(self, **kwargs):
        pool = getattr(self.batch, "_pool", None)
        if pool is not None:
            pool.shutdown()


__all__ = ["BatchIdealEnv"]
