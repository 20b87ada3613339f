"""The run store: one folder per run, keyed by a content hash of what decides it.

    STORE/runs/<run_id>/      record.npz, metrics.json, scenario.yaml (a normal run folder)
                              + run.json (the key, the outcome, the flat metrics, timing)
    STORE/failures/<run_id>.json  a run that raised, timed out or lost its worker
    STORE/.lock               held (flock) by the campaign writing into the store

run_id = the first 16 hex digits of sha256 over the canonical JSON of `run_key(spec)`: the
fully resolved scenario, the plant and controller names, the code version, a plug-in's
sources and the aircraft files (a seed that cannot change the flight is left out). A run
is written into a temporary folder and renamed when complete; run.json lists the size and
sha256 of every other file, checked before reuse (`Store.verify`): a damaged run is flown
again. Flight outcomes are finished runs; infrastructure failures (error, timeout,
worker_died) go to failures/ and are flown again by the next campaign. What the key holds
and why: docs/campaigns.md ("How ftcbed/campaign/store.py works").

`fly_one(spec, folder)` is the one place that flies a run and writes its outputs.
"""
from __future__ import annotations

import ast
import fcntl
import functools
import hashlib
import importlib.machinery
import importlib.util
import json
import math
import os
import shutil
import site
import socket
import sys
import sysconfig
import tempfile
import time
import traceback
from pathlib import Path
from typing import cast

import numpy as np

from ftcbed.campaign.sweep import RunSpec, scenario_from_spec
from ftcbed.fdm.plant import PlantError
from ftcbed.flight.guard import PluginFailure, call
from ftcbed.provenance import (  # noqa: F401 (the key; package_roots, sources_sha256 re-exported)
    aircraft_sha256, code_version, git_commit, package_roots, sources_sha256)
from ftcbed.warmup import warm_up

KEY_VERSION = 2                       # bump when the meaning of the key changes
FLIGHT_STATUSES = ("completed", "diverged", "ground_impact", "stall", "overspeed", "overload",
                   "controller_error")
FINISHED_STATUSES = FLIGHT_STATUSES + ("plant_error",)


class RunTimeout(Exception):
    """A run exceeded its wall-clock budget (raised inside the flight loop)."""


class StoreBusy(Exception):
    """Another process holds the store's lock."""


# ------------------------------------------------------------------ the key

def _excluded_roots() -> tuple[str, ...]:
    """Folders whose modules are not the user's: the standard library, site-packages and
    ftcbed's own sources (those are in code_version)."""
    paths = sysconfig.get_paths()
    roots = {paths[k] for k in ("stdlib", "platstdlib", "purelib", "platlib") if k in paths}
    roots.update(getattr(site, "getsitepackages", lambda: [])())
    roots.add(site.getusersitepackages() if hasattr(site, "getusersitepackages") else "")
    roots.update(str(r) for r in package_roots().values())
    return tuple(sorted(os.path.realpath(r) + os.sep for r in roots if r))


def plugin_sources(mod_name: str) -> list[tuple[str, Path]]:
    """The source files of module `mod_name` and of every module it imports, transitively
    (read from the import statements, so the list does not depend on what was imported
    before), that live outside _excluded_roots(): (module name, file), sorted by name; []
    if it cannot be found."""
    excluded = _excluded_roots()
    seen: dict[str, Path | None] = {}
    home: list[str] = []
    todo = [mod_name]
    while todo:
        name = todo.pop()
        if name in seen or not name:
            continue
        try:
            spec = importlib.util.find_spec(name)
            if spec is None and "." not in name and home:   # beside the plug-in itself
                spec = importlib.machinery.PathFinder.find_spec(name, home)
        except (ImportError, ValueError, AttributeError):
            spec = None
        origin = getattr(spec, "origin", None)
        if not origin or not origin.endswith(".py") or \
                (os.path.realpath(origin) + os.sep).startswith(excluded) or \
                any(os.path.realpath(origin).startswith(r) for r in excluded):
            seen[name] = None
            continue
        path = Path(origin)
        seen[name] = path
        home = home or [str(path.parent)]
        try:
            tree = ast.parse(path.read_bytes())
        except (OSError, SyntaxError, ValueError):
            continue
        pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                todo.extend(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    parts = pkg.split(".") if pkg else []
                    parts = parts[:len(parts) - node.level + 1] if node.level > 1 else parts
                    base = ".".join(parts + ([base] if base else []))
                todo.append(base)
                todo.extend(f"{base}.{a.name}" for a in node.names if base)
        if "." in name:
            todo.append(name.rpartition(".")[0])
    return sorted((n, p) for n, p in seen.items() if p is not None)


@functools.lru_cache(maxsize=64)
def plugin_sha256(name: str) -> str | None:
    """sha256 over a 'module:Class' plug-in's sources (plugin_sources: its module and the
    user modules it imports), or over its declared `version` text when the class has one
    (None for a built-in name, or when the module cannot be found: it then fails when the
    run is built)."""
    if ":" not in name:
        return None
    mod_name, _, attr = name.partition(":")
    mod = sys.modules.get(mod_name)
    if mod is None:
        try:
            mod = call("module", mod_name, "import", importlib.import_module, mod_name)
        except PluginFailure:
            mod = None
    version = getattr(getattr(mod, attr, None), "version", None) if mod is not None else None
    if isinstance(version, str) and version:
        return hashlib.sha256(b"version\0" + version.encode()).hexdigest()
    files = plugin_sources(mod_name)
    if not files:
        return None
    h = hashlib.sha256()
    for n, f in files:
        try:
            h.update(n.encode() + b"\0" + f.read_bytes() + b"\0")
        except OSError:
            return None
    return h.hexdigest()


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
    sc = spec.scenario
    seed: int | None = spec.seed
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
    from ftcbed.flight.metrics import flat_metrics as shared  # lazy: metrics imports numpy-heavy code
    out = dict(shared(metrics))
    for k in ("wall_time_s", "realtime_factor",      # timing: the machine's, not the run's
              "exit_status", "exit_time_s"):          # columns of their own in the table
        out.pop(k, None)
    return {k: v for k, v in out.items()
            if not k.endswith(("settling_band_deg", ".t_start_s", ".t_end_s"))}


# ------------------------------------------------------------------ flying one run

PRELOAD_WINDS = 8                     # distinct wind configurations pre-built by preload


def preload(specs=()) -> None:
    """Import what a flight needs (pymavlink's dialect when a run writes a .tlog) and the
    built-in plants the specs fly, with their compiled kernels (both when they fly none;
    not the other one when they fly one only): called once in
    the campaign's process before its workers fork, so that each fresh worker starts warm
    instead of paying it again. For each distinct wind of the specs (at most PRELOAD_WINDS)
    one wind field is built here and dropped: what a build with the same parameters reuses
    whatever the seed (the Dryden filters' exact discretisation, cached by parameter in
    ftcbed.fdm.dryden, which imports scipy.linalg only when its disk cache does not have
    them) is then inherited by every worker; no seed's realisation is shared. With more
    distinct winds than that, scipy.linalg is imported here too (the others may miss the
    disk cache in the workers)."""
    import numpy.fft  # lazy: preloaded (the metrics' np.fft imports it on first use)  # noqa: F401
    import numpy.ma  # lazy: preloaded (np.median and np.unique import it on first use)  # noqa: F401
    import ftcbed.fdm.dryden  # lazy: preloaded before the workers fork  # noqa: F401
    import ftcbed.fdm.wind  # lazy: preloaded before the workers fork  # noqa: F401
    import ftcbed.flight.assemble  # lazy: preloaded before the workers fork  # noqa: F401
    import ftcbed.flight.fly  # lazy: preloaded before the workers fork  # noqa: F401
    import ftcbed.flight.metrics  # lazy: preloaded before the workers fork  # noqa: F401
    import ftcbed.outputs.write  # lazy: preloaded before the workers fork  # noqa: F401
    import ftcbed.testing  # lazy: preloaded before the workers fork (each law's protocol check)  # noqa: F401
    from ftcbed.flight.assemble import scenario_wind_field  # lazy: preloaded before the workers fork
    flown = {s.plant for s in specs}
    plants = tuple(p for p in ("ideal", "jsbsim") if p in flown or not flown & {"ideal", "jsbsim"})
    if "ideal" in plants:            # a built-in plant no run flies is not imported
        import ftcbed.fdm.ideal  # lazy: preloaded before the workers fork  # noqa: F401
    if "jsbsim" in plants:
        import ftcbed.fdm.jsbsim.plant  # lazy: preloaded before the workers fork  # noqa: F401
    warm_up(plants)
    git_commit()
    if any(((s.scenario.get("outputs") or {}).get("telemetry") or {}).get("enabled")
           for s in specs):
        from ftcbed.outputs.telemetry import load_dialect  # lazy: preloaded before the workers fork
        load_dialect()                   # pymavlink: 0.03-0.05 s of CPU per worker otherwise
    seen: set[str] = set()
    for spec in specs:
        sc = spec.scenario
        key = json.dumps([sc.get(k) for k in ("wind", "initial", "duration_s")]
                         + [(sc.get("plant") or {}).get("aircraft")], sort_keys=True, default=str)
        if key in seen:
            continue
        if len(seen) == PRELOAD_WINDS:
            # a wind not built here may miss the disk cache in a worker: scipy.linalg
            # here (0.2-0.3 s of CPU once, not in each worker); a wind built here that
            # misses imports it by computing
            import scipy.linalg  # lazy: preloaded before the workers fork  # noqa: F401
            break
        seen.add(key)
        try:
            scenario_wind_field(scenario_from_spec(spec))
        except ValueError:           # a bad wind: the run itself reports it
            pass


def fly_one(spec: RunSpec, folder: Path, timeout_s: float | None = None) -> dict:
    """Fly one run and write its outputs into `folder` (created); return the outcome
    {status, exit_time_s, error, metrics (flat), wall_time_s}. A plant that cannot be
    built or trimmed is the outcome plant_error; a run past timeout_s raises
    RunTimeout; anything else raises."""
    from ftcbed.flight.fly import fly  # lazy: start-up budget: loads jsbsim only when used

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
    return outcome_of(res, t0)


def outcome_of(res, t0: float) -> dict:
    """The outcome of a run whose Record `res` has been written with its outputs
    (res.outputs) since perf_counter() was t0."""
    m = cast(dict, res.outputs)["metrics"]     # its outputs were written (or it raised)
    return {"status": m["exit_status"], "exit_time_s": m["exit_time_s"], "error": res.meta.error,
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
        self._ok: set[str] = set()          # run ids verified in this process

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
        """The run's folder checks out (verify)."""
        return self.verify(rid) is None

    def verify(self, rid: str) -> str | None:
        """None when runs/<rid>/ is a finished run whose files are those recorded in its
        run.json (size and sha256), else what is wrong (one phrase); 'absent' if there is
        nothing at all."""
        if rid in self._ok:
            return None
        why = self._verify(rid)
        if why is None:
            self._ok.add(rid)
        return why

    def _verify(self, rid: str) -> str | None:
        p = self.runs / rid
        if not (p.exists() or p.is_symlink()):
            return "absent"
        if p.is_symlink() or not p.is_dir():
            return "the run folder is not a folder"
        try:
            doc = json.loads((p / "run.json").read_bytes())
        except FileNotFoundError:
            return "run.json is missing"
        except (OSError, ValueError) as e:
            return f"run.json does not read as JSON ({type(e).__name__})"
        if not isinstance(doc, dict) or doc.get("status") not in FINISHED_STATUSES or \
                doc.get("run_id") != rid or not isinstance(doc.get("files"), dict):
            return "run.json is not a finished run's record of this run"
        listed = doc["files"]
        for name, want in listed.items():
            f = p / name
            if "/" in name or f.is_symlink() or not f.is_file():
                return f"{name} is missing or not a file"
            if not isinstance(want, dict) or f.stat().st_size != want.get("size"):
                return f"{name} has another size than recorded"
            if _sha256_file(f) != want.get("sha256"):
                return f"{name} has other contents than recorded"
        return None

    def damaged(self) -> list[tuple[str, str]]:
        """(run id, what is wrong) of every entry of runs/ that does not check out."""
        out: list[tuple[str, str]] = []
        if not self.runs.is_dir():
            return out
        for p in sorted(self.runs.iterdir()):
            if p.name.startswith("."):
                continue
            why = self.verify(p.name)
            if why is not None:
                out.append((p.name, why))
        return out

    def read(self, rid: str) -> dict | None:
        """The run's document: run.json of a run that checks out, else its failure record
        (None: neither, or one that is not a record)."""
        paths = ((self.runs / rid / "run.json",) if self.verify(rid) is None else ()) + \
            (self.failures / f"{rid}.json",)
        for p in paths:
            try:
                doc = json.loads(p.read_text())
            except (OSError, ValueError):
                continue
            if isinstance(doc, dict) and isinstance(doc.get("status"), str):
                return doc
        return None

    def forget(self, rid: str) -> None:
        """--force: drop a finished run (renamed away first, so a crash leaves no half)."""
        self._ok.discard(rid)
        p = self.runs / rid
        if p.is_symlink() or p.is_file():
            p.unlink()
        elif p.exists():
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

    def commit(self, tmp: Path, rid: str, doc: dict) -> dict:
        """Write run.json (with the size and sha256 of every other file of tmp: `files`)
        into tmp and rename tmp to runs/<rid> (atomic); return the document written."""
        doc = dict(doc, files=manifest(tmp))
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
        return doc

    def commit_files(self, rid: str, files: dict[str, bytes], doc: dict) -> dict:
        """Commit a run whose files came back from a remote worker."""
        tmp = self.temp_folder(rid)
        for name, data in files.items():
            if "/" in name or "\\" in name or name in ("", ".", ".."):
                raise ValueError(f"bad file name from a worker: {name!r}")
            (tmp / name).write_bytes(data)
        return self.commit(tmp, rid, doc)

    def record_failure(self, rid: str, doc: dict) -> None:
        self.failures.mkdir(parents=True, exist_ok=True)
        tmp = self.failures / f".{rid}.json.tmp"
        _write_json(tmp, doc)
        os.replace(tmp, self.failures / f"{rid}.json")


def _sha256_file(path: Path) -> str:
    """The file's sha256 (hex), read through one reused buffer (hashlib.file_digest): a
    fresh 1 MiB block per read cost a worker page faults each run (docs/speed.md: how many)."""
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


def manifest(folder: Path) -> dict:
    """{name: {size, sha256}} of the regular files of a run folder but run.json."""
    out = {}
    for f in sorted(Path(folder).iterdir()):
        if f.name != "run.json" and f.is_file() and not f.is_symlink():
            out[f.name] = {"size": f.stat().st_size, "sha256": _sha256_file(f)}
    return out


def _write_json(path: Path, doc: dict) -> None:
    path.write_text(json.dumps(doc, indent=1, allow_nan=False, default=_json_safe) + "\n")


def _json_safe(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, np.generic):
        return x.item()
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
    return store_outcome(store, spec, tmp, fly_outcome(spec, tmp, timeout_s))


def store_outcome(store: "Store", spec: RunSpec, tmp: Path, out: dict) -> dict:
    """Commit the run flown into `tmp` with its outcome (or record its failure); the run
    document."""
    rid = run_id(spec)
    doc = run_document(spec, out)
    if out["status"] in FINISHED_STATUSES:
        doc = store.commit(tmp, rid, doc)
    else:
        shutil.rmtree(tmp, ignore_errors=True)
        store.record_failure(rid, doc)
    return doc


def remote_task(spec_json: dict, timeout_s: float | None) -> tuple[dict, dict]:
    """A worker anywhere (Dask): fly into a local temporary folder and return the run
    document and the run's files (name -> bytes); the client commits them."""
    spec = RunSpec.from_json(spec_json)
    with tempfile.TemporaryDirectory(prefix="ftcbed-run-") as d:
        out = fly_outcome(spec, Path(d), timeout_s)
        doc = run_document(spec, out)
        files = {p.name: p.read_bytes() for p in sorted(Path(d).iterdir()) if p.is_file()} \
            if out["status"] in FINISHED_STATUSES else {}
    return doc, files
