"""Time the suite: `make test-fast`'s and `make test`'s pytest runs, with the load average
before and after each (uptime) and the 20 slowest tests, as markdown for docs/testing.md.

    .venv/bin/python tests/timings.py [--fast-only] [--jobs N]     (make test-timings)

The commands are the Makefile's own (FAST, FULL below, same markers and kernel pass); the
wall times are of each pytest process. The load matters: on the shared 2-core machine a
load of 8 doubles the wall time, so a time without its load is not a measurement.
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable
KERNEL_TESTS = re.search(r"KERNEL_TESTS := (.*?)\n\n", (ROOT / "Makefile").read_text(),
                         re.S).group(1).replace("\\\n", " ").split()
# the Makefile's PYENV (bytecode written also where PYTHONDONTWRITEBYTECODE is set), as its
# test targets set it
PYENV = dict(kv.split("=", 1) for kv in re.search(
    r"^PYENV := (.*)$", (ROOT / "Makefile").read_text(), re.M).group(1).split())


def load() -> str:
    """The 1/5/15-minute load averages, as uptime prints them."""
    return " / ".join(f"{x:.2f}" for x in os.getloadavg())


def run(label: str, args: list[str], env: dict) -> dict:
    """Run one pytest command; its wall time, loads, summary line and slowest tests."""
    before = load()
    t0 = time.monotonic()
    p = subprocess.run([PY, "-m", "pytest", "-q", "-p", "no:cacheprovider", *args], cwd=ROOT,
                       env={**os.environ, **PYENV, "MPLBACKEND": "Agg", **env}, capture_output=True,
                       text=True)
    wall = time.monotonic() - t0
    lines = p.stdout.splitlines()
    summary = next((ln for ln in reversed(lines) if re.search(r"\d+ (passed|failed)", ln)), "?")
    slow = [m.groups() for ln in lines
            if (m := re.match(r"^\s*([\d.]+)s (call|setup|teardown)\s+(\S+)", ln))]
    return {"label": label, "wall_s": wall, "load_before": before, "load_after": load(),
            "summary": summary.strip("= "), "slowest": slow, "rc": p.returncode}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fast-only", action="store_true", help="time make test-fast only")
    ap.add_argument("--jobs", default="2", help="pytest-xdist workers (the Makefile's JOBS)")
    ap.add_argument("--slowest", type=int, default=20, help="how many slowest tests to list")
    a = ap.parse_args(argv)
    n = ["-n", a.jobs]
    dur = f"--durations={a.slowest}"
    runs = [("make test-fast", [*n, "-m", "not slow", dur], {})]
    if not a.fast_only:
        runs += [("make test (1/2: all tests, compiled)", [*n, dur], {}),
                 ("make test (2/2: kernel tests as Python)",
                  [*n, "-m", "not slow", *KERNEL_TESTS], {"FTCBED_JIT": "0"})]
    print(f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {os.cpu_count()} CPUs, "
          f"load before: {load()}", flush=True)
    results = []
    for label, args, env in runs:
        r = run(label, args, env)
        results.append(r)
        print(f"- {label}: {r['wall_s']:.0f} s wall, {r['summary']}; load "
              f"{r['load_before']} before, {r['load_after']} after", flush=True)
    if not a.fast_only:
        total = results[1]["wall_s"] + results[2]["wall_s"]
        print(f"- make test, both passes: {total:.0f} s wall")
    for r in results:
        if not r["slowest"]:
            continue
        print(f"\n{len(r['slowest'])} slowest of `{r['label']}` (pytest --durations; load "
              f"{r['load_before']} -> {r['load_after']}):\n")
        print("| # | s | phase | test |\n|---|---|---|---|")
        for k, (s, phase, test) in enumerate(r["slowest"], 1):
            print(f"| {k} | {float(s):.1f} | {phase} | `{test}` |")
    return max(r["rc"] for r in results)


if __name__ == "__main__":
    sys.exit(main())
