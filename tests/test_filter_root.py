"""The implicit Euler step of the fixed-time filters (37)/(44) solves y + dt h(y) = a to
round-off for every size of a: from 1e-12 (a settled filter) to 10 (a reference step),
both signs, both filters with the paper's gains, dt = 10 ms and 1 ms.

Residual |y + dt h(y) - a| / |a| measured <= 2.1e-16 (one ulp); asserted <= 1e-15 (a
Newton iteration stopped a step early, or a wrong derivative, leaves far more). The root
also keeps the sign of a and |y| <= |a|.
"""
from __future__ import annotations

import pytest

from ftcbed.controller.fixed_time_filter import FilterGains

PAPER_37 = FilterGains(10.0, 1.0, 10.0, 0.1)      # kf21, kf22, kf23, eps_y2 of (54)
PAPER_44 = FilterGains(1.0, 0.001, 10.0, 0.0001)  # kf31, kf32, kf33, eps_y3
A_VALUES = (1e-12, 1e-9, 1e-6, 1e-3, 0.1, 10.0, -1e-12, -1e-7, -3.0)


@pytest.mark.parametrize("dt", [0.01, 0.001])
@pytest.mark.parametrize("g", [PAPER_37, PAPER_44], ids=["f37", "f44"])
def test_implicit_step_solved_to_round_off(g, dt):
    for a in A_VALUES:
        y = g.implicit_euler_error(a, dt)
        assert abs(y + dt * g.h(y) - a) <= 1e-15 * abs(a), (a, y)
        assert (y > 0) == (a > 0) and abs(y) <= abs(a)
    assert g.implicit_euler_error(0.0, dt) == 0.0
