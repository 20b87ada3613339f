"""The surviving `trim` mutant of solve_trim's start (docs/testing.md, "Scores per module"):
the elevator start at mid-travel when the travel excludes 0, `0.5 * (lo + hi)`, mutated to
`0.5 / (lo + hi)` (outside the travel, so clipped to a limit), measured against the
unmutated start: the trims it finds.

    FTCBED_JIT=0 .venv/bin/python tests/mutation/trim_start_equivalence.py

For the pa28 (45 m/s) and the c172x (50 m/s), level at 1000 m: the unrestricted trim, then
a travel that excludes 0 and holds that trim (0.2 rad on one side, 0.06 on the other),
solved from each start; prints each trim's difference from the unrestricted one.
"""
from __future__ import annotations

import math
import os

os.environ.setdefault("JSBSIM_DEBUG", "0")

from ftcbed.fdm.jsbsim.aircraft import resolve_aircraft  # noqa: E402
from ftcbed.fdm.jsbsim.trim import solve_trim  # noqa: E402


def main() -> None:
    for name, v in (("pa28", 45.0), ("c172x", 50.0)):
        ac = resolve_aircraft(name)
        fdm = ac.new_fdm(1 / 120)
        ref = solve_trim(fdm, v, 1000.0, 0.0, (ac.elevator.min_rad, ac.elevator.max_rad),
                         ac.alpha_max_rad)
        e = ref.elevator_rad
        lims = (e - 0.2, e + 0.06) if e < 0 else (e - 0.06, e + 0.2)
        assert not lims[0] <= 0.0 <= lims[1]
        for what, start in (("unmutated", 0.5 * (lims[0] + lims[1])),
                            ("mutant", 0.5 / (lims[0] + lims[1]))):
            tp = solve_trim(fdm, v, 1000.0, 0.0, lims, ac.alpha_max_rad,
                            x0=(math.radians(3.0), start, 0.6))
            print(f"{name} {what} start {start:+.3f} rad: alpha {tp.alpha_rad - ref.alpha_rad:+.1e}, "
                  f"elevator {tp.elevator_rad - ref.elevator_rad:+.1e} rad, throttle "
                  f"{tp.throttle - ref.throttle:+.1e}")


if __name__ == "__main__":
    main()
