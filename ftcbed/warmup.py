"""Load (and on first use compile) every kernel a standard flight runs, before it matters.

    python -m ftcbed.warmup        # `make install` runs it: fills Numba's cache

A process that compiles its kernels (ftcbed.fdm.jit) pays Numba once: compiling each kernel
the first time after an install or a change (cached afterwards), and loading the cached
code in each process at the first call (docs/speed.md). `warm_up` pays it by
flying one second of paper-calm on the ideal model and on JSBSim with the proposed law,
through the one loop, and computing each record's common reference (the metrics'
prefilter kernel): a campaign calls it before its workers fork (they inherit the loaded
kernels), `make install` calls it so that the first campaign does not compile. Nothing is
done when the kernels run as Python (FTCBED_JIT=0, or a short command under `auto`).
"""
from __future__ import annotations

import sys
import time

from ftcbed.fdm import jit
from ftcbed.resources import scenarios_dir
from ftcbed.scenario.schema import load_scenario

PAPER_CALM = scenarios_dir() / "paper-calm.yaml"


def warm_up(plants: tuple[str, ...] = ("ideal", "jsbsim")) -> float:
    """Fly 1 s of paper-calm on each plant if kernels are compiled; CPU seconds spent."""
    if not jit.enabled():
        return 0.0
    from ftcbed.flight.assemble import assemble  # lazy: start-up budget: loads jsbsim only when used
    from ftcbed.flight.metrics import common_reference  # lazy: start-up budget: the metrics' imports
    c0 = time.process_time()
    sc = load_scenario(PAPER_CALM, ("duration_s=1", "reference.segments=[]", "faults=[]",
                                    "outputs.figures=false", "outputs.telemetry.enabled=false"))
    for plant in plants:
        rec = assemble(sc, plant).fly()
        common_reference(rec, rec.meta)     # what every run's metrics call (prefilter_run)
    return time.process_time() - c0


def main() -> int:
    cold = jit.cache_is_cold()
    s = warm_up()
    print((f"ftcbed: kernels {jit.backend()}: compiled in {s:.1f} s CPU, cached in "
           f"{jit.cache_folder()}" if cold else
           f"ftcbed: kernels {jit.backend()}: loaded from the cache in {s:.1f} s CPU "
           f"({jit.cache_folder()})")
          if s else
          f"ftcbed: kernels run as Python ({jit.backend()}): nothing to warm up")
    return 0


if __name__ == "__main__":
    sys.exit(main())
