"""The numbers README.md quotes, recomputed from the code (issue 16: docs that stay true).

    PYTHONPATH=. .venv/bin/python validation/readme_numbers.py            # quick part, ~10 s
    PYTHONPATH=. .venv/bin/python validation/readme_numbers.py --full     # + continuous
                      reference and 50/100 Hz digital runs (~40 s), case 15 seeds 1-10 (~30 s)

Prints the README's "Results measured today" table and the sentences' numbers as
`key = value` lines. `quick_numbers()` is what tests/test_docs_commands.py checks against
README.md (every value printed there must appear in README.md as printed here).
The speed table comes from bench/run_bench.py (bench/results/latest.json), not from here.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:   # validation.continuous_reference, run as a script or imported
    sys.path.insert(0, str(ROOT))
FAULT_S = 20.0
SPIKE_TV_WINDOW_S = (20.00, 20.03)     # the one-tick elevator spike at the 20 s step
D3_FROM_S = 20.05                      # d3 observer RMSE without the spike


def _fly(plant: str, sets=(), seed=None, scenario="paper-calm.yaml"):
    from ftcbed import fly
    from ftcbed.scenario.schema import load_scenario
    sc = load_scenario(ROOT / "scenarios" / scenario, tuple(sets), seed=seed)
    res = fly(sc, plant=plant)
    return sc, res


def _metrics(sc, res) -> dict:
    from ftcbed.flight.metrics import compute_metrics
    return compute_metrics(res.arrays, res.meta, res.wall_time_s, res.meta.get("fixed_time_bound_s"))


def _post(m: dict) -> dict:
    return m["windows"]["post_fault"]


def paper_calm_rows() -> dict:
    """Per plant: the README table's five columns and the two spike-free numbers."""
    from validation.continuous_reference import elevator_tv_deg
    from ftcbed.flight.metrics import window_metrics
    out = {}
    for plant in ("ideal", "jsbsim"):
        sc, res = _fly(plant)
        m = _metrics(sc, res)
        a = res.arrays
        t = a["t_s"]
        post = _post(m)
        out[plant] = {
            "post_e1_max_deg": post["e1_max_abs_deg"],
            "post_e1_rms_deg": post["e1_rms_deg"],
            "post_settling_s": post["settling_time_s"],
            "post_rmse_d3": post["observer_rmse"][2],
            "elevator_tv_deg_s": m["elevator_tv_deg_s"],
            "tv_no_spike_deg_s": elevator_tv_deg(t, a["elevator_cmd_rad"], (SPIKE_TV_WINDOW_S,))
            / float(t[-1] - t[0]),
            "rmse_d3_from_20_05": window_metrics(a, D3_FROM_S, math.inf)["observer_rmse"][2],
        }
    return out


def _sig(x: float, digits: int) -> str:
    """x to `digits` significant figures, trailing zeros kept (0.40, 0.073)."""
    return f"{x:#.{digits}g}"


def quick_numbers() -> dict[str, str]:
    """README strings of the quick part, formatted exactly as README.md prints them."""
    rows = paper_calm_rows()
    n = {}
    for plant, r in rows.items():
        n[f"{plant}.post_e1_max"] = f"{r['post_e1_max_deg']:.2f} deg"
        n[f"{plant}.post_e1_rms"] = f"{r['post_e1_rms_deg']:.3f} deg"
        n[f"{plant}.settling"] = f"{r['post_settling_s']:.2f} s"
        n[f"{plant}.rmse_d3"] = f"{r['post_rmse_d3']:.2f} rad/s²"
        n[f"{plant}.tv"] = f"{r['elevator_tv_deg_s']:.1f} deg/s"
        n[f"{plant}.tv_no_spike"] = f"{r['tv_no_spike_deg_s']:.1f} deg/s"
        n[f"{plant}.rmse_d3_no_spike"] = _sig(r["rmse_d3_from_20_05"], 2)
    return n


def full_numbers() -> dict[str, str]:
    """The continuous reference, the 50/100 Hz digital controller against it, case 15."""
    from validation.continuous_reference import comparison_table
    n = {}
    rows = comparison_table(rates_hz=(50.0, 100.0), prefilters=("first_order",))
    cont = {r["sampling_hz"]: r for r in rows if r["run"] == "continuous"}
    dig = {r["sampling_hz"]: r for r in rows if r["run"] != "continuous"}
    c = cont[100.0]
    n["continuous.post_e1_max"] = f"{c['post_e1_max_deg']:.3f} deg"
    n["continuous.post_e1_rms"] = f"{c['post_e1_rms_deg']:.3f} deg"
    for rate in (50.0, 100.0):
        d, cc = dig[rate], cont[rate]
        n[f"{rate:g}Hz.post_e1_max"] = f"{d['post_e1_max_deg']:.3f} deg"
        n[f"{rate:g}Hz.post_e1_max_off"] = f"{100 * (d['post_e1_max_deg'] / cc['post_e1_max_deg'] - 1):.0f} %"
        n[f"{rate:g}Hz.post_e1_rms_off"] = f"{100 * (d['post_e1_rms_deg'] / cc['post_e1_rms_deg'] - 1):.0f} %"
    for plant in ("ideal", "jsbsim"):
        v = []
        for seed in range(1, 11):
            sc, res = _fly(plant, seed=seed, scenario="paper-case15.yaml")
            v.append(_post(_metrics(sc, res))["e1_rms_deg"])
        v = np.array(v)
        mean = f"{v.mean():.3g}"
        decimals = len(mean.split(".")[1]) if "." in mean else 0
        n[f"case15.{plant}.post_e1_rms"] = f"{mean} ± {v.std(ddof=1):.{decimals}f} deg"
    return n


def table(n: dict[str, str]) -> str:
    lines = ["| plant | post-fault max\\|e1\\| | post-fault RMS e1 | settling | observer RMSE d3 (post) | elevator TV |",
             "|---|---|---|---|---|---|"]
    for plant, name in (("ideal", "ideal model (1 kHz RK4)"), ("jsbsim", "JSBSim (1 kHz)")):
        lines.append(f"| {name} | {n[plant + '.post_e1_max']} | {n[plant + '.post_e1_rms']} | "
                     f"{n[plant + '.settling']} | {n[plant + '.rmse_d3']} | {n[plant + '.tv']} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--full", action="store_true", help="also the slow numbers (~70 s)")
    args = p.parse_args(argv)
    n = quick_numbers()
    print(table(n))
    print()
    if args.full:
        n.update(full_numbers())
    for k, v in n.items():
        print(f"{k} = {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
