"""Benchmarks of ftcbed.gym (issue 27): the batched ideal model's aircraft-steps per second,
one environment's step against `simulate`'s tick, and the JSBSim AsyncVectorEnv's scaling.

    .venv/bin/python bench/bench_gym.py [--repeats N] [--n 512] [--json PATH] [--parts batch,...]
                                        [--with-nrt] [--no-latest]

aircraft_steps_per_s: ftcbed.flight.batch.IdealBatch, n aircraft, one step = one 100 Hz
  control tick of the paper's law with the 100 Hz fast-mode ideal plant (light-turbulence:
  steady wind, light Dryden turbulence, a 1-cosine gust; an elevator effectiveness loss at
  12 s), 1000 ticks after the first; threads 1 and 2 (blocks of aircraft in parallel);
  mode "tick" (one call per tick: an agent in the loop) and "run" (`IdealBatch.run`: the
  1000 ticks in one compiled call per block, no agent: campaigns). The headline
  `aircraft_steps_per_s` is the best 2-thread wall figure; `aircraft_steps_per_s_one_thread`
  the best 1-thread one.
  Wall figures (what an agent gets on this shared machine) and CPU figures (aircraft-steps
  per CPU second of this process: the machine's load does not enter); `start_ms`: the
  episode start per aircraft (its Dryden realisation, fault schedule), not in the figure.
single_env: Residual-v0 step (gymnasium.make, with its wrappers; and the bare env) per
  control tick, against `simulate` per tick, same scenario (paper-calm 40 s), both plants.
async_scaling (--parts async or async_scaling): JSBSim Residual-v0 env-steps per wall second,
  AsyncVectorEnv of 2 sub-environments against SyncVectorEnv(1) in this process, for
  info="full" and "minimal", with the per-step cost breakdown and the floor under it (the
  pipe's round trip, a sleeping worker's cold step; `async_scaling`'s docstring).
vector_scaling (--parts vector): ftcbed.gym.workers.WorkerVectorEnv (several JSBSim envs per
  worker process) at num_envs 2, 8, 16 with workers 1 and 2, against one process stepping
  the same envs in turn and Gymnasium's AsyncVectorEnv of them, wall and CPU
  (`vector_scaling`'s docstring).
--with-nrt: every kernel compiled with Numba's reference counting (fdm/jit.py's fallback for
a Numba without `_nrt=False`), for the A/B of bench/results/nrt-ab.json; --no-latest: only
--json is written. Best of N (CPU s where stated). Writes `gym` into bench/results/latest.json (the other keys
are run_bench.py's, kept) and the same to --json (its parts not measured this time kept).
Each part's result holds its own `measured` stamp (bench/measured.py: machine, load at its
start and end, UTC times, git commit), so a kept part keeps the load it was measured at;
`this_run` describes this run and names its parts.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

import measured  # noqa: E402  (bench/measured.py)


def _turbulent(sim_rate_hz=100.0):
    from ftcbed.flight.fly import scenario_of
    return scenario_of(str(ROOT / "scenarios" / "light-turbulence.yaml"), {
        "sim_rate_hz": sim_rate_hz, "plant.name": "ideal", "faults": [
            {"target": "elevator", "kind": "effectiveness", "start_s": 12.0,
             "magnitude": 0.5}]}, None)


def batch_rate(n: int, threads: int, repeats: int, ticks: int = 1000,
               mode: str = "tick") -> dict:
    """mode "tick": one `IdealBatch.tick` call per control tick (an agent in the loop);
    "run": `IdealBatch.run(ticks)`, all ticks in one compiled call per block of aircraft."""
    from ftcbed.flight.batch import IdealBatch
    sc = _turbulent()
    b = IdealBatch(sc, n, threads=threads)
    c0, w0 = time.process_time(), time.perf_counter()
    for i in range(n):
        b.start(i, dataclasses.replace(sc, seed=i))
    start_ms = (time.perf_counter() - w0) / n * 1e3
    b.tick()                                     # compiles (or loads) the kernels
    b.run(1)
    best_w = best_c = None
    res = np.zeros((n, 2))
    for _ in range(repeats):
        for i in range(n):                       # the same episodes again, from t = 0
            b.start(i, dataclasses.replace(sc, seed=i))
        b.tick(res)
        c0, w0 = time.process_time(), time.perf_counter()
        if mode == "run":
            b.run(ticks, res)
        else:
            for _ in range(ticks):
                b.tick(res)
        w, c = time.perf_counter() - w0, time.process_time() - c0
        assert b.alive.all() and (b.k == ticks + 1).all()
        best_w = w if best_w is None else min(best_w, w)
        best_c = c if best_c is None else min(best_c, c)
    return {"n": n, "threads": threads, "mode": mode, "ticks": ticks,
            "aircraft_steps_per_s_wall": n * ticks / best_w,
            "aircraft_steps_per_cpu_s": n * ticks / best_c, "start_ms": start_ms,
            "load_average_after": os.getloadavg()[0]}


def single_env(plant: str, repeats: int) -> dict:
    import gymnasium

    import ftcbed.gym  # noqa: F401
    from ftcbed.flight.assemble import assemble
    from ftcbed.scenario.schema import load_scenario
    sc = load_scenario(ROOT / "scenarios" / "paper-calm.yaml")
    ticks = int(round(sc.duration_s * sc.control_rate_hz))
    out = {"plant": plant, "ticks": ticks}
    best = None
    for _ in range(repeats):
        f = assemble(sc, plant)
        c0 = time.process_time()
        f.fly()
        c = time.process_time() - c0
        best = c if best is None else min(best, c)
    out["simulate_us_per_tick"] = best / (ticks + 1) * 1e6
    for name, make in (("env_us_per_step", lambda: gymnasium.make(
            "ftcbed/Residual-v0", scenario=sc, plant=plant)), ("bare_env_us_per_step",
                                                              lambda: ftcbed.gym.FlightEnv(
                                                                  sc, plant, mode="residual"))):
        best = None
        zero = np.zeros(1)
        for _ in range(repeats):
            env = make()
            env.reset(seed=0)
            c0 = time.process_time()
            n = 0
            while True:
                _, _, te, tr, _ = env.step(zero)
                n += 1
                if te or tr:
                    break
            c = time.process_time() - c0
            best = c if best is None else min(best, c / n)
        out[name] = best * 1e6
    out["env_over_simulate"] = out["env_us_per_step"] / out["simulate_us_per_tick"]
    out["bare_env_over_simulate"] = out["bare_env_us_per_step"] / out["simulate_us_per_tick"]
    return out


def _make_jsbsim(info="full"):
    import ftcbed.gym
    from ftcbed.scenario.schema import load_scenario
    sc = load_scenario(ROOT / "scenarios" / "paper-calm.yaml")
    return ftcbed.gym.FlightEnv(sc, "jsbsim", mode="residual", info=info)


class _Replay:
    """A JSBSim Residual-v0's spaces, one observation and one step's info, returned without
    flying: what a vector env costs beside the flight (IPC, info aggregation)."""

    def __new__(cls, info="full"):
        import gymnasium

        class Replay(gymnasium.Env):
            def __init__(self):
                e = _make_jsbsim(info)
                self.action_space, self.observation_space = e.action_space, e.observation_space
                self.o, self.i0 = e.reset(seed=0)
                self.step_out = e.step(np.zeros(1))

            def reset(self, *, seed=None, options=None):
                return self.o, self.i0

            def step(self, action):
                return self.step_out
        return Replay()


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of process pid so far (/proc, clock-tick resolution)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _vector_rate(build, steps: int, repeats: int) -> dict:
    """Best of `repeats`: wall, parent-process CPU and worker CPU (each, mean) us per
    vector step, env-steps/s, the workers' thread counts."""
    best = None
    for _ in range(repeats):
        venv = build()
        venv.reset(seed=0)
        a = np.zeros((venv.num_envs, 1))
        venv.step(a)
        procs = [p.pid for p in getattr(venv, "processes", ())]
        k0 = [_cpu_s(p) for p in procs]
        w0, c0 = time.perf_counter(), time.process_time()
        for _ in range(steps):
            venv.step(a)
        w, c = time.perf_counter() - w0, time.process_time() - c0
        k = [_cpu_s(p) - q for p, q in zip(procs, k0)]
        threads = [len(os.listdir(f"/proc/{p}/task")) for p in procs]
        venv.close()
        r = {"wall_us_per_step": w / steps * 1e6, "parent_cpu_us_per_step": c / steps * 1e6,
             "worker_cpu_us_per_step": float(np.mean(k)) / steps * 1e6 if k else None,
             "env_steps_per_s": venv.num_envs * steps / w, "worker_threads": threads}
        if best is None or r["env_steps_per_s"] > best["env_steps_per_s"]:
            best = r
    return best


def _echo(conn) -> None:
    """A worker that sends back each message it receives (bytes) until b"" arrives."""
    while True:
        m = conn.recv_bytes()
        if not m:
            break
        conn.send_bytes(m)


def pipe_round_trip(workers: int, repeats: int, rounds: int = 5000) -> dict:
    """The operating system's floor under a vector step: a one-byte message to each of
    `workers` processes over a multiprocessing Pipe and back (no pickling, no env), as
    AsyncVectorEnv's step_async / step_wait order them: wall, parent CPU and worker CPU
    (each, mean) us per round (best of `repeats`)."""
    import multiprocessing as mp
    ctx = mp.get_context()                       # AsyncVectorEnv's default context
    best = None
    for _ in range(repeats):
        pipes, procs = [], []
        for _ in range(workers):
            a, b = ctx.Pipe()
            p = ctx.Process(target=_echo, args=(b,), daemon=True)
            p.start()
            pipes.append(a)
            procs.append(p)
        for k in range(rounds // 10 + rounds):
            if k == rounds // 10:                # after the warm-up rounds
                k0 = [_cpu_s(p.pid) for p in procs]
                w0, c0 = time.perf_counter(), time.process_time()
            for a in pipes:
                a.send_bytes(b"x")
            for a in pipes:
                a.recv_bytes()
        w, c = time.perf_counter() - w0, time.process_time() - c0
        k = [_cpu_s(p.pid) - q for p, q in zip(procs, k0)]
        for a, p in zip(pipes, procs):
            a.send_bytes(b"")
            p.join()
        r = {"workers": workers, "wall_us_per_round": w / rounds * 1e6,
             "parent_cpu_us_per_round": c / rounds * 1e6,
             "worker_cpu_us_per_round": float(np.mean(k)) / rounds * 1e6}
        if best is None or r["wall_us_per_round"] < best["wall_us_per_round"]:
            best = r
    return best


def cold_step(info: str, repeats: int, pairs: int = 700, pause_s: float = 3e-4) -> dict:
    """The JSBSim env's step CPU (us, mean over `pairs`, best of `repeats`) after a
    `pause_s` sleep ("after_pause_us": what a vector env's worker pays, asleep on its pipe
    between steps while its core's caches serve other processes) and right after that
    step ("hot_us"), alternating in this process, timed around `step` only."""
    env = _make_jsbsim(info)
    zero = np.zeros(1)
    best = None
    for _ in range(repeats):
        env.reset(seed=0)
        cold = hot = 0
        for _ in range(pairs):
            time.sleep(pause_s)
            c0 = time.thread_time_ns()
            env.step(zero)
            c1 = time.thread_time_ns()
            env.step(zero)
            c2 = time.thread_time_ns()
            cold, hot = cold + c1 - c0, hot + c2 - c1
        r = (cold / pairs / 1e3, hot / pairs / 1e3)
        best = r if best is None or sum(r) < sum(best) else best
    return {"pause_us": pause_s * 1e6, "after_pause_us": best[0], "hot_us": best[1],
            "penalty_us": best[0] - best[1]}


def async_scaling(repeats: int, steps: int = 1500) -> dict:
    """The JSBSim AsyncVectorEnv(2) against one process (SyncVectorEnv(1)), for each info
    level, with the cost breakdown: the env's step in this process (CPU, t_env), what a
    vector env adds per step without the flight (a `_Replay` env: Sync's info aggregation;
    Async's pipes, pickling and aggregation: CPU of the parent t_parent and of each worker
    t_worker), the env step's CPU after a pause (`cold_step`: what a worker that sleeps
    between steps pays) and the pipe's own round trip (`pipe_round_trip`). Two models of
    the speed-up, t1 one process's CPU per env step (the env's step and Sync's
    aggregation): `speedup_bound_2_cores` = 2 t1 / max(t_env + t_worker, (2 (t_env +
    t_worker) + t_parent) / 2), the CPU bound on 2 idle cores if the parent's work
    overlapped the workers'; `speedup_serial_cpu` = 2 t1 / (P + W), P and W the parent's
    and each worker's CPU per vector step in the real AsyncVectorEnv(2) run: Gymnasium's
    order (the parent sends, the workers step, the parent collects; neither overlaps the
    other) without the wake-up latencies. `env_step_us_for_1p8x`: the env step at which
    that model gives 1.8x, the overheads P + W - t_env and t1 - t_env held fixed
    (9 (P + W - t_env) - 10 (t1 - t_env)). On a loaded machine the wall time adds the
    wake-up latency of each pipe round trip (the replay's wall_us_per_step)."""
    import gymnasium
    from functools import partial
    out = {"steps": steps}
    for info in ("full", "minimal"):
        make = partial(_make_jsbsim, info)
        env = make()
        zero = np.zeros(1)
        best = None
        for _ in range(repeats):
            env.reset(seed=0)                     # steps x repeats exceed one episode
            c0 = time.process_time()
            for _ in range(steps):
                env.step(zero)
            c = time.process_time() - c0
            best = c if best is None else min(best, c)
        t_env = best / steps * 1e6
        replay = partial(_Replay, info)
        sync, async_ = gymnasium.vector.SyncVectorEnv, gymnasium.vector.AsyncVectorEnv
        one = _vector_rate(partial(sync, [make]), steps, repeats)
        two = _vector_rate(partial(async_, [make] * 2), steps, repeats)
        sync_replay = _vector_rate(partial(sync, [replay]), steps, repeats)
        async_replay = _vector_rate(partial(async_, [replay] * 2), 4 * steps, repeats)
        t1 = t_env + sync_replay["parent_cpu_us_per_step"]
        t_parent = async_replay["parent_cpu_us_per_step"]
        t_worker = async_replay["worker_cpu_us_per_step"]
        bound = 2 * t1 / max(t_env + t_worker, (2 * (t_env + t_worker) + t_parent) / 2)
        p_cpu, w_cpu = two["parent_cpu_us_per_step"], two["worker_cpu_us_per_step"]
        t1_cpu = one["parent_cpu_us_per_step"]
        out[info] = {"env_step_cpu_us": t_env, "one_process": one, "async_2": two,
                     "replay_sync_1": sync_replay, "replay_async_2": async_replay,
                     "cold_step": cold_step(info, repeats),
                     "speedup": two["env_steps_per_s"] / one["env_steps_per_s"],
                     "speedup_bound_2_cores": bound,
                     "speedup_serial_cpu": 2 * t1_cpu / (p_cpu + w_cpu),
                     "env_step_us_for_1p8x": 9.0 * (p_cpu + w_cpu - t_env)
                     - 10.0 * (t1_cpu - t_env)}
    out["pipe_round_trip"] = [pipe_round_trip(k, repeats) for k in (1, 2)]
    out["speedup"] = max(out[i]["speedup"] for i in ("full", "minimal"))
    out["env_steps_per_s"] = {"one_process": out["minimal"]["one_process"]["env_steps_per_s"],
                              "async_2": out["minimal"]["async_2"]["env_steps_per_s"]}
    return out


def _one_process(n: int, info: str, steps: int) -> dict:
    """n JSBSim Residual-v0 envs stepped in turn in this process (no vector env: the
    fastest one process can do), wall and CPU us per vector step of n env steps."""
    envs = [_make_jsbsim(info) for _ in range(n)]
    for i, e in enumerate(envs):
        e.reset(seed=i)
    a = np.zeros(1)
    for e in envs:
        e.step(a)
    w0, c0 = time.perf_counter(), time.process_time()
    for _ in range(steps):
        for e in envs:
            e.step(a)
    w, c = time.perf_counter() - w0, time.process_time() - c0
    return {"wall_us_per_step": w / steps * 1e6, "parent_cpu_us_per_step": c / steps * 1e6,
            "env_steps_per_s": n * steps / w, "env_steps_per_cpu_s": n * steps / c}


def _pool_rate(build, steps: int) -> dict:
    """One run of a vector env with worker processes (`processes`): wall, the parent's and
    each worker's CPU us per vector step, env-steps per wall and per CPU second (all
    processes), the load average after."""
    venv = build()
    venv.reset(seed=0)
    a = np.zeros((venv.num_envs, 1))
    venv.step(a)
    procs = [p.pid for p in venv.processes]
    k0 = [_cpu_s(p) for p in procs]
    w0, c0 = time.perf_counter(), time.process_time()
    for _ in range(steps):
        venv.step(a)
    w, c = time.perf_counter() - w0, time.process_time() - c0
    k = [(_cpu_s(p) - q) / steps * 1e6 for p, q in zip(procs, k0)]
    venv.close()
    parent = c / steps * 1e6
    return {"wall_us_per_step": w / steps * 1e6, "parent_cpu_us_per_step": parent,
            "worker_cpu_us_per_step": k, "env_steps_per_s": venv.num_envs * steps / w,
            "env_steps_per_cpu_s": venv.num_envs * steps / ((parent + sum(k)) * steps / 1e6),
            "load_average_after": os.getloadavg()[0]}


def vector_scaling(repeats: int, steps: int = 300, sizes=(2, 8, 16)) -> dict:
    """ftcbed.gym.workers.WorkerVectorEnv over n JSBSim Residual-v0 envs (paper-calm, 1 kHz
    plant, 100 Hz control), workers 1 and 2, against one process stepping the same n envs
    in turn (`_one_process`), and Gymnasium's AsyncVectorEnv of the same n envs (one
    process each), info "minimal" (and "full" at the largest n); best of `repeats` per
    row, the rows interleaved per repeat. Per row: wall and CPU us per vector step (parent,
    each worker), env-steps per wall second and per CPU second of all its processes,
    `speedup` = wall env-steps/s over one process's, `speedup_cpu_bound` = the one
    process's CPU per vector step over max(P + max W, (P + sum W) / 2), P the parent's and
    W a worker's CPU per vector step: the speed-up 2 idle cores allow at these CPU costs
    (parent and workers in turn, or every core busy), the load not entering."""
    import gymnasium
    from functools import partial

    from ftcbed.gym.workers import WorkerVectorEnv
    rows = []
    for n in sizes:
        for info in ("minimal", "full") if n == max(sizes) else ("minimal",):
            make = partial(_make_jsbsim, info)
            build = {"one_process": None,
                     "workers_1": partial(WorkerVectorEnv, [make] * n, workers=1),
                     "workers_2": partial(WorkerVectorEnv, [make] * n, workers=2),
                     "gymnasium_async": partial(gymnasium.vector.AsyncVectorEnv, [make] * n)}
            best: dict = {}
            for _ in range(repeats):
                for name, b in build.items():
                    r = _one_process(n, info, steps) if b is None else _pool_rate(b, steps)
                    if name not in best or r["env_steps_per_s"] > best[name]["env_steps_per_s"]:
                        best[name] = r
            one = best["one_process"]
            for name, r in best.items():
                r["speedup"] = r["env_steps_per_s"] / one["env_steps_per_s"]
                if name != "one_process":
                    p, w = r["parent_cpu_us_per_step"], r["worker_cpu_us_per_step"]
                    r["speedup_cpu_bound"] = one["parent_cpu_us_per_step"] / max(
                        p + max(w), (p + sum(w)) / 2)
            rows.append({"num_envs": n, "info": info, "steps": steps, **best})
    two = [r for r in rows if r["info"] == "minimal"]
    return {"rows": rows, "speedup_workers_2": {str(r["num_envs"]): r["workers_2"]["speedup"]
                                                for r in two}}


#: the parts of this script (--parts), in the module docstring's order
PARTS = ("batch", "single_env", "async", "vector")
#: each part's key in the results
PART_KEYS = {"batch": "batch", "single_env": "single_env", "async": "async_scaling",
             "vector": "vector_scaling"}


def measure(repeats: int, n: int = 512, parts=PARTS) -> dict:
    """Every figure of this script (the module docstring) as one dict (`parts` of it). Each
    part's result holds its own `measured` (bench/measured.py: machine, load start/end, UTC
    time, git commit; in each row of the list parts batch and single_env); `this_run` the
    same for the whole call and the parts it measured, not for parts a results file kept."""
    run0 = measured.start()
    res: dict = {}
    timed = measured.part
    if "batch" in parts:
        res["batch"] = [timed(batch_rate, n, t, repeats, 1000, m) for m in ("tick", "run")
                        for t in (1, 2)]
    if "single_env" in parts:
        res["single_env"] = [timed(single_env, p, repeats) for p in ("ideal", "jsbsim")]
    if "async" in parts:
        res["async_scaling"] = timed(async_scaling, repeats)
    if "vector" in parts:
        res["vector_scaling"] = timed(vector_scaling, repeats)
    if "batch" in parts:
        two = [r for r in res["batch"] if r["threads"] == 2]
        best = max(two, key=lambda r: r["aircraft_steps_per_s_wall"])
        res["aircraft_steps_per_s"] = best["aircraft_steps_per_s_wall"]
        res["aircraft_steps_per_s_one_thread"] = max(
            r["aircraft_steps_per_s_wall"] for r in res["batch"] if r["threads"] == 1)
        res["aircraft_steps_per_cpu_s"] = max(r["aircraft_steps_per_cpu_s"]
                                              for r in res["batch"])
    res["this_run"] = dict(measured.stamp(run0), parts=[PART_KEYS[p] for p in parts])
    return res


def merged(kept: dict, res: dict) -> dict:
    """A results file's parts `kept` from earlier runs with this run's `res` over them: each
    part carries its own `measured` stamp (a kept part from before bench/measured.py, with
    none: "measured": None, not stored); `this_run` is res's (the parts it names). The one
    `machine` header of older files is dropped: it stated the last run's load for all."""
    out = {k: v for k, v in kept.items() if k != "machine"}
    for key in PART_KEYS.values():
        rows = out.get(key)
        for r in (rows if isinstance(rows, list) else [rows] if isinstance(rows, dict) else ()):
            r.setdefault("measured", None)
    return dict(out, **res)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--n", type=int, default=512)
    ap.add_argument("--json", default=str(ROOT / "bench" / "results" / "gym.json"))
    ap.add_argument("--parts", default="batch,single_env,async,vector",
                    help="comma-separated: batch, single_env, async, vector (default: all)")
    ap.add_argument("--with-nrt", action="store_true",
                    help="compile every kernel with Numba's reference counting (fdm/jit.py's "
                         "fallback): the A/B of docs/speed.md")
    ap.add_argument("--no-latest", action="store_true",
                    help="write only --json, not bench/results/latest.json (an A/B's runs)")
    args = ap.parse_args(argv)
    if args.with_nrt:
        from ftcbed.fdm import jit
        jit.with_reference_counting()
    # a part may also be named by its key in the results (async_scaling: async)
    alias = {"async_scaling": "async", "vector_scaling": "vector"}
    parts = tuple(alias.get(p, p) for p in args.parts.split(","))
    unknown = [p for p in parts if p not in PARTS]
    if unknown:
        ap.error(f"--parts: unknown {', '.join(unknown)} (one of {', '.join(PARTS)})")
    res = measure(args.repeats, args.n, parts)
    load0 = res["this_run"]["load_average_start"][0]
    out = Path(args.json)
    kept = json.loads(out.read_text()) if out.exists() else {}
    if "batch" in res:      # a summary of earlier batch runs no longer describes the figures
        for k in ("bench_runs", "median_of_runs", "note"):
            kept.pop(k, None)
    res["this_run"]["kernels_reference_counted"] = args.with_nrt
    out.write_text(json.dumps(merged(kept, res), indent=2) + "\n")
    latest = ROOT / "bench" / "results" / "latest.json"
    if not args.no_latest:
        doc = json.loads(latest.read_text()) if latest.exists() else {}
        doc["gym"] = merged(doc.get("gym", {}), res)
        if "aircraft_steps_per_s" in res:   # beside run_bench.py's header: the batch part's stamp
            doc["aircraft_steps_per_s"] = res["aircraft_steps_per_s"]
            doc["aircraft_steps_per_s_measured"] = res["batch"][0]["measured"]
        latest.write_text(json.dumps(doc, indent=2) + "\n")
    for r in res.get("batch", ()):
        print(f"batch n={r['n']} threads={r['threads']} {r['mode']}: "
              f"{r['aircraft_steps_per_s_wall']:.3g} aircraft-steps/s wall, "
              f"{r['aircraft_steps_per_cpu_s']:.3g} per CPU s; episode start "
              f"{r['start_ms']:.2f} ms per aircraft; load {r['load_average_after']:.1f}")
    for r in res.get("single_env", ()):
        print(f"{r['plant']}: simulate {r['simulate_us_per_tick']:.1f} us/tick, env step "
              f"{r['env_us_per_step']:.1f} us ({r['env_over_simulate']:.2f}x; bare env "
              f"{r['bare_env_us_per_step']:.1f} us, {r['bare_env_over_simulate']:.2f}x)")
    a = res.get("async_scaling")
    for info in ("full", "minimal") if a else ():
        r = a[info]
        print(f"JSBSim AsyncVectorEnv(2), info={info}: {r['async_2']['env_steps_per_s']:.0f} "
              f"env-steps/s against {r['one_process']['env_steps_per_s']:.0f} in one process: "
              f"{r['speedup']:.2f}x (bound {r['speedup_bound_2_cores']:.2f}x); env step "
              f"{r['env_step_cpu_us']:.0f} us CPU; without the flight: Sync(1) "
              f"{r['replay_sync_1']['parent_cpu_us_per_step']:.0f} us, Async(2) parent "
              f"{r['replay_async_2']['parent_cpu_us_per_step']:.0f} us CPU, workers "
              f"{r['replay_async_2']['worker_cpu_us_per_step']:.0f} us CPU each, "
              f"{r['replay_async_2']['wall_us_per_step']:.0f} us wall per vector step; "
              f"worker threads {r['async_2']['worker_threads']}; env step "
              f"{r['cold_step']['after_pause_us']:.0f} us CPU after a "
              f"{r['cold_step']['pause_us']:.0f} us pause, {r['cold_step']['hot_us']:.0f} hot; "
              f"serial CPU model {r['speedup_serial_cpu']:.2f}x: 1.8x needs an env step of "
              f"{r['env_step_us_for_1p8x']:.0f} us")
    for r in a["pipe_round_trip"] if a else ():
        print(f"pipe round trip, {r['workers']} worker(s), one byte: "
              f"{r['wall_us_per_round']:.1f} us wall, parent {r['parent_cpu_us_per_round']:.1f}"
              f" us CPU, each worker {r['worker_cpu_us_per_round']:.1f} us CPU")
    for r in res["vector_scaling"]["rows"] if "vector_scaling" in res else ():
        one = r["one_process"]
        print(f"JSBSim n={r['num_envs']} info={r['info']}: one process "
              f"{one['env_steps_per_s']:.0f} env-steps/s ({one['parent_cpu_us_per_step']:.0f} "
              f"us CPU a vector step)")
        for name in ("workers_1", "workers_2", "gymnasium_async"):
            x = r[name]
            print(f"  {name}: {x['env_steps_per_s']:.0f} env-steps/s, {x['speedup']:.2f}x "
                  f"wall, CPU bound {x['speedup_cpu_bound']:.2f}x; parent "
                  f"{x['parent_cpu_us_per_step']:.0f} us, workers "
                  f"{', '.join(f'{w:.0f}' for w in x['worker_cpu_us_per_step'][:4])} us CPU a "
                  f"vector step; load {x['load_average_after']:.1f}")
    print(f"load average {load0:.1f} -> {res['this_run']['load_average_end'][0]:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
