"""Peak RSS of paper-case15 on JSBSim for a short and a ten-times-longer flight (issue 23:
the paper's wind (56) flown physically must not cost memory in proportion to the flight).

    .venv/bin/python bench/bench_paper_wind.py [--short-s 360] [--long-s 3600]
                                               [--json bench/results/paper-wind.json]

Each run is bench/stages.py (what `ftcbed run` does, stage by stage) in a fresh process,
no figures; the JSON holds each run's peak RSS (VmHWM), its stages and the ratio long /
short (the claim: within 1.10).
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCEN = ROOT / "scenarios" / "paper-case15.yaml"


def run(duration_s: float) -> dict:
    cmd = [sys.executable, str(ROOT / "bench" / "stages.py"), str(SCEN), "--plant", "jsbsim",
           "--no-figures", "--set", f"duration_s={duration_s:g}"]
    t0 = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    st = json.loads(out.strip().splitlines()[-1])
    return {"duration_s": duration_s, "peak_rss_mib": st["peak_rss_mib"],
            "anon_max_mib": st.get("anon_max_mib"), "wall_s": time.perf_counter() - t0,
            "stages": st["stages"]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--short-s", type=float, default=360.0)
    ap.add_argument("--long-s", type=float, default=3600.0)
    ap.add_argument("--json", default=str(ROOT / "bench" / "results" / "paper-wind.json"))
    args = ap.parse_args(argv)
    short, long_ = run(args.short_s), run(args.long_s)
    ratio = long_["peak_rss_mib"] / short["peak_rss_mib"]
    res = {"scenario": "paper-case15", "plant": "jsbsim", "short": short, "long": long_,
           "peak_rss_ratio_long_over_short": ratio,
           "time_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(res, indent=1) + "\n")
    print(f"paper-case15 on JSBSim: peak RSS {short['peak_rss_mib']:.0f} MiB for "
          f"{args.short_s:g} s, {long_['peak_rss_mib']:.0f} MiB for {args.long_s:g} s "
          f"(ratio {ratio:.3f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
