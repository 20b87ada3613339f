"""What `ftcbed campaign` checks of its store folder: `--verify DIR` (check a store without
flying), the folder a campaign may write its store into, and the line about damaged runs.

    ftcbed campaign --verify out/c      # exit 0: every stored run checks out
                                        # exit 1: one line per damaged run, then a count
                                        # exit 2: DIR is not a campaign store

A store is verified as `ftcbed.campaign.store.Store.verify` does before reusing a run:
run.json reads as this run's finished record and every file it lists has the recorded size
and sha256. Nothing is written, locked or removed.
"""
from __future__ import annotations

import fnmatch
import os
import sys
from pathlib import Path

from ftcbed.campaign.store import Store

#: what a campaign writes into its folder (anything else there is the user's)
CAMPAIGN_FILES = (".lock", "campaign.csv", "campaign.parquet", "campaign_summary.csv",
                  "campaign.json")
CAMPAIGN_FOLDERS = ("runs", "failures", "fault_suite")
CAMPAIGN_PATTERNS = ("campaign_*.png", "campaign_*.pdf", "campaign_*.svg",
                     ".campaign*.tmp", ".*.tmp")


def foreign_entries(out: Path) -> list[str]:
    """Entries of an existing campaign folder that a campaign did not write (sorted)."""
    bad = []
    for p in sorted(Path(out).iterdir()):
        n = p.name
        if p.is_symlink():
            if not os.readlink(p).startswith("runs" + os.sep):
                bad.append(n)
        elif p.is_dir():
            if n not in CAMPAIGN_FOLDERS:
                bad.append(n + "/")
        elif n not in CAMPAIGN_FILES and not any(fnmatch.fnmatch(n, pat)
                                                 for pat in CAMPAIGN_PATTERNS):
            bad.append(n)
    return bad


def check_campaign_out(out: Path) -> str | None:
    """Why `out` cannot hold a campaign's store (None: it can): it must be absent, empty or
    a campaign's folder, and not the current folder or one that holds it."""
    out = Path(out)
    if not out.exists():
        return None
    if not out.is_dir():
        return f"{out}: exists and is not a folder"
    here = Path.cwd().resolve()
    if out.resolve() == here or out.resolve() in here.parents:
        return f"{out}: is the current folder (or holds it); give a sub-folder, e.g. out/c1"
    bad = foreign_entries(out)
    if bad:
        shown = ", ".join(bad[:3]) + (", ..." if len(bad) > 3 else "")
        return (f"{out}: holds files that are not a campaign's ({shown}); give a new or "
                "empty folder")
    return None


def damaged_line(damaged: dict) -> str | None:
    """'N runs re-flown: record damaged (first: <id>: <what>)', None when none were."""
    if not damaged:
        return None
    rid, why = next(iter(damaged.items()))
    n = len(damaged)
    return f"{n} run{'s' if n != 1 else ''} re-flown: record damaged (first: {rid}: {why})"


def verify(folder) -> int:
    """`ftcbed campaign --verify DIR`: exit status (module docstring)."""
    root = Path(folder)
    if not (root / "runs").is_dir():
        print(f"ftcbed: error: --verify {root}: not a campaign store (no runs/ folder)",
              file=sys.stderr)
        return 2
    store = Store(root)
    names = [p.name for p in sorted(store.runs.iterdir()) if not p.name.startswith(".")]
    bad = store.damaged()
    for rid, why in bad:
        print(f"{root}/runs/{rid}: {why}")
    print(f"{len(names) - len(bad)} of {len(names)} stored runs check out"
          + (f", {len(bad)} damaged (the next campaign on this store flies them again)"
             if bad else ""))
    return 1 if bad else 0
