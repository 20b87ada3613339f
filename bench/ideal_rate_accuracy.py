"""How fast and how accurate the ideal plant is at a plant rate below 1 kHz.

    .venv/bin/python bench/ideal_rate_accuracy.py [--rates 100 200 500 1000] [--no-continuous]

The ideal model (fdm/ideal.py) is integrated by RK4 at the loop's plant rate `sim_rate_hz`
(default 1 kHz, the scenario's). Its fastest pole is the short period (|s| ~ 10 1/s), so
RK4 at 100 Hz (h |s| ~ 0.1) is already accurate to far below the digital controller's own
discretisation error: the fast mode is `--set sim_rate_hz=100` (control stays at 100 Hz).
For paper-calm and paper-case15 this prints, per plant rate, the CPU time of the flight,
the real-time factor and the post-fault metrics (ftcbed.flight.metrics) with their relative change
against the 1 kHz default, and the continuous-time reference
(validation.continuous_reference, Radau) of paper-calm for scale.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

KEYS = ("e1_max_abs_deg", "e1_rms_deg", "iae_deg_s", "ise_deg2_s", "itae_deg_s2",
        "settling_time_s", "recovery_time_s", "detection_time_s", "elevator_cmd_max_abs_deg",
        "elevator_effort_deg2_s", "elevator_tv_deg_s", "elevator_saturated_s",
        "observer_rmse_d1_rad_s", "observer_rmse_d2_rad_s", "observer_rmse_d3_rad_s2")


def fly(scenario_name: str, rate_hz: float, repeats: int = 1) -> dict:
    from ftcbed.flight.assemble import assemble
    from ftcbed.flight.metrics import compute_metrics, flat_metrics
    from ftcbed.scenario.schema import load_scenario
    sc = load_scenario(ROOT / "scenarios" / f"{scenario_name}.yaml",
                       (f"sim_rate_hz={rate_hz}",))
    best = math.inf
    for _ in range(repeats):
        flight = assemble(sc, "ideal")
        c0 = time.process_time()
        rec = flight.fly()
        best = min(best, time.process_time() - c0)
    m = flat_metrics(compute_metrics(rec.arrays, rec.meta.to_dict()))
    post = {k: m.get(f"post_fault.{k}") for k in KEYS}
    return {"cpu_s": best, "realtime_factor": sc.duration_s / best, "post_fault": post}


def _f(x, digits: int) -> str:
    return "-" if x is None else f"{x:.{digits}f}"


def rel(a, b):
    if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)):
        return None
    if b == 0.0:
        return 0.0 if a == 0.0 else math.inf
    return (a - b) / abs(b)


def table(rates=(100.0, 200.0, 500.0, 1000.0), scenarios=("paper-calm", "paper-case15"),
          continuous: bool = True, repeats: int = 1) -> dict:
    out: dict = {"rates_hz": list(rates), "scenarios": {}}
    for name in scenarios:
        runs = {r: fly(name, r, repeats) for r in rates}
        ref = runs[max(rates)]["post_fault"]
        for _r, v in runs.items():
            v["rel_change"] = {k: rel(v["post_fault"][k], ref[k]) for k in KEYS}
            changes = [abs(x) for x in v["rel_change"].values() if x is not None]
            v["max_abs_rel_change"] = max(changes) if changes else None
        out["scenarios"][name] = {f"{r:g}": v for r, v in runs.items()}
    if continuous:
        from validation.continuous_reference import simulate_continuous
        c = simulate_continuous(40.0, sample_rate_hz=100.0)
        post = c["metrics"]["post_fault"]
        out["continuous_paper_calm"] = {"e1_max_abs_deg": post["e1_max_abs_deg"],
                                        "e1_rms_deg": post["e1_rms_deg"],
                                        "settling_time_s": post["settling_time_s"]}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rates", type=float, nargs="+", default=[100.0, 200.0, 500.0, 1000.0])
    ap.add_argument("--no-continuous", action="store_true")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    res = table(tuple(args.rates), continuous=not args.no_continuous, repeats=args.repeats)
    for name, runs in res["scenarios"].items():
        print(f"{name} (ideal plant, control 100 Hz): post-fault metrics against the "
              f"{max(args.rates):g} Hz plant")
        print("| plant Hz | CPU s | x real time | max|e1| deg | RMS e1 deg | settling s | "
              "TV deg/s | max|de| deg | largest rel. change |")
        print("|---|---|---|---|---|---|---|---|---|")
        for r, v in runs.items():
            p = v["post_fault"]
            worst = max(((abs(x), k) for k, x in v["rel_change"].items() if x is not None),
                        default=(0.0, "-"))
            print(f"| {r} | {v['cpu_s']:.3f} | {v['realtime_factor']:.0f} | "
                  f"{_f(p['e1_max_abs_deg'], 4)} | {_f(p['e1_rms_deg'], 5)} | "
                  f"{_f(p['settling_time_s'], 2)} | {_f(p['elevator_tv_deg_s'], 3)} | "
                  f"{_f(p['elevator_cmd_max_abs_deg'], 2)} | {worst[0] * 100:.3g} % ({worst[1]}) |")
    if "continuous_paper_calm" in res:
        c = res["continuous_paper_calm"]
        print(f"continuous reference, paper-calm: post-fault max|e1| {c['e1_max_abs_deg']:.4f} deg, "
              f"RMS e1 {c['e1_rms_deg']:.5f} deg, settling {c['settling_time_s']:.2f} s")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
