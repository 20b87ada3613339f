"""Peak RSS of paper-case15 on JSBSim for a short and a ten-times-longer flight (issue 23:
the paper's wind (56) flown physically must not cost memory in proportion to the flight).

    .venv/bin/python bench/bench_paper_wind.py [--short-s 360] [--long-s 3600]
                                               [--json bench/results/paper-wind.json]

Each run is bench/stages.py (what `ftcbed run` does, stage by stage) in a fresh process,
no figures, with the same compiled kernels (FTCBED_JIT=1: with the default `auto` a run
under 50 000 control ticks runs them as Python and loads no Numba, which alone is ~110 MiB
of resident memory, not a cost of the duration); the JSON holds each run's peak RSS
(VmHWM), its stages and the ratio long / short (the claim: within 1.10). bench/run_bench.py
includes this measurement (`memory_paper_wind`).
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
SCEN = ROOT / "scenarios" / "paper-case15.yaml"


def run(duration_s: float) -> dict:
    """bench/stages.py of paper-case15 on JSBSim for duration_s, no figures, compiled kernels."""
    cmd = [sys.executable, str(ROOT / "bench" / "stages.py"), str(SCEN), "--plant", "jsbsim",
           "--no-figures", "--set", f"duration_s={duration_s:g}"]
    t0 = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, check=True,
                         env=dict(os.environ, FTCBED_JIT="1")).stdout
    st = json.loads(out.strip().splitlines()[-1])
    return {"duration_s": duration_s, "peak_rss_mib": st["peak_rss_mib"],
            "peak_rss_after_flight_mib": st["peak_rss_after_flight_mib"],
            "anon_max_mib": st.get("anon_max_mib"), "rows": st["rows"], "exit": st["exit"],
            "wall_s": time.perf_counter() - t0, "stages": st["stages"]}


def measure(short_s: float, long_s: float) -> dict:
    """Both runs (short first) and the ratio of their peaks."""
    short, long_ = run(short_s), run(long_s)
    return {"scenario": "paper-case15", "plant": "jsbsim", "jit_env": "1",
            "short": short, "long": long_,
            "peak_rss_ratio_long_over_short": long_["peak_rss_mib"] / short["peak_rss_mib"],
            "target_ratio": 1.10, "load_average_end": os.getloadavg(),
            "time_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}


def line(res: dict) -> str:
    s, g = res["short"], res["long"]
    return (f"memory bounded, paper-case15 on JSBSim (the paper's wind (56) with Dryden, "
            f"FTCBED_JIT={res['jit_env']}): peak RSS {g['peak_rss_mib']:.0f} MiB for "
            f"{g['duration_s']:g} s against {s['peak_rss_mib']:.0f} MiB for "
            f"{s['duration_s']:g} s: ratio {res['peak_rss_ratio_long_over_short']:.3f} "
            f"(target <= {res['target_ratio']:g})")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--short-s", type=float, default=360.0)
    ap.add_argument("--long-s", type=float, default=3600.0)
    ap.add_argument("--json", default=str(ROOT / "bench" / "results" / "paper-wind.json"))
    args = ap.parse_args(argv)
    res = measure(args.short_s, args.long_s)
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(res, indent=1) + "\n")
    print(line(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
