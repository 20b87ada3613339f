"""Fair tuning of the baseline laws (docs/baselines.md, "Tuning").

Every law gets the same procedure and the same effort:

- TUNING scenario (not an evaluation scenario): the ideal plant (constant speed, 25 m/s,
  1000 m, trimmed at gamma = 0) behind JSBSim's elevator path (fault -> first-order lag
  tau = elevator_tau_s -> rate limit -> clip at the limits, numbers from
  aircraft/aerosonde), 1000 Hz plant, 100 Hz control, 32 s. gamma_d: two 3-2-1 doublets
  of +-2 deg (1.5 s unit: +2 for 4.5 s, -2 for 3 s, +2 for 1.5 s) starting at 2 s and
  20 s, through the paper's first-order prefilter 5/(s+5). Elevator fault at 14 s:
  p1 = 0.6, b_f1 = +0.05 rad (paper-calm: 0.7 / 0.07 rad at 20 s, a step reference).
- COST J = RMS(e1) [deg] over the whole run + W_TV * TV [deg/s], e1 = gamma - x1c,
  TV = total variation of the elevator command clipped to the limits, per second (what
  can reach the surface; a chatter index). W_TV = 0.02. A run that leaves the envelope
  (|gamma| > 60 deg, |alpha| > 25 deg, |q| > 10 rad/s, non-finite) costs J_FAIL = 100.
- SEARCH: N evaluations (default 96): the hand-designed start point, then 63 points drawn
  log-uniformly within one decade either side of the start (uniform within the stated
  range for exponents), then 32 points within 0.25 decade of the best so far. Seeded
  (same seed for every law). The best point becomes the law's default gains.

The proposed law keeps the paper's gains (that is what is reproduced); for fairness the
same budget is also spent on it (`--laws proposed`) and reported, but not adopted.

    cd /work/main && PYTHONPATH=. .venv/bin/python bench/tune_baselines.py --jobs 2
    ... --laws fractional pid proposed --n 96 --seed 1 --out /tmp/tune.json
    ... --evaluate       # no tuning: J of the defaults, then the evaluation table
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from ftcbed.controller.base import Reference  # noqa: E402
from ftcbed.controller.fractional import FractionalConfig, FractionalController, FractionalGains  # noqa: E402
from ftcbed.controller.model import ModelParams  # noqa: E402
from ftcbed.controller.pid import PidConfig, PidController, PidGains  # noqa: E402
from ftcbed.controller.proposed import ProposedConfig, ProposedController, ProposedGains  # noqa: E402
from ftcbed.controller.sign_observer import SignObserverGains  # noqa: E402
from ftcbed.fdm.jsbsim.airframe import load_airframe  # noqa: E402
from ftcbed.fdm.ideal import IdealPlant  # noqa: E402
from ftcbed.fdm.actuator import ElevatorActuator  # noqa: E402
from ftcbed.fdm.faults import FaultEvent  # noqa: E402
from ftcbed.fdm.plant import InitialCondition  # noqa: E402
from ftcbed.fdm.wind import CalmWind  # noqa: E402
from ftcbed.flight.metrics import window_metrics  # noqa: E402
from ftcbed.flight.simulate import simulate  # noqa: E402

W_TV = 0.02
J_FAIL = 100.0


# --------------------------------------------------------------------------- scenarios
@dataclass(frozen=True)
class Case:
    """One closed-loop flight on the ideal plant (see the module docstring)."""

    name: str
    duration_s: float
    yd_deg: tuple          # ((t_start_s, delta_deg), ...) steps added to 0 deg
    fault_s: float
    p1: float
    bias_rad: float
    actuator: bool = True  # the airframe's lag + rate limit + clip
    sim_rate_hz: float = 1000.0
    control_rate_hz: float = 100.0

    def gamma_cmd_rad(self, t: float) -> float:
        return math.radians(sum(d for ts, d in self.yd_deg if t >= ts))


def _doublet_321(t0: float, amp: float, unit: float = 1.0) -> tuple:
    return ((t0, amp), (t0 + 3 * unit, -2 * amp), (t0 + 5 * unit, 2 * amp), (t0 + 6 * unit, -amp))


TUNING = Case("tune-321", 32.0, _doublet_321(2.0, 2.0, 1.5) + _doublet_321(20.0, 2.0, 1.5),
              fault_s=14.0, p1=0.6, bias_rad=0.05)
# paper-calm's set-up on the ideal plant (as /tmp/t1.py: no actuator model, no clip)
PAPER_CALM_IDEAL = Case("paper-calm-ideal", 40.0, ((0.0, 3.0), (20.0, 2.0)), 20.0, 0.7, 0.07,
                        actuator=False)
PAPER_CALM_ACT = dataclasses.replace(PAPER_CALM_IDEAL, name="paper-calm-ideal+actuator",
                                     actuator=True)


def case_plant(case: Case):
    """The ideal plant of a tuning case, behind the airframe's elevator actuator
    (ftcbed.fdm.actuator.ElevatorActuator: JSBSim's path, numbers from aircraft/aerosonde) when
    case.actuator."""
    af = load_airframe()
    plant = IdealPlant(sim_rate_hz=case.sim_rate_hz, elevator_limits=False)
    if not case.actuator:
        return plant
    return ElevatorActuator(plant, af.elevator_tau_s, af.elevator_rate_max_rad_s,
                            af.elevator_min_rad, af.elevator_max_rad)


def fly(ctrl, case: Case):
    """Fly `ctrl` through `case` with ftcbed.flight.simulate.simulate (the product's loop): the
    Record. With case.actuator the elevator path is JSBSim's (fault -> lag -> rate limit ->
    clip) and d_true is referred to the command u0 (fdm/actuator.py)."""
    faults = (FaultEvent("elevator", "effectiveness", case.fault_s, magnitude=case.p1),
              FaultEvent("elevator", "bias", case.fault_s, magnitude=case.bias_rad))

    def reference(t):
        return Reference(case.gamma_cmd_rad(t), 25.0)

    return simulate(case_plant(case), ctrl, reference, CalmWind(case.duration_s), faults,
                    InitialCondition(trim=True), sim_rate_hz=case.sim_rate_hz,
                    control_rate_hz=case.control_rate_hz, duration_s=case.duration_s)


def metrics(r, case: Case) -> dict:
    """The cost J and the tracking numbers of a flown case, from ftcbed.flight.metrics."""
    af = load_airframe()
    t = r["t_s"]
    whole = window_metrics(r, 0.0, math.inf)
    pre, post = window_metrics(r, 0.0, case.fault_s), window_metrics(r, case.fault_s, math.inf)
    # TV of what can reach the surface: the command clipped to the travel, per second
    de = np.degrees(np.clip(r["elevator_cmd_rad"], af.elevator_min_rad, af.elevator_max_rad))
    dur = t[-1] - t[0] if t.size > 1 else 1.0
    tv = float(np.abs(np.diff(de)).sum() / dur)
    ok = r.exit_status.ok
    rms = whole["e1_rms_deg"] if whole else math.nan
    out = {"J": rms + W_TV * tv if ok else J_FAIL, "ok": bool(ok), "rms_e1_deg": rms,
           "tv_deg_s": tv, "max_e1_deg": whole["e1_max_abs_deg"] if whole else math.nan,
           "elevator_max_abs_deg": float(np.max(np.abs(np.degrees(r["elevator_cmd_rad"])))),
           "t_end_s": float(t[-1])}
    if post:
        out.update(post_rms_e1_deg=post["e1_rms_deg"], post_max_e1_deg=post["e1_max_abs_deg"],
                   pre_rms_e1_deg=pre["e1_rms_deg"], pre_max_e1_deg=pre["e1_max_abs_deg"])
        if all(math.isfinite(x) for x in post["observer_rmse"]):
            out["post_observer_rmse"] = post["observer_rmse"]
    return out


# --------------------------------------------------------------------------- the laws
# (name, lo, hi, log?) ranges; start points = the hand designs documented in
# docs/baselines.md. Tied gains: fractional k_i2 = k_i1; proposed k_i2 = k_i1.
SPACES = {
    "fractional": {
        "start": {"k11": 0.1, "k21": 0.1, "k31": 0.1, "k13": 0.74, "k23": 2.2, "k33": 6.7,
                  "tau2": 0.15, "tau3": 0.05, "a": 0.6, "b": 1.4},
        "linear": {"a": (0.3, 0.9), "b": (1.1, 2.0)},
    },
    "pid": {
        "start": {"kp_gamma": 1.0, "ki_gamma": 0.5, "kd_gamma": 0.1, "kp_theta": 2.0,
                  "ki_theta": 2.0, "kq": 0.35, "kt": 10.0},
        "linear": {},
        "upper": {"kt": 90.0},  # kt dt < 1 at 100 Hz
    },
    "proposed": {
        "start": {"k11": 0.1, "k21": 0.1, "k31": 0.1, "k13": 0.2, "k23": 0.7, "k33": 0.4},
        "linear": {},
    },
}


def make_controller(law: str, x: dict, observer_kind: str = "adaptive", dt: float = 0.01):
    af = load_airframe()
    mp = ModelParams.from_airframe(af)
    if law == "fractional":
        g = dataclasses.replace(FractionalGains(), **x, **{f"k{i}2": x[f"k{i}1"] for i in (1, 2, 3)
                                                          if f"k{i}1" in x})
        return FractionalController(mp, FractionalConfig(gains=g, observer_kind=observer_kind), dt)
    if law == "pid":
        g = dataclasses.replace(PidGains(), **x)
        return PidController(af.elevator_min_rad, af.elevator_max_rad, mp.Cmde, PidConfig(gains=g), dt)
    if law == "proposed":
        g = dataclasses.replace(ProposedGains(), **x, **{f"k{i}2": x[f"k{i}1"] for i in (1, 2, 3)
                                                         if f"k{i}1" in x})
        obs = SignObserverGains() if observer_kind == "sign" else None
        return ProposedController(mp, ProposedConfig(gains=g, use_observer=observer_kind != "none"),
                                  dt, observer=obs)
    raise ValueError(law)


def evaluate(args) -> dict:
    law, x, case = args
    try:
        r = fly(make_controller(law, x), case)
        return metrics(r, case)
    except (ValueError, OverflowError, ZeroDivisionError) as e:
        return {"J": J_FAIL, "ok": False, "error": str(e)}


def sample(space: dict, centre: dict, decades: float, rng: np.random.Generator) -> dict:
    x = {}
    for k, c in centre.items():
        if k in space["linear"]:
            lo, hi = space["linear"][k]
            w = (hi - lo) * min(1.0, decades)  # global: the full range; local: a quarter
            x[k] = float(np.clip(c + rng.uniform(-w, w) if decades < 1 else rng.uniform(lo, hi), lo, hi))
        else:
            v = c * 10.0 ** rng.uniform(-decades, decades)
            x[k] = float(min(v, space.get("upper", {}).get(k, math.inf)))
    return x


def tune(law: str, n: int, seed: int, jobs: int, case: Case = TUNING, log=print) -> dict:
    space = SPACES[law]
    rng = np.random.default_rng(seed)
    n_local = n // 3
    n_global = n - 1 - n_local
    pts = [dict(space["start"])] + [sample(space, space["start"], 1.0, rng) for _ in range(n_global)]
    pool = None
    if jobs > 1:
        import multiprocessing as mp
        pool = mp.get_context("fork").Pool(jobs)
    mapper = pool.map if pool else map
    t0 = time.perf_counter()
    res = list(mapper(evaluate, [(law, x, case) for x in pts]))
    best = int(np.argmin([r["J"] for r in res]))
    local = [sample(space, pts[best], 0.25, rng) for _ in range(n_local)]
    res += list(mapper(evaluate, [(law, x, case) for x in local]))
    pts += local
    if pool:
        pool.close()
    js = np.array([r["J"] for r in res])
    best = int(np.argmin(js))
    log(f"{law}: {len(pts)} evaluations in {time.perf_counter() - t0:.0f} s; start J = {js[0]:.4f}, "
        f"best J = {js[best]:.4f} (#{best}), failures {int(np.sum(js >= J_FAIL))}")
    return {"law": law, "n": len(pts), "seed": seed, "start": pts[0], "start_metrics": res[0],
            "best": pts[best], "best_metrics": res[best], "best_index": best,
            "all_J": js.tolist()}


# --------------------------------------------------------------------------- evaluation
# What the same budget gives the proposed law (seed 1, bench run of docs/baselines.md):
# reported for fairness, NOT adopted (the proposed law keeps the paper's gains (54)).
PROPOSED_TUNED = {"k11": 0.158, "k21": 0.14, "k31": 0.0149, "k13": 0.67, "k23": 3.28, "k33": 2.83}

CONFIGS = (
    ("proposed (paper gains)", ("controller.name=proposed",)),
    ("proposed + sign DO", ("controller.name=proposed", "controller.observer_kind=sign")),
    ("proposed (budget-tuned)", ("controller.name=proposed",)
     + tuple(f"controller.gains.{k}={v}" for k, v in PROPOSED_TUNED.items())
     + tuple(f"controller.gains.k{i}2={PROPOSED_TUNED[f'k{i}1']}" for i in (1, 2, 3))),
    ("fractional", ("controller.name=fractional",)),
    ("fractional + sign DO", ("controller.name=fractional", "controller.observer_kind=sign")),
    ("pid", ("controller.name=pid",)),
)
EVAL_RUNS = (("paper-calm", "ideal"), ("paper-calm", "jsbsim"), ("second-order-prefilter", "jsbsim"),
             ("light-turbulence", "jsbsim"), ("doublet-ideal", "ideal"), ("stuck-elevator", "jsbsim"),
             ("slow-actuator", "jsbsim"))


def evaluate_scenarios(runs=EVAL_RUNS, configs=CONFIGS, log=print) -> list[dict]:
    """Fly each configuration through the evaluation scenarios with ftcbed.fly; one
    row per (scenario, plant, configuration) with the post-fault metrics."""
    from ftcbed.flight.metrics import compute_metrics
    from ftcbed import fly
    from ftcbed.scenario.schema import load_scenario
    root = Path(__file__).resolve().parent.parent / "scenarios"
    rows = []
    for scen, plant in runs:
        for label, ov in configs:
            sc = load_scenario(root / f"{scen}.yaml", ov)
            r = fly(sc, plant=plant)
            m = compute_metrics(r.arrays, r.meta, r.wall_time_s, r.meta.fixed_time_bound_s)
            w = m["windows"]["post_fault"] or {}
            obs = w.get("observer_rmse") or [None] * 3
            row = {"scenario": scen, "plant": plant, "config": label, "exit": r.exit_status.value,
                   "post_max_e1_deg": w.get("e1_max_abs_deg"), "post_rms_e1_deg": w.get("e1_rms_deg"),
                   "pre_rms_e1_deg": (m["windows"]["pre_fault"] or {}).get("e1_rms_deg"),
                   "settling_s": w.get("settling_time_s"), "tv_deg_s": m["elevator_tv_deg_s"],
                   "elev_max_deg": m["elevator_max_abs_deg"], "obs_rmse_d3": obs[2]}
            rows.append(row)
            log(" | ".join(_fmt(row[k]) for k in row))
    return rows


def _fmt(v):
    if v is None:
        return "-"
    if isinstance(v, float):
        return "nan" if not math.isfinite(v) else f"{v:.3g}" if abs(v) < 100 else f"{v:.0f}"
    return str(v)


def tuning_case_costs(configs=(("proposed", SPACES["proposed"]["start"]),
                               ("proposed", PROPOSED_TUNED), ("fractional", None), ("pid", None)),
                      log=print) -> list[dict]:
    """J of the default gains (None) or of the given gains on the tuning case."""
    rows = []
    for law, x in configs:
        m = evaluate((law, x if x is not None else _defaults(law), TUNING))
        rows.append({"law": law, "gains": x or "defaults", **m})
        log(f"{law:10s} {'defaults' if x is None else x}: J = {m['J']:.4f} "
            f"(RMS e1 {m['rms_e1_deg']:.3f} deg, TV {m['tv_deg_s']:.2f} deg/s)")
    return rows


def _defaults(law: str) -> dict:
    keys = SPACES[law]["start"].keys()
    g = {"fractional": FractionalGains(), "pid": PidGains(), "proposed": ProposedGains()}[law]
    return {k: getattr(g, k) for k in keys}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--laws", nargs="+", default=["fractional", "pid", "proposed"],
                    choices=list(SPACES))
    ap.add_argument("--n", type=int, default=96, help="cost evaluations per law")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default=None, help="write the results as JSON here")
    ap.add_argument("--evaluate", action="store_true",
                    help="no tuning: J of the defaults on the tuning case, then the evaluation "
                         "scenarios (ftcbed.fly) for every configuration")
    a = ap.parse_args(argv)
    if a.evaluate:
        out = {"tuning_case": tuning_case_costs(), "scenarios": evaluate_scenarios()}
        if a.out:
            Path(a.out).write_text(json.dumps(out, indent=1, default=str) + "\n")
        return 0
    results = {"tuning_case": dataclasses.asdict(TUNING), "w_tv": W_TV, "j_fail": J_FAIL, "laws": {}}
    for law in a.laws:
        r = tune(law, a.n, a.seed, a.jobs)
        results["laws"][law] = r
        print(json.dumps({"best": r["best"], "metrics": r["best_metrics"]}, indent=1))
    if a.out:
        Path(a.out).write_text(json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
