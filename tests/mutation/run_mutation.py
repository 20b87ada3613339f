"""Mutation testing of the physics, wind, observer, filter and metrics modules.

    .venv/bin/python tests/mutation/run_mutation.py MODULE [--rev REV] [--tests SET]
                                                    [--json FILE]

MODULE is a key of MODULES below. The mutants are mutmut's (mutmut 2.5, its operators:
numbers, operators, comparisons, keywords, names, strings, arguments, decorators; pip
install -e '.[mutation]'), one at a time; each is tested with the module's fast tests
(`pytest -x`, the tests that target the module first, so a kill is quick).

Why not `mutmut run`: it starts a new Python per mutant, and on this shared two-core
machine importing numpy/scipy/jsbsim alone takes 5-10 s under load; here one parent
process imports those libraries once and forks a child per mutant, in which the
project's modules (never imported by the parent) are imported fresh from the mutated
file. (mutmut 2's own runner also counts a collection error, pytest exit code 2, as a
surviving mutant; here any non-zero exit is a kill.) Bytecode caching is off, so a
mutant is never hidden by a stale .pyc.

The run happens in a scratch copy of the repository (the working tree, or
`git archive REV` with --rev), never in the working tree itself. Mutated: only the
functions in the module's scope (None: the whole file); lines that only build an
error message (starting with raise or a string) are left out: messages are checked by
the input-error tests, not the physics tests selected here.

--sample N tests a seeded random subset of N mutants (the same subset before and after
when the module's source is the same). Prints killed / survived / timeout, the score (killed + timeout) / tested, and each
survivor as a one-line diff. Results and the equivalent mutants: docs/testing.md.
"""
from __future__ import annotations

import argparse
import ast
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# path, scope (functions/methods mutated; None = the whole file), test sets
MODULES = {
    "ideal": ("fdm/ideal.py", ["air_relative", "dynamics", "trim", "_rk4"], {
        "before": ["tests/test_fly.py::test_advance_equals_step",
                   "tests/test_input_checks.py::test_ideal_throttle_stuck_holds_the_thrust",
                   "tests/test_closed_loop_ideal.py::test_forward_euler_filters_chatter_in_the_loop",
                   "tests/test_closed_loop_ideal.py::test_same_scenario_twice_bit_identical",
                   "tests/test_closed_loop_ideal.py::test_first_order_spike_lasts_about_10ms"],
        "after": ["tests/test_ideal_reference.py", "tests/test_wind_headings.py",
                  "tests/test_fly.py::test_advance_equals_step",
                  "tests/test_input_checks.py::test_ideal_throttle_stuck_holds_the_thrust",
                  "tests/test_closed_loop_ideal.py::test_forward_euler_filters_chatter_in_the_loop",
                  "tests/test_closed_loop_ideal.py::test_same_scenario_twice_bit_identical",
                  "tests/test_closed_loop_ideal.py::test_first_order_spike_lasts_about_10ms"],
    }),
    "wind": ("fdm/wind.py", ["SteadyWind.ned_mps", "paper56_as_physical",
                             "SyntheticWind.sample"], {
        "before": ["tests/test_wind.py", "-m", "not slow"],
        "after": ["tests/test_wind_headings.py", "tests/test_wind_sample.py", "tests/test_wind.py",
                  "-m", "not slow"],
    }),
    # the formulas are kernels (each in its part's module), mutated as Python (FTCBED_JIT=0)
    "observer": ("controller/observer.py", ["observer_output", "bound_rate", "observer_heun",
                                          "observer_correct", "observer_commit"], {
        "before": ["tests/test_observer.py", "-k", "not closed_loop"],
        "after": ["tests/test_observer.py", "-k", "not closed_loop"],
    }),
    "filter": ("controller/fixed_time_filter.py", ["filter_h", "filter_dh", "filter_slope_at_zero",
                                         "implicit_euler_error", "filter_step"], {
        "before": ["tests/test_filters.py"],
        "after": ["tests/test_filters.py"],
    }),
    "metrics": ("ftcbed/flight/metrics.py", None, {
        "before": ["tests/test_campaign.py::test_campaign_rows_and_statistics"],
        "after": ["tests/test_metrics.py"],
    }),
}

# imported once by the parent (the children inherit them); never a project module
PRELOAD = ("numpy", "scipy.integrate", "scipy.signal", "scipy.linalg", "jsbsim", "yaml",
           "matplotlib", "pymavlink.mavutil", "pytest")


def scratch_copy(dest: Path, rev: str | None) -> None:
    if rev:
        arch = subprocess.run(["git", "archive", rev], cwd=ROOT, check=True,
                              capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(dest)], input=arch, check=True)
    else:
        files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT,
                               check=True, capture_output=True, text=True).stdout.split()
        for f in files:
            src = ROOT / f
            if src.is_file():
                (dest / f).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(src, dest / f)


def spans(source: str, names) -> list[tuple[int, int]] | None:
    if not names:
        return None
    out, found = [], set()

    def walk(node, prefix):
        for ch in ast.iter_child_nodes(node):
            if isinstance(ch, (ast.FunctionDef, ast.ClassDef)):
                q = f"{prefix}{ch.name}"
                if q in names:
                    out.append((ch.lineno, ch.end_lineno))
                    found.add(q)
                walk(ch, q + ".")
    walk(ast.parse(source), "")
    if set(names) - found:
        raise SystemExit(f"scope: no function {sorted(set(names) - found)} in the file")
    return out


def list_mutants(path: str, source: str, scope):
    from mutmut import Context, list_mutations
    sp = spans(source, scope)
    keep = []
    for mid in list_mutations(Context(source=source, filename=path)):
        line = mid.line.strip()
        n = mid.line_number + 1
        if line.startswith(("raise ", 'f"', '"', "f'", "'")):
            continue
        if sp is not None and not any(a <= n <= b for a, b in sp):
            continue
        keep.append(mid)
    return keep


def mutated(path: str, source: str, mid) -> str:
    from mutmut import Context, mutate
    return mutate(Context(source=source, mutation_id=mid, filename=path))[0]


def run_tests(work: Path, args: list[str], timeout_s: float) -> tuple[str, float]:
    """Fork; the child runs pytest on `args` in `work`. Returns (status, seconds)."""
    t0 = time.monotonic()
    pid = os.fork()
    if pid == 0:  # child
        try:
            os.chdir(work)
            sys.path.insert(0, str(work))
            fd = os.open(os.devnull, os.O_WRONLY)
            os.dup2(fd, 1)
            os.dup2(fd, 2)
            import pytest
            rc = pytest.main(["-x", "-q", "-p", "no:cacheprovider", *args])
            os._exit(0 if int(rc) == 0 else 1)
        except BaseException:
            os._exit(1)
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            code = os.waitstatus_to_exitcode(status)
            return ("survived" if code == 0 else "killed"), time.monotonic() - t0
        if time.monotonic() - t0 > timeout_s:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            return "timeout", time.monotonic() - t0
        time.sleep(0.02)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("module", choices=sorted(MODULES))
    ap.add_argument("--rev", help="mutate this git revision (e.g. the commit before the tests)")
    ap.add_argument("--tests", default=None, choices=("before", "after"),
                    help="test set (default: before with --rev, after without)")
    ap.add_argument("--json", help="also write the result here")
    ap.add_argument("--sample", type=int, default=0,
                    help="test only N mutants drawn at random (seeded, --sample-seed; the "
                         "same N for the same source, so before and after compare)")
    ap.add_argument("--sample-seed", type=int, default=17)
    a = ap.parse_args(argv)
    path, scope, sets = MODULES[a.module]
    tests = sets[a.tests or ("before" if a.rev else "after")]
    sys.dont_write_bytecode = True
    os.environ["PYTHONDONTWRITEBYTECODE"] = "1"
    os.environ["FTCBED_JIT"] = "0"   # the kernels as Python: a mutant is not recompiled
    os.environ.setdefault("MPLBACKEND", "Agg")
    os.environ.setdefault("JSBSIM_DEBUG", "0")
    for m in PRELOAD:
        __import__(m)
    with tempfile.TemporaryDirectory(prefix=f"ftcbed-mutation-{a.module}-") as d:
        work = Path(d)
        scratch_copy(work, a.rev)
        target = work / path
        source = target.read_text()
        mids = list_mutants(path, source, scope)
        n_all = len(mids)
        if a.sample and a.sample < n_all:
            import random
            pick = sorted(random.Random(a.sample_seed).sample(range(n_all), a.sample))
            mids = [mids[i] for i in pick]
        print(f"{path}: {len(mids)} of {n_all} mutants in scope {scope or 'whole file'}; "
              f"tests: {' '.join(tests)}", flush=True)
        base, t_base = run_tests(work, tests, 1e9)
        if base != "survived":
            print("the tests fail without any mutant: fix them first", file=sys.stderr)
            return 1
        timeout = max(3.0 * t_base, t_base + 15.0)  # a diverging mutant is a kill
        count = {"killed": 0, "survived": 0, "timeout": 0}
        survivors = []
        t_start = time.monotonic()
        for k, mid in enumerate(mids):
            new = mutated(path, source, mid)
            target.write_text(new)
            status, _ = run_tests(work, tests, timeout)
            target.write_text(source)
            count[status] += 1
            if status == "survived":
                new_line = new.split("\n")[mid.line_number]
                survivors.append({"line": mid.line_number + 1, "from": mid.line.strip(),
                                  "to": new_line.strip()})
                print(f"  SURVIVED line {mid.line_number + 1}: {mid.line.strip()}  ->  "
                      f"{new_line.strip()}", flush=True)
            if (k + 1) % 10 == 0:
                print(f"  {k + 1}/{len(mids)} ({time.monotonic() - t_start:.0f} s)", flush=True)
        tested = sum(count.values())
        score = (count["killed"] + count["timeout"]) / tested if tested else float("nan")
        res = {"module": path, "scope": scope, "tests": tests, "rev": a.rev, **count,
               "mutants": tested, "mutants_in_scope": n_all, "sample_seed":
               a.sample_seed if a.sample else None, "score": round(score, 4), "baseline_s": round(t_base, 2),
               "wall_s": round(time.monotonic() - t_start, 1), "survivors": survivors}
        print(json.dumps({k: v for k, v in res.items() if k != "survivors"}), flush=True)
        if a.json:
            Path(a.json).write_text(json.dumps(res, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
