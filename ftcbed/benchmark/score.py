"""Scoring a law on a suite tier: fly through the run store, tabulate, score, compare.

`run_benchmark(suite, tier, controller, out)` flies what the store OUT/ lacks (the
campaign engine: ftcbed.campaign.orchestrate.fly_runs) and writes OUT/benchmark.json: the
suite's name and sha256, the tier, the law, one row per flight and the scorecard.
`result_sha256` hashes the rows and the suite's hash (no wall time, no host): the same
suite, law and numbers give the same hash on any machine.

Outcomes: `survived` (completed); `lost` (the flight ended early or the law raised);
`failed` (the flight could not be judged), never counted as not surviving.
Scorecard: one cell per (airframe, fault, severity, onset, wind, sensors), the seeds its
replications: survival with its 95 % Wilson interval and the median of each scored metric
(SCORED) over the surviving flights. The aggregate score and the paired comparison
(`compare_results(a, b)`: bootstrap interval and exact sign test): docs/benchmark.md
("How ftcbed/benchmark/score.py works").
"""
from __future__ import annotations

import hashlib
import json
import math
import time
from pathlib import Path

import numpy as np

from ftcbed.benchmark.suite import Suite, canonical_json, expand, write_cases
from ftcbed.campaign.orchestrate import ProgressLine, fly_runs, make_executor
from ftcbed.campaign.orchestrate import bootstrap_mean_interval, wilson_interval
from ftcbed.campaign.store import FINISHED_STATUSES, Store, run_id, aircraft_sha256, code_version

RESULT_FILE = "benchmark.json"
LOST = ("diverged", "ground_impact", "stall", "overspeed", "overload", "controller_error")
SURVIVED = ("completed",)

# metric -> (label, unit): the scorecard's columns (post-fault window, e1 against the
# suite's own reference; e1_law against the law's own reference is shown, not scored)
SCORED = {
    "post_fault.e1_rms_deg": ("RMS e1", "deg"),
    "post_fault.e1_max_abs_deg": ("max abs e1", "deg"),
    "post_fault.recovery_time_s": ("recovery", "s"),
    "post_fault.elevator_effort_deg2_s": ("effort", "deg^2 s"),
    "post_fault.elevator_tv_deg_s": ("TV", "deg/s"),
    "post_fault.elevator_saturated_s": ("saturated", "s"),
    "post_fault.detection_time_s": ("detection", "s"),
    "post_fault.e1_law_rms_deg": ("RMS e1 (law's ref)", "deg"),
}


def outcome(status: str) -> str:
    if status in SURVIVED:
        return "survived"
    if status in LOST:
        return "lost"
    return "failed"


def run_benchmark(s: Suite, tier: str, controller: str, out, *, executor: str = "local",
                  jobs: int = 1, scheduler: str | None = None, timeout_s: float | None = 600.0,
                  force: bool = False, progress: bool = False, stop=lambda: False) -> dict:
    """Fly the tier for `controller` into the store OUT (what it has is not flown again
    unless force) and write OUT/benchmark.json; return its document. Stopped (stop() true
    before every flight ended): nothing is written (an earlier benchmark.json is kept) and
    the return is {"interrupted": True, "flights": N, "done": n, "flown_now": k}."""
    out = Path(out)
    plan = expand(s, tier, controller)        # a bad tier or controller: nothing written
    check_controller(plan)
    out.mkdir(parents=True, exist_ok=True)
    write_cases(plan, out)
    store = Store(out)
    store.lock()
    t0 = time.monotonic()
    try:
        ids = [run_id(sp) for sp in plan.specs]
        if force:
            for rid in dict.fromkeys(ids):
                store.forget(rid)
        todo, seen = [], set()
        for rid, sp in zip(ids, plan.specs):
            if rid not in seen and not store.is_finished(rid):
                todo.append(sp)
            seen.add(rid)
        bar = ProgressLine(len(set(ids)), len(set(ids)) - len(todo), progress)
        count = {"done": len(set(ids)) - len(todo), "failed": 0}

        def on_run(spec, doc):
            count["done"] += 1
            count["failed"] += doc["status"] not in FINISHED_STATUSES
            bar.update(count["done"], count["failed"])

        flown, stopped = 0, False
        try:
            if todo:
                ex = make_executor(executor, min(jobs, len(todo)), timeout_s, scheduler)
                flown, _, stopped = fly_runs(todo, store, ex, timeout_s=timeout_s,
                                             on_run=on_run, stop=stop)
        finally:
            bar.finish()
        if stopped:          # no result: what flew stays in the store, a rerun resumes
            return {"interrupted": True, "flights": len(set(ids)), "done": count["done"],
                    "flown_now": flown}
        rows = []
        for rid, sp in zip(ids, plan.specs):
            c = plan.case_of[sp.index]
            doc = store.read(rid) or {"status": "missing", "metrics": {}}
            m = doc.get("metrics") or {}
            rows.append({"case": c.id, "airframe": c.airframe, "fault": c.fault,
                         "severity": c.severity, "onset_s": c.onset_s, "wind": c.wind,
                         "sensors": c.sensors, "deterministic": c.deterministic,
                         "seed": sp.seed, "run_id": rid, "status": doc["status"],
                         "outcome": outcome(doc["status"]),
                         "exit_time_s": doc.get("exit_time_s"),
                         **{k: _num(m.get(k)) for k in SCORED}})
    finally:
        store.unlock()
    doc = result_document(s, tier, controller, rows)
    doc["run"] = {"flown_now": flown, "wall_time_s": time.monotonic() - t0,
                  "executor": executor, "jobs": jobs}
    (out / RESULT_FILE).write_text(json.dumps(doc, indent=1, allow_nan=False))
    return doc


def check_controller(plan) -> None:
    """Build the plan's law once per airframe, as its flights will: a law that cannot be
    built, does not meet the protocol or was built for another period raises ValueError
    (or RegistryError for a plug-in that does not import) before anything is written."""
    from ftcbed.campaign.sweep import scenario_from_spec  # lazy: loads jsbsim only when used
    from ftcbed.fdm.plant import PlantError  # lazy: loads jsbsim only when used
    from ftcbed.flight.assemble import controller_for  # lazy: loads jsbsim only when used
    seen = set()
    for sp in plan.specs:
        airframe = plan.case_of[sp.index].airframe
        if airframe in seen:
            continue
        seen.add(airframe)
        try:
            controller_for(scenario_from_spec(sp))
        except (ValueError, PlantError, RuntimeError) as e:
            raise ValueError(f"--controller {plan.controller}: {e}") from None


def _num(v):
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) and \
        math.isfinite(v) else None


def result_document(s: Suite, tier: str, controller: str, rows: list[dict]) -> dict:
    cells = scorecard(rows)
    # the hash covers what was flown and what came out, not the code's run ids: the
    # same numbers from another commit give the same hash (the code version is beside it)
    body = {"suite": s.name, "suite_sha256": s.sha256, "tier": tier, "controller": controller,
            "rows": [{k: v for k, v in r.items() if k != "run_id"} for r in rows]}
    return {"format": "ftcbed-benchmark-result/1", "suite": s.name, "suite_version": s.file.version,
            "suite_sha256": s.sha256, "tier": tier, "controller": controller,
            "result_sha256": hashlib.sha256(canonical_json(body)).hexdigest(),
            "code": code_version(), "aircraft_sha256": aircraft_sha256(),
            "counts": {o: sum(r["outcome"] == o for r in rows)
                       for o in ("survived", "lost", "failed")},
            "aggregate": aggregate(cells), "cells": cells, "rows": rows}


CELL_KEYS = ("airframe", "fault", "severity", "onset_s", "wind", "sensors")


def scorecard(rows: list[dict]) -> list[dict]:
    """One cell per case (CELL_KEYS), in the rows' order: n flights, outcomes, survival
    and its Wilson interval over survived + lost, medians of SCORED over the survivors."""
    cells: dict[tuple, list[dict]] = {}
    for r in rows:
        cells.setdefault(tuple(r[k] for k in CELL_KEYS), []).append(r)
    out = []
    for key, rs in cells.items():
        c = dict(zip(CELL_KEYS, key))
        n_s = sum(r["outcome"] == "survived" for r in rs)
        n_l = sum(r["outcome"] == "lost" for r in rs)
        judged = n_s + n_l
        c.update(n=len(rs), survived=n_s, lost=n_l, failed=len(rs) - judged,
                 deterministic=rs[0]["deterministic"],
                 lost_as=sorted({r["status"] for r in rs if r["outcome"] == "lost"}),
                 failed_as=sorted({r["status"] for r in rs if r["outcome"] == "failed"}))
        if judged:
            c["survival"] = n_s / judged
            c["survival_ci"] = list(wilson_interval(n_s, judged))
        else:
            c["survival"], c["survival_ci"] = None, None
        surv = [r for r in rs if r["outcome"] == "survived"]
        for k in SCORED:
            v = [r[k] for r in surv if r.get(k) is not None]
            c[k] = float(np.median(v)) if v else None
        out.append(c)
    return out


AGGREGATE_FORMULA = "100 x mean over cells of survival / (1 + median post-fault RMS e1 / 1 deg)"


def aggregate(cells: list[dict]) -> dict:
    """The one documented number (module docstring); null when a cell has no judged
    flight (every flight failed: the score would not be comparable)."""
    terms = []
    for c in cells:
        if c["survival"] is None:
            return {"score": None, "formula": AGGREGATE_FORMULA,
                    "note": "a cell has no judged flight (all failed)"}
        r = c["post_fault.e1_rms_deg"]
        terms.append(0.0 if not c["survived"] or r is None else c["survival"] / (1.0 + r))
    return {"score": 100.0 * float(np.mean(terms)) if terms else None,
            "formula": AGGREGATE_FORMULA,
            "incomplete": any(c["failed"] for c in cells)}


def load_result(path) -> dict:
    """benchmark.json of a result folder (or the file itself); ValueError if not one."""
    p = Path(path)
    if p.is_dir():
        p = p / RESULT_FILE
    try:
        doc = json.loads(p.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"{p}: not a benchmark result ({e})") from None
    if doc.get("format") != "ftcbed-benchmark-result/1":
        raise ValueError(f"{p}: not a benchmark result (no ftcbed-benchmark-result/1 format)")
    return doc


# ------------------------------------------------------------------ paired comparison

BOOTSTRAP_RESAMPLES = 2000


def sign_test_p(n_pos: int, n_neg: int) -> float | None:
    """Two-sided exact sign test (ties left out): 2 P(X <= min) for X ~ Bin(n, 1/2)."""
    n = n_pos + n_neg
    if n == 0:
        return None
    k = min(n_pos, n_neg)
    p = 2.0 * sum(math.comb(n, i) for i in range(k + 1)) / 2.0 ** n
    return min(1.0, p)


def compare_results(a: dict, b: dict) -> dict:
    """Pair b against a by (case, seed) (same suite and tier required: ValueError).
    Survival: pairs where one survived and the other was lost; metrics: b - a where both
    survived (negative: b lower)."""
    if (a["suite_sha256"], a["tier"]) != (b["suite_sha256"], b["tier"]):
        raise ValueError(f"results of different suites or tiers: {a['suite']} {a['tier']} "
                         f"({a['suite_sha256'][:12]}) and {b['suite']} {b['tier']} "
                         f"({b['suite_sha256'][:12]})")
    ra = {(r["case"], r["seed"]): r for r in a["rows"]}
    pairs = [(ra[(r["case"], r["seed"])], r) for r in b["rows"] if (r["case"], r["seed"]) in ra]
    judged = [(x, y) for x, y in pairs if "failed" not in (x["outcome"], y["outcome"])]
    only_a = sum(x["outcome"] == "survived" and y["outcome"] == "lost" for x, y in judged)
    only_b = sum(y["outcome"] == "survived" and x["outcome"] == "lost" for x, y in judged)
    out = {"a": a["controller"], "b": b["controller"], "suite": a["suite"], "tier": a["tier"],
           "n_pairs": len(pairs), "n_judged": len(judged),
           "n_failed_pairs": len(pairs) - len(judged),
           "survival": {"only_a_survived": only_a, "only_b_survived": only_b,
                        "sign_test_p": sign_test_p(only_b, only_a)},
           "metrics": {}}
    both = [(x, y) for x, y in judged if x["outcome"] == y["outcome"] == "survived"]
    for k, (label, unit) in SCORED.items():
        d = np.array([y[k] - x[k] for x, y in both if x.get(k) is not None
                      and y.get(k) is not None], dtype=float)
        st = {"label": label, "unit": unit, "n": int(d.size)}
        if d.size:
            lo, hi = bootstrap_mean_interval(d, f"{a['controller']}/{b['controller']}/{k}",
                                             resamples=BOOTSTRAP_RESAMPLES)
            st.update(mean_diff=float(d.mean()), ci_low=lo, ci_high=hi,
                      b_lower=int((d < 0).sum()), b_higher=int((d > 0).sum()),
                      sign_test_p=sign_test_p(int((d < 0).sum()), int((d > 0).sum())))
        out["metrics"][k] = st
    return out
