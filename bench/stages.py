"""Where the time of one `ftcbed run` goes, stage by stage, in a fresh process.

    .venv/bin/python bench/stages.py [SCENARIO] [--plant NAME] [--set KEY=VALUE ...]
                                     [--no-figures] [--no-outputs]

Does what `ftcbed run SCENARIO` does, in the same order and with the same functions,
timing each stage (wall and CPU seconds of this process):
  imports        ftcbed.cli and the modules a run uses (jsbsim with the JSBSim plant);
                 matplotlib is imported by the figures stage, where a run pays it;
  load_and_trim  load_scenario, assemble (plant, controller, wind), plant.reset (trim);
  provenance     package versions, git commit, aircraft XML hash (once per process);
  flight         the flight loop (simulate's loop; meta.wall_time_s is its wall part),
                 recorded to disk as `ftcbed run` records it (a ColumnSpool in the
                 temporary output folder; in RAM with --no-outputs);
  record         record.npz; metrics: compute_metrics + metrics.json;
  tlog           telemetry.tlog; figures: the seven PNGs (matplotlib import included).
Prints one JSON object: {"stages": {name: {"wall_s", "cpu_s", "peak_rss_mib" (the process's
peak so far, after the stage)}}, "peak_rss_mib", ...}.
(The loop's own reset of the plant repeats the trim inside `flight`'s wall clock; it is
timed in load_and_trim and subtracted from flight.)
"""
from __future__ import annotations

import json
import resource
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def peak_rss_mib() -> float:
    """High-water mark of this process's resident memory since its exec (VmHWM; ru_maxrss
    would carry over the parent's peak across fork + exec)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def rss_split_mib() -> dict:
    """This process's resident memory now, split (MiB): "anon" (what it allocated) and
    "file" (pages of mapped files: the shared libraries, Numba's LLVM above all; how many of
    them are resident depends on the page cache, e.g. 54 or 117 MiB after `import numba`
    for the same wheel in two venvs)."""
    out = {}
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            key = {"RssAnon:": "anon", "RssFile:": "file"}.get(line.split(":")[0] + ":")
            if key:
                out[key] = int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return out


class Stopwatch:
    def __init__(self):
        self.stages: dict[str, dict[str, float]] = {}

    def __call__(self, name: str, fn, *args, **kw):
        w0, c0 = time.perf_counter(), time.process_time()
        out = fn(*args, **kw)
        self.add(name, time.perf_counter() - w0, time.process_time() - c0)
        return out

    def add(self, name, wall, cpu):
        s = self.stages.setdefault(name, {"wall_s": 0.0, "cpu_s": 0.0})
        s["wall_s"] += wall
        s["cpu_s"] += cpu
        # peak RSS of the process so far: the first stage that raises it is where it grew;
        # and what the process has allocated at the stage's end (RssAnon: no library pages)
        s["peak_rss_mib"] = peak_rss_mib()
        s["anon_mib"] = rss_split_mib().get("anon", float("nan"))


def main(argv=None) -> int:
    import argparse
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario", nargs="?", default=str(ROOT / "scenarios" / "paper-calm.yaml"))
    ap.add_argument("--plant")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--no-figures", action="store_true")
    ap.add_argument("--no-outputs", action="store_true")
    args = ap.parse_args(argv)
    sw = Stopwatch()

    def imports_cli():
        import ftcbed.cli.main  # noqa: F401
        import ftcbed.scenario.schema  # noqa: F401
    sw("imports", imports_cli)
    from ftcbed.scenario.schema import load_scenario, run_estimate
    sc = sw("load_and_trim", load_scenario, Path(args.scenario), tuple(args.set))
    from ftcbed.fdm import jit       # the kernels' choice as `ftcbed run` makes it (FTCBED_JIT=auto)
    jit.plan(run_estimate(sc).rows)

    def imports():
        import ftcbed.flight.assemble  # noqa: F401
        import ftcbed.flight.metrics  # noqa: F401
        import ftcbed.outputs.write  # noqa: F401
        import ftcbed.outputs.telemetry  # noqa: F401
        import ftcbed.fdm.jsbsim.plant  # noqa: F401
        import ftcbed.fdm.ideal  # noqa: F401
    sw("imports", imports)

    from ftcbed.flight.assemble import assemble
    from ftcbed.flight.metrics import compute_metrics
    from ftcbed.provenance import provenance
    from ftcbed.flight.record import save_record

    flight = sw("load_and_trim", assemble, sc, args.plant)
    w0, c0 = time.perf_counter(), time.process_time()
    flight.plant.reset(flight.initial, sc.seed)
    trim_wall, trim_cpu = time.perf_counter() - w0, time.process_time() - c0
    sw.add("load_and_trim", trim_wall, trim_cpu)
    sw("provenance", provenance, sc.plant.aircraft)
    # fly() resets (trims) again: that second reset is subtracted from the flight. It is
    # timed on its own, because the first one can include once-per-process work (loading
    # the ideal plant's compiled kernels: Numba's code generator starts, ~0.4 s)
    w1, c1 = time.perf_counter(), time.process_time()
    flight.plant.reset(flight.initial, sc.seed)
    again_wall, again_cpu = time.perf_counter() - w1, time.process_time() - c1
    # as `ftcbed run`: a run with outputs records its flight to disk beside its folder
    spool = tempfile.TemporaryDirectory()
    w1, c1 = time.perf_counter(), time.process_time()
    rec = flight.fly(spool_dir=None if args.no_outputs else spool.name)
    w, c = time.perf_counter() - w1, time.process_time() - c1
    sw.add("flight", w - again_wall, c - again_cpu)
    rss_flight = peak_rss_mib()

    if not args.no_outputs:
        with spool as d:
            out = Path(d)
            sw("record", save_record, out / "record.npz", rec.arrays, rec.meta)

            def metrics():
                m = compute_metrics(rec.arrays, rec.meta, rec.wall_time_s,
                                    rec.meta.fixed_time_bound_s)
                (out / "metrics.json").write_text(json.dumps(m, indent=2) + "\n")
            sw("metrics", metrics)
            tel = sc.outputs.telemetry
            if tel.enabled:
                from ftcbed.outputs.telemetry import write_tlog
                sw("tlog", write_tlog, rec.arrays, rec.meta, out / "telemetry.tlog", tel)
            if not args.no_figures:
                def figures():
                    from ftcbed.outputs.figures import plot_run
                    plot_run(rec.arrays, rec.meta, out)
                sw("figures", figures)
    total_w = sum(s["wall_s"] for s in sw.stages.values())
    total_c = sum(s["cpu_s"] for s in sw.stages.values())
    print(json.dumps({
        "scenario": sc.name, "plant": rec.meta.plant, "duration_s": sc.duration_s,
        "sim_rate_hz": sc.sim_rate_hz, "control_rate_hz": sc.control_rate_hz,
        "rows": rec.n_rows, "exit": rec.meta.exit_status,
        "stages": sw.stages, "total_wall_s": total_w, "total_cpu_s": total_c,
        "peak_rss_after_flight_mib": rss_flight,
        "peak_rss_mib": peak_rss_mib(), "rss_end_mib": rss_split_mib(),
        "anon_max_mib": max(s["anon_mib"] for s in sw.stages.values())}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
