"""Plant one bug in a scratch copy of the working tree and run tests on it (the working tree is
never edited): how a new test is seen failing on the bug it is written for.

    .venv/bin/python tests/mutation/plant.py FILE OLD NEW -- PYTEST_ARGS...

OLD must occur exactly once in FILE. Prints the tests' verdict ("FAILED on the planted bug"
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


def main(argv: list[str]) -> int:
    if "--" not in argv or len(argv[:argv.index("--")]) != 3:
        print(__doc__)
        return 2
    path, old, new = argv[:3]
    tests = argv[argv.index("--") + 1:]
    os.environ["FTCBED_JIT"] = os.environ.get("FTCBED_PLANT_JIT", "0")
    os.environ.setdefault("MPLBACKEND", "Agg")
    sys.dont_write_bytecode = True
    with tempfile.TemporaryDirectory(prefix="ftcbed-plant-") as d:
        work = Path(d)
        rm.scratch_copy(work, None)
        rm.check_resolution(work, path)
        src = (work / path).read_text()
        if src.count(old) != 1:
            print(f"{path}: {old!r} occurs {src.count(old)} times, not once")
            return 2
        (work / path).write_text(src.replace(old, new))
        status, secs = rm.run_tests(work, tests, 1e9)
    verdict = "FAILED on the planted bug" if status == "killed" else "passed: the bug is not caught"
    print(f"{path}: {old!r} -> {new!r}: {verdict} ({secs:.1f} s)")
    return 0 if status == "killed" else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
