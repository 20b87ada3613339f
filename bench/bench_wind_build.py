"""What the paper's wind (56) costs a JSBSim flight of paper-case15, by part, in a fresh
process per duration (issues 23 and 26: the wind's cost must not grow faster than the
flight's, nor its memory with the flight at all).

    .venv/bin/python bench/bench_wind_build.py [--durations 40 3600] [--json FILE]
                                               [--python OTHER_TREE/.venv/bin/python]

Parts (CPU s of the child, best of --repeats builds for the build itself):
  build     ftcbed.flight.assemble.scenario_wind_field (scipy imported before, the Dryden
            coefficients cached by one build of another duration first);
  physical  ftcbed.fdm.wind.paper56_as_physical (the field JSBSim flies);
  samples   physical.sample at every plant step (1 kHz) of the flight, as the loop does;
  record    the field's series at the record's times (100 Hz) in chunks, as the record's
            paper_wind_mps is filled;
  total     the sum: what the wind costs the flight (a field realised as the flight reaches
            it has its build in `samples`);
  peak_rss_mib after all of it (VmHWM), and after the build alone.
--python runs the same measurement with another checkout's interpreter (e.g. the tree
before a change), so before and after are measured in one run of this script.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CHILD = r'''
import json, sys, time
from pathlib import Path
import numpy as np
import scipy.linalg, scipy.signal  # noqa: F401  (imported before: not the build's cost)
from ftcbed.scenario.schema import load_scenario
from ftcbed.flight.assemble import scenario_wind_field
from ftcbed.fdm.wind import paper56_as_physical

def hwm():
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024.0

scen, dur, repeats = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
scenario_wind_field(load_scenario(scen, ("duration_s=24",)))   # coefficients cached
sc = load_scenario(scen, (f"duration_s={dur:g}",))
best = float("inf")
for _ in range(repeats):
    c0 = time.process_time()
    field = scenario_wind_field(sc)
    best = min(best, time.process_time() - c0)
rss_build = hwm()
c0 = time.process_time()
phys = paper56_as_physical(field, duration_s=dur)
c1 = time.process_time()
n = int(round(dur * 1000.0))
for k in range(n):
    phys.sample(k / 1000.0)
c2 = time.process_time()
t = np.arange(int(round(dur * 100.0)) + 1) / 100.0
for lo in range(0, t.size, 65536):
    field.series(t[lo:lo + 65536])
c3 = time.process_time()
print(json.dumps({"duration_s": dur, "total_cpu_s": best + c3 - c0,
                  "build_cpu_s": best, "physical_cpu_s": c1 - c0,
                  "samples_1khz_cpu_s": c2 - c1, "record_series_cpu_s": c3 - c2,
                  "peak_rss_after_build_mib": rss_build, "peak_rss_mib": hwm()}))
'''


def tree_of(python: str) -> Path:
    """The checkout whose .venv holds `python` (TREE/.venv/bin/python)."""
    return Path(python).absolute().parent.parent.parent


def measure(python: str, duration_s: float, repeats: int) -> dict:
    tree = tree_of(python)       # run in that tree (its own scenario file and package)
    p = subprocess.run([python, "-c", CHILD, str(tree / "scenarios" / "paper-case15.yaml"),
                        str(duration_s), str(repeats)], capture_output=True, text=True,
                       cwd=tree, env=dict(os.environ, PYTHONDONTWRITEBYTECODE="1"))
    if p.returncode:
        raise SystemExit(f"{python}: {p.stderr}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--durations", type=float, nargs="+", default=[40.0, 3600.0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--python", help="also measure with this interpreter (another tree)")
    ap.add_argument("--json", default=str(ROOT / "bench" / "results" / "wind-build.json"))
    args = ap.parse_args(argv)
    trees = {"this": sys.executable}
    if args.python:
        trees["other"] = args.python
    res: dict = {"scenario": "paper-case15", "load_average_start": os.getloadavg(),
                 "trees": {k: str(tree_of(v)) for k, v in trees.items()}, "runs": {}}
    for d in args.durations:
        for tree, py in trees.items():
            r = measure(py, d, args.repeats)
            res["runs"][f"{tree}_{d:g}s"] = r
            print(f"{tree:5s} {d:6g} s: total {r['total_cpu_s']:.2f} s = build "
                  f"{r['build_cpu_s']:.3f} s, physical "
                  f"{r['physical_cpu_s']:.3f} s, samples {r['samples_1khz_cpu_s']:.2f} s, "
                  f"record series {r['record_series_cpu_s']:.2f} s; peak RSS "
                  f"{r['peak_rss_after_build_mib']:.0f} MiB after the build, "
                  f"{r['peak_rss_mib']:.0f} MiB", flush=True)
    res["load_average_end"] = os.getloadavg()
    res["time_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    Path(args.json).write_text(json.dumps(res, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
