"""One scenario on several (plant, controller) pairs, in the same wind: `ftcbed compare`.

Wind: the scenario's wind field is realised ONCE (`scenario_wind_field`) and the same
object is passed to every run (`run(..., wind_field=...)`), so every plant sees the same
gusts and the same Dryden realisation. When the turbulence is JSBSim's own generator
(`wind.turbulence.source: jsbsim_milspec | jsbsim_tustin`, the field then exposes
`native_turbulence`), the field cannot give that turbulence to the ideal model: the
JSBSim run of each controller flies first and the total wind JSBSim applied (its
record's `wind_ned_mps`, `gust_pqr_rad_s`, plus the field's `paper_delta`) is replayed
into that controller's ideal run with `ftcbed.fdm.wind.ReplayWind`.

Differences (`signal_differences`): for every two runs that differ in exactly one of
plant and controller, each signal of SIGNALS is interpolated (linearly) onto a common
time grid (the overlap of the two runs, at the finer of their record periods) and the
maximum and RMS of (a - b) are reported, in the record's units (rad, rad/s, m/s; the
d vectors per component). A terminated run contributes only its recorded part.
"""
from __future__ import annotations

import itertools
import json
import math
import os
from dataclasses import dataclass, field
from typing import Mapping, cast
from pathlib import Path

import numpy as np

from ftcbed.campaign.orchestrate import fly_runs, make_executor
from ftcbed.campaign.store import FINISHED_STATUSES, Store, run_id
from ftcbed.campaign.sweep import (RunSpec, run_label, scenario_data,  # noqa: F401
                                   scenario_from_spec)
from ftcbed.fdm.wind import ReplayWind
from ftcbed.flight.assemble import scenario_for_controller, scenario_wind_field  # noqa: F401
from ftcbed.flight.fly import fly
from ftcbed.flight.metrics import flat_metrics
from ftcbed.flight.record import Record
from ftcbed.plants import PLANTS

# record arrays compared run to run (docs/architecture.md names, SI)
SIGNALS = ("gamma_rad", "alpha_rad", "q_rad_s", "theta_rad", "elevator_rad",
           "elevator_cmd_rad", "airspeed_mps", "d_hat", "d_true")

# rows of the terminal table: (title, ftcbed.flight.metrics.flat_metrics key, format); a "yes/no"
# format shows a flag. comparison.json's side_by_side holds every flat_metrics key.
TABLE_METRICS = (
    ("exit", "exit_status", "{}"),
    ("exit time s", "exit_time_s", "{:.2f}"),
    ("pre max|e1| deg", "pre_fault.e1_max_abs_deg", "{:.3f}"),
    ("pre rms e1 deg", "pre_fault.e1_rms_deg", "{:.3f}"),
    ("post max|e1| deg", "post_fault.e1_max_abs_deg", "{:.3f}"),
    ("post rms e1 deg", "post_fault.e1_rms_deg", "{:.3f}"),
    ("post IAE deg s", "post_fault.iae_deg_s", "{:.3f}"),
    ("post settle s", "post_fault.settling_time_s", "{:.2f}"),
    ("post detect s", "post_fault.detection_time_s", "{:.2f}"),
    ("max|elev cmd| deg", "elevator_max_abs_deg", "{:.1f}"),
    ("max cmd/travel", "run.elevator_cmd_travel_ratio", "{:.1f}"),
    ("max|surface| deg", "elevator_surface_max_abs_deg", "{:.1f}"),
    ("elev TV deg/s", "elevator_tv_deg_s", "{:.1f}"),
    ("saturated s", "run.elevator_saturated_s", "{:.2f}"),
    ("runaway", "run.runaway", "yes/no"),
    ("limit cycle", "run.limit_cycle", "yes/no"),
    ("  at Hz", "run.limit_cycle_freq_hz", "{:.1f}"),
    ("  amplitude deg", "run.limit_cycle_amplitude_deg", "{:.2f}"),
)


def replay_of(result, wind_field):
    """A ReplayWind of the total wind a (JSBSim) run applied, for the ideal model; None
    if the run recorded fewer than two rows."""
    a = result.arrays
    t = np.asarray(a["t_s"], dtype=float)
    if t.size < 2:
        return None
    w = np.nan_to_num(np.asarray(a["wind_ned_mps"], dtype=float))
    g = np.nan_to_num(np.asarray(a.get("gust_pqr_rad_s", np.zeros((t.size, 3))), dtype=float))
    pd = np.asarray(wind_field.series(t)["paper_delta"], dtype=float)
    # a terminated run ends early: hold its last wind to the end of the scenario
    t_end = float(result.meta.get("duration_s", t[-1])) + 1.0
    if t_end > t[-1]:
        t = np.append(t, t_end)
        w, g = np.vstack([w, w[-1]]), np.vstack([g, g[-1]])
        pd = np.vstack([pd, np.asarray(wind_field.series([t_end])["paper_delta"])])
    return ReplayWind(t, w, g, pd, interpolation="linear")


@dataclass
class CompareRun:
    label: str
    plant: str
    controller: str
    scenario: object
    result: Record
    wind: str                       # how the wind was given to this run
    metrics: dict | None = None
    folder: str | None = None
    files: list = field(default_factory=list)


def fly_all(scenario, plants, controllers, *, envelope=None, progress=None,
            wind_field=None) -> list[CompareRun]:
    """Fly every (plant, controller) pair in the same wind (module docstring). progress:
    callable(label) -> per-run progress callback (or None)."""

    wf = wind_field if wind_field is not None else scenario_wind_field(scenario)
    native = getattr(wf, "native_turbulence", None)

    def flies_native(p):
        return "native_turbulence" in PLANTS.get(p).capabilities

    # the plants that fly JSBSim's own turbulence go first: the others replay their wind
    order = sorted(plants, key=lambda p: 0 if flies_native(p) else 1) if native else list(plants)
    runs: list[CompareRun] = []
    for cname in controllers:
        sc = scenario_for_controller(scenario, cname)
        src: Record | None = None
        for plant in order:
            label = run_label(plant, cname)
            field_ = wf
            how = "shared field"
            if native and not flies_native(plant):
                rep = replay_of(src, wf) if src is not None else None
                if rep is not None and src is not None:
                    field_, how = rep, f"replay of the {src.meta.plant} run's realised wind"
                else:
                    how = "shared field without JSBSim's native turbulence (no run to replay)"
            elif native:
                how = "shared field + JSBSim native turbulence"
            res = fly(sc, plant=plant, wind_field=field_, envelope=envelope,
                      progress=progress(label) if progress is not None else None)
            if res.meta.partial:           # Ctrl-C / SIGTERM: keep what flew, fly no more
                runs.append(CompareRun(label, plant, cname, sc, res, how))
                return _in_asked_order(runs, plants, controllers)
            if native and flies_native(plant) and src is None:
                src = res
            runs.append(CompareRun(label, plant, cname, sc, res, how))
    return _in_asked_order(runs, plants, controllers)


def _in_asked_order(runs, plants, controllers):
    rank = {(c, p): (i, j) for i, c in enumerate(controllers) for j, p in enumerate(plants)}
    runs.sort(key=lambda r: rank[(r.controller, r.plant)])
    return runs


def _grid(ta: np.ndarray, tb: np.ndarray) -> np.ndarray | None:
    t0, t1 = max(ta[0], tb[0]), min(ta[-1], tb[-1])
    if not t1 >= t0:
        return None
    steps = [float(np.median(np.diff(t))) for t in (ta, tb) if t.size > 1]
    dt = min(steps) if steps else 1.0
    n = int(math.floor((t1 - t0) / dt + 1e-6)) + 1
    return t0 + dt * np.arange(n)


def _interp(t_grid, t, y):
    y = np.asarray(y, dtype=float)
    if y.ndim == 1:
        return np.interp(t_grid, t, y)
    return np.column_stack([np.interp(t_grid, t, y[:, i]) for i in range(y.shape[1])])


def _stat(x: np.ndarray):
    x = np.abs(x)
    if x.ndim == 1:
        ok = np.isfinite(x)
        if not ok.any():
            return None, None
        return float(np.max(x[ok])), float(np.sqrt(np.mean(x[ok] ** 2)))
    cols = [_stat(x[:, i]) for i in range(x.shape[1])]
    return [c[0] for c in cols], [c[1] for c in cols]


def signal_differences(a: Mapping, b: Mapping, signals=SIGNALS) -> dict:
    """Per-signal max |a - b| and RMS(a - b) on a common time grid (module docstring)."""
    ta, tb = np.asarray(a["t_s"], float), np.asarray(b["t_s"], float)
    grid = _grid(ta, tb) if ta.size and tb.size else None
    out: dict = {"t_start_s": None, "t_end_s": None, "n_samples": 0, "signals": {}}
    if grid is None:
        return out
    out.update(t_start_s=float(grid[0]), t_end_s=float(grid[-1]), n_samples=int(grid.size))
    for s in signals:
        if s not in a or s not in b:
            continue
        ya = _interp(grid, ta, a[s]) if ta.size > 1 else np.broadcast_to(np.asarray(a[s], float)[0], grid.shape + np.asarray(a[s]).shape[1:])
        yb = _interp(grid, tb, b[s]) if tb.size > 1 else np.broadcast_to(np.asarray(b[s], float)[0], grid.shape + np.asarray(b[s]).shape[1:])
        mx, rms = _stat(ya - yb)
        out["signals"][s] = {"max_abs": mx, "rms": rms}
    return out


def _side_by_side(runs: list[CompareRun]) -> dict:
    """flat_metrics key -> {label: value}, every key of any run (in first-seen order)."""
    flat = {r.label: flat_metrics(r.metrics or {}) for r in runs}
    keys = list(dict.fromkeys(k for f in flat.values() for k in f))
    return {k: {lab: f.get(k) for lab, f in flat.items()} for k in keys}


def comparison_document(scenario, runs: list[CompareRun]) -> dict:
    """The content of comparison.json."""
    pairs = []
    for ra, rb in itertools.combinations(runs, 2):
        if (ra.plant == rb.plant) == (ra.controller == rb.controller):
            continue            # compare along one axis at a time
        d = signal_differences(ra.result.arrays, rb.result.arrays)
        d = {"a": ra.label, "b": rb.label,
             "differ_in": "plant" if ra.plant != rb.plant else "controller", **d}
        pairs.append(d)
    labels = [r.label for r in runs]
    return {
        "scenario": scenario.name,
        "scenario_sha256": scenario.sha256(),
        "seed": scenario.seed,
        "duration_s": scenario.duration_s,
        "wind_model": scenario.wind.model,
        "runs": [{"label": r.label, "plant": r.plant, "controller": r.controller,
                  "folder": r.folder, "wind": r.wind,
                  "exit_status": r.result.exit_status.value,
                  "exit_time_s": r.result.meta.get("exit_time_s")} for r in runs],
        "metrics": {r.label: r.metrics for r in runs},
        "side_by_side": _side_by_side(runs),
        "labels": labels,
        "differences": pairs,
        "signals_units": {"gamma_rad": "rad", "alpha_rad": "rad", "q_rad_s": "rad/s",
                          "theta_rad": "rad", "elevator_rad": "rad", "elevator_cmd_rad": "rad",
                          "airspeed_mps": "m/s", "d_hat": "(rad/s, rad/s, rad/s^2)",
                          "d_true": "(rad/s, rad/s, rad/s^2)"},
    }


def _f(v, fmt="{:.3f}"):
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    if isinstance(v, list):
        return "(" + ", ".join(_f(x, fmt) for x in v) + ")"
    return fmt.format(v)


def _window_rows(sb: dict) -> list[tuple[str, str, str]]:
    """Extra rows: each fault event when there are two or more onsets (one event is
    post_fault), and the scenario's own metrics windows."""
    names = list(dict.fromkeys(k.split(".", 1)[0] for k in sb if "." in k))
    events = [n for n in names if n.startswith("event_")]
    rows = []
    for ev in events if len(events) > 1 else []:
        rows += [(f"{ev} max|e1| deg", f"{ev}.e1_max_abs_deg", "{:.3f}"),
                 (f"{ev} recovery s", f"{ev}.recovery_time_s", "{:.2f}"),
                 (f"{ev} detect s", f"{ev}.detection_time_s", "{:.2f}")]
    for n in names:
        if n not in ("pre_fault", "post_fault", "run") and not n.startswith("event_"):
            rows += [(f"{n} max|e1| deg", f"{n}.e1_max_abs_deg", "{:.3f}"),
                     (f"{n} IAE deg s", f"{n}.iae_deg_s", "{:.3f}")]
    return rows


def _flag(v) -> str:
    return "-" if v is None else ("YES" if v else "no")


def format_comparison(doc: dict) -> str:
    """A compact terminal table of comparison.json (rows: TABLE_METRICS)."""
    labels = doc["labels"]
    w = max([12] + [len(s) for s in labels]) + 1
    sb = doc["side_by_side"]
    rows = list(TABLE_METRICS) + _window_rows(sb)
    tw = max(18, *(len(r[0]) for r in rows))
    n_runs = f"{len(labels)} run{'s' if len(labels) != 1 else ''}"
    lines = [f"{doc['scenario']}: {n_runs}, same wind ({doc['wind_model']})",
             f"  {'':{tw}s}" + "".join(f"{s:>{w}s}" for s in labels)]
    for title, key, fmt in rows:
        vals = sb.get(key, {})
        cells = [_flag(vals.get(s)) if fmt == "yes/no" else _f(vals.get(s), fmt) for s in labels]
        if key.endswith(("limit_cycle_freq_hz", "limit_cycle_amplitude_deg")) and \
                all(c == "-" for c in cells):
            continue            # no limit cycle in any run
        lines.append(f"  {title:{tw}s}" + "".join(f"{c:>{w}s}" for c in cells))
    for d in doc["differences"]:
        sig = d["signals"]

        def deg(name):
            v = sig.get(name, {})  # noqa: B023 (deg is called in this iteration only)
            return (_f(None if v.get("max_abs") is None else math.degrees(v["max_abs"]), "{:.3f}"),
                    _f(None if v.get("rms") is None else math.degrees(v["rms"]), "{:.3f}"))
        g, el = deg("gamma_rad"), deg("elevator_rad")
        v = sig.get("airspeed_mps", {})
        span = (f"{d['t_start_s']:.1f}-{d['t_end_s']:.1f} s" if d["t_start_s"] is not None
                else "no overlap")
        lines.append(f"  {d['a']} - {d['b']} ({span}): gamma max {g[0]} rms {g[1]} deg, "
                     f"surface max {el[0]} rms {el[1]} deg, airspeed max "
                     f"{_f(v.get('max_abs'), '{:.2f}')} m/s")
    return "\n".join(lines)


def uses_native_turbulence(scenario) -> bool:
    """Whether the scenario's wind field exposes `native_turbulence` (JSBSim's own
    generator, wind.turbulence.source jsbsim_*), told from the configuration without
    building the field (tests/test_compare_native.py checks it against the built field)."""
    turb = getattr(scenario.wind, "turbulence", None)
    return turb is not None and str(turb.source).startswith("jsbsim")


def fly_all_parallel(scenario, plants, controllers, out_dir, *, jobs: int, executor: str = "local",
                     on_run=None, timeout_s: float | None = None) -> list[CompareRun]:
    """fly_all through the campaign executor and run store (`ftcbed compare --jobs N`):
    each (plant, controller) run flies in its own worker, which rebuilds the scenario's
    wind field from the seed (the same realisation as the shared field of fly_all), and
    is written to OUT/runs/<run_id>/ (link OUT/<label>) as it completes, without figures
    (the command draws them afterwards, with its own figure options); a run already
    in the store is not flown again. Runs that need JSBSim's realised native turbulence
    replayed (ideal, with wind.turbulence.source jsbsim_*) fly afterwards in this process.
    on_run(label, status) after each run. Returns the runs in the order asked for."""

    out = Path(out_dir)
    # JSBSim's own turbulence (wind.turbulence.source jsbsim_*: ftcbed.fdm.wind exposes
    # native_turbulence then) is the one case that needs the field here, for the replays;
    # otherwise every worker builds its own and this process need not (paper56: seconds)
    native = uses_native_turbulence(scenario)
    wf = scenario_wind_field(scenario) if native else None
    store = Store(out)
    store.lock()
    try:
        specs: list = []
        labels: dict = {}
        later: list = []
        for cname in controllers:
            sc = scenario_for_controller(scenario, cname)
            for plant in plants:
                if native and plant == "ideal" and "jsbsim" in plants:
                    later.append((cname, sc))
                    continue
                d = scenario_data(sc)
                d["plant"]["name"] = plant
                # the run's figures are drawn here, with the command's options, if at all
                d["outputs"]["figures"] = False
                spec = RunSpec(len(specs), (), sc.seed, plant, cname, d)
                specs.append(spec)
                labels[run_id(spec)] = run_label(plant, cname)
        # the costliest runs start first (the plants' declared cost_per_sim_s; the last
        # run to finish is a short one); the asked order among runs of equal cost
        cost = {p: PLANTS.get(p).cost_per_sim_s for p in plants}
        todo = sorted((s for s in specs if not store.is_finished(run_id(s))),
                      key=lambda s: -cost[s.plant])

        def done(spec, doc):
            _link(out, labels[run_id(spec)], run_id(spec))
            if on_run:
                on_run(labels[run_id(spec)], doc["status"])
        if todo:
            fly_runs(todo, store, make_executor(executor, min(jobs, len(todo)), timeout_s),
                     timeout_s=timeout_s, on_run=done)
        runs, failed = [], []
        by = {}
        for s in specs:
            rid = run_id(s)
            doc = store.read(rid) or {}
            if doc.get("status") not in FINISHED_STATUSES:
                failed.append(f"{labels[rid]}: {doc.get('status')}: {doc.get('error')}")
                continue
            if doc["status"] == "plant_error":
                failed.append(f"{labels[rid]}: {doc.get('error')}")
                continue
            _link(out, labels[rid], rid)
            res = Record.load(store.folder(rid) / "record.npz")
            metrics = json.loads((store.folder(rid) / "metrics.json").read_text())
            how = "shared field + JSBSim native turbulence" if native and s.plant == "jsbsim" \
                else "the scenario's field, realised in the worker from the seed"
            r = CompareRun(labels[rid], s.plant, s.controller, s.scenario, res, how, metrics,
                           labels[rid])
            r.scenario = scenario_from_spec(s)
            runs.append(r)
            by[(s.controller, s.plant)] = r
        if failed:
            raise RuntimeError("; ".join(failed))
        # the replays: ideal runs in the wind JSBSim realised
        for cname, sc in later:
            js = by.get((cname, "jsbsim"))
            rep = replay_of(js.result, wf) if js is not None else None
            label = run_label("ideal", cname)
            res = fly(sc, plant="ideal", wind_field=rep if rep is not None else wf,
                      out=out / label)
            written = cast(dict, res.outputs)   # fly(out=...) wrote them (or raised)
            runs.append(CompareRun(label, "ideal", cname, sc, res,
                                   "replay of the JSBSim run's realised wind", written["metrics"],
                                   label, written["files"]))
            if on_run:
                on_run(label, res.exit_status.value)
    finally:
        store.unlock()
    rank = {(c, p): (i, j) for i, c in enumerate(controllers) for j, p in enumerate(plants)}
    runs.sort(key=lambda r: rank[(r.controller, r.plant)])
    return runs


def _link(out, label: str, rid: str) -> None:
    """OUT/<label> -> runs/<rid> (a real folder of that name is left alone)."""
    link = out / label
    target = os.path.join("runs", rid)
    if link.is_symlink():
        if os.readlink(link) == target:
            return
        link.unlink()
    elif link.exists():
        return
    link.symlink_to(target)
