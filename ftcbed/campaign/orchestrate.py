"""Campaigns: many runs of one base scenario, flown through the run store, tabulated.

    camp = sweep.load_campaign("c.yaml")            # or sweep.expand(scenario, ...)
    res = run_campaign(camp, "out/c", executor="local", jobs=2, timeout_s=600)

Flow: the campaign's RunSpecs (ftcbed/campaign/sweep.py) -> run ids (content hashes,
ftcbed/campaign/store.py) -> the runs not yet in the store go to an executor
(ftcbed/campaign/executor.py: local processes or Dask) -> each run is committed to the store
as it finishes -> the table is rebuilt from the store for the whole plan.

Files in OUT/ (columns and statistics: docs/campaigns.md):
- campaign.csv (and .parquet with pyarrow): one row per run of the plan (not_flown for
  a run an interrupted campaign did not reach), in plan order; built from the stored run.json files only, so the same bit for bit
  whatever the executor, the jobs or the interruptions;
- campaign_summary.csv: per group (every run but the seed) and metric: n, n_flights (seeds
  of a deterministic case share one run), n_judged, n_completed, n_failed, survival =
  completed / judged with its Wilson interval, statistics of the completed runs and a
  seeded bootstrap interval;
- campaign.json: the campaign as expanded, counts, the groups' statistics;
- runs/<run_id>/ (the store) and one symlink per run, <label> -> runs/<run_id>,
  label = <plant>-<controller>[-p<point>]-s<seed>.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import shutil
import sys
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ftcbed.campaign import batching
from ftcbed.campaign import store as campaign_store
from ftcbed.campaign.executor import DaskExecutor, LocalExecutor
from ftcbed.campaign.fault_suite import write_suite
from ftcbed.campaign.store import FINISHED_STATUSES, Store, run_document, run_id
from ftcbed.campaign.sweep import Campaign, run_label
from ftcbed.fdm.plant import PlantError
from ftcbed.flight.preflight import check_plant_axes

BOOTSTRAP_RESAMPLES = 2000
BOOTSTRAP_SEED = 20240229
CI_LEVEL = 0.95
Z95 = 1.959963984540054
PERCENTILES = (5, 25, 75, 95)


# ------------------------------------------------------------------ statistics

def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion k/n (n > 0)."""
    p = k / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, centre - half), min(1.0, centre + half)


def bootstrap_mean_interval(v: np.ndarray, label: str, level: float = CI_LEVEL,
                            resamples: int = BOOTSTRAP_RESAMPLES) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean; the generator is seeded from
    BOOTSTRAP_SEED and the label, so the same data give the same interval."""
    rng = np.random.default_rng([BOOTSTRAP_SEED, zlib.crc32(label.encode())])
    idx = rng.integers(0, v.size, size=(resamples, v.size))
    means = v[idx].mean(axis=1)
    a = (1.0 - level) / 2.0
    lo, hi = np.quantile(means, [a, 1.0 - a])
    return float(lo), float(hi)


def _nan_to_null(x):
    """JSON has no NaN: a statistic that is undefined (std of one run) is null."""
    if isinstance(x, dict):
        return {k: _nan_to_null(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_nan_to_null(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def metric_stats(v: np.ndarray, label: str) -> dict:
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {"n": 0}
    out = {"n": int(v.size), "mean": float(v.mean()),
           "std": float(v.std(ddof=1)) if v.size > 1 else math.nan,   # undefined for n = 1
           "median": float(np.median(v))}
    for p, x in zip(PERCENTILES, np.percentile(v, PERCENTILES)):   # one call: the same bits
        out[f"p{p:02d}"] = float(x)
    out["mean_ci_low"], out["mean_ci_high"] = bootstrap_mean_interval(v, label)
    return out


# ------------------------------------------------------------------ rows

BASE_COLUMNS = ("index", "run_id", "label")
# flights that say something about the law: survival = completed / these; the others
# (plant_error: no trim, error, timeout, worker_died) are failures of their own, never
# "not surviving"
JUDGED_STATUSES = ("completed", "diverged", "ground_impact", "stall", "overspeed", "overload",
                   "controller_error")
RUN_COLUMNS = ("seed", "plant", "controller", "status", "exit_time_s", "error")
# finished runs that are failures all the same: the plant or the law broke (counted as
# failed in the summary line, the progress line and the exit code)
ERROR_STATUSES = ("plant_error", "controller_error")


def is_failure(status: str) -> bool:
    """Whether a run of this status failed: it did not finish (error, timeout,
    worker_died) or finished in ERROR_STATUSES."""
    return status not in FINISHED_STATUSES or status in ERROR_STATUSES


def plant_refusals(specs) -> dict[int, str]:
    """{spec index: why} for the runs whose plant cannot take their faults or their law's
    commands (ftcbed.flight.preflight.check_plant_axes: from the registry and the resolved
    aircraft, nothing flown); one check per distinct (plant, controller, aircraft, fault
    targets)."""
    from ftcbed.campaign.sweep import scenario_from_spec  # lazy: loads jsbsim only when used
    seen: dict[tuple, str | None] = {}
    out: dict[int, str] = {}
    for spec in specs:
        sc = spec.scenario
        key = (spec.plant, spec.controller, json.dumps(sc.get("plant"), sort_keys=True),
               tuple((f or {}).get("target") for f in sc.get("faults") or ()))
        if key not in seen:
            try:
                check_plant_axes(scenario_from_spec(spec), spec.plant)
                seen[key] = None
            except PlantError as e:
                seen[key] = str(e)
        why = seen[key]
        if why is not None:
            out[spec.index] = why
    return out


def _cell(v):
    """A swept value as a table cell: scalars as they are, the rest as JSON."""
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    return json.dumps(v, sort_keys=True)


def collect_rows(camp: Campaign, store: Store) -> list[dict]:
    """The table: one row per spec of the plan with a stored result, plan order."""
    rows = []
    labels = _labels(camp)
    for spec in camp.specs:
        rid = run_id(spec)
        doc = store.read(rid) or {"status": "not_flown", "exit_time_s": None,
                                  "error": "no result in the store (not flown yet)"}
        row = {"index": spec.index, "run_id": rid, "label": labels[spec.index]}
        if camp.axes:
            row["point"] = spec.point_index
        for k, v in spec.point:
            row[k] = _cell(v)
        row.update(seed=spec.seed, plant=spec.plant, controller=spec.controller,
                   status=doc["status"], exit_time_s=doc.get("exit_time_s"),
                   error=doc.get("error"))
        for k, v in (doc.get("metrics") or {}).items():
            row[k] = v
        rows.append(row)
    return rows


def _labels(camp: Campaign) -> dict[int, str]:
    """index -> label '<plant>-<controller>[-p<point>]-s<seed>' (also the run's link name;
    a plug-in's ':' as '.', ftcbed.campaign.sweep.run_label)."""
    out = {}
    for s in camp.specs:
        pt = f"-p{s.point_index}" if camp.axes else ""
        out[s.index] = f"{run_label(s.plant, s.controller)}{pt}-s{s.seed}"
    return out



def table_columns(camp: Campaign, rows: list[dict]) -> list[str]:
    cols = list(BASE_COLUMNS) + (["point"] if camp.axes else []) + list(camp.axis_keys) \
        + list(RUN_COLUMNS)
    seen = set(cols)
    for r in rows:
        for k in r:
            if k not in seen:
                seen.add(k)
                cols.append(k)
    return cols


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ""
    return str(v)


def write_csv(path: Path, cols: list[str], rows: list[dict]) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_fmt(r.get(c)) for c in cols])
    _atomic_write(path, buf.getvalue().encode())


def write_parquet(path: Path, cols: list[str], rows: list[dict]) -> bool:
    try:
        import pyarrow as pa  # lazy: optional dependency pyarrow (extra parquet)
        import pyarrow.parquet as pq  # lazy: optional dependency pyarrow (extra parquet)
    except ImportError:
        return False
    arrays = {}
    for c in cols:
        vals = [r.get(c) for r in rows]
        kinds = {type(v) for v in vals if v is not None}
        if kinds <= {int, float} and float in kinds:
            vals = [None if v is None else float(v) for v in vals]
        elif len(kinds) > 1:
            vals = [None if v is None else str(v) for v in vals]
        arrays[c] = pa.array(vals)
    tmp = path.with_suffix(".parquet.tmp")
    pq.write_table(pa.table(arrays), tmp)
    os.replace(tmp, path)
    return True


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def group_statistics(camp: Campaign, rows: list[dict]) -> list[dict]:
    """Per group (everything but the seed): survival and each metric's statistics."""
    metric_cols = [c for c in table_columns(camp, rows)
                   if c not in set(BASE_COLUMNS) | set(RUN_COLUMNS) | set(camp.axis_keys)
                   | {"point"}]
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        key = (r["plant"], r["controller"]) + tuple(json.dumps(r.get(k)) for k in camp.axis_keys)
        groups.setdefault(key, []).append(r)
    out = []
    for _key, rs in groups.items():
        first = rs[0]
        g = {"plant": first["plant"], "controller": first["controller"]}
        for k in camp.axis_keys:
            g[k] = first.get(k)
        label = "/".join(str(g[k]) for k in g)
        if camp.axes:
            g["point"] = first.get("point")
        g["n"] = len(rs)
        g["statuses"] = {s: sum(r["status"] == s for r in rs) for s in
                         sorted({r["status"] for r in rs})}
        # seeds that share one run (a deterministic case: store.seed_matters) are one
        # observation, not n: the statistics are over distinct flights
        flights = list({r["run_id"]: r for r in rs}.values())
        g["n_flights"] = len(flights)
        g["deterministic"] = len(flights) < len(rs)
        judged = [r for r in flights if r["status"] in JUDGED_STATUSES]
        done = [r for r in judged if r["status"] == "completed"]
        g["n_completed"] = len(done)
        g["n_judged"] = len(judged)
        g["n_failed"] = len(flights) - len(judged)      # timeout, error, ...: not judged
        if judged:
            g["survival"] = len(done) / len(judged)
            g["survival_ci_low"], g["survival_ci_high"] = wilson_interval(len(done), len(judged))
        else:
            g["survival"] = g["survival_ci_low"] = g["survival_ci_high"] = math.nan
        g["metrics"] = {}
        for m in metric_cols:
            v = np.array([r[m] for r in done if isinstance(r.get(m), (int, float))], dtype=float)
            g["metrics"][m] = metric_stats(v, f"{label}/{m}")
        out.append(g)
    return out


SUMMARY_STATS = ("n_metric", "mean", "std", "median") + tuple(f"p{p:02d}" for p in PERCENTILES) \
    + ("mean_ci_low", "mean_ci_high")


def write_summary_csv(path: Path, camp: Campaign, groups: list[dict]) -> None:
    head = ["plant", "controller"] + (["point"] if camp.axes else []) + list(camp.axis_keys) + \
        ["n", "n_flights", "n_judged", "n_completed", "n_failed", "survival", "survival_ci_low",
         "survival_ci_high", "metric"] + list(SUMMARY_STATS)
    rows = []
    for g in groups:
        for m, st in g["metrics"].items():
            r = {k: g[k] for k in head if k in g}
            r["metric"] = m
            r["n_metric"] = st.get("n", 0)
            for k in SUMMARY_STATS[1:]:
                r[k] = st.get(k)
            rows.append(r)
    write_csv(path, head, rows)


def write_tables(camp: Campaign, store: Store, out: Path) -> dict:
    rows = collect_rows(camp, store)
    cols = table_columns(camp, rows)
    write_csv(out / "campaign.csv", cols, rows)
    parquet = write_parquet(out / "campaign.parquet", cols, rows)
    groups = group_statistics(camp, rows)
    write_summary_csv(out / "campaign_summary.csv", camp, groups)
    counts: dict = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    doc = {"campaign": camp.describe(), "n_planned": len(camp.specs), "n_in_table": len(rows),
           "statuses": dict(sorted(counts.items())), "groups": groups,
           "files": ["campaign.csv"] + (["campaign.parquet"] if parquet else [])
           + ["campaign_summary.csv"],
           "statistics": {"survival_interval": "Wilson score, 95 %",
                          "mean_interval": f"percentile bootstrap, 95 %, {BOOTSTRAP_RESAMPLES} "
                                           "resamples, seeded from the group's name",
                          "over": "completed runs",
                          "survival": "completed / judged flights (completed, diverged, "
                                      "ground_impact, stall, overspeed, controller_error); "
                                      "plant_error, error, timeout and worker_died are "
                                      "failures (n_failed), not judged",
                          "deterministic": "seeds of a scenario whose seed cannot change the "
                                           "flight share one run (n_flights < n): one "
                                           "observation"}}
    _atomic_write(out / "campaign.json", (json.dumps(_nan_to_null(doc), indent=1,
                                                      allow_nan=False, default=_json_safe)
                                           + "\n").encode())
    _link_labels(camp, store, out, rows)
    return {"rows": rows, "columns": cols, "groups": groups, "doc": doc}


def _json_safe(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    raise TypeError(type(x).__name__)


def _link_labels(camp: Campaign, store: Store, out: Path, rows: list[dict]) -> None:
    for r in rows:
        if r["status"] not in FINISHED_STATUSES:
            continue
        link = out / r["label"]
        target = Path("runs") / r["run_id"]
        try:
            if link.is_symlink():
                if os.readlink(link) == str(target):
                    continue
                link.unlink()
            elif link.exists():
                continue                     # a user's own file: leave it
            link.symlink_to(target)
        except OSError:
            pass


# ------------------------------------------------------------------ progress

class ProgressLine:
    """'  37/120 runs (12 stored before), 2 failed, 5.3 runs/min, ETA 15 min' on stderr:
    rewritten in place on a terminal, a plain line every 10 % (or 60 s) otherwise."""

    def __init__(self, total: int, skipped: int, enabled: bool, stream=None):
        self.total, self.skipped = total, skipped
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.tty = self.stream.isatty()
        self.t0 = time.monotonic()
        self.last_line = 0.0
        self.last_decile = -1

    def text(self, done: int, failed: int) -> str:
        el = time.monotonic() - self.t0
        flown = done - self.skipped
        rate = flown / el * 60.0 if el > 0 and flown else 0.0
        left = self.total - done
        eta = f", ETA {_duration(left / rate * 60.0)}" if rate > 0 and left else ""
        before = f" ({self.skipped} stored before)" if self.skipped else ""
        return (f"  {done}/{self.total} runs{before}, {failed} failed, "
                f"{rate:.1f} runs/min{eta}")

    def update(self, done: int, failed: int) -> None:
        if not self.enabled:
            return
        line = self.text(done, failed)
        if self.tty:
            print(f"\r{line}   ", end="", file=self.stream, flush=True)
            return
        dec = int(10 * done / self.total) if self.total else 10
        now = time.monotonic()
        if dec > self.last_decile or now - self.last_line > 60.0 or done == self.total:
            self.last_decile, self.last_line = dec, now
            print(line, file=self.stream, flush=True)

    def finish(self) -> None:
        if self.enabled and self.tty:
            print(file=self.stream, flush=True)


def _duration(s: float) -> str:
    if s < 90:
        return f"{s:.0f} s"
    if s < 5400:
        return f"{s / 60:.0f} min"
    return f"{s / 3600:.1f} h"


# ------------------------------------------------------------------ running

@dataclass
class CampaignResult:
    rows: list[dict]
    groups: list[dict]
    n_planned: int
    n_flown: int
    n_skipped: int
    n_failed: int
    interrupted: bool = False               # stop() became true before the end
    doc: dict = field(default_factory=dict)
    damaged: dict = field(default_factory=dict)   # run id -> what was wrong (flown again)
    paths: list = field(default_factory=list)     # {path, runs, why} per group (fly_runs)

    @property
    def n_with_result(self) -> int:
        """Planned runs (rows) that have a result: every status but not_flown."""
        return sum(1 for r in self.rows if r["status"] != "not_flown")


def make_executor(kind: str, jobs: int, timeout_s: float | None, scheduler: str | None = None):
    if kind == "local":
        return LocalExecutor(jobs, timeout_s)
    if kind == "dask":
        return DaskExecutor(scheduler, jobs, timeout_s)
    raise ValueError(f"executor: unknown {kind!r} (local, dask)")


def fly_runs(specs: list, store: Store, executor, *, timeout_s: float | None = None,
             on_run=None, stop=lambda: False, batch: bool = False,
             paths: list | None = None) -> tuple[int, int, bool]:
    """Fly the specs (distinct run ids) through `executor` into `store`; on_run(spec, doc)
    after each (completion order). Returns (flown, failed, stopped). batch: with the
    local executor, fly the batchable ideal runs a group per worker through the batched
    model (ftcbed.campaign.batching; the same records and outputs); paths, if a list: one
    {path: batch or single, runs, why} per group is appended to it (the batchable groups,
    then the runs flown one by one)."""
    by_id = {run_id(s): s for s in specs}

    def single_task(s):
        return (run_id(s), campaign_store.local_task, (s.to_json(), str(store.root), timeout_s))
    # workers that see this store (local processes, a Dask LocalCluster) write their runs
    # into it; remote Dask workers send the files back
    remote = executor.name == "dask" and not getattr(executor, "shares_store", False)
    tasks: list[tuple]
    group_of: dict[str, list] = {}         # batch task key -> the run ids of its group
    if remote:
        tasks = [(rid, campaign_store.remote_task, (s.to_json(), timeout_s)) for rid, s in by_id.items()]
    else:
        if executor.name != "dask" or getattr(executor, "forks_local_workers", False):
            campaign_store.preload(specs)                # the forked workers start warm
        alone: list[tuple] = [(s, None) for s in by_id.values()]
        groups: list = []
        if batch and executor.name == "local" and timeout_s is None:
            groups, alone = batching.plan(list(by_id.values()), executor.jobs)
        elif batch:
            why = ("executor dask: the batch flies with the local executor"
                   if executor.name != "local" else
                   f"a per-run timeout ({timeout_s:g} s): the batch cannot stop one run at it")
            alone = [(s, why) for s in by_id.values()]
        tasks = []
        for _key, g in groups:
            key = f"batch-{run_id(g[0])}-{len(g)}"
            group_of[key] = [run_id(s) for s in g]
            tasks.append((key, batching.batch_task,
                          ([s.to_json() for s in g], str(store.root), timeout_s)))
        tasks += [single_task(s) for s, _ in alone]
        if paths is not None and batch:
            why_alone: dict = {}
            for _s, why in alone:
                why_alone[why] = why_alone.get(why, 0) + 1
            paths.extend({"path": "single", "runs": n, "why": why}
                         for why, n in why_alone.items())
    stats = {"flown": 0, "failed": 0}
    pids: dict[str, int] = {}

    def started(rid, pid):
        pids[rid] = pid

    def done(key, outcome):
        if key not in group_of:
            one(key, outcome)
            return
        rids = group_of[key]
        if outcome.status == "ok":
            res = outcome.value
            if paths is not None:
                paths.append({"path": res["path"], "runs": len(rids), "why": res["why"]}
                             if not res["alone"] or res["path"] == "single" else
                             {"path": "batch", "runs": len(rids),
                              "why": f"{res['alone']} flown alone (an end the batch does "
                                     "not record, or a run that failed in it)"})
            for doc in res["docs"]:
                finish(by_id[doc["run_id"]], doc)
            return
        # the group's worker died (or its task raised): the runs it committed are stored;
        # each other one flies alone in this same executor run, so that only a run whose
        # own flight fails is a failure, as on the single path
        unfinished = []
        for rid in rids:
            if store.is_finished(rid):
                finish(by_id[rid], store.read(rid))
                continue
            unfinished.append(rid)
            if key in pids:                  # the dead worker's unfinished folder
                for p in store.runs.glob(f".tmp-{rid}-{pids[key]}-*"):
                    shutil.rmtree(p, ignore_errors=True)
        if paths is not None:
            if len(unfinished) < len(rids):
                paths.append({"path": "batch", "runs": len(rids) - len(unfinished),
                              "why": f"of a group of {len(rids)}, committed before its "
                                     "worker ended"})
            paths.append({"path": "single", "runs": len(unfinished),
                          "why": f"the rest of a batch whose worker ended: {outcome.status}: "
                                 f"{outcome.error}"})
        return [single_task(by_id[rid]) for rid in unfinished]

    def one(rid, outcome):
        spec = by_id[rid]
        if outcome.status == "ok" and remote:
            doc, files = outcome.value
            if doc["key"]["code"] != campaign_store.code_version() or \
                    doc["key"]["aircraft_sha256"] != campaign_store.aircraft_sha256():
                doc = dict(doc, status="error", metrics={}, error=(
                    f"the worker on {doc.get('host')} runs other code or aircraft files "
                    f"(sources {doc['key']['code']['sources_sha256'][:12]}, here "
                    f"{campaign_store.code_version()['sources_sha256'][:12]}): install the same checkout "
                    "on every worker"))
                files = {}
            if doc["status"] in FINISHED_STATUSES:
                store.commit_files(rid, files, doc)
            else:
                store.record_failure(rid, doc)
        elif outcome.status == "ok":
            doc = outcome.value              # committed by the worker itself
        else:
            doc = run_document(spec, {"status": outcome.status, "exit_time_s": None,
                                      "error": outcome.error, "metrics": {},
                                      "wall_time_s": outcome.wall_time_s})
            store.record_failure(rid, doc)
            if rid in pids:                  # the dead worker's unfinished folder
                for p in store.runs.glob(f".tmp-{rid}-{pids[rid]}-*"):
                    shutil.rmtree(p, ignore_errors=True)
        finish(spec, doc)

    reported: set = set()

    def finish(spec, doc):
        reported.add(run_id(spec))
        stats["flown"] += 1
        if is_failure(doc["status"]):
            stats["failed"] += 1
        if on_run:
            on_run(spec, doc)

    complete = executor.run(tasks, done, on_start=started, stop=stop)
    if not complete:     # interrupted: the killed workers' tasks were not reported, but
        for rid, spec in by_id.items():  # what they committed is flown (a group's runs)
            if rid not in reported and store.is_finished(rid):
                finish(spec, store.read(rid))
    return stats["flown"], stats["failed"], not complete


def run_campaign(camp: Campaign, out_dir: str | Path, *, executor: str = "local",
                 jobs: int = 1, scheduler: str | None = None, timeout_s: float | None = None,
                 force: bool = False, progress: bool = False,
                 stop=lambda: False, batch: bool = True) -> CampaignResult:
    """Fly what is missing from the store, then write the tables. stop() is polled
    (the CLI's SIGINT / SIGTERM handlers set it): when it turns true the running
    workers are killed and the tables are written for what finished. batch: the
    batchable ideal runs fly through the batched model (fly_runs; the same records)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    store = Store(out)
    store.lock()
    timeout_s = timeout_s if timeout_s is not None else camp.timeout_s
    try:
        if camp.suite is not None:           # the suite as explicit scenario files
            write_suite(camp.base_path, camp.suite, out / "fault_suite", camp.overrides)
        ids = [run_id(s) for s in camp.specs]
        if force:
            for rid in dict.fromkeys(ids):
                store.forget(rid)
        damaged = {}                 # a stored run that does not check out: flown again
        for rid in dict.fromkeys(ids):
            why = store.verify(rid)
            if why not in (None, "absent"):
                damaged[rid] = why
                store.forget(rid)
        todo, seen = [], set()
        for rid, s in zip(ids, camp.specs):
            if rid in seen or store.is_finished(rid):
                continue
            seen.add(rid)
            todo.append(s)
        n_unique = len(set(ids))
        skipped = n_unique - len(todo)
        bar = ProgressLine(n_unique, skipped, progress)
        count = {"done": skipped, "failed": 0}

        def on_run(spec, doc):
            count["done"] += 1
            if is_failure(doc["status"]):
                count["failed"] += 1
            bar.update(count["done"], count["failed"])

        bar.update(skipped, 0)
        interrupted = False
        flown = failed = 0
        paths: list = []
        try:
            if todo:
                ex = make_executor(executor, min(jobs, len(todo)), timeout_s, scheduler)
                flown, failed, interrupted = fly_runs(todo, store, ex, timeout_s=timeout_s,
                                                      on_run=on_run, stop=stop, batch=batch,
                                                      paths=paths)
        finally:
            bar.finish()
            tables = write_tables(camp, store, out)
        res = CampaignResult(tables["rows"], tables["groups"], len(camp.specs), flown, skipped,
                             failed, interrupted, tables["doc"], damaged, paths)
        return res
    finally:
        store.unlock()


# ------------------------------------------------------------------ terminal table

HEADLINE = (("post_fault.e1_max_abs_deg", "post max|e1| deg"),
            ("post_fault.e1_rms_deg", "post RMS e1 deg"),
            ("elevator_tv_deg_s", "elev TV deg/s"))


def format_campaign(camp: Campaign, groups: list[dict], max_groups: int = 40) -> str:
    """Survival (completed / judged flights, 95 % Wilson interval) and headline metrics
    (mean ± sample standard deviation over the completed flights) per group."""
    names = []
    for g in groups:
        def show(k, v):
            if isinstance(v, float):
                return f"{k}={v:.4g}"
            if isinstance(v, str) and v[:1] in "[{":       # a fault schedule, a mapping
                return f"{k}=case {g.get('point')}"  # noqa: B023 (show is called in this iteration only)
            return f"{k}={v}"
        pt = ", ".join(show(k, g[k]) for k in camp.axis_keys)
        names.append(f"{g['plant']}/{g['controller']}" + (f" {pt}" if pt else ""))
    w = max([16] + [len(n) for n in names[:max_groups]])
    lines = [f"{'group':{w}s} {'n':>4s} {'survival [95% CI]':>19s} "
             + " ".join(f"{h:>18s}" for _, h in HEADLINE)]
    for name, g in list(zip(names, groups))[:max_groups]:
        surv = (f"{g['survival']:.2f} [{g['survival_ci_low']:.2f},{g['survival_ci_high']:.2f}]"
                if math.isfinite(g["survival"]) else "n/a (none judged)")
        cells = []
        for key, _ in HEADLINE:
            st = g["metrics"].get(key) or {}
            cells.append(f"{'-':>18s}" if not st.get("n") else
                         f"{st['mean']:>9.4g} ±{st['std']:<7.2g}" if math.isfinite(st['std'])
                         else f"{st['mean']:>9.4g} (n=1)  ")
        bad = {k: v for k, v in g["statuses"].items() if k != "completed"}
        tail = f"  ({', '.join(f'{v} {k}' for k, v in bad.items())})" if bad else ""
        if g.get("deterministic"):
            tail += f"  ({g['n']} seeds, {g['n_flights']} flight: deterministic)"
        lines.append(f"{name:{w}s} {g['n']:>4d} {surv:>19s} " + " ".join(cells) + tail)
    if len(groups) > max_groups:
        lines.append(f"... {len(groups) - max_groups} more groups in campaign_summary.csv")
    lines.append("survival: completed / judged flights (timeouts and errors are failures, "
                 "not judged), 95 % Wilson interval; metrics: mean ± sample std over the "
                 "completed flights")
    return "\n".join(lines)
