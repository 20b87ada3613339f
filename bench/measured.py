"""When, where and at what load a part of a bench script was measured: `start()` before the
part, `stamp(s)` after it, stored inside the part's result (a results file that keeps parts
of earlier runs then says, per part, the machine, load, UTC time and commit it was measured
at; a file's top-level header only describes the run that wrote it)."""
from __future__ import annotations

import datetime
import os
import platform


def _utc() -> str:
    return datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def start() -> dict:
    """The state at the start of a part: UTC time, 1/5/15-min load averages."""
    return {"utc_start": _utc(), "load_average_start": list(os.getloadavg())}


def stamp(begun: dict) -> dict:
    """{machine, load_average_start/end (1/5/15 min), utc_start/end, git_commit} of a part
    that began at `begun` (start()) and ends now; git_commit None outside a checkout (with
    "+dirty" for uncommitted changes, ftcbed.provenance.git_commit)."""
    from ftcbed.provenance import git_commit
    return {"machine": {"python": platform.python_version(),
                        "cpu": platform.processor() or platform.machine(),
                        "cores": os.cpu_count()},
            "load_average_start": begun["load_average_start"],
            "load_average_end": list(os.getloadavg()),
            "utc_start": begun["utc_start"], "utc_end": _utc(),
            "git_commit": git_commit()}


def part(f, *args) -> dict:
    """f(*args) (a dict: one part's result) with its `measured` stamp added."""
    begun = start()
    out = f(*args)
    out["measured"] = stamp(begun)
    return out
