"""The kinds of output folder ftcbed writes, and the one check of an existing `--out`.

Each command writes one kind of folder (KINDS: what it may hold) and writes into, or
replaces, an existing `--out` only when it is empty or a folder of that same kind
(`ensure_output_folder`): a folder holding anything else, be it a user's file or another
ftcbed command's output, is refused before anything flies (docs/cli.md, "Interrupted runs
and output folders"). The refusal names what the folder is: another ftcbed kind ("is a
campaign folder, not a run folder") or the entries that are no ftcbed command's.

    kind              command                    accepts besides an empty folder
    run               run                        a run folder
    comparison        compare                    a comparison folder (run folders, a store)
    campaign          campaign                   a campaign folder or a bare run store
    benchmark run     benchmark run              a benchmark run folder (resumed) or a store
    benchmark report  benchmark report           a benchmark report folder
"""
from __future__ import annotations

import fnmatch
import os
from dataclasses import dataclass
from pathlib import Path

MARKER = ".ftcbed-run"       # what wrote a run folder (ftcbed.outputs.write)
PARTIAL = "PARTIAL"
FIGURE_FORMATS = ("png", "pdf", "svg")


def _figures(stem: str) -> tuple[str, ...]:
    return tuple(f"{stem}*.{f}" for f in FIGURE_FORMATS)


@dataclass(frozen=True)
class Kind:
    """What a folder of one kind may hold: `files` (names) and `patterns` (fnmatch) of its
    files, `folders` its sub-folders (any content), `run_folders` True when sub-folders
    that are run folders may be there too, `links` True when symlinks into runs/ may be;
    `signs`: entries that only this kind writes (a folder holding one, and nothing
    foreign to the kind, is of this kind)."""

    name: str
    files: tuple[str, ...] = ()
    patterns: tuple[str, ...] = ()
    folders: tuple[str, ...] = ()
    run_folders: bool = False
    links: bool = False
    signs: tuple[str, ...] = ()


STORE_FILES = (".lock",)                 # a run store (ftcbed.campaign.store)
STORE_FOLDERS = ("runs", "failures")
TEMP_PATTERNS = (".*.tmp",)              # a table or file being written (renamed when whole)

RUN = Kind("run", (MARKER, PARTIAL, "record.npz", "metrics.json", "scenario.yaml",
                   "telemetry.tlog"), _figures("fig_"), signs=("record.npz", "metrics.json"))
COMPARISON = Kind("comparison", (MARKER, "comparison.json") + STORE_FILES,
                  _figures("compare_"), STORE_FOLDERS, run_folders=True, links=True,
                  signs=("comparison.json",))
CAMPAIGN = Kind("campaign", STORE_FILES + ("campaign.csv", "campaign.parquet",
                                           "campaign_summary.csv", "campaign.json"),
                _figures("campaign_") + (".campaign*.tmp",) + TEMP_PATTERNS,
                STORE_FOLDERS + ("fault_suite",), links=True,
                signs=("campaign.csv", "campaign.json", "campaign_summary.csv",
                       "campaign.parquet", "fault_suite"))
BENCHMARK_RUN = Kind("benchmark run", STORE_FILES + ("benchmark.json",), TEMP_PATTERNS,
                     STORE_FOLDERS + ("cases",), signs=("benchmark.json", "cases"))
BENCHMARK_REPORT = Kind("benchmark report", ("leaderboard.csv", "scorecard.csv",
                                             "leaderboard.md", "scorecard.md",
                                             "benchmark.html"), _figures("benchmark_"),
                        signs=("leaderboard.csv", "scorecard.csv", "benchmark.html"))
STORE = Kind("run store", STORE_FILES, (), STORE_FOLDERS, signs=STORE_FILES + STORE_FOLDERS)
KINDS = {k.name: k for k in (RUN, COMPARISON, CAMPAIGN, BENCHMARK_RUN, BENCHMARK_REPORT)}


def foreign_entries(folder: Path, kind: Kind = RUN) -> list[str]:
    """Entries of `folder` that a command writing `kind` did not write there (names, sorted;
    a folder's with a trailing '/')."""
    out = []
    for p in sorted(Path(folder).iterdir()):
        n = p.name
        if p.is_symlink() and kind.links and os.readlink(p).startswith("runs" + os.sep):
            continue                     # a store's link to its run
        if p.is_dir() and not p.is_symlink():
            if n not in kind.folders and not (kind.run_folders and not foreign_entries(p)):
                out.append(n + "/")
        elif n not in kind.files and not any(fnmatch.fnmatch(n, pat) for pat in kind.patterns):
            out.append(n)
    return out


def kind_of(folder: Path) -> str | None:
    """The name of the ftcbed kind the existing folder `folder` is ('run store' for a bare
    store), or None (empty, or it holds entries no single kind writes)."""
    names = {p.name for p in Path(folder).iterdir()}
    for k in tuple(KINDS.values()) + (STORE,):
        if names & set(k.signs) and not foreign_entries(folder, k):
            return k.name
    return None


def ensure_output_folder(out: Path, kind: str) -> None:
    """ValueError (one line, starting with `out`) unless `out` is absent, an empty folder or
    a folder of `kind` (a name of KINDS): a command never writes into, or replaces, a
    folder holding anything it did not write. The current folder and its parents are
    refused too. A symlink at `out` is accepted when `kind` is 'run' (it is replaced)."""
    out = Path(out)
    k = KINDS[kind]
    if not out.exists():
        return
    if out.is_symlink() and kind == RUN.name:
        return
    if not out.is_dir():
        raise ValueError(f"{out}: exists and is not a folder")
    here = Path.cwd().resolve()
    if out.resolve() == here or out.resolve() in here.parents:
        raise ValueError(f"{out}: is the current folder (or holds it); give a sub-folder, "
                         "e.g. out/run1")
    bad = foreign_entries(out, k)
    if not bad:
        return
    other = kind_of(out)
    if other is not None:
        raise ValueError(f"{out}: is {_a(other)} folder, not {_a(kind)} folder; give a new "
                         "or empty folder")
    ours = set()
    for kk in tuple(KINDS.values()) + (STORE,):
        ours |= set(bad) - set(foreign_entries(out, kk))
    users = [n for n in bad if n not in ours]
    shown = users or bad
    text = ", ".join(shown[:3]) + (", ..." if len(shown) > 3 else "")
    what = "that ftcbed did not write" if users else f"of another ftcbed output, not {_a(kind)} folder's"
    raise ValueError(f"{out}: holds files {what} ({text}); give a new or empty folder")


def _a(name: str) -> str:
    return f"an {name}" if name[0] in "aeiou" else f"a {name}"
