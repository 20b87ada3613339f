"""The paper's model (6) in ftcbed.fdm.paper_model against the equation written out here from
the paper's definitions, at states away from trim (every term matters), and the lumped
disturbances d_i = x_i' - f_i - g_i x_{i+1} (f2 = -gamma', g2 = 1, x4 = u0):

    f1 = qbar S CL0 / (m V) - g cos(gamma) / V        g1 = (qbar S CLa + T) / (m V)
    f3 = qbar S c (Cma alpha + Cm0 + Cmq c q / (2 V)) / Iyy      g3 = qbar S c Cmde / Iyy

qbar = rho V^2 / 2. Tolerance 1e-13 relative (round-off of a few operations)."""
from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from ftcbed.fdm import paper_model as pm
from ftcbed.fdm.jsbsim.airframe import load_airframe

AF = load_airframe()
STATES = [  # gamma, alpha (rad), q (rad/s), V (m/s), rho (kg/m^3), thrust (N)
    (0.05, 0.12, 0.3, 25.0, 1.112, 12.0),
    (-0.3, -0.05, -0.8, 18.0, 1.225, 0.0),
    (1.0, 0.2, 1.5, 40.0, 0.9, 30.0),
]


def _by_hand(gamma, alpha, q, v, rho, thrust, p, g):
    qbar_s = rho * v ** 2 / 2.0 * p.wing_area_m2
    f1 = qbar_s * p.CL0 / (p.mass_kg * v) - g * math.cos(gamma) / v
    g1 = (qbar_s * p.CLalpha + thrust) / (p.mass_kg * v)
    f3 = qbar_s * p.chord_m * (p.Cmalpha * alpha + p.Cm0
                               + p.Cmq * p.chord_m * q / (2.0 * v)) / p.iyy_kgm2
    g3 = qbar_s * p.chord_m * p.Cmde / p.iyy_kgm2
    return f1, g1, f3, g3


@pytest.mark.parametrize("state", STATES)
def test_terms_are_equation_6(state):
    want = _by_hand(*state, AF, pm.G0_MPS2)
    got = pm.model_terms(*state, AF)
    assert (got.f1, got.g1, got.f3, got.g3) == pytest.approx(want, rel=1e-13, abs=0.0)
    assert pm.G0_MPS2 == 9.80665     # standard gravity: the default when p has none


def test_gravity_comes_from_the_airframe_or_the_argument():
    """p.g_mps2 is used when p has one; an explicit g_mps2 wins over both."""
    s = STATES[0]
    p = SimpleNamespace(**{k: getattr(AF, k) for k in ("wing_area_m2", "mass_kg", "CL0",
                                                       "CLalpha", "chord_m", "Cmalpha", "Cm0",
                                                       "Cmq", "Cmde", "iyy_kgm2")}, g_mps2=3.7)
    assert pm.model_terms(*s, p).f1 == pytest.approx(_by_hand(*s, p, 3.7)[0], rel=1e-13)
    assert pm.model_terms(*s, p, g_mps2=1.6).f1 == pytest.approx(_by_hand(*s, p, 1.6)[0],
                                                                 rel=1e-13)


@pytest.mark.parametrize("state", STATES)
def test_lumped_disturbances_are_the_residuals_of_6(state):
    gamma, alpha, q, v, rho, thrust = state
    mt = pm.model_terms(*state, AF)
    gdot, adot, qdot, u0 = 0.07, -0.4, 2.5, -0.06
    d = pm.lumped_disturbances(gdot, adot, qdot, alpha, q, u0, mt)
    assert d == pytest.approx((gdot - mt.f1 - mt.g1 * alpha,
                               adot - (-gdot) - 1.0 * q,
                               qdot - mt.f3 - mt.g3 * u0), rel=1e-14, abs=1e-15)
    # the residual vanishes on a trajectory that follows (6) with d = 0
    x1d = mt.f1 + mt.g1 * alpha
    x2d = -x1d + q
    x3d = mt.f3 + mt.g3 * u0
    assert pm.lumped_disturbances(x1d, x2d, x3d, alpha, q, u0, mt) == pytest.approx(
        (0.0, 0.0, 0.0), abs=1e-14)


def test_model_terms_is_frozen():
    mt = pm.model_terms(*STATES[0], AF)
    with pytest.raises(AttributeError):
        mt.f1 = 0.0
