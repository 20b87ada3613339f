"""What `ftcbed campaign` checks of its store folder: `--verify DIR` (check a store without
flying), the folder a campaign may write its store into, and the line about damaged runs.

    ftcbed campaign --verify out/c      # exit 0: every stored run checks out
                                        # exit 1: one line per damaged run, then a count
                                        # (either: a line on temporaries left in runs/)
                                        # exit 2: DIR is not a campaign store

A store is verified as `ftcbed.campaign.store.Store.verify` does before reusing a run:
run.json reads as this run's finished record and every file it lists has the recorded size
and sha256. Nothing is written, locked or removed.
"""
from __future__ import annotations

import sys
from pathlib import Path

from ftcbed.campaign.store import Store, is_temporary

def check_campaign_out(out: Path) -> str | None:
    """Why `out` cannot hold a campaign's store (None: it can): it must be absent, empty or
    a campaign's folder (a bare run store too), and not the current folder or one that
    holds it (ftcbed.outputs.folders: what a campaign folder holds)."""
    from ftcbed.outputs.folders import ensure_output_folder  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    try:
        ensure_output_folder(out, "campaign")
    except ValueError as e:
        return str(e)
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
    names = [p.name for p in sorted(store.runs.iterdir()) if not is_temporary(p.name)]
    bad = store.damaged()
    for rid, why in bad:
        print(f"{root}/runs/{rid}: {why}")
    tmp = store.temporaries()
    print(f"{len(names) - len(bad)} of {len(names)} stored runs check out"
          + (f", {len(bad)} damaged (the next campaign on this store flies them again)"
             if bad else ""))
    if tmp:
        size = sum(f.stat().st_size for p in tmp for f in ([p] if not p.is_dir() else p.rglob("*"))
                   if f.is_file() and not f.is_symlink())
        print(f"{len(tmp)} temporar{'ies' if len(tmp) != 1 else 'y'} of unfinished runs left in "
              f"{root}/runs/ ({_size(size)}; e.g. {tmp[0].name}): the next campaign on this "
              f"store removes {'them' if len(tmp) != 1 else 'it'}")
    return 1 if bad else 0


def _size(n: int) -> str:
    return f"{n / 1e6:.1f} MB" if n >= 1e5 else f"{n} bytes"
