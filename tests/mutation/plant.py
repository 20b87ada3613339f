"""Plant one bug in a scratch copy of the working tree and run tests on it (the working tree is
never edited): how a new test is seen failing on the bug it is written for.

    .venv/bin/python tests/mutation/plant.py FILE OLD NEW [--line N] -- PYTEST_ARGS...

OLD must occur exactly once in FILE; with --line, OLD is the text that starts line N (1-based)
and only that one is replaced (summary.py --verify: a statement that occurs more than once). Prints the tests' verdict ("FAILED on the planted bug"
or "passed: the bug is not caught") and exits 0 when the tests fail. FTCBED_JIT=0, or
FTCBED_PLANT_JIT's value (1: the compiled kernels).
"""
from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import run_mutation as rm  # noqa: E402


def planted(src: str, old: str, new: str, line: int | None = None, python: bool = True) -> str:
    """src with OLD replaced by NEW: its only occurrence, or (line) the one starting that line.
    ValueError (why) otherwise, or (python) when the result does not compile: a mutant that
    is not Python would fail any test, and say nothing of it."""
    if line is None:
        if src.count(old) != 1:
            raise ValueError(f"{old!r} occurs {src.count(old)} times, not once")
        out = src.replace(old, new)
    else:
        lines = src.split("\n")
        if not 1 <= line <= len(lines):
            raise ValueError(f"no line {line}")
        start = sum(len(x) + 1 for x in lines[:line - 1])
        if not src.startswith(old, start):
            raise ValueError(f"line {line} does not start {old!r}")
        out = src[:start] + new + src[start + len(old):]
    if python:
        try:
            compile(out, "<planted>", "exec")
        except SyntaxError as e:
            raise ValueError(f"the planted source does not compile: {e}") from None
    return out


def main(argv: list[str]) -> int:
    head = argv[:argv.index("--")] if "--" in argv else []
    line = None
    if "--line" in head:
        i = head.index("--line")
        line = int(head[i + 1])
        del head[i:i + 2]
    if "--" not in argv or len(head) != 3:
        print(__doc__)
        return 2
    path, old, new = head
    tests = argv[argv.index("--") + 1:]
    os.environ["FTCBED_JIT"] = os.environ.get("FTCBED_PLANT_JIT", "0")
    os.environ.setdefault("MPLBACKEND", "Agg")
    sys.dont_write_bytecode = True
    with tempfile.TemporaryDirectory(prefix="ftcbed-plant-") as d:
        work = Path(d)
        rm.scratch_copy(work, None)
        rm.check_resolution(work, path)
        try:
            (work / path).write_text(planted((work / path).read_text(), old, new, line,
                                             python=path.endswith(".py")))
        except ValueError as err:
            print(f"{path}: {err}")
            return 2
        status, secs = rm.run_tests(work, tests, 1e9)
    verdict = "FAILED on the planted bug" if status == "killed" else "passed: the bug is not caught"
    print(f"{path}: {old!r} -> {new!r}: {verdict} ({secs:.1f} s)")
    return 0 if status == "killed" else 1

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
