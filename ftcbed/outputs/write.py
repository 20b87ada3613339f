"""Writing one run's output folder, as a unit.

    OUT/record.npz      the run record (docs/record.md)
    OUT/metrics.json    the metrics (ftcbed/flight/metrics.py)
    OUT/scenario.yaml   the fully resolved scenario that was flown
    OUT/telemetry.tlog  MAVLink 2 log (outputs.telemetry.enabled)
    OUT/fig_*.png       figures (outputs.figures; .pdf/.svg with --format)
    OUT/.ftcbed-run     marker: what wrote the folder (an ftcbed output folder may be replaced)
    OUT/PARTIAL         only when the flight was interrupted (Ctrl-C, SIGTERM): what flew

Everything is written into a fresh temporary sibling folder (`.OUT.*.tmp`), then swapped in
for OUT with two renames (signals held off in between): a run never mixes with an older
run's files, an interrupted or failed write leaves the old folder as it was (and no
temporary folder), symlinks in or at OUT are never followed (a symlink at OUT is replaced,
not written through), and files are mode 0644. An existing OUT is replaced only when it is
empty or a run folder (`ensure_replaceable`, ftcbed.outputs.folders); anything else, and
the current folder, is refused before flying.
"""
from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import tempfile
from pathlib import Path

import yaml

from ftcbed.flight.metrics import compute_metrics
from ftcbed.flight.record import save_record
# what a run folder may hold and the check of an existing OUT (MARKER, foreign_entries re-exported)
from ftcbed.outputs.folders import MARKER, PARTIAL, ensure_output_folder, foreign_entries  # noqa: F401
from ftcbed.outputs.telemetry import write_tlog


class OutputError(OSError):
    """The outputs could not be written (disk full, permissions, ...): exit code 3."""


def ensure_replaceable(out: Path) -> None:
    """ValueError unless `out` is absent, an empty folder, or a run folder (so replacing it
    can never delete a user's file or another command's output); the current folder and
    its parents are never replaced (ftcbed.outputs.folders)."""
    ensure_output_folder(out, "run")


def ensure_compare_folder(out: Path) -> None:
    """ValueError unless `out` is absent, empty, or a comparison folder (comparison.json,
    compare_* figures, run folders, a compare --jobs run store): compare writes into it
    and must never mix with, or touch, a user's files or another command's output."""
    ensure_output_folder(out, "comparison")


@contextlib.contextmanager
def output_folder(out: Path, *, partial_note: str | None = None):
    """Yield a fresh temporary folder beside `out`; on success swap it in as `out`
    (module docstring). partial_note: the text of OUT/PARTIAL (None: a complete run)."""
    out = Path(os.path.abspath(out))
    parent = out.parent if str(out.parent) else Path(".")
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=parent))
    try:
        yield tmp
        (tmp / MARKER).write_text(json.dumps({"written_by": "ftcbed",
                                              "partial": partial_note is not None}) + "\n")
        if partial_note is not None:
            (tmp / PARTIAL).write_text(partial_note.rstrip() + "\n")
        for f in tmp.rglob("*"):
            if f.is_file() and not f.is_symlink():
                os.chmod(f, 0o644)
            elif f.is_dir():
                os.chmod(f, 0o755)
        os.chmod(tmp, 0o755)
        _swap(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


@contextlib.contextmanager
def files_into(out: Path, what: str = "the figures"):
    """Yield a fresh temporary folder inside the folder `out` (made when absent, and
    removed again if nothing could be written; `ftcbed plot` redrawing a run's figures); on success move each file written there
    into `out` (os.replace: a symlink or file of the same name is replaced, never written
    through), on failure remove it: no partial file is left. A name in `out` that is not
    a regular file (a folder, a device, a FIFO) is refused before anything moves.
    OutputError (exit 3, one line) when the disk refuses."""
    out = Path(out)
    made = not out.exists() and not out.is_symlink()     # a new folder: removed on failure
    try:
        if made:
            out.mkdir(parents=True)
        tmp = Path(tempfile.mkdtemp(prefix=".ftcbed-", suffix=".tmp", dir=out))
    except OSError as e:
        raise OutputError(f"could not write {what} to {out}/: {e.strerror or e}") from None
    ok = False
    try:
        yield tmp
        names = sorted(p.name for p in tmp.iterdir())
        for n in names:
            dst = out / n
            if (dst.exists() or dst.is_symlink()) and not dst.is_symlink() and not dst.is_file():
                raise OutputError(f"could not write {what} to {out}/: {n} there is not a "
                                  "regular file (left as it is; nothing was written)")
        for n in names:
            os.chmod(tmp / n, 0o644)
            os.replace(tmp / n, out / n)
        ok = True
    except OutputError:
        raise
    except (OSError, MemoryError) as e:
        why = e.strerror if isinstance(e, OSError) and e.strerror else type(e).__name__
        raise OutputError(f"could not write {what} to {out}/: {why} (nothing was "
                          "written)") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        if made and not ok:
            shutil.rmtree(out, ignore_errors=True)


def _swap(tmp: Path, out: Path) -> None:
    held = {signal.SIGINT, signal.SIGTERM}
    old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        old = None
        if out.is_symlink() or out.exists():
            old = out.with_name(f".{out.name}.old-{os.getpid()}")
            os.rename(out, old)
        os.rename(tmp, out)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)
    if old is not None:
        if old.is_symlink() or old.is_file():
            old.unlink()
        else:
            shutil.rmtree(old, ignore_errors=True)


def write_run_outputs(out: Path, scenario, result, figures: bool = True,
                      figure_options: dict | None = None) -> dict:
    """Write everything for one Record into `out` as a unit (module docstring); return
    {'metrics', 'files'} (paths inside `out`). OutputError if it cannot be written.
    figure_options: formats/dpi/style of ftcbed.outputs.figures.plot_run (default: screen PNG)."""
    out = Path(out)
    meta = result.meta
    note = None
    if meta.partial:
        note = (f"This run was interrupted by {meta.interrupted_by or 'a signal'} at t = "
                f"{meta.exit_time_s:g} s of {meta.duration_s:g} s: the files hold what flew "
                "until then (record.npz meta.partial = true).")
    try:
        with output_folder(out, partial_note=note) as tmp:
            written = _write_files(tmp, scenario, result, figures, figure_options)
    except (OSError, MemoryError) as e:
        why = e.strerror if isinstance(e, OSError) and e.strerror else type(e).__name__
        raise OutputError(f"could not write the outputs to {out}/: {why}") from None
    written["files"] = [out / p.relative_to(tmp) for p in written["files"]]
    return written


def _write_files(out: Path, scenario, result, figures: bool = True,
                 figure_options: dict | None = None) -> dict:
    """Write everything for one Record into the (fresh) folder `out`."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = [save_record(out / "record.npz", result.arrays, result.meta)]
    metrics = compute_metrics(result.arrays, result.meta, result.wall_time_s,
                              result.meta.fixed_time_bound_s)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    files.append(out / "metrics.json")
    (out / "scenario.yaml").write_text(
        yaml.safe_dump(json.loads(json.dumps(scenario.to_dict(), default=str)), sort_keys=False))
    files.append(out / "scenario.yaml")
    tel = scenario.outputs.telemetry
    if tel.enabled:
        write_tlog(result.arrays, result.meta, out / "telemetry.tlog", tel)
        files.append(out / "telemetry.tlog")
    if figures:
        from ftcbed.outputs.figures import plot_run  # lazy: matplotlib, only when figures are drawn
        files.extend(plot_run(result.arrays, result.meta, out, **(figure_options or {})))
    return {"metrics": metrics, "files": files}
