"""ftcbed.gym.workers.WorkerVectorEnv: W worker processes stepping blocks of sub-environments
give, step for step, what Gymnasium's AsyncVectorEnv and SyncVectorEnv of the same envs give
(observations, rewards, flags, infos and their key order, across autoresets, in the three
autoreset modes), each sub-environment equal to the same env stepped alone; a worker's
exception is raised in the parent; close() leaves no process; pickling and other processes
reproduce the trajectory bit for bit."""
from __future__ import annotations

import hashlib
import multiprocessing
import os
import pickle
import subprocess
import sys
from functools import partial
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import ftcbed.gym  # noqa: E402,F401  (registers the environments)
from gymnasium.utils.env_checker import data_equivalence  # noqa: E402
from gymnasium.vector import AutoresetMode  # noqa: E402

from ftcbed.gym.env import FlightEnv  # noqa: E402
from ftcbed.gym.workers import WorkerVectorEnv, blocks, join_infos  # noqa: E402
ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
from test_gym import SHORT  # noqa: E402

# 1.2 s episodes (120 control periods) with a fault drawn per episode
SUITE = {"onset_s": [0.3, 0.9], "kinds": [
    {"kind": "effectiveness", "magnitude": [0.3, 0.6]},
    {"kind": "bias", "magnitude": [0.02, 0.05], "signed": True}]}
STEPS = 130          # the episodes are 120 control periods: each sub-env autoresets


def _actions(k: int, n: int) -> np.ndarray:
    """A deterministic (n, 1) action batch of step k, different per sub-env."""
    return (0.3 * np.sin(0.07 * k + np.arange(n)))[:, None]


def _same(a, b) -> bool:
    """Bit-identical vector-env outputs, infos' key order included."""
    def keys(x):
        return [(k, keys(v)) for k, v in x.items()] if isinstance(x, dict) else None
    return data_equivalence(a, b, exact=True) and keys(a) == keys(b)


def _trajectory(venv, seeds, steps=STEPS) -> list:
    out = [venv.reset(seed=seeds)]
    for k in range(steps):
        out.append(venv.step(_actions(k, venv.num_envs)))
    return out


def _alone(kw, seed, steps=STEPS, index=0, n=1) -> list:
    """One env stepped alone with Gymnasium's next-step autoreset: (obs, reward,
    terminated, truncated) per step, the first the reset's observation."""
    env = FlightEnv(**kw)
    obs, _ = env.reset(seed=seed)
    out, done = [(obs, 0.0, False, False)], False
    for k in range(steps):
        if done:
            obs, _ = env.reset()
            r, te, tr = 0.0, False, False
        else:
            obs, r, te, tr, _ = env.step(_actions(k, n)[index])
        done = te or tr
        out.append((obs, r, te, tr))
    return out


@pytest.mark.parametrize("plant,info", [pytest.param("jsbsim", "full", marks=pytest.mark.slow),
                                        ("ideal", "minimal")])
def test_each_sub_env_is_async_sync_and_alone_across_an_autoreset(plant, info):
    kw = dict(scenario=SHORT, duration_s=1.2, plant=plant, mode="residual", faults=SUITE,
              info=info)
    n, seeds = 5, [3, 11, 4, 8, 1]           # blocks of 3 and 2
    fns = [partial(FlightEnv, **kw)] * n
    ours = WorkerVectorEnv(fns, workers=2)
    assert ours.blocks == [(0, 3), (3, 5)]
    got = _trajectory(ours, seeds)
    ours.close()
    for vec_cls in (gymnasium.vector.AsyncVectorEnv, gymnasium.vector.SyncVectorEnv):
        ref = vec_cls(fns)
        want = _trajectory(ref, seeds)
        ref.close()
        for k, (g, w) in enumerate(zip(got, want)):
            assert _same(g, w), (vec_cls.__name__, k)
    ends = [k for k in range(1, STEPS + 1) if got[k][3].any()]
    assert ends, "no sub-env ended: the autoreset is not exercised"
    for i in (0, 4):
        for k, (obs, r, te, tr) in enumerate(_alone(kw, seeds[i], index=i, n=n)):
            step = got[k]
            assert step[0][i].tobytes() == obs.tobytes(), (i, k)
            if k:
                assert (step[1][i], step[2][i], step[3][i]) == (r, te, tr), (i, k)


def test_make_vec_gives_it_with_workers_and_seeds_like_async():
    kw = dict(scenario=SHORT, duration_s=1.2, plant="ideal", faults=SUITE, info="minimal")
    venv = gymnasium.make_vec("ftcbed/Residual-v0", num_envs=4, workers=3, **kw)
    assert isinstance(venv, WorkerVectorEnv) and venv.workers == 3
    assert venv.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    ref = gymnasium.make_vec("ftcbed/Residual-v0", num_envs=4, vectorization_mode="async",
                             **kw)
    for g, w in zip(_trajectory(venv, 5, 40), _trajectory(ref, 5, 40)):  # an int seed
        assert _same(g, w)
        assert venv.observation_space.contains(g[0])
    direct = gymnasium.make_vec("ftcbed/Flight-v0", num_envs=2, workers=1, **kw)
    assert direct.call("mode") == ("direct", "direct")
    for v in (venv, ref, direct):
        v.close()


def test_make_vec_without_workers_is_gymnasiums_sync_in_this_process():
    kw = dict(scenario=SHORT, duration_s=1.2, plant="ideal", faults=SUITE, info="minimal")
    before = set(multiprocessing.active_children())
    for env_id, mode in (("ftcbed/Residual-v0", "residual"), ("ftcbed/Flight-v0", "direct")):
        venv = gymnasium.make_vec(env_id, num_envs=3, **kw)
        assert type(venv) is gymnasium.vector.SyncVectorEnv, env_id
        assert set(multiprocessing.active_children()) == before   # no worker process
        assert [e.spec.id for e in venv.envs] == [env_id] * 3
        assert venv.call("mode") == (mode,) * 3
        ref = gymnasium.make_vec(env_id, num_envs=3, vectorization_mode="sync", **kw)
        for g, w in zip(_trajectory(venv, 5, 40), _trajectory(ref, 5, 40)):
            assert _same(g, w), env_id
        venv.close()
        ref.close()
    same = gymnasium.make_vec("ftcbed/Residual-v0", num_envs=2,
                              autoreset_mode=AutoresetMode.SAME_STEP, **kw)
    assert type(same) is gymnasium.vector.SyncVectorEnv
    assert same.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    same.close()
    with pytest.raises(ValueError, match="context='spawn'.*only with workers"):
        gymnasium.make_vec("ftcbed/Residual-v0", num_envs=2, context="spawn", **kw)


@pytest.mark.parametrize("mode", [AutoresetMode.SAME_STEP, AutoresetMode.DISABLED])
def test_other_autoreset_modes_are_asyncs(mode):
    kw = dict(scenario=SHORT, plant="ideal", mode="residual", faults=SUITE)
    # episodes of 120, 105, 110 steps: the sub-envs end (and are reset) at different steps
    fns = [partial(FlightEnv, **kw, duration_s=d) for d in (1.2, 1.05, 1.1)]
    ours = WorkerVectorEnv(fns, workers=2, autoreset_mode=mode)
    ref = gymnasium.vector.AsyncVectorEnv(fns, autoreset_mode=mode)
    for venv in (ours, ref):
        venv.out = [venv.reset(seed=[2, 9, 6])]
    for k in range(STEPS):
        for venv in (ours, ref):
            venv.out.append(venv.step(_actions(k, 3)))
        g, w = ours.out[-1], ref.out[-1]
        assert _same(g, w), k
        if mode is AutoresetMode.DISABLED and (g[2] | g[3]).any():
            mask = g[2] | g[3]
            opts = {"reset_mask": mask}
            assert _same(ours.reset(options=dict(opts)), ref.reset(options=dict(opts))), k
    ends = [k for k, o in enumerate(ours.out[1:]) if (o[2] | o[3]).any()]
    assert len(ends) >= 3, ends
    if mode is AutoresetMode.SAME_STEP:
        assert any("final_obs" in o[4] for o in ours.out[1:])
    for venv in (ours, ref):
        venv.close()


def test_join_infos_is_add_info_over_all():
    """Blocks aggregated apart and joined equal one aggregation, with keys missing in some
    sub-envs, nested dicts, arrays and objects."""
    infos = [{"a": 1.5, "n": {"x": 1}}, {}, {"b": "s", "a": 2.0},
             {"c": np.arange(2.0), "n": {"y": True}}, {"a": 3.0, "b": "t"}]
    whole = gymnasium.vector.SyncVectorEnv.__new__(gymnasium.vector.SyncVectorEnv)
    whole.num_envs = len(infos)
    want: dict = {}
    for i, info in enumerate(infos):
        want = whole._add_info(want, info, i)
    for workers in (1, 2, 3, 5):
        parts = []
        for lo, hi in blocks(len(infos), workers):
            part_env = gymnasium.vector.SyncVectorEnv.__new__(gymnasium.vector.SyncVectorEnv)
            part_env.num_envs = hi - lo
            part: dict = {}
            for j, info in enumerate(infos[lo:hi]):
                part = part_env._add_info(part, info, j)
            parts.append(part)
        got = join_infos(parts, [hi - lo for lo, hi in blocks(len(infos), workers)])
        assert _same(got, want), workers


class _Fails(gymnasium.Env):
    """An env that raises at its `at`-th step (None: never)."""

    observation_space = gymnasium.spaces.Box(-1.0, 1.0, (1,), np.float64)
    action_space = gymnasium.spaces.Box(-1.0, 1.0, (1,), np.float64)

    def __init__(self, at=None):
        self.at, self.k = at, 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return np.zeros(1), {}

    def step(self, action):
        self.k += 1
        if self.at is not None and self.k == self.at:
            raise ValueError(f"planted failure at step {self.k}")
        return np.zeros(1), 0.0, False, False, {}


def _gone(procs) -> bool:
    """Every process exited and was reaped (no /proc entry, not an active child)."""
    live = {p.pid for p in multiprocessing.active_children()}
    return all(p.exitcode is not None and p.pid not in live
               and not os.path.exists(f"/proc/{p.pid}/stat") for p in procs)


def test_a_worker_error_is_raised_in_the_parent_and_closes_every_worker():
    venv = WorkerVectorEnv([_Fails, _Fails, partial(_Fails, 3), _Fails], workers=2)
    venv.reset(seed=0)
    venv.step(np.zeros((4, 1)))
    venv.step(np.zeros((4, 1)))
    with pytest.raises(ValueError, match="planted failure at step 3") as err:
        venv.step(np.zeros((4, 1)))
    assert any("worker 1 (sub-environments 2 ... 3)" in n for n in err.value.__notes__)
    assert venv.closed and _gone(venv.processes)
    with pytest.raises(gymnasium.error.ClosedEnvironmentError):
        venv.step(np.zeros((4, 1)))


def test_close_leaves_no_process_also_with_a_step_pending():
    for pending in (False, True):
        venv = WorkerVectorEnv([_Fails] * 3, workers=3)
        venv.reset(seed=1)
        venv.step(np.zeros((3, 1)))
        if pending:
            venv.step_async(np.zeros((3, 1)))
        procs = list(venv.processes)
        assert all(p.is_alive() for p in procs)
        venv.close()
        assert _gone(procs), pending
    with pytest.raises(ValueError, match="workers"):
        WorkerVectorEnv([_Fails] * 2, workers=3)


class _Echo(_Fails):
    """An env whose observation is the action it was stepped with."""

    def step(self, action):
        return np.asarray(action, np.float64), 0.0, False, False, {}


def test_a_refused_call_leaves_the_pending_step_and_its_actions_alone():
    venv = WorkerVectorEnv([_Echo] * 4, workers=2)
    venv.reset(seed=0)
    for k in range(50):
        sent = np.full((4, 1), 0.5 + 0.001 * k)
        venv.step_async(sent)
        with pytest.raises(gymnasium.error.AlreadyPendingCallError):
            venv.step_async(np.full((4, 1), -0.5))  # the shared-buffer path (same dtype)
        with pytest.raises(gymnasium.error.AlreadyPendingCallError):
            venv.step_async([[-0.25]] * 4)          # the pickled path
        for refused in (lambda: venv.reset(seed=1), lambda: venv.call("k"),
                        lambda: venv.set_attr("k", 0)):
            with pytest.raises(gymnasium.error.AlreadyPendingCallError):
                refused()
        assert venv._actions.tobytes() == sent.tobytes(), k   # the buffer untouched
        obs = venv.step_wait()[0]
        assert obs.tobytes() == sent.tobytes(), k            # the step used its own actions
    assert venv.get_attr("k") == (0, 0, 0, 0)               # set_attr was refused
    with pytest.raises((pickle.PicklingError, AttributeError)):
        venv.set_attr("k", [1, 1, lambda: 0, 1])   # worker 1's values do not pickle
    assert venv.get_attr("k") == (0, 0, 0, 0)      # nothing sent, the replies in step
    venv.close()
    with pytest.raises(gymnasium.error.ClosedEnvironmentError):
        venv.step_async(np.full((4, 1), -0.5))
    assert venv._actions.tobytes() == sent.tobytes()


def _shm() -> set[str]:
    return set(os.listdir("/dev/shm"))


def _held_by_others(name: str) -> bool:
    """/dev/shm/name is mapped by a process other than this one (another job on the
    machine made it: not a leak of this test's)."""
    path, me = f"/dev/shm/{name}", os.getpid()
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            if int(pid) != me and path in Path(f"/proc/{pid}/maps").read_text():
                return True
        except OSError:
            continue
    return False


@pytest.mark.skipif(not os.path.isdir("/dev/shm"), reason="no /dev/shm")
@pytest.mark.parametrize("context", ["fork", pytest.param("spawn", marks=pytest.mark.slow)])
def test_no_shared_memory_segment_outlives_close_a_worker_error_or_death(context):
    for case in ("close", "error", "killed"):
        before = _shm()
        venv = WorkerVectorEnv([_Fails, partial(_Fails, 2), _Fails], workers=2,
                               context=context)
        venv.reset(seed=0)
        venv.step(np.zeros((3, 1)))
        procs = list(venv.processes)
        if case == "close":
            venv.close()
        elif case == "error":
            with pytest.raises(ValueError, match="planted failure"):
                venv.step(np.zeros((3, 1)))
        else:
            procs[1].kill()
            procs[1].join(5.0)
            with pytest.raises(RuntimeError, match=r"worker 1 \(sub-environments 2 ... 2\) "
                                                   r"died \(exit code -9\)"):
                venv.step(np.zeros((3, 1)))
        assert venv.closed and _gone(procs), case
        del venv
        leaked = [n for n in _shm() - before if not _held_by_others(n)]
        assert leaked == [], (context, case)


def test_pickles_in_the_middle_of_episodes_and_continues_bit_for_bit():
    kw = dict(scenario=SHORT, duration_s=1.2, plant="jsbsim", mode="residual", faults=SUITE,
              info="minimal")
    venv = WorkerVectorEnv([partial(FlightEnv, **kw)] * 3, workers=2)
    venv.reset(seed=[5, 6, 7])
    for k in range(120):                      # the episodes end at 120: pickled at the end,
        last = venv.step(_actions(k, 3))      # their autoreset pending
    assert last[3].all()
    twin = pickle.loads(pickle.dumps(venv))
    assert twin.workers == 2 and twin.processes[0].pid != venv.processes[0].pid
    for k in range(120, 130):                 # the autoreset, then the new episodes
        assert _same(venv.step(_actions(k, 3)), twin.step(_actions(k, 3))), k
    procs = venv.processes + twin.processes
    venv.close()
    twin.close()
    assert _gone(procs)


_CHILD = """
import hashlib, sys, numpy as np
sys.path.insert(0, {root!r})
from functools import partial
from tests.test_gym_workers import SHORT, SUITE, _trajectory
from ftcbed.gym.env import FlightEnv
from ftcbed.gym.workers import WorkerVectorEnv
kw = dict(scenario=SHORT, duration_s=1.2, plant="jsbsim", mode="residual", faults=SUITE,
          info="minimal")
v = WorkerVectorEnv([partial(FlightEnv, **kw)] * 3, workers=2)
h = hashlib.sha256()
for out in _trajectory(v, 21, 60):
    for x in out[:-1]:                  # the arrays, not the infos
        h.update(np.asarray(x).tobytes())
v.close()
print(h.hexdigest())
"""


@pytest.mark.slow
def test_same_seed_same_trajectory_in_another_process():
    out = subprocess.run([sys.executable, "-c", _CHILD.format(root=str(ROOT))],
                         capture_output=True, text=True, check=True, cwd=ROOT)
    kw = dict(scenario=SHORT, duration_s=1.2, plant="jsbsim", mode="residual", faults=SUITE,
              info="minimal")
    v = WorkerVectorEnv([partial(FlightEnv, **kw)] * 3, workers=1)
    h = hashlib.sha256()
    for step in _trajectory(v, 21, 60):
        for x in step[:-1]:
            h.update(np.asarray(x).tobytes())
    v.close()
    assert out.stdout.strip() == h.hexdigest()


def test_vector_checks_reset_determinism_and_data_not_reused():
    """gymnasium.utils.env_checker's checks that apply to a vector env: the same seed
    resets to the same observations, a step's returned arrays are not changed by the next
    step (copy=True), outputs lie in the batch spaces."""
    kw = dict(scenario=SHORT, duration_s=1.2, plant="ideal", mode="residual", faults=SUITE)
    venv = WorkerVectorEnv([partial(FlightEnv, **kw)] * 4, workers=2)
    o1, i1 = venv.reset(seed=13)
    first = venv.step(_actions(0, 4))
    kept = pickle.dumps(first)
    venv.step(_actions(1, 4))
    assert pickle.dumps(first) == kept
    o2, i2 = venv.reset(seed=13)
    assert _same((o1, i1), (o2, i2))
    assert venv.observation_space.contains(first[0]) and first[1].dtype == np.float64
    assert first[2].dtype == first[3].dtype == np.bool_
    seeds = venv.np_random_seed
    assert seeds == (13, 14, 15, 16)
    venv.set_attr("residual_scale", [0.1, 0.2, 0.3, 0.4])
    assert venv.get_attr("residual_scale") == (0.1, 0.2, 0.3, 0.4)
    venv.close()
