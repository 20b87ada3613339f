"""The controller tick alone, per call, in two source trees in one run (before/after a change).

    .venv/bin/python bench/bench_tick.py [--repeats 3] [--rounds 3] [--set KEY=VALUE ...]
                                         TREE [TREE ...]

For each TREE (a checkout with its own .venv) and each kernel mode (FTCBED_JIT=1 compiled,
0 Python), a fresh child process flies paper-calm on the ideal plant (100 Hz plant, 100 Hz
control), rebuilds the observations the controller saw (bench/run_bench.py:
`_observations`), then times `controller.update` over those 4 001 ticks (best CPU time of
--repeats, after a reset each). The trees' children are interleaved --rounds times, so a
change of the machine's load falls on both; the best per tree and mode is printed, with the
ratio of each tree to the first. CPU time per call, us. --set: scenario overrides (e.g.
controller.name=pid), as `ftcbed run --set`.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

CHILD = r"""
import json, sys, time
tree = sys.argv[1]; repeats = int(sys.argv[2]); overrides = tuple(sys.argv[3:])
sys.path[:0] = [tree, tree + "/bench"]
import run_bench as rb
from ftcbed.flight.assemble import assemble
from ftcbed.scenario.schema import load_scenario
sc = rb.load_scenario_fast(load_scenario(tree + "/scenarios/paper-calm.yaml", overrides))
flight = assemble(sc, "ideal")
rec = flight.fly()
obs = rb._observations(flight, rec)
ctrl, ref = flight.controller, flight.reference
refs = [ref(t) for t in rec["t_s"]]
ts = [float(t) for t in rec["t_s"]]
def run():
    ctrl.reset()
    for t, o, r in zip(ts, obs, refs):
        ctrl.update(t, o, r)
run()
best = min(rb.best_of(1, run)[0] for _ in range(repeats))
print(json.dumps({"us_per_call": best / len(obs) * 1e6, "calls": len(obs)}))
"""


def measure(tree: Path, mode: str, repeats: int, overrides=()) -> float:
    py = tree / ".venv" / "bin" / "python"
    env = {"FTCBED_JIT": mode, "PATH": "/usr/bin:/bin", "HOME": str(Path.home())}
    r = subprocess.run([str(py), "-c", CHILD, str(tree), str(repeats), *overrides], cwd=tree, env=env,
                       capture_output=True, text=True, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])["us_per_call"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("trees", nargs="+", type=Path)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    best: dict = {}
    for _ in range(args.rounds):
        for mode in ("1", "0"):
            for tree in args.trees:
                us = measure(tree.resolve(), mode, args.repeats, args.set)
                key = (str(tree), mode)
                best[key] = min(best.get(key, us), us)
    for mode in ("1", "0"):
        base = best[(str(args.trees[0]), mode)]
        for tree in args.trees:
            us = best[(str(tree), mode)]
            print(f"FTCBED_JIT={mode} {tree}: {us:.2f} us per controller update "
                  f"(ratio to {args.trees[0]}: {us / base:.3f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
