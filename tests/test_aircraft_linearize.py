"""The linear model at the trim (issue 24, item 8): ftcbed.fdm.jsbsim.linearize's central
differences of JSBSim held against three independent references on JSBSim's pa28 at
47.4 m/s, 1000 m (its survey condition):
- JSBSim's own FGLinearization (the bindings expose it): short period, Dutch roll and roll
  mode within 1 % (its state vector carries the engine's rpm; the quasi-steady engine here
  moves only the phugoid, which is therefore held against Lanchester instead);
- the identified ideal model (the paper's gamma, theta, q model with the identified
  coefficients) linearised at the same trim: the short period within 2 % in frequency and
  0.02 in damping (the pa28 has no alpha-dot term; the c172p's Cm_alphadot makes its
  damping differ by 0.13, which the ideal model cannot have);
- Lanchester's phugoid sqrt(2) g / V: within 10 %.
"""
from __future__ import annotations

import math
import os
import tempfile

import numpy as np
import pytest

os.environ.setdefault("FTCBED_CACHE_DIR", tempfile.mkdtemp(prefix="ftcbed-test-cache-"))

from ftcbed.fdm.jsbsim.linearize import FULL_STATES, LONG_INPUTS, LONG_STATES, linearize  # noqa: E402

V, H = 47.4, 1000.0


@pytest.fixture(scope="module")
def long_model():
    return linearize("pa28", V, H)


@pytest.fixture(scope="module")
def full_model():
    return linearize("pa28", V, H, full=True)


def _osc(eigs):
    return sorted((abs(l), -l.real / abs(l)) for l in eigs if l.imag > 1e-9)


def test_names_units_and_kinematics(long_model):
    m = long_model
    assert m.states == LONG_STATES and m.inputs == LONG_INPUTS
    assert m.A.shape == (5, 5) and m.B.shape == (5, 2) and np.all(m.C == np.eye(5))
    i = {s: k for k, s in enumerate(m.states)}
    # exact kinematics: theta' = q, h' = V sin(theta) ... at theta0: dh'/dtheta = V cos(alpha) ~ V
    assert m.A[i["theta_rad"], i["q_rad_s"]] == pytest.approx(1.0, abs=1e-9)
    assert m.A[i["h_m"], i["theta_rad"]] == pytest.approx(V, rel=2e-3)
    assert m.A[i["u_mps"], i["theta_rad"]] == pytest.approx(-9.80, abs=0.02)    # -g cos(theta)
    d = m.as_dict()
    assert d["states"][0] == {"name": "u_mps", "unit": "m/s"}


@pytest.mark.slow
def test_against_jsbsim_fglinearization(full_model):
    import jsbsim
    from ftcbed.fdm.jsbsim.aircraft import resolve_aircraft
    from ftcbed.fdm.jsbsim.airframe import c_stdout_silenced
    from ftcbed.fdm.jsbsim.trim import trim_aircraft
    ac = resolve_aircraft("pa28")
    fdm = ac.new_fdm(1.0 / 120.0)
    with c_stdout_silenced():
        trim_aircraft(fdm, V, H, 0.0, (ac.elevator.min_rad, ac.elevator.max_rad),
                      ac.alpha_max_rad)
        lin = jsbsim.FGLinearization(fdm)
    ref = _osc(np.linalg.eigvals(np.array(lin.system_matrix)))
    ours = _osc(np.linalg.eigvals(full_model.A))
    assert full_model.states == FULL_STATES
    # Dutch roll and short period: the two fastest oscillatory modes of both
    for (wn, z), (wn_r, z_r) in zip(ours[-2:], ref[-2:]):
        assert wn == pytest.approx(wn_r, rel=0.01) and z == pytest.approx(z_r, abs=0.01)
    roll = min(np.linalg.eigvals(full_model.A).real)
    roll_ref = min(np.linalg.eigvals(np.array(lin.system_matrix)).real)
    assert roll == pytest.approx(roll_ref, rel=0.01)


def test_against_the_identified_ideal_model_and_lanchester(long_model):
    from ftcbed.fdm import ideal
    from ftcbed.fdm.jsbsim.identify import identify
    af = identify("pa28", V, H).airframe
    rho = 1.225 * (1 - 2.25577e-5 * H) ** 4.2559        # ISA (JSBSim's at 1000 m to 1e-4)
    p = ideal.IdealParams(af=af, rho_kgm3=rho)
    f = ideal.derivative(p)
    a0, de0, t0 = ideal.trim(af, rho, V, 0.0)
    x0, u = np.array([0.0, a0, 0.0]), (de0, t0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    J = np.zeros((3, 3))
    for j in range(3):
        dx = np.zeros(3)
        dx[j] = 1e-6
        J[:, j] = (np.array(f(*(x0 + dx), V, u)[:3]) - np.array(f(*(x0 - dx), V, u)[:3])) / 2e-6
    (wn_i, z_i), = _osc(np.linalg.eigvals(J))
    (wn_ph, z_ph), (wn_sp, z_sp) = _osc(np.linalg.eigvals(long_model.A))
    assert wn_sp == pytest.approx(wn_i, rel=0.02)
    assert z_sp == pytest.approx(z_i, abs=0.02)
    assert wn_ph == pytest.approx(math.sqrt(2.0) * 9.80665 / V, rel=0.10)


def test_python_control_state_space(long_model):
    control = pytest.importorskip("control")
    sys = long_model.to_control()
    assert isinstance(sys, control.StateSpace)
    assert sorted(np.round(control.poles(sys), 8), key=abs) == \
        sorted(np.round(np.linalg.eigvals(long_model.A), 8), key=abs)


def test_cli_linearize(tmp_path, capsys):
    import json
    from ftcbed.cli.main import main
    assert main(["aircraft", "linearize", "nonesuch", "--airspeed-mps", "40",
                 "--altitude-m", "1000"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nonesuch" in err
    npz = tmp_path / "m.npz"
    assert main(["aircraft", "linearize", "pa28", "--airspeed-mps", str(V), "--altitude-m",
                 str(H), "--json", "--npz", str(npz)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [s["name"] for s in d["states"]] == list(LONG_STATES)
    assert d["inputs"][0] == {"name": "elevator_rad", "unit": "rad"}
    assert len(d["modes"]) == 2 and d["modes"][1]["wn_rad_s"] == pytest.approx(6.78, abs=0.02)
    z = np.load(npz)
    assert z["A"].shape == (5, 5) and list(z["states"]) == list(LONG_STATES)
