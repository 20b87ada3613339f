"""`python -m ftcbed.cli ARGS` with each flight's CPU logged (bench instrumentation only).

    python bench/timed_cli.py LOG ARGS...

Flies as the command would, with bench/flight_cpu.py's wrappers installed (one JSON line
per flight in LOG, from whichever process flies it) and, after the command, one JSON
object in LOG.cpu: {"pid": this process, "self_cpu_s": its own CPU, "children_cpu_s": its
reaped children's (the campaign's workers)}. FTCBED_BENCH_DASK_BEFORE=1 runs a Dask
LocalCluster as before issue 26 (spawned workers, every file sent back through the
scheduler).
"""
from __future__ import annotations

import json
import os
import resource
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import flight_cpu  # noqa: E402


def main() -> int:
    log, args = sys.argv[1], sys.argv[2:]
    flight_cpu.install(log)
    if os.environ.get("FTCBED_BENCH_DASK_BEFORE") == "1":
        from ftcbed.campaign import executor as ex_mod
        ex_mod.DaskExecutor.forks_local_workers = property(lambda self: False)
        ex_mod.DaskExecutor.shares_store = property(lambda self: False)
    from ftcbed.cli.main import main as ftcbed
    code = ftcbed(args)
    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    Path(log + ".cpu").write_text(json.dumps({"pid": os.getpid(),
                                              "self_cpu_s": s.ru_utime + s.ru_stime,
                                              "children_cpu_s": c.ru_utime + c.ru_stime}))
    return code


if __name__ == "__main__":
    sys.exit(main())
