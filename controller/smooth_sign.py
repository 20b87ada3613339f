"""The smooth sign of the paper's laws, observer and filters (docs/reference/paper-spec.md,
"Fixed-time controller and filters"):

    sat(z; k, eps) = z / sqrt(z^2 + (eps/k)^2)

dimensionless, in (-1, 1): k sat(z; k, eps) -> k sign(z) for |z| >> eps/k, slope k^2/eps
at z = 0. No fractional power anywhere (the paper's point).

Kernels (ftcbed.fdm.jit.kernel), as every equation of the laws: compiled and Python give
the same bits when only +, -, *, /, abs, sqrt, tanh, exp, cos, copysign and float powers
are used, squares written as products and cubes as `z ** 3.0` (docs/controller.md).
"""
from __future__ import annotations

import math

from ftcbed.fdm.jit import kernel


@kernel
def sat(z, k, eps):
    """sat(z; k, eps), dimensionless, in (-1, 1)."""
    w = eps / k
    return z / math.sqrt(z * z + w * w)


@kernel
def dsat_dz(z, k, eps):
    """d sat / dz = w^2 / (z^2 + w^2)^(3/2), w = eps/k (1 / the unit of z)."""
    w = eps / k
    w2 = w * w
    r = z * z + w2
    return w2 / (r * math.sqrt(r))
