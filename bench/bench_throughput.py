"""Throughput ratios of issue 26, measured in one run, interleaved (each variant once per
round, --rounds rounds: the spread across rounds is reported, the machine's load moves).

    .venv/bin/python bench/bench_throughput.py [--rounds 2] [--seeds 8] [--json FILE]

1. campaign runs per minute, paper-case15 (40 s, JSBSim, the paper's (56) wind: every
   seed a new flight): local jobs 1, local jobs 2, Dask LocalCluster 2 workers as before
   issue 26 (spawned, every file sent back through the scheduler) and after (forked from
   the preloaded process, writing into the store). Ratios: local 2 / local 1 (>= 1.8
   wanted), Dask / local 2 (>= 0.9).
2. `ftcbed compare scenarios/paper-case14.yaml --controllers
   proposed,fractional,pid` (6 runs: JSBSim and ideal) with --jobs 2 against --jobs 1
   (sequential, in one process): wall of the command (>= 1.5 wanted).
3. what is not the flight in a campaign: per run, the campaign's wall at jobs 1 / runs
   against the flight loop's own wall (metrics.json wall_time_s) of the same runs.
4. one turbulent run: `ftcbed run scenarios/paper-case15.yaml --no-figures` wall against
   its flight's wall.
Wall clock on whatever else the machine is doing (2 cores shared): read the spread.
3 and 4 are also measured in CPU seconds (bench/flight_cpu.py logs each flight's own CPU,
the loop without its trim, from whichever process flies it; the campaign's CPU is this
process's plus its reaped children's), which the load does not inflate: the ratios
"..._cpu" are the issue's targets as CPU shares. Each measurement records the 1-minute
load average before it.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
import flight_cpu  # noqa: E402

# a command as `python -m ftcbed.cli ARGS`, with each flight's CPU logged to argv[1]
RUNNER = ("import sys; sys.path.insert(0, {bench!r}); import flight_cpu; "
          "flight_cpu.install(sys.argv[1]); from ftcbed.cli.main import main; "
          "sys.exit(main(sys.argv[2:]))").format(bench=str(ROOT / "bench"))


def _cpu_now() -> float:
    """CPU seconds of this process and of its reaped children."""
    s = resource.getrusage(resource.RUSAGE_SELF)
    c = resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


def _children_cpu() -> float:
    c = resource.getrusage(resource.RUSAGE_CHILDREN)
    return c.ru_utime + c.ru_stime


def _campaign(seeds: int, executor: str, jobs: int, fork: bool | None) -> dict:
    from ftcbed.campaign import executor as ex_mod
    from ftcbed.campaign.orchestrate import run_campaign
    from ftcbed.campaign.sweep import expand
    camp = expand(ROOT / "scenarios" / "paper-case15.yaml", seeds=tuple(range(1, seeds + 1)),
                  overrides=("outputs.telemetry.enabled=false", "outputs.figures=false"),
                  plants=("jsbsim",), controllers=("proposed",))
    # fork False: the executor before issue 26 (spawned workers, every file sent back
    # through the scheduler); True: forked from the preloaded process, writing the store
    saved = ex_mod.DaskExecutor.forks_local_workers, ex_mod.DaskExecutor.shares_store
    if fork is not None:
        ex_mod.DaskExecutor.forks_local_workers = property(lambda self: fork)
        ex_mod.DaskExecutor.shares_store = property(lambda self: fork)
    load = os.getloadavg()[0]
    try:
        with tempfile.TemporaryDirectory() as tmp:
            log = str(Path(tmp) / "flights.jsonl")
            flight_cpu.install(log)
            c0, k0 = _cpu_now(), _children_cpu()
            t0 = time.perf_counter()
            res = run_campaign(camp, Path(tmp) / "store", executor=executor, jobs=jobs)
            wall = time.perf_counter() - t0
            cpu, child_cpu = _cpu_now() - c0, _children_cpu() - k0
            assert res.n_flown == seeds and res.n_failed == 0, res
            flights = []
            for p in Path(tmp, "store", "runs").glob("*/metrics.json"):
                flights.append(json.loads(p.read_text())["wall_time_s"])
            logged = [x for x in flight_cpu.read(log) if x["pid"] != os.getpid()]
    finally:
        ex_mod.DaskExecutor.forks_local_workers, ex_mod.DaskExecutor.shares_store = saved
    fl_cpu = [x["flight_cpu_s"] for x in logged]
    out = {"wall_s": wall, "runs_per_min": seeds / wall * 60.0, "load_before": load,
           "flight_wall_s_mean": statistics.fmean(flights), "cpu_s": cpu,
           "children_cpu_s": child_cpu, "flights_logged": len(logged)}
    if len(logged) == seeds:
        f = statistics.fmean(fl_cpu)
        out.update(flight_cpu_s_mean=f,
                   trim_cpu_s_mean=statistics.fmean(x["trim_cpu_s"] for x in logged),
                   # per run: all the campaign's CPU (its own start, preload, tables too)
                   non_flight_share_cpu=(cpu / seeds - f) / f,
                   # per run, the workers only (fork, wind field, trim, metrics, store)
                   non_flight_share_worker_cpu=(child_cpu / seeds - f) / f)
    return out


def _command(args: list[str], log: str) -> tuple[float, float]:
    """(wall, CPU) seconds of `ftcbed ARGS` in a fresh process (CPU: it and its children)."""
    k0 = _children_cpu()
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", RUNNER, log] + args, cwd=ROOT,
                       capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode not in (0, 1):
        raise SystemExit(f"ftcbed {' '.join(args)}: exit {r.returncode}\n{r.stderr[-800:]}")
    return wall, _children_cpu() - k0


def _compare(jobs: int) -> dict:
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        wall, cpu = _command(["compare", "scenarios/paper-case14.yaml",
                              "--controllers", "proposed,fractional,pid", "--jobs", str(jobs),
                              "--out", str(Path(tmp) / "c"), "--no-figures"],
                             str(Path(tmp) / "flights.jsonl"))
        fl = flight_cpu.read(str(Path(tmp) / "flights.jsonl"))
    return {"wall_s": wall, "cpu_s": cpu, "load_before": load,
            "flight_cpu_s": sum(x["flight_cpu_s"] for x in fl if x["simulate_wall_s"] > 0.0),
            "flights_logged": len(fl)}


def _single_run() -> dict:
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "r"
        log = str(Path(tmp) / "flights.jsonl")
        wall, cpu = _command(["run", "scenarios/paper-case15.yaml", "--no-figures", "--out",
                              str(out)], log)
        flight = json.loads((out / "metrics.json").read_text())["wall_time_s"]
        (fl,) = flight_cpu.read(log)
    return {"command_wall_s": wall, "flight_wall_s": flight, "ratio": wall / flight,
            "command_cpu_s": cpu, "flight_cpu_s": fl["flight_cpu_s"],
            "trim_cpu_s": fl["trim_cpu_s"], "ratio_cpu": cpu / fl["flight_cpu_s"],
            "load_before": load}


def _spread(v: list[float]) -> dict:
    return {"values": v, "min": min(v), "max": max(v), "median": statistics.median(v)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--only", choices=("campaign", "commands"),
                    help="only the campaigns (1, 3) or only the commands (2, 4)")
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--variants", default="local_1,local_2,dask_2_before,dask_2_after",
                    help="the campaign variants flown (comma-separated)")
    ap.add_argument("--json", default=str(ROOT / "bench" / "results" / "throughput.json"))
    args = ap.parse_args(argv)
    variants = {"local_1": ("local", 1, None), "local_2": ("local", 2, None),
                "dask_2_before": ("dask", 2, False), "dask_2_after": ("dask", 2, True)}
    variants = {k: v for k, v in variants.items() if k in args.variants.split(",")}
    camp = {k: [] for k in variants}
    cmp1, cmp2, single = [], [], []
    for rnd in range(args.rounds):
        for k, (ex, jobs, fork) in variants.items():
            if args.only == "commands":
                break
            camp[k].append(_campaign(args.seeds, ex, jobs, fork))
            print(f"round {rnd}: campaign {k:13s} {camp[k][-1]['wall_s']:6.1f} s "
                  f"({camp[k][-1]['runs_per_min']:.1f} runs/min)", flush=True)
        if args.only == "campaign":
            continue
        cmp1.append(_compare(1))
        cmp2.append(_compare(2))
        single.append(_single_run())
        print(f"round {rnd}: compare jobs 1 {cmp1[-1]['wall_s']:.1f} s "
              f"({cmp1[-1]['cpu_s']:.1f} s CPU), jobs 2 {cmp2[-1]['wall_s']:.1f} s "
              f"({cmp2[-1]['cpu_s']:.1f} s CPU); run {single[-1]['command_wall_s']:.1f} s "
              f"({single[-1]['command_cpu_s']:.1f} s CPU) for a "
              f"{single[-1]['flight_wall_s']:.2f} s flight ({single[-1]['flight_cpu_s']:.2f} s "
              "CPU, trim excluded)", flush=True)

    def ratio(a, b):
        v = [x["runs_per_min"] / y["runs_per_min"] for x, y in zip(camp.get(a, []), camp.get(b, []))]
        return _spread(v) if v else None

    def spread(v):
        return _spread(v) if v else None
    overhead = [(c["wall_s"] / args.seeds - c["flight_wall_s_mean"]) / c["flight_wall_s_mean"]
                for c in camp.get("local_1", [])]
    out = {"cpus": os.cpu_count(), "load_avg_at_end": os.getloadavg(), "rounds": args.rounds,
           "seeds": args.seeds, "campaign": camp,
           "ratios": {"local_2_over_local_1": ratio("local_2", "local_1"),
                      "dask_after_over_local_2": ratio("dask_2_after", "local_2"),
                      "dask_before_over_local_2": ratio("dask_2_before", "local_2"),
                      "compare_jobs2_speedup": spread([a["wall_s"] / b["wall_s"]
                                                       for a, b in zip(cmp1, cmp2)]),
                      "compare_jobs2_cpu_over_jobs1_cpu": spread([b["cpu_s"] / a["cpu_s"]
                                                                 for a, b in zip(cmp1, cmp2)]),
                      "campaign_non_flight_share_of_flight": spread(overhead),
                      "campaign_non_flight_share_cpu": spread(
                          [c["non_flight_share_cpu"] for c in camp.get("local_1", [])
                           if "non_flight_share_cpu" in c]),
                      "campaign_non_flight_share_worker_cpu": spread(
                          [c["non_flight_share_worker_cpu"] for c in camp.get("local_1", [])
                           if "non_flight_share_worker_cpu" in c]),
                      "single_turbulent_run_command_over_flight":
                          spread([s["ratio"] for s in single]),
                      "single_turbulent_run_command_over_flight_cpu":
                          spread([s["ratio_cpu"] for s in single])},
           "compare": {"jobs_1": cmp1, "jobs_2": cmp2}, "single_run": single}
    for k, v in out["ratios"].items():
        if v is None:
            continue
        print(f"{k:45s} median {v['median']:.2f} (min {v['min']:.2f}, max {v['max']:.2f})")
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
