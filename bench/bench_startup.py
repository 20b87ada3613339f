"""Start-up cost of the CLI: wall time of whole commands and the heavy modules they import.

    .venv/bin/python bench/bench_startup.py [--repeats N] [--from-source] [--json FILE]

For `ftcbed --help`, `ftcbed validate scenarios/*.yaml` and `ftcbed list`: the best of N
wall times of a fresh process (python -m ftcbed.cli ...), and which of scipy, matplotlib,
pymavlink and jsbsim the command imported (run in-process with sys.modules inspected).
A command should import a heavy module only when it needs it.

Bytecode: by default the checkout's packages are compiled first (compileall), as an
installed ftcbed is (pip writes the .pyc at install) and as a checkout is after its first
command. With PYTHONDONTWRITEBYTECODE set (as in this machine's sessions) no .pyc is ever
written and every command compiles its ~80 ftcbed modules again (0.2-0.3 s of CPU);
`--from-source` measures that case (the packages' __pycache__ removed, none written).
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HEAVY = ("scipy", "matplotlib", "pymavlink", "jsbsim", "numba")
COMMANDS = {
    "--help": ["--help"],
    "validate scenarios/*.yaml": ["validate"] + sorted(str(p.relative_to(ROOT))
                                                       for p in (ROOT / "scenarios").glob("*.yaml")),
    "list": ["list"],
}

_PROBE = """
import sys, io, contextlib
from ftcbed.cli.main import main
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    code = main({args!r})
print(code, ",".join(m for m in {heavy!r} if m in sys.modules))
"""


PACKAGES = ("ftcbed", "fdm", "controller")


def prepare_bytecode(from_source: bool) -> dict | None:
    """Compile the checkout's packages (the default), or remove their __pycache__ folders
    (from_source); the environment for the measured commands."""
    if not from_source:
        subprocess.run([sys.executable, "-m", "compileall", "-q", *PACKAGES], cwd=ROOT,
                       check=True, capture_output=True)
        return None
    import os
    import shutil
    for pkg in PACKAGES:
        for cache in (ROOT / pkg).rglob("__pycache__"):
            shutil.rmtree(cache, ignore_errors=True)
    return dict(os.environ, PYTHONDONTWRITEBYTECODE="1")


def wall(args, repeats: int, env: dict | None = None) -> tuple[float, float]:
    """Best wall time and best CPU time (user + sys of the child) over `repeats` runs: on a
    loaded machine the CPU time is the cost, the wall time includes waiting for a core."""
    import resource
    best, best_cpu = float("inf"), float("inf")
    for _ in range(repeats):
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "ftcbed.cli", *args], cwd=ROOT, env=env,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - t0)
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        best_cpu = min(best_cpu, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime))
    return best, best_cpu


def imports(args, env: dict | None = None) -> tuple[int, list[str]]:
    r = subprocess.run([sys.executable, "-c", _PROBE.format(args=args, heavy=HEAVY)], cwd=ROOT,
                       env=env, capture_output=True, text=True)
    code, _, mods = r.stdout.strip().rpartition("\n")[2].partition(" ")
    return int(code), [m for m in mods.split(",") if m]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--from-source", action="store_true",
                    help="no .pyc of the checkout's packages (see the module docstring)")
    ap.add_argument("--json", default=str(ROOT / "bench" / "results" / "startup.json"))
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    env = prepare_bytecode(a.from_source)
    base = float("inf")
    for _ in range(a.repeats):          # a bare interpreter, for scale
        s = time.perf_counter()
        subprocess.run([sys.executable, "-c", "pass"], cwd=ROOT)
        base = min(base, time.perf_counter() - s)
    import os
    load = os.getloadavg()[0]
    bytecode = "from source" if a.from_source else "compiled"
    res = {"python_startup_s": base, "load_average_1min": load, "cpus": os.cpu_count(),
           "repeats": a.repeats,
           "bytecode": bytecode, "commands": {}}
    print(f"bare python start-up: {base * 1e3:.0f} ms (load average {load:.1f} on "
          f"{os.cpu_count()} cores; ftcbed's bytecode {bytecode})")
    for label, args in COMMANDS.items():
        w, cpu = wall(args, a.repeats, env)
        code, mods = imports(args, env)
        res["commands"][label] = {"wall_s": w, "cpu_s": cpu, "exit": code, "heavy_imports": mods}
        print(f"ftcbed {label:28s} wall {w * 1e3:6.0f} ms  cpu {cpu * 1e3:6.0f} ms  exit {code}  "
              f"heavy imports: {', '.join(mods) or 'none'}")
    res["load_average_1min_end"] = os.getloadavg()[0]
    res["bench_s"] = time.perf_counter() - t0
    Path(a.json).parent.mkdir(parents=True, exist_ok=True)
    Path(a.json).write_text(json.dumps(res, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
