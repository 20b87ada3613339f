"""The surviving mutants of the kernel controller/fixed_time_filter.py: implicit_euler_error,
measured against the unmutated solver (docs/testing.md, "Equivalent mutants").

    FTCBED_JIT=0 .venv/bin/python tests/mutation/filter_equivalence.py

Each survivor changes the start or the stopping of the bracketed Newton iteration, not
the equation it solves. For each one: on how many of 12000 (a, dt, gains) cases the
result differs from the unmutated solver's at all, the largest relative difference,
and the largest residual |y + dt h(y) - a| / |a| (the unmutated solver's own is printed
first). a: +-1e-14 .. 30 (log-spaced, 400 each sign); dt: 10, 5, 1 ms; gains: the
paper's (37) and (44) and three stiffer/softer sets.
"""
from __future__ import annotations

import inspect
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import ftcbed.controller.fixed_time_filter as F  # noqa: E402
from ftcbed.controller import fixed_time_filter as K  # noqa: E402  (run with FTCBED_JIT=0 for the Python source)

MUTANTS = {   # as printed by run_mutation.py filter --sample 20 (seed 17)
    "start 1 + dt h'(0) -> 1 - dt h'(0)": ("y = aa / (1.0 + dt_s * filter_slope_at_zero(",
                                           "y = aa / (1.0 - dt_s * filter_slope_at_zero("),
    "start dt * h'(0) -> dt / h'(0)": ("y = aa / (1.0 + dt_s * filter_slope_at_zero(",
                                       "y = aa / (1.0 + dt_s / filter_slope_at_zero("),
    "y_sat aa - dt k1 -> aa + dt k1": ("y_sat = (aa - dt_s * k1)", "y_sat = (aa + dt_s * k1)"),
    "range(100) -> range(101)": ("for _ in range(100):", "for _ in range(101):"),
    "lo < y_new < hi -> <= hi": ("if not (lo < y_new < hi):", "if not (lo < y_new <= hi):"),
    "break -> continue": ("            y = y_new\n            break",
                          "            y = y_new\n            continue"),
    # as printed by run_mutation.py filter --sample 30 (seed 17, the whole file; issue 28; the
    # bracket stop `or hi - lo <= 4.4e-16 * hi` never fired and is deleted since)
    "r == 0: break -> continue": ("if r == 0.0:\n            break",
                                  "if r == 0.0:\n            continue"),
    "|y_new - y| <= 4.4e-16 y -> <": ("abs(y_new - y) <= 4.4e-16 * y", "abs(y_new - y) < 4.4e-16 * y"),
}
GAINS = [F.FilterGains(*k) for k in ((10.0, 1.0, 10.0, 0.1), (1.0, 0.001, 10.0, 1e-4),
                                     (0.1, 10.0, 10.0, 1e-5), (1.0, 10.0, 10.0, 1e-4),
                                     (1.0, 1.0, 1.0, 1e-3))]
DTS = (0.01, 0.005, 0.001)
A = np.concatenate([np.logspace(-14, 1.5, 400), -np.logspace(-14, 1.5, 400)])


def _solver(old: str = "", new: str = ""):
    """The kernel's source, mutated, as a Python function of (a, dt, FilterGains)."""
    src = inspect.getsource(getattr(K.implicit_euler_error, "py_func", K.implicit_euler_error))
    src = src.replace("@kernel\n", "")
    assert old in src, old
    ns = dict(K.__dict__)
    exec(src.replace(old, new) if old else src, ns)
    f = ns["implicit_euler_error"]
    return lambda a, dt, g: f(a, dt, g.k1, g.k2, g.k3, g.eps)


def main() -> None:
    cases = [(a, dt, g) for g in GAINS for dt in DTS for a in A]
    ref = [g.implicit_euler_error(a, dt) for a, dt, g in cases]
    res = max(abs(y + dt * g.h(y) - a) / abs(a) for y, (a, dt, g) in zip(ref, cases))
    print(f"unmutated: max residual {res:.2e} over {len(cases)} cases")
    for name, (old, new) in MUTANTS.items():
        f = _solver(old, new)
        ys = [f(a, dt, g) for a, dt, g in cases]
        diff = [abs(y - y0) / abs(y0) for y, y0 in zip(ys, ref) if y != y0]
        res = max(abs(y + dt * g.h(y) - a) / abs(a) for y, (a, dt, g) in zip(ys, cases))
        print(f"{name}: differs in {len(diff)}/{len(cases)}, max rel diff "
              f"{max(diff, default=0.0):.2e}, max residual {res:.2e}")


if __name__ == "__main__":
    main()
