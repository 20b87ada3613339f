"""Ideal campaign runs per CPU second, flown through the batch (ftcbed.campaign.batching) and
one run per worker (--no-batch): the same runs, the same store.

    .venv/bin/python bench/bench_campaign_batch.py [--runs 16] [--duration 30] [--repeats 3]

A campaign of --runs seeds of paper-calm (light turbulence, so every seed is its own
flight; the elevator faults at half the duration; no figures, no telemetry) on the ideal
plant with the paper's law, at 100 Hz fast mode (sim_rate_hz 100) and at 1 kHz, flown
by `run_campaign(jobs=1)` into a fresh store, batched and unbatched interleaved, best of
--repeats. CPU: this process and its workers (getrusage SELF + CHILDREN, user + system),
so the figure does not depend much on the machine's load; wall beside it. Writes
bench/results/campaign-batch.json (each part with its `measured` stamp: load, time,
commit).
"""
from __future__ import annotations

import argparse
import json
import resource
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import measured  # noqa: E402  (bench/measured.py)


def _cpu_s() -> float:
    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


def _fly(camp, batch: bool) -> tuple[float, float, list]:
    from ftcbed.campaign.orchestrate import run_campaign
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as d:
        c0, w0 = _cpu_s(), time.perf_counter()
        res = run_campaign(camp, Path(d) / "o", jobs=1, batch=batch)
        cpu, wall = _cpu_s() - c0, time.perf_counter() - w0
    if res.n_flown != len(camp.specs) or res.n_failed:
        raise SystemExit(f"the campaign flew {res.n_flown} runs, {res.n_failed} failed")
    return cpu, wall, res.paths


def rate_part(runs: int, duration: float, sim_rate_hz: float, repeats: int) -> dict:
    from ftcbed.campaign.sweep import expand
    d = duration
    sets = (f"duration_s={d:g}", f"faults.0.start_s={d / 2:g}", f"faults.1.start_s={d / 2:g}",
            f"sim_rate_hz={sim_rate_hz:g}", "outputs.telemetry.enabled=false",
            "outputs.figures=false", "wind={model: physical, turbulence: {intensity: light}}")
    camp = expand(ROOT / "scenarios" / "paper-calm.yaml", overrides=sets,
                  seeds=tuple(range(1, runs + 1)), plants=("ideal",), controllers=("proposed",))
    best = {"single": (float("inf"), 0.0), "batch": (float("inf"), 0.0)}
    paths = None
    _fly(camp, True)                     # the kernels loaded once before measuring
    for _ in range(repeats):
        for mode in ("single", "batch"):
            cpu, wall, p = _fly(camp, mode == "batch")
            if mode == "batch":
                paths = p
            if cpu < best[mode][0]:
                best[mode] = (cpu, wall)
    out = {"sim_rate_hz": sim_rate_hz, "runs": runs, "duration_s": d, "paths": paths}
    for mode, (cpu, wall) in best.items():
        out[mode] = {"cpu_s": cpu, "wall_s": wall, "runs_per_cpu_s": runs / cpu,
                     "runs_per_wall_s": runs / wall}
    out["cpu_ratio_batch_over_single"] = best["batch"][0] / best["single"][0]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=16)
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", default=str(ROOT / "bench" / "results" / "campaign-batch.json"))
    args = ap.parse_args(argv)
    parts = {}
    for label, rate in (("fast_100hz", 100.0), ("1khz", 1000.0)):
        parts[label] = measured.part(rate_part, args.runs, args.duration, rate, args.repeats)
        r = parts[label]
        print(f"{label}: {args.runs} runs of {args.duration:g} s: single "
              f"{r['single']['runs_per_cpu_s']:.2f} runs/CPU-s ({r['single']['cpu_s']:.2f} CPU-s, "
              f"{r['single']['wall_s']:.2f} s wall), batch {r['batch']['runs_per_cpu_s']:.2f} "
              f"runs/CPU-s ({r['batch']['cpu_s']:.2f} CPU-s, {r['batch']['wall_s']:.2f} s wall): "
              f"batch CPU = {r['cpu_ratio_batch_over_single']:.2f} x single; load "
              f"{r['measured']['load_average_start'][0]:.1f} -> "
              f"{r['measured']['load_average_end'][0]:.1f}")
    Path(args.json).write_text(json.dumps({"bench": "bench/bench_campaign_batch.py",
                                           "repeats": args.repeats, **parts}, indent=1) + "\n")
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
