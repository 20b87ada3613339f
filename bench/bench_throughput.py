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
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FTCBED = [sys.executable, "-m", "ftcbed.cli"]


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
    try:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            res = run_campaign(camp, tmp, executor=executor, jobs=jobs)
            wall = time.perf_counter() - t0
            assert res.n_flown == seeds and res.n_failed == 0, res
            flights = []
            for p in Path(tmp, "runs").glob("*/metrics.json"):
                flights.append(json.loads(p.read_text())["wall_time_s"])
    finally:
        ex_mod.DaskExecutor.forks_local_workers, ex_mod.DaskExecutor.shares_store = saved
    return {"wall_s": wall, "runs_per_min": seeds / wall * 60.0,
            "flight_wall_s_mean": statistics.fmean(flights)}


def _command(args: list[str]) -> float:
    t0 = time.perf_counter()
    r = subprocess.run(FTCBED + args, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode not in (0, 1):
        raise SystemExit(f"ftcbed {' '.join(args)}: exit {r.returncode}\n{r.stderr[-800:]}")
    return wall


def _compare(jobs: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        return _command(["compare", "scenarios/paper-case14.yaml",
                         "--controllers", "proposed,fractional,pid", "--jobs", str(jobs),
                         "--out", str(Path(tmp) / "c"), "--no-figures"])


def _single_run() -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "r"
        wall = _command(["run", "scenarios/paper-case15.yaml", "--no-figures", "--out", str(out)])
        flight = json.loads((out / "metrics.json").read_text())["wall_time_s"]
    return {"command_wall_s": wall, "flight_wall_s": flight, "ratio": wall / flight}


def _spread(v: list[float]) -> dict:
    return {"values": v, "min": min(v), "max": max(v), "median": statistics.median(v)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--only", choices=("campaign", "commands"),
                    help="only the campaigns (1, 3) or only the commands (2, 4)")
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--json", default=str(ROOT / "bench" / "results" / "throughput.json"))
    args = ap.parse_args(argv)
    variants = {"local_1": ("local", 1, None), "local_2": ("local", 2, None),
                "dask_2_before": ("dask", 2, False), "dask_2_after": ("dask", 2, True)}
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
        print(f"round {rnd}: compare jobs 1 {cmp1[-1]:.1f} s, jobs 2 {cmp2[-1]:.1f} s; run "
              f"{single[-1]['command_wall_s']:.1f} s for a {single[-1]['flight_wall_s']:.2f} s "
              "flight", flush=True)

    def ratio(a, b):
        v = [x["runs_per_min"] / y["runs_per_min"] for x, y in zip(camp[a], camp[b])]
        return _spread(v) if v else None

    def spread(v):
        return _spread(v) if v else None
    overhead = [(c["wall_s"] / args.seeds - c["flight_wall_s_mean"]) / c["flight_wall_s_mean"]
                for c in camp["local_1"]]
    out = {"cpus": os.cpu_count(), "load_avg_at_end": os.getloadavg(), "rounds": args.rounds,
           "seeds": args.seeds, "campaign": camp,
           "ratios": {"local_2_over_local_1": ratio("local_2", "local_1"),
                      "dask_after_over_local_2": ratio("dask_2_after", "local_2"),
                      "dask_before_over_local_2": ratio("dask_2_before", "local_2"),
                      "compare_jobs2_speedup": spread([a / b for a, b in zip(cmp1, cmp2)]),
                      "campaign_non_flight_share_of_flight": spread(overhead),
                      "single_turbulent_run_command_over_flight":
                          spread([s["ratio"] for s in single])},
           "compare_wall_s": {"jobs_1": cmp1, "jobs_2": cmp2}, "single_run": single}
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
