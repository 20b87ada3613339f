"""Smooth sign functions used by the paper's laws (no fractional powers).

sat(z; k, eps) = z / sqrt(z^2 + (eps/k)^2): a smooth sign of width eps/k, so that
k * sat(z; k, eps) -> k sign(z) for |z| >> eps/k and has slope k^2/eps at z = 0.
"""
from __future__ import annotations

# The formulas are kernels (controller/kernels.py, which imports Numba): `sat` and `dsat_dz`
# are looked up there on first use, so importing this module stays light.
_KERNELS = ("sat", "dsat_dz")


def __getattr__(name):
    if name in _KERNELS:
        from ftcbed.controller import kernels
        return getattr(kernels, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
