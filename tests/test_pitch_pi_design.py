"""The example PI law's model-based gains (examples/pitch_pi.py, `design: model`): the
closed loop of the short-period model, built here as a state matrix and solved by numpy,
has the poles the design places (the gamma pair at OUTER_DAMPING), for an aircraft like the
Aerosonde and for one whose elevator is 30 times weaker (an airliner's numbers)."""
from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
import pitch_pi  # noqa: E402

from ftcbed.controller.model import ModelParams  # noqa: E402

RHO = 1.112         # kg/m^3 (1000 m)
AEROSONDE = ModelParams(mass_kg=13.5, iyy_kgm2=1.135, wing_area_m2=0.55, chord_m=0.18994,
                        CL0=0.28, CLalpha=3.45, Cm0=-0.02338, Cmalpha=-0.38, Cmq=-3.6,
                        Cmde=-0.5, thrust_max_n=60.0)
AIRLINER = ModelParams(mass_kg=2.0e5, iyy_kgm2=3.0e7, wing_area_m2=339.0, chord_m=8.0,
                       CL0=0.2, CLalpha=5.0, Cm0=0.0, Cmalpha=-0.5, Cmq=-15.0, Cmde=-1.2,
                       thrust_max_n=6.0e5)


def closed_loop(m: ModelParams, V: float, kp: float, ki: float, kq: float) -> np.ndarray:
    """States (gamma, alpha, q, integral of e), e = -gamma, u = kp gamma - ki I + kq q."""
    qbar = 0.5 * RHO * V * V
    k = qbar * m.wing_area_m2 * m.chord_m / m.iyy_kgm2
    mde, ma = k * m.Cmde, k * m.Cmalpha
    mq = k * m.chord_m / (2 * V) * m.Cmq
    za = qbar * m.wing_area_m2 * m.CLalpha / (m.mass_kg * V)
    return np.array([[0.0, za, 0.0, 0.0],
                     [0.0, -za, 1.0, 0.0],
                     [mde * kp, ma, mq + mde * kq, -mde * ki],
                     [-1.0, 0.0, 0.0, 0.0]])


@pytest.mark.parametrize("m, V", [(AEROSONDE, 25.0), (AIRLINER, 140.0)])
def test_model_gains_place_the_poles(m, V):
    kp, ki, kq = pitch_pi.model_gains(m, V, RHO)
    assert kp > 0 and ki > 0 and kq >= 0
    poles = np.linalg.eigvals(closed_loop(m, V, kp, ki, kq))
    assert np.all(poles.real < 0)
    # the slowest pair is the gamma pair, damping OUTER_DAMPING (to 1e-6)
    slow = sorted(poles, key=abs)[:2]
    wn = math.sqrt(abs(slow[0] * slow[1]))
    zeta = -(slow[0] + slow[1]).real / (2 * wn)
    assert zeta == pytest.approx(pitch_pi.OUTER_DAMPING, abs=1e-6)


def test_weak_elevator_gets_larger_gains():
    """The same law, 30 times less pitch control power: the gains are not the Aerosonde's."""
    weak = dataclasses.replace(AEROSONDE, Cmde=AEROSONDE.Cmde / 30.0)
    kp, ki, kq = pitch_pi.model_gains(AEROSONDE, 25.0, RHO)
    kpw, kiw, kqw = pitch_pi.model_gains(weak, 25.0, RHO)
    # the loop polynomial holds b kp, b ki and b kq + M_q: the products stay, the gains scale
    assert kpw == pytest.approx(30.0 * kp, rel=1e-9)
    assert kiw == pytest.approx(30.0 * ki, rel=1e-9)
    assert kqw == pytest.approx(30.0 * kq, rel=1e-9)
