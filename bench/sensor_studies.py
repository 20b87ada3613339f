"""The two studies of docs/sensors.md and docs/baselines.md (issue 13), from the scenarios in
scenarios/, through `ftcbed.fly` and `ftcbed.flight.metrics.compute_metrics`:

    .venv/bin/python bench/sensor_studies.py sensors  [--seeds 1-10] [--out FILE.json]
    .venv/bin/python bench/sensor_studies.py observer [--seeds 1-10] [--out FILE.json]

sensors:  paper-calm and paper-case14 on both plants, the proposed law, without sensors and
          with the `adis16470_ins` and `adis16470_m8` presets: post-fault max|e1|, RMS e1, settling time
          (ftcbed/flight/metrics.py's definitions, on the TRUE gamma) and elevator total variation.
observer: the observer-based laws (proposed, fractional) with observer_input command /
          actuator_model / surface_sensor on stuck-elevator, slow-actuator (rate limit),
          hardover-crash and paper-case14, both plants: command wind-up (max |command|),
          post-fault max|e1| and RMS e1, and the observer's channel-3 error against two
          targets: the paper's d3 = q' - f3 - g3 u (u the command: the actuator fault is
          part of the disturbance) and d3_surf = q' - f3 - g3 delta (delta the true surface:
          the disturbance apart from the actuator), d3_surf = d3 + g3 (u - delta) with g3
          of (6) at the recorded airspeed and the standard-atmosphere density at the
          recorded altitude. `--sensors PRESET` flies the observer study with sensors.
Every run prints one line; the summary (mean and range over seeds) is printed as Markdown.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from ftcbed.controller.model import ModelParams, model_terms  # noqa: E402
from ftcbed.fdm.jsbsim.airframe import atmosphere_density_kgm3, load_airframe  # noqa: E402
from ftcbed.flight.metrics import compute_metrics  # noqa: E402
import ftcbed  # noqa: E402
from ftcbed.scenario.schema import load_scenario  # noqa: E402


def _seeds(text: str) -> tuple[int, ...]:
    a, _, b = text.partition("-")
    return tuple(range(int(a), int(b or a) + 1))


def _g3(arrays, aircraft: str) -> np.ndarray:
    p = ModelParams.from_airframe(load_airframe(aircraft))
    return np.array([model_terms(0.0, 0.0, 0.0, v, atmosphere_density_kgm3(round(h, 0)), 0.0, p).g3
                     for v, h in zip(arrays["airspeed_mps"], arrays["altitude_m"])])


def observer_errors(arrays, meta, aircraft: str) -> tuple[float, float]:
    """Post-fault RMS of d_hat3 - d3 and of d_hat3 - d3_surf (module docstring), rad/s^2."""
    t = arrays["t_s"]
    onsets = [e["start_s"] for e in meta["fault_events"]]
    t_f = min(onsets) if onsets else 0.0
    u_prev = np.concatenate([[np.nan], arrays["elevator_cmd_rad"][:-1]])  # held over the last period
    d3 = arrays["d_true"][:, 2]
    d3_surf = d3 + _g3(arrays, aircraft) * (u_prev - arrays["elevator_rad"])
    sel = (t >= t_f) & np.isfinite(arrays["d_hat"][:, 2]) & np.isfinite(u_prev)
    e = arrays["d_hat"][sel, 2]
    rms = lambda x: float(np.sqrt(np.mean(x ** 2))) if x.size else math.nan  # noqa: E731
    return rms(e - d3[sel]), rms(e - d3_surf[sel])


def fly(scenario_file: str, plant: str, seed: int, sets: tuple[str, ...]) -> dict:
    sc = load_scenario(ROOT / "scenarios" / f"{scenario_file}.yaml", sets, seed=seed)
    r = ftcbed.fly(sc, plant=plant)
    m = compute_metrics(r.arrays, r.meta)
    pf = m["windows"]["post_fault"] or {}
    e3, e3s = observer_errors(r.arrays, r.meta, sc.plant.aircraft)
    return {"scenario": scenario_file, "plant": plant, "seed": seed, "sets": list(sets),
            "exit": r.exit_status.value, "exit_time_s": r.meta["exit_time_s"],
            "cmd_max_deg": m["elevator_max_abs_deg"], "tv_deg_s": m["elevator_tv_deg_s"],
            "e1_max_deg": pf.get("e1_max_abs_deg"), "e1_rms_deg": pf.get("e1_rms_deg"),
            "settling_s": pf.get("settling_time_s"), "obs3_rms": e3, "obs3_surf_rms": e3s}


def _stat(rows, key, fmt="{:.3g}") -> str:
    v = np.array([r[key] if r[key] is not None else np.nan for r in rows], float)
    if np.all(np.isnan(v)):
        return "-"
    n_nan = int(np.isnan(v).sum())
    f = v[np.isfinite(v)]
    s = fmt.format(np.mean(f))
    if f.size > 1 and np.ptp(f) > 1e-9 * max(1.0, abs(np.mean(f))):
        s += f" ({fmt.format(f.min())}-{fmt.format(f.max())})"
    if n_nan:
        s += f" [{n_nan} none]"
    return s


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("study", choices=("sensors", "observer"))
    ap.add_argument("--seeds", default="1-10")
    ap.add_argument("--sensors", default=None, help="observer study: fly with this preset")
    ap.add_argument("--scenarios", default=None, help="comma-separated subset")
    ap.add_argument("--plants", default="ideal,jsbsim")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    seeds = _seeds(args.seeds)
    plants = args.plants.split(",")
    rows = []
    groups = []
    if args.study == "sensors":
        scen = (args.scenarios or "paper-calm,paper-case14").split(",")
        for s in scen:
            for p in plants:
                for label, sets in (("truth", ()),
                                    ("adis16470_ins", ("sensors.preset=adis16470_ins",)),
                                    ("adis16470_m8", ("sensors.preset=adis16470_m8",))):
                    groups.append(((s, p, label), sets))
    else:
        scen = (args.scenarios or "stuck-elevator,slow-actuator,hardover-crash,paper-case14").split(",")
        extra = (f"sensors.preset={args.sensors}",) if args.sensors else ()
        for s in scen:
            for p in plants:
                for law in ("proposed", "fractional"):
                    for oi in ("command", "actuator_model", "surface_sensor"):
                        groups.append(((s, p, law, oi), (f"controller.name={law}",
                                                         f"controller.observer_input={oi}") + extra))
    table = []
    for key, sets in groups:
        got = []
        for seed in seeds:
            r = fly(key[0], key[1], seed, sets)
            got.append(r)
            print(" ".join(map(str, key)), seed, r["exit"], f"cmd {r['cmd_max_deg']:.1f}",
                  f"e1max {r['e1_max_deg']}", file=sys.stderr, flush=True)
        rows += got
        ok = sum(r["exit"] == "completed" for r in got)
        if args.study == "sensors":
            table.append([*key, f"{ok}/{len(got)}", _stat(got, "e1_max_deg"), _stat(got, "e1_rms_deg"),
                          _stat(got, "settling_s"), _stat(got, "tv_deg_s")])
        else:
            table.append([*key, f"{ok}/{len(got)}", _stat(got, "cmd_max_deg", "{:.4g}"),
                          _stat(got, "e1_max_deg"), _stat(got, "e1_rms_deg"),
                          _stat(got, "obs3_rms"), _stat(got, "obs3_surf_rms")])
    if args.study == "sensors":
        head = ["scenario", "plant", "sensors", "completed", "post-fault max abs e1 (deg)",
                "RMS e1 (deg)", "settling (s)", "elevator TV (deg/s)"]
    else:
        head = ["scenario", "plant", "law", "observer_input", "completed", "max abs command (deg)",
                "post-fault max abs e1 (deg)", "RMS e1 (deg)", "obs. err. vs d3 (rad/s^2)",
                "obs. err. vs d3_surf (rad/s^2)"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for row in table:
        print("| " + " | ".join(map(str, row)) + " |")
    if args.out:
        Path(args.out).write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
