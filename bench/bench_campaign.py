"""Campaign throughput and the run store's cost.

    .venv/bin/python bench/bench_campaign.py [--runs 12] [--duration 10] [--json FILE]

1. runs per minute of `run_campaign` over N ideal-plant runs (paper-calm shortened to
   --duration s, light turbulence so every seed is a new flight) at jobs 1 and 2 (local
   processes) and on a Dask LocalCluster of 2 workers (its start-up counted separately);
   each into a fresh store, so everything flies.
2. the store's cost per run: a bare flight (ftcbed.fly, nothing written) against
   the same flight through the store in this process (ftcbed.campaign.store.local_task: rebuild
   the scenario from the spec, fly, write record.npz / metrics.json / scenario.yaml /
   run.json into a temporary folder, rename), interleaved, best of --repeats; and the
   content hash alone.
Timings are wall clock on whatever else the machine is doing: best-of repeats for the
per-run costs, one pass for the campaigns.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=12)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--json", default=str(ROOT / "bench" / "results" / "campaign.json"))
    args = ap.parse_args(argv)

    from ftcbed.campaign import store as st
    from ftcbed.campaign.orchestrate import run_campaign
    from ftcbed import fly
    from ftcbed.campaign.sweep import expand, scenario_from_spec

    d = args.duration
    sets = (f"duration_s={d:g}", f"faults.0.start_s={d / 2:g}", f"faults.1.start_s={d / 2:g}",
            "reference.segments=[]", "outputs.telemetry.enabled=false", "outputs.figures=false",
            "wind={model: physical, turbulence: {intensity: light}}")
    camp = expand(ROOT / "scenarios" / "paper-calm.yaml", overrides=sets,
                  seeds=tuple(range(1, args.runs + 1)), plants=("ideal",),
                  controllers=("proposed",))
    out: dict = {"runs": args.runs, "duration_s": d, "cpus": os.cpu_count(),
                 "campaign": {}, "store": {}}
    variants = [("local, jobs 1", "local", 1), ("local, jobs 2", "local", 2)]
    try:
        import distributed  # noqa: F401
        variants.append(("dask LocalCluster, 2 workers", "dask", 2))
    except ImportError:
        print("(dask not installed: no LocalCluster figure)")
    for label, ex, jobs in variants:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            res = run_campaign(camp, tmp, executor=ex, jobs=jobs)
            wall = time.perf_counter() - t0
            assert res.n_flown == args.runs and res.n_failed == 0, res
        out["campaign"][label] = {"wall_s": wall, "runs_per_min": args.runs / wall * 60.0}
        print(f"{label:32s} {args.runs} runs in {wall:6.2f} s = {args.runs / wall * 60:6.1f} runs/min")
    if len(variants) == 3:
        from distributed import Client, LocalCluster
        t0 = time.perf_counter()
        cl = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None, silence_logs=40)
        c = Client(cl)
        startup = time.perf_counter() - t0
        c.close()
        cl.close()
        out["campaign"]["dask LocalCluster start-up + shutdown"] = {"wall_s": startup}
        print(f"{'  (LocalCluster start-up alone)':32s} {startup:6.2f} s, included above")

    spec = camp.specs[0]
    sc = scenario_from_spec(spec)

    def timed(fn):
        t0 = time.perf_counter()
        fn()
        return time.perf_counter() - t0
    bare_t, stored_t = [], []
    with tempfile.TemporaryDirectory() as tmp:
        store = st.Store(tmp)
        store.lock()
        fly(sc, plant="ideal")                                    # warm both paths
        for _ in range(args.repeats):                       # interleaved: same load
            bare_t.append(timed(lambda: fly(sc, plant="ideal")))
            store.forget(st.run_id(spec))
            stored_t.append(timed(lambda: st.local_task(spec.to_json(), tmp, None)))
        store.unlock()
    bare, stored = min(bare_t), min(stored_t)
    h = min(timed(lambda: [st.run_hash(s) for s in camp.specs])
            for _ in range(args.repeats)) / len(camp.specs)
    out["store"] = {"bare_flight_s": bare, "through_store_s": stored,
                    "store_cost_per_run_s": stored - bare, "hash_per_run_s": h}
    print(f"bare flight {bare:.3f} s; through the store {stored:.3f} s: the store adds "
          f"{stored - bare:.3f} s per run ({100 * (stored - bare) / bare:.0f} %); the content "
          f"hash {1e3 * h:.2f} ms")
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
