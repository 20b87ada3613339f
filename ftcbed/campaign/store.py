"""The run store: one folder per run, keyed by a content hash of what decides it.

    STORE/runs/<run_id>/      record.npz, metrics.json, scenario.yaml (a normal run folder)
                              + run.json (the key, the outcome, the flat metrics, timing)
    STORE/failures/<run_id>.json  a run that raised, timed out or lost its worker
    STORE/.lock               held (flock) by the campaign writing into the store

run_id = the first 16 hex digits of sha256 over the canonical JSON of `run_key(spec)`:
the fully resolved scenario (every field, defaults included: seed, plant.name,
controller.name and the controller's gains are inside it), the plant and controller
names, the code version (the ftcbed package version and a sha256 of every .py file of
ftcbed/, fdm/, controller/), the sha256 of a 'module:Class' plug-in's source file, and
the sha256 of the aircraft files (aircraft/**/*.xml; ftcbed.provenance). A scenario whose
seed cannot change its flight (calm air, no sensors, a built-in plant: `seed_matters`) is
keyed without its seed: its seeds share one run, flown once (the campaign table says so).
The git commit is recorded in run.json but not hashed: a documentation commit does
not make every run stale, a code change does (through the source hash).

A run is written into STORE/runs/.tmp-<run_id>-<pid>-<n>/ and renamed to
STORE/runs/<run_id>/ when complete (rename is atomic on one file system): a run folder
is either complete or absent, whatever kills the process. A run whose folder exists is
finished and never flown again (unless --force). Flight outcomes are finished runs:
completed, diverged, ground_impact, stall, overspeed and plant_error (e.g. no trim at
that condition). Infrastructure failures (error: the code raised; timeout; worker_died)
go to failures/ and are flown again by the next campaign on the store.

`fly_one(spec, folder)` is the one place that flies a run and writes its outputs.
"""
from __future__ import annotations

import fcntl
import functools
import hashlib
import json
import math
import os
import shutil
import socket
import time
import traceback
from pathlib import Path

from ftcbed.campaign.sweep import RunSpec, scenario_from_spec
from ftcbed.provenance import (  # noqa: F401 (the key; package_roots, sources_sha256 re-exported)
    aircraft_sha256, code_version, git_commit, package_roots, sources_sha256)

KEY_VERSION = 1                       # bump when the meaning of the key changes
FLIGHT_STATUSES = ("completed", "diverged", "ground_impact", "stall", "overspeed")
FINISHED_STATUSES = FLIGHT_STATUSES + ("plant_error",)
FAILURE_STATUSES = ("error", "timeout", "worker_died")


class RunTimeout(Exception):
    """A run exceeded its wall-clock budget (raised inside the flight loop)."""


class StoreBusy(Exception):
    """Another process holds the store's lock."""


# ------------------------------------------------------------------ the key

@functools.lru_cache(maxsize=64)
def plugin_sha256(name: str) -> str | None:
    """sha256 of the source file of a 'module:Class' plug-in (None for a built-in name,
    or when the module cannot be found: it then fails when the run is built)."""
    if ":" not in name:
        return None
    import importlib
    import sys
    mod_name = name.split(":", 1)[0]
    try:
        mod = sys.modules.get(mod_name) or importlib.import_module(mod_name)
        path = Path(mod.__file__)
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except (ImportError, AttributeError, OSError, TypeError):
        return None


def seed_matters(scenario: dict) -> bool:
    """Whether a run's seed can change its flight (conservative): it draws the wind's
    turbulence, sensor noise and JSBSim's own turbulence, so a scenario in calm air
    (wind model none), without a `sensors:` section, on a built-in plant flies the same
    whatever the seed."""
    wind = (scenario.get("wind") or {}).get("model", "none")
    plant = (scenario.get("plant") or {}).get("name")
    return wind != "none" or bool(scenario.get("sensors")) or plant not in ("jsbsim", "ideal")


def run_key(spec: RunSpec) -> dict:
    """What decides a run. The seed of a scenario whose seed does not matter
    (seed_matters) is left out: its seeds share one run id, flown once."""
    sc, seed = spec.scenario, spec.seed
    if not seed_matters(sc):
        sc, seed = dict(sc, seed=None), None
    key = {"key_version": KEY_VERSION, "scenario": sc, "plant": spec.plant,
           "controller": spec.controller, "seed": seed, "code": code_version(),
           "aircraft_sha256": aircraft_sha256()}
    plugins = {n: plugin_sha256(n) for n in (spec.plant, spec.controller) if ":" in n}
    if plugins:
        key["plugins_sha256"] = plugins        # a plug-in's own source decides its runs
    return key


def run_hash(spec: RunSpec) -> str:
    text = json.dumps(run_key(spec), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def run_id(spec: RunSpec) -> str:
    return run_hash(spec)[:16]


# ------------------------------------------------------------------ metrics as columns

def flat_metrics(metrics: dict) -> dict:
    """metrics.json flattened to columns (units in the names): windows.pre_fault.x ->
    pre_fault.x, observer_rmse -> observer_rmse_d1_rad_s, _d2_rad_s, _d3_rad_s2. Timing
    (wall time, real-time factor) is left out: it is not a property of the run and
    would make the table depend on the machine's load."""
    try:                                   # the shared flattener, once it exists
        from ftcbed.flight.metrics import flat_metrics as shared
    except ImportError:
        shared = None
    if shared is not None:
        out = dict(shared(metrics))
    else:
        out = {}
        rmse_units = ("d1_rad_s", "d2_rad_s", "d3_rad_s2")
        skip = {"exit_status", "exit_time_s", "plant", "controller", "scenario", "seed"}

        def walk(prefix, v):
            if isinstance(v, dict):
                for k, x in v.items():
                    walk(f"{prefix}{k}.", x)
            elif isinstance(v, (list, tuple)):
                names = rmse_units if prefix.endswith("observer_rmse.") and len(v) == 3 \
                    else [str(i + 1) for i in range(len(v))]
                for n, x in zip(names, v):
                    walk(prefix[:-1] + "_" + n + ".", x)
            elif v is None or (isinstance(v, (int, float)) and not isinstance(v, bool)):
                out[prefix[:-1]] = None if v is None else float(v)
        for k, v in metrics.items():
            if k in skip:
                continue
            if k == "windows":
                for w, x in (v or {}).items():
                    if x is None:
                        continue
                    walk(f"{w}.", x)
            else:
                walk(f"{k}.", v)
    for k in ("wall_time_s", "realtime_factor",      # timing: the machine's, not the run's
              "exit_status", "exit_time_s"):          # columns of their own in the table
        out.pop(k, None)
    return {k: v for k, v in out.items()
            if not k.endswith(("settling_band_deg", ".t_start_s", ".t_end_s"))}


# ------------------------------------------------------------------ flying one run

def preload() -> None:
    """Import what a flight needs (scipy.signal alone takes seconds): called once in the
    campaign's process before the local executor forks its workers, so that each fresh
    worker starts warm instead of importing it again."""
    import scipy.signal  # noqa: F401
    import ftcbed.fdm.dryden  # noqa: F401
    import ftcbed.fdm.ideal  # noqa: F401
    import ftcbed.fdm.jsbsim.plant  # noqa: F401
    import ftcbed.fdm.wind  # noqa: F401
    import ftcbed.flight.assemble  # noqa: F401
    import ftcbed.flight.metrics  # noqa: F401
    import ftcbed.outputs.write  # noqa: F401
    from ftcbed.warmup import warm_up
    warm_up()                # compiled kernels loaded once here, not ~0.5 s per fresh worker
    git_commit()


def fly_one(spec: RunSpec, folder: Path, timeout_s: float | None = None) -> dict:
    """Fly one run and write its outputs into `folder` (created); return the outcome
    {status, exit_time_s, error, metrics (flat), wall_time_s}. A plant that cannot be
    built or trimmed is the outcome plant_error; a run past timeout_s raises
    RunTimeout; anything else raises."""
    from ftcbed.fdm.plant import PlantError
    from ftcbed.flight.fly import fly

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    sc = scenario_from_spec(spec)        # controller.name and plant.name are set in it

    def check(t_s, duration_s):
        if timeout_s is not None and time.perf_counter() - t0 > timeout_s:
            raise RunTimeout(f"exceeded the per-run timeout of {timeout_s:g} s (wall) at "
                             f"t = {t_s:.1f} s of {duration_s:g} s")
    try:   # recorded to disk beside the folder, then written into it
        res = fly(sc, plant=spec.plant, progress=check, spool_dir=folder.parent,
                  out=folder, figures=sc.outputs.figures)
    except PlantError as e:
        return {"status": "plant_error", "exit_time_s": None, "error": str(e), "metrics": {},
                "wall_time_s": time.perf_counter() - t0}
    m = res.outputs["metrics"]
    return {"status": m["exit_status"], "exit_time_s": m["exit_time_s"], "error": None,
            "metrics": flat_metrics(m), "wall_time_s": time.perf_counter() - t0}


def _error_text(e: BaseException) -> str:
    tb = traceback.extract_tb(e.__traceback__)
    where = f" ({Path(tb[-1].filename).name}:{tb[-1].lineno})" if tb else ""
    return f"{type(e).__name__}: {e}{where}"


def fly_outcome(spec: RunSpec, folder: Path, timeout_s: float | None) -> dict:
    """fly_one with every failure turned into an outcome (status error / timeout)."""
    t0 = time.perf_counter()
    try:
        out = fly_one(spec, folder, timeout_s)
    except RunTimeout as e:
        out = {"status": "timeout", "exit_time_s": None, "error": str(e), "metrics": {}}
    except Exception as e:         # a bug or a bad value: this run's failure, not the campaign's
        out = {"status": "error", "exit_time_s": None, "error": _error_text(e), "metrics": {}}
    out.setdefault("wall_time_s", time.perf_counter() - t0)
    return out


def run_document(spec: RunSpec, outcome: dict) -> dict:
    return {"run_id": run_id(spec), "run_sha256": run_hash(spec), **outcome,
            "plant": spec.plant, "controller": spec.controller, "seed": spec.seed,
            "point": [[k, v] for k, v in spec.point], "key": run_key(spec),
            "host": socket.gethostname(), "pid": os.getpid(), "git_commit": git_commit(),
            "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}


# ------------------------------------------------------------------ the store

class Store:
    def __init__(self, root: str | Path):
        self.root = Path(root)
        self.runs = self.root / "runs"
        self.failures = self.root / "failures"
        self._lock_fd: int | None = None

    # locking: one campaign per store at a time
    def lock(self) -> None:
        self.runs.mkdir(parents=True, exist_ok=True)
        self.failures.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.root / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            other = os.read(fd, 64).decode(errors="replace").strip()
            os.close(fd)
            raise StoreBusy(f"{self.root}: another campaign (pid {other or '?'}) is writing "
                            "into this folder") from None
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        self._lock_fd = fd
        self.clean_temporary()

    def unlock(self) -> None:
        if self._lock_fd is not None:
            fcntl.flock(self._lock_fd, fcntl.LOCK_UN)
            os.close(self._lock_fd)
            self._lock_fd = None

    def clean_temporary(self) -> int:
        """Remove the temporary folders of runs that never finished (a killed worker's)."""
        n = 0
        for p in self.runs.glob(".tmp-*"):
            shutil.rmtree(p, ignore_errors=True)
            n += 1
        return n

    def folder(self, rid: str) -> Path:
        return self.runs / rid

    def is_finished(self, rid: str) -> bool:
        return (self.runs / rid / "run.json").is_file()

    def read(self, rid: str) -> dict | None:
        for p in (self.runs / rid / "run.json", self.failures / f"{rid}.json"):
            try:
                return json.loads(p.read_text())
            except (OSError, ValueError):
                continue
        return None

    def forget(self, rid: str) -> None:
        """--force: drop a finished run (renamed away first, so a crash leaves no half)."""
        p = self.runs / rid
        if p.exists():
            trash = self.runs / f".tmp-forget-{rid}-{os.getpid()}"
            os.rename(p, trash)
            shutil.rmtree(trash, ignore_errors=True)
        (self.failures / f"{rid}.json").unlink(missing_ok=True)

    def temp_folder(self, rid: str) -> Path:
        self.runs.mkdir(parents=True, exist_ok=True)
        for n in range(1000):
            p = self.runs / f".tmp-{rid}-{os.getpid()}-{n}"
            try:
                p.mkdir()
                return p
            except FileExistsError:
                continue
        raise OSError(f"cannot create a temporary folder in {self.runs}")

    def commit(self, tmp: Path, rid: str, doc: dict) -> None:
        """Write run.json into tmp and rename tmp to runs/<rid> (atomic)."""
        _write_json(tmp / "run.json", doc)
        _fsync_dir(tmp)
        dst = self.runs / rid
        try:
            os.rename(tmp, dst)
        except OSError:
            if dst.exists():                 # the same run finished twice: keep the first
                shutil.rmtree(tmp, ignore_errors=True)
            else:
                raise
        _fsync_dir(self.runs)
        (self.failures / f"{rid}.json").unlink(missing_ok=True)

    def commit_files(self, rid: str, files: dict[str, bytes], doc: dict) -> None:
        """Commit a run whose files came back from a remote worker."""
        tmp = self.temp_folder(rid)
        for name, data in files.items():
            if "/" in name or "\\" in name or name in ("", ".", ".."):
                raise ValueError(f"bad file name from a worker: {name!r}")
            (tmp / name).write_bytes(data)
        self.commit(tmp, rid, doc)

    def record_failure(self, rid: str, doc: dict) -> None:
        self.failures.mkdir(parents=True, exist_ok=True)
        tmp = self.failures / f".{rid}.json.tmp"
        _write_json(tmp, doc)
        os.replace(tmp, self.failures / f"{rid}.json")


def _write_json(path: Path, doc: dict) -> None:
    path.write_text(json.dumps(doc, indent=1, allow_nan=False, default=_json_safe) + "\n")


def _json_safe(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    try:
        import numpy as np
        if isinstance(x, np.generic):
            return x.item()
    except ImportError:
        pass
    raise TypeError(f"not JSON: {type(x).__name__}")


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


# ------------------------------------------------------------------ worker tasks

def local_task(spec_json: dict, root: str, timeout_s: float | None) -> dict:
    """A worker on the store's machine: fly into a temporary folder of the store and
    commit it (or record the failure). Returns the run document."""
    spec = RunSpec.from_json(spec_json)
    store = Store(root)
    rid = run_id(spec)
    tmp = store.temp_folder(rid)
    out = fly_outcome(spec, tmp, timeout_s)
    doc = run_document(spec, out)
    if out["status"] in FINISHED_STATUSES:
        store.commit(tmp, rid, doc)
    else:
        shutil.rmtree(tmp, ignore_errors=True)
        store.record_failure(rid, doc)
    return doc


def remote_task(spec_json: dict, timeout_s: float | None) -> tuple[dict, dict]:
    """A worker anywhere (Dask): fly into a local temporary folder and return the run
    document and the run's files (name -> bytes); the client commits them."""
    import tempfile
    spec = RunSpec.from_json(spec_json)
    with tempfile.TemporaryDirectory(prefix="ftcbed-run-") as d:
        out = fly_outcome(spec, Path(d), timeout_s)
        doc = run_document(spec, out)
        files = {p.name: p.read_bytes() for p in sorted(Path(d).iterdir()) if p.is_file()} \
            if out["status"] in FINISHED_STATUSES else {}
    return doc, files
