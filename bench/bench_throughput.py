"""Throughput ratios of issue 26, measured in one run, interleaved (each variant once per
round, --rounds rounds: the spread across rounds is reported, the machine's load moves).

    .venv/bin/python bench/bench_throughput.py [--rounds 2] [--seeds 16] [--base DIR] [--json FILE]

1. campaign runs per minute, paper-case15 (40 s, JSBSim, the paper's (56) wind: every
   seed a new flight; --seeds 16 by default, issue 26's own measurement `ftcbed campaign
   scenarios/paper-case15.yaml --seeds 1-16 --plants jsbsim --jobs J`): local jobs 1, local jobs 2, Dask LocalCluster 2 workers as before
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
Every variant is a fresh `ftcbed` process (bench/timed_cli.py), so start-up and imports
count. 3 and 4 are also measured in CPU seconds (bench/flight_cpu.py logs each flight's own CPU,
the loop without its trim, from whichever process flies it; the campaign's CPU is this
process's plus its reaped children's), which the load does not inflate: the ratios
"..._cpu" are the issue's targets as CPU shares. "..._cpu_bound": the speed-up two free
cores would give (sequential CPU over the parallel command's own CPU plus half of its
workers'): with the kernel's autogroup scheduling, a loaded machine gives a command's
process group its share whatever its number of processes, so the wall-clock speed-ups of
1 and 2 are load-limited there. Each measurement records the 1-minute load average before.
The trees' .pyc are written first (unless --no-compile), as a user's first run does.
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
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
import flight_cpu  # noqa: E402


@dataclass(frozen=True)
class Tree:
    """A checkout to measure: its Python (its own venv) and its folder (the cwd)."""
    python: str
    root: Path


def _children_cpu() -> float:
    c = resource.getrusage(resource.RUSAGE_CHILDREN)
    return c.ru_utime + c.ru_stime


def _compile_sources(tree: Tree) -> None:
    """Write the .pyc of the tree's own packages, as a first run of an installed checkout
    does: with PYTHONDONTWRITEBYTECODE set (as in this machine's sessions) none is written
    and every command compiles about 80 modules from source again (0.3-0.6 s CPU)."""
    subprocess.run([tree.python, "-m", "compileall", "-q", "ftcbed", "fdm", "controller"],
                   cwd=tree.root, check=True, capture_output=True)


def _command(tree: Tree, args: list[str], tmp: str, env: dict | None = None) -> dict:
    """`ftcbed ARGS` in a fresh process (bench/timed_cli.py): wall and CPU seconds (the
    command and its workers; "self_cpu_s" the command's own process), and the flights it
    flew ("flights": bench/flight_cpu.py's lines of the workers; "own_flights": those of
    the command's process, e.g. a campaign's warm-up)."""
    log = str(Path(tmp) / "flights.jsonl")
    load = os.getloadavg()[0]
    k0 = _children_cpu()
    t0 = time.perf_counter()
    r = subprocess.run([tree.python, str(ROOT / "bench" / "timed_cli.py"), log] + args,
                       cwd=tree.root, capture_output=True, text=True,
                       env=None if env is None else dict(os.environ, **env))
    wall = time.perf_counter() - t0
    cpu = _children_cpu() - k0
    if r.returncode not in (0, 1):
        raise SystemExit(f"ftcbed {' '.join(args)}: exit {r.returncode}\n{r.stderr[-800:]}")
    me = json.loads(Path(log + ".cpu").read_text())
    fl = flight_cpu.read(log)
    return {"wall_s": wall, "cpu_s": cpu, "self_cpu_s": me["self_cpu_s"], "load_before": load,
            "flights": [x for x in fl if x["pid"] != me["pid"]],
            "own_flights": [x for x in fl if x["pid"] == me["pid"]]}


def _campaign(tree: Tree, seeds: int, executor: str, jobs: int, before: bool) -> dict:
    """`ftcbed campaign paper-case15 --seeds 1-N --plants jsbsim --controllers proposed`
    (no telemetry, no figures: the campaign's defaults), a fresh process and store."""
    with tempfile.TemporaryDirectory() as tmp:
        c = _command(tree, ["campaign", "scenarios/paper-case15.yaml", "--seeds", f"1-{seeds}",
                      "--plants", "jsbsim", "--controllers", "proposed", "--jobs", str(jobs),
                      "--executor", executor, "--out", str(Path(tmp) / "store")], tmp,
                     env={"FTCBED_BENCH_DASK_BEFORE": "1" if before else "0"})
        flights = [json.loads(p.read_text())["wall_time_s"]
                   for p in Path(tmp, "store", "runs").glob("*/metrics.json")]
    assert len(flights) == seeds, (len(flights), seeds)
    out = {"wall_s": c["wall_s"], "runs_per_min": seeds / c["wall_s"] * 60.0,
           "load_before": c["load_before"], "flight_wall_s_mean": statistics.fmean(flights),
           "cpu_s": c["cpu_s"], "command_self_cpu_s": c["self_cpu_s"],
           "flights_logged": len(c["flights"])}
    if len(c["flights"]) == seeds:    # (the Dask "before" workers are spawned: not logged)
        f = statistics.fmean(x["flight_cpu_s"] for x in c["flights"])
        out.update(flight_cpu_s_mean=f,
                   trim_cpu_s_mean=statistics.fmean(x["trim_cpu_s"] for x in c["flights"]),
                   # per run: all of the command's CPU (start-up, imports, preload, tables)
                   non_flight_share_cpu=(c["cpu_s"] / seeds - f) / f,
                   # per run, the workers only (fork, wind field, trim, metrics, store)
                   non_flight_share_worker_cpu=((c["cpu_s"] - c["self_cpu_s"]) / seeds - f) / f)
    return out


def _compare(tree: Tree, jobs: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        c = _command(tree, ["compare", "scenarios/paper-case14.yaml",
                      "--controllers", "proposed,fractional,pid", "--jobs", str(jobs),
                      "--out", str(Path(tmp) / "c"), "--no-figures"], tmp)
    fl = c["flights"] + c["own_flights"]
    return {"wall_s": c["wall_s"], "cpu_s": c["cpu_s"], "self_cpu_s": c["self_cpu_s"],
            "load_before": c["load_before"], "flights_logged": len(fl),
            "flight_cpu_s": sum(x["flight_cpu_s"] for x in fl),
            "workers_cpu_s": c["cpu_s"] - c["self_cpu_s"]}


def _single_run(tree: Tree) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "r"
        c = _command(tree, ["run", "scenarios/paper-case15.yaml", "--no-figures", "--out", str(out)],
                     tmp)
        flight = json.loads((out / "metrics.json").read_text())["wall_time_s"]
    (fl,) = c["own_flights"]
    return {"command_wall_s": c["wall_s"], "flight_wall_s": flight, "ratio": c["wall_s"] / flight,
            "command_cpu_s": c["cpu_s"], "flight_cpu_s": fl["flight_cpu_s"],
            "trim_cpu_s": fl["trim_cpu_s"], "ratio_cpu": c["cpu_s"] / fl["flight_cpu_s"],
            "load_before": c["load_before"]}


def _spread(v: list[float]) -> dict:
    return {"values": v, "min": min(v), "max": max(v), "median": statistics.median(v)}


def _ratios(camp: dict, cmp1: list, cmp2: list, single: list, seeds: int) -> dict:
    """The issue's ratios (and their CPU forms) over the rounds of one tree."""
    def spread(v):
        return _spread(v) if v else None

    def pairs(a, b):
        return list(zip(camp.get(a, []), camp.get(b, [])))
    return {
        "local_2_over_local_1": spread([y["runs_per_min"] / x["runs_per_min"]
                                        for x, y in pairs("local_1", "local_2")]),
        # what 2 free cores would give: the sequential CPU over the parallel command's own
        # CPU plus half of its workers' (shared perfectly)
        "local_2_over_local_1_cpu_bound": spread(
            [x["cpu_s"] / (y["command_self_cpu_s"] + (y["cpu_s"] - y["command_self_cpu_s"]) / 2)
             for x, y in pairs("local_1", "local_2")]),
        "dask_after_over_local_2": spread([x["runs_per_min"] / y["runs_per_min"]
                                           for x, y in pairs("dask_2_after", "local_2")]),
        "dask_after_over_local_2_cpu": spread([y["cpu_s"] / x["cpu_s"]
                                               for x, y in pairs("dask_2_after", "local_2")]),
        "dask_before_over_local_2": spread([x["runs_per_min"] / y["runs_per_min"]
                                            for x, y in pairs("dask_2_before", "local_2")]),
        "compare_jobs2_speedup": spread([a["wall_s"] / b["wall_s"] for a, b in zip(cmp1, cmp2)]),
        "compare_jobs2_cpu_over_jobs1_cpu": spread([b["cpu_s"] / a["cpu_s"]
                                                    for a, b in zip(cmp1, cmp2)]),
        "compare_jobs2_speedup_cpu_bound": spread(
            [a["cpu_s"] / (b["self_cpu_s"] + b["workers_cpu_s"] / 2.0)
             for a, b in zip(cmp1, cmp2)]),
        "campaign_non_flight_share_of_flight": spread(
            [(c["wall_s"] / seeds - c["flight_wall_s_mean"]) / c["flight_wall_s_mean"]
             for c in camp.get("local_1", [])]),
        "campaign_non_flight_share_cpu": spread(
            [c["non_flight_share_cpu"] for c in camp.get("local_1", [])
             if "non_flight_share_cpu" in c]),
        "campaign_non_flight_share_worker_cpu": spread(
            [c["non_flight_share_worker_cpu"] for c in camp.get("local_1", [])
             if "non_flight_share_worker_cpu" in c]),
        "single_turbulent_run_command_over_flight": spread([s["ratio"] for s in single]),
        "single_turbulent_run_command_over_flight_cpu": spread([s["ratio_cpu"] for s in single]),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--only", choices=("campaign", "commands"),
                    help="only the campaigns (1, 3) or only the commands (2, 4)")
    ap.add_argument("--seeds", type=int, default=16,
                    help="campaign seeds 1-N (16: issue 26's definition of the measurement)")
    ap.add_argument("--variants", default="local_1,local_2,dask_2_before,dask_2_after",
                    help="the campaign variants flown (comma-separated)")
    ap.add_argument("--base", metavar="DIR",
                    help="also measure the checkout DIR (its own .venv), interleaved with this "
                         "one: each measurement runs here, then there (before/after)")
    ap.add_argument("--no-compile", action="store_true",
                    help="measure without writing the trees' .pyc first (bench/bench_throughput.py"
                         " `_compile_sources`)")
    ap.add_argument("--json", default=str(ROOT / "bench" / "results" / "throughput.json"))
    args = ap.parse_args(argv)
    variants = {"local_1": ("local", 1, False), "local_2": ("local", 2, False),
                "dask_2_before": ("dask", 2, True), "dask_2_after": ("dask", 2, False)}
    variants = {k: v for k, v in variants.items() if k in args.variants.split(",")}
    trees = {"this": Tree(sys.executable, ROOT)}
    if args.base:
        base = Path(args.base).resolve()
        trees["base"] = Tree(str(base / ".venv" / "bin" / "python"), base)
    if not args.no_compile:
        for tree in trees.values():
            _compile_sources(tree)
    res = {t: {"campaign": {k: [] for k in variants}, "compare_1": [], "compare_2": [],
               "single": []} for t in trees}
    for rnd in range(args.rounds):
        for k, (ex, jobs, before) in variants.items():
            if args.only == "commands":
                break
            for t, tree in trees.items():
                c = _campaign(tree, args.seeds, ex, jobs, before)
                res[t]["campaign"][k].append(c)
                print(f"round {rnd} {t:4s}: campaign {k:13s} {c['wall_s']:6.1f} s "
                      f"({c['runs_per_min']:.1f} runs/min, {c['cpu_s']:.1f} s CPU, load "
                      f"{c['load_before']:.1f})", flush=True)
        if args.only == "campaign":
            continue
        for what, fn in (("compare_1", lambda tr: _compare(tr, 1)),
                         ("compare_2", lambda tr: _compare(tr, 2)), ("single", _single_run)):
            for t, tree in trees.items():
                m = fn(tree)
                res[t][what].append(m)
                wall = m.get("wall_s", m.get("command_wall_s"))
                cpu = m.get("cpu_s", m.get("command_cpu_s"))
                print(f"round {rnd} {t:4s}: {what:9s} {wall:6.1f} s ({cpu:.1f} s CPU, flights "
                      f"{m['flight_cpu_s']:.2f} s CPU, load {m['load_before']:.1f})", flush=True)
    out = {"cpus": os.cpu_count(), "load_avg_at_end": os.getloadavg(), "rounds": args.rounds,
           "pyc_written_first": not args.no_compile,
           "seeds": args.seeds, "trees": {t: str(tr.root) for t, tr in trees.items()},
           "results": res,
           "ratios": {t: _ratios(r["campaign"], r["compare_1"], r["compare_2"], r["single"],
                                 args.seeds) for t, r in res.items()}}
    for t, rs in out["ratios"].items():
        for k, v in rs.items():
            if v is not None:
                print(f"{t:4s} {k:45s} median {v['median']:.2f} (min {v['min']:.2f}, "
                      f"max {v['max']:.2f})")
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
