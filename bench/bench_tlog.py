"""Benchmark of the MAVLink telemetry writer (issue 14: .tlog at <= 2 us per message).

    .venv/bin/python bench/bench_tlog.py [--repeats N] [--baseline-rev REV] [--profile]
                                         [--json bench/results/tlog.json]

All numbers from one run of this script, in one process:
1. paper-calm (40 s, 100 Hz record) flown on the ideal plant; its .tlog written by
   - the baseline: ftcbed/outputs/telemetry.py of git revision REV (default 1be5bb1, the last one
     that built every message as a pymavlink object), loaded from `git show`;
   - this tree's writer, with the named values at the fast rate (the baseline's message
     set plus GPS_RAW_INT) and at the default named_value_rate_hz.
   us/message = best wall time of N writes / messages written (a fresh file each time).
2. A 3600 s record (the 40 s record tiled 90 times, 360 000 rows): one write, its wall
   time and the Python heap peak during it (tracemalloc, a second write), against the
   record's own size.
3. The live sink: the 40 s record fed row by row to LiveMavlinkSink (no pacing, to a
   closed UDP port): CPU per record row and per message.
--profile: the cProfile top entries of one write (cumulative and internal time).
"""
from __future__ import annotations

import argparse
import cProfile
import importlib.util
import io
import json
import math
import platform
import pstats
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def best_of(n, fn):
    """(best wall time, best CPU time of this process, last result) of n calls. On a
    shared machine the CPU time leaves out the time the process waited for a core."""
    best, best_cpu, out = math.inf, math.inf, None
    for _ in range(n):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return best, best_cpu, out


def load_baseline(rev: str):
    """ftcbed/outputs/telemetry.py as of `rev`, imported as a separate module."""
    src = subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:ftcbed/outputs/telemetry.py"],
                         capture_output=True, text=True, check=True).stdout
    path = Path(tempfile.mkdtemp()) / "telemetry_baseline.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location("telemetry_baseline", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["telemetry_baseline"] = mod            # dataclasses look the module up
    spec.loader.exec_module(mod)
    return mod


def timed_writes(write, record, meta, cfg, repeats, d: Path, tag: str):
    """Best wall time of `repeats` writes, each to a fresh file (as a new run writes)."""
    k = [0]

    def one():
        k[0] += 1
        return write(record, meta, d / f"{tag}-{k[0]}.tlog", cfg)
    w, cpu, counts = best_of(repeats, one)
    n = sum(counts.values())
    return {"messages": n, "wall_s": w, "us_per_message": w / n * 1e6, "cpu_s": cpu,
            "cpu_us_per_message": cpu / n * 1e6, "bytes": (d / f"{tag}-1.tlog").stat().st_size}


def tiled(record, meta, copies: int):
    """The record repeated `copies` times back to back (t_s continued)."""
    t = np.asarray(record["t_s"])
    n = t.size - 1                        # drop the last row of each copy (it is the next's first)
    period = t[n] - t[0]
    out = {}
    for k, v in record.items():
        a = np.asarray(v)
        if k == "t_s":
            out[k] = np.concatenate([a[:n] + i * period for i in range(copies)])
        elif a.ndim in (1, 2) and a.shape[0] == t.size and a.dtype.kind in "fiub":
            out[k] = np.concatenate([a[:n]] * copies)
    m = dict(meta)
    m["exit_time_s"] = float(out["t_s"][-1])
    m["fault_events"] = []
    return out, m


def profile_top(fn, n=12) -> str:
    pr = cProfile.Profile()
    pr.enable()
    fn()
    pr.disable()
    buf = io.StringIO()
    st = pstats.Stats(pr, stream=buf)
    st.sort_stats("tottime").print_stats(n)
    return buf.getvalue()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--baseline-rev", default="1be5bb1")
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--json", default=str(ROOT / "bench" / "results" / "tlog.json"))
    args = ap.parse_args(argv)

    import ftcbed
    from ftcbed.outputs import telemetry
    rec = ftcbed.fly(ROOT / "scenarios" / "paper-calm.yaml", plant="ideal")
    meta = rec.meta.to_dict() if hasattr(rec.meta, "to_dict") else dict(rec.meta)
    record = {k: np.asarray(rec[k]) for k in rec}
    import os
    res: dict = {"machine": {"python": platform.python_version(), "numpy": np.__version__,
                             "cpu": platform.processor() or platform.machine(),
                             "cores": os.cpu_count(), "load_average_1min": os.getloadavg()[0]},
                 "repeats": args.repeats, "baseline_rev": args.baseline_rev,
                 "record_rows": int(record["t_s"].size)}
    cfg = telemetry.TelemetryConfig.from_meta(meta)
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        base = load_baseline(args.baseline_rev)
        base.write_tlog(record, meta, d / "warm-b.tlog", base.TelemetryConfig())
        telemetry.write_tlog(record, meta, d / "warm-n.tlog", cfg)       # imports, tables
        res["baseline_40s"] = timed_writes(base.write_tlog, record, meta, base.TelemetryConfig(),
                                           args.repeats, d, "b")
        same_set = telemetry.TelemetryConfig.from_meta(meta, named_value_rate_hz=cfg.rate_hz)
        res["new_40s_named_at_fast_rate"] = timed_writes(telemetry.write_tlog, record, meta,
                                                         same_set, args.repeats, d, "n50")
        res["new_40s_default"] = timed_writes(telemetry.write_tlog, record, meta, cfg,
                                              args.repeats, d, "n10")
        res["speedup_us_per_message"] = (res["baseline_40s"]["us_per_message"]
                                         / res["new_40s_named_at_fast_rate"]["us_per_message"])

        long_rec, long_meta = tiled(record, meta, 90)
        rec_mb = sum(a.nbytes for a in long_rec.values()) / 2 ** 20
        for tag, c in (("new_3600s_default", cfg), ("new_3600s_named_at_fast_rate", same_set)):
            t0, c0 = time.perf_counter(), time.process_time()
            counts = telemetry.write_tlog(long_rec, long_meta, d / f"{tag}.tlog", c)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            size = (d / f"{tag}.tlog").stat().st_size
            (d / f"{tag}.tlog").unlink()
            tracemalloc.start()
            telemetry.write_tlog(long_rec, long_meta, d / f"{tag}.tlog", c)
            _, peak = tracemalloc.get_traced_memory()
            tracemalloc.stop()
            n = sum(counts.values())
            res[tag] = {"duration_s": float(long_rec["t_s"][-1]), "rows": int(long_rec["t_s"].size),
                        "messages": n, "wall_s": wall, "us_per_message": wall / n * 1e6,
                        "cpu_us_per_message": cpu / n * 1e6,
                        "bytes": size, "heap_peak_mb": peak / 2 ** 20, "record_mb": rec_mb}

        # live sink: rows one by one, no pacing, to a port nobody listens on
        rows = [{k: (v[i] if v.ndim == 1 else v[i]) for k, v in record.items()}
                for i in range(record["t_s"].size)]
        sink = telemetry.LiveMavlinkSink("udpout:127.0.0.1:9", cfg, speedup=math.inf, meta=meta)
        t0 = time.process_time()
        for r in rows:
            sink.send_tick(r)
        counts = sink.close(meta.get("exit_status"), meta.get("exit_time_s"))
        cpu = time.process_time() - t0
        n = sum(counts.values())
        res["live_sink_40s"] = {"rows": len(rows), "messages": n, "cpu_s": cpu,
                                "us_per_row": cpu / len(rows) * 1e6, "us_per_message": cpu / n * 1e6}
        if args.profile:
            res["profile_new"] = profile_top(lambda: telemetry.write_tlog(
                record, meta, d / "prof.tlog", same_set))
            res["profile_baseline"] = profile_top(lambda: base.write_tlog(
                record, meta, d / "prof-b.tlog", base.TelemetryConfig()))

    b, n50, n10 = res["baseline_40s"], res["new_40s_named_at_fast_rate"], res["new_40s_default"]
    print(f"paper-calm 40 s on the ideal plant, {res['record_rows']} rows; best of {args.repeats}; "
          f"load average {res['machine']['load_average_1min']:.1f} on {res['machine']['cores']} cores")
    for label, r in ((f"baseline ({args.baseline_rev}):", b), ("new, named at 50 Hz:", n50),
                     ("new, default (10 Hz):", n10)):
        print(f"  {label:22s} {r['messages']:7d} messages  {r['wall_s']*1e3:8.1f} ms  "
              f"{r['us_per_message']:6.2f} us/message wall, {r['cpu_us_per_message']:6.2f} CPU")
    print(f"  speedup (same message set, wall): {res['speedup_us_per_message']:.1f}x")
    for tag in ("new_3600s_default", "new_3600s_named_at_fast_rate"):
        L = res[tag]
        print(f"  3600 s ({tag[10:]}): {L['messages']} messages, {L['wall_s']:.2f} s, "
              f"{L['us_per_message']:.2f} us/message wall ({L['cpu_us_per_message']:.2f} CPU), "
              f"{L['bytes'] / 2**20:.0f} MB file, "
              f"heap peak {L['heap_peak_mb']:.0f} MB (record itself {L['record_mb']:.0f} MB)")
    lv = res["live_sink_40s"]
    print(f"  live sink: {lv['us_per_row']:.0f} us CPU per 100 Hz row, "
          f"{lv['us_per_message']:.2f} us per message")
    if args.profile:
        print(res["profile_new"])
        print(res["profile_baseline"])
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(res, indent=2) + "\n")
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
