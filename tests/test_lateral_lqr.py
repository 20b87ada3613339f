"""The example lateral LQR (examples/full_axis.py LqrLateral), designed on the Aerosonde's
linear model at the trim (ControllerSetup.linear_model(full=True), JSBSim's own A and B):
its gain solves the Riccati equation (residual <= 1e-9 of ||Q||), python-control's `lqr` and
scipy's Riccati solver give the same K (1e-8), the closed loop is stable with both surfaces
and, from the same model, with the aileron column removed (the stuck aileron: the rudder
alone holds it), and the full-axis law passes the conformance checker. The flight through
the stuck aileron is tests/test_lateral_scenarios.py (bank error < 10 deg from 10 s after
the fault)."""
from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("JSBSIM_DEBUG", "0")

from ftcbed.controller.lateral import FullAxis  # noqa: E402
from ftcbed.flight.assemble import controller_for, controller_setup  # noqa: E402
from ftcbed.scenario.schema import load_scenario  # noqa: E402
from ftcbed.testing import controller_problems  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "examples" / "aileron-stuck-rudder.yaml"


@pytest.fixture(scope="module")
def example():
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        import full_axis
    finally:
        sys.path.remove(str(ROOT / "examples"))
    return full_axis


@pytest.fixture(scope="module")
def setup():
    return controller_setup(load_scenario(SCENARIO))


def test_gain_is_the_lqr_of_the_linear_model(example, setup, monkeypatch):
    monkeypatch.setitem(sys.modules, "control", None)     # the fallback: scipy's Riccati
    law = example.LqrLateral(setup)
    monkeypatch.undo()
    g = law.params
    a, b = example.lateral_model(setup.linear_model(full=True))
    q = np.diag([g.q_v, g.q_p, g.q_r, g.q_phi, g.q_int])
    r = np.diag([g.r_aileron, g.r_rudder])
    # K = R^-1 B' P with P the stabilising solution of A'P + PA - PBR^-1B'P + Q = 0
    import scipy.linalg
    p = scipy.linalg.solve_continuous_are(a, b, q, r)
    assert np.abs(a.T @ p + p @ a - p @ b @ np.linalg.solve(r, b.T) @ p + q).max() \
        <= 1e-9 * np.abs(q).max()
    np.testing.assert_allclose(law.K, np.linalg.solve(r, b.T @ p), rtol=1e-8, atol=1e-10)
    pytest.importorskip("control")
    import control
    k, _, _ = control.lqr(a, b, q, r)
    np.testing.assert_allclose(law.K, np.asarray(k), rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(example.LqrLateral(setup).K, law.K, rtol=1e-8, atol=1e-10)


def test_closed_loop_stable_with_and_without_the_aileron(example, setup):
    """The model's own B: the rudder's gain on the bank integral rolls the aircraft (the
    design uses the rudder for roll), and A - B K stays stable when B's aileron column is
    zero (the aileron stuck); the model's B agrees in sign with the Aerosonde's surfaces
    (+ aileron rolls right: L_da > 0; + rudder yaws left: N_dr < 0)."""
    law = example.LqrLateral(setup)
    a, b = example.lateral_model(setup.linear_model(full=True))
    assert b[1, 0] > 0 and b[2, 1] < 0
    assert max(np.linalg.eigvals(a - b @ law.K).real) < -0.1
    dead = b.copy()
    dead[:, 0] = 0.0
    assert max(np.linalg.eigvals(a - dead @ law.K).real) < -0.1
    # the steady rudder that holds the wings level against a stuck aileron of 2 deg
    x = np.linalg.solve(a - dead @ law.K, -b[:, 0] * np.radians(2.0))
    assert abs(x[3]) < 1e-12 and 0.05 < -(law.K[1] @ x) < np.radians(25.0)


def test_full_axis_lqr_conforms(setup):
    """The scenario's controller (the paper's law + LqrLateral, built by ftcbed as a run
    builds it) passes ftcbed.testing's controller checks (units, finite, reset determinism,
    lateral commands given)."""
    ctrl = controller_for(load_scenario(SCENARIO))
    assert isinstance(ctrl, FullAxis) and ctrl.lateral.name == "full_axis:LqrLateral"
    assert controller_problems(ctrl, period_s=setup.period_s) == []


def test_without_a_linear_model_it_says_so(example, setup):
    import dataclasses
    with pytest.raises(ValueError, match="linear model"):
        example.LqrLateral(dataclasses.replace(setup, linear_model=None))
