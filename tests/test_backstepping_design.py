"""The backstepping laws' virtual controls do what the design says (paper (30), (36), (43);
controller/fractional.py for the fractional ones): put into the model (6) with the
disturbance estimate equal to the disturbance, each step's error obeys its designed
dynamics

    z1' = f1 + g1 x2d + d1 - x1c'  = -k11 sat(z1) - k12 z1^3 - (k13/2 + g1^2/(2 kf23)) z1
    z2' = f2 + x3d + d2 - x2c'     = -k21 sat(z2) - k22 z2^3 - (k23/2 + 1/(2 kf33)) z2 - g1 z1
    z3' = f3 + g3 u0 + d3 - x3c'   = -k31 sat(z3) - k32 z3^3 - k33 z3 - z2

(fractional: sig^a and sig^b in place of sat and the cube, k13 z1 alone). Checked on 300
random draws of every argument (signs of f, g, d and z both ways) to 1e-9 relative of the
largest term: a sign or factor slip in any term breaks the cancellation."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ftcbed.controller import fractional as FR
from ftcbed.controller import proposed as PR
from ftcbed.controller import smooth_sign as SS

RNG = np.random.default_rng(28)


def _draws(n=300):
    for _ in range(n):
        z1, z2, z3 = RNG.uniform(-0.5, 0.5, 3)
        f1, f2, f3, d1, d2, d3, x1cd, x2cd, x3cd = RNG.uniform(-3.0, 3.0, 9)
        g1 = RNG.uniform(0.5, 8.0)
        g3 = RNG.choice([-1.0, 1.0]) * RNG.uniform(5.0, 60.0)
        k = RNG.uniform(0.1, 10.0, 9)
        eps = RNG.uniform(1e-3, 0.2, 3)
        kf = RNG.uniform(0.5, 5.0, 2)
        yield z1, z2, z3, f1, f2, f3, g1, g3, d1, d2, d3, x1cd, x2cd, x3cd, k, eps, kf


def _close(lhs, rhs, *terms):
    scale = max(abs(t) for t in (lhs, rhs, *terms))
    assert lhs == pytest.approx(rhs, rel=0.0, abs=1e-9 * scale)


def test_proposed_virtual_controls_give_the_designed_error_dynamics():
    for (z1, z2, z3, f1, f2, f3, g1, g3, d1, d2, d3, x1cd, x2cd, x3cd, k, eps,
         kf) in _draws():
        x2d = PR.proposed_alpha(z1, f1, g1, d1, x1cd, k[0], k[1], k[2], eps[0], kf[0])
        s1 = SS.sat(z1, k[0], eps[0])
        _close(f1 + g1 * x2d + d1 - x1cd,
               -k[0] * s1 - k[1] * z1 ** 3 - (k[2] / 2 + g1 * g1 / (2 * kf[0])) * z1, f1, d1,
               x1cd, g1 * x2d)
        x3d = PR.proposed_q(z1, z2, f2, g1, d2, x2cd, k[3], k[4], k[5], eps[1], kf[1])
        s2 = SS.sat(z2, k[3], eps[1])
        _close(f2 + x3d + d2 - x2cd,
               -k[3] * s2 - k[4] * z2 ** 3 - (k[5] / 2 + 1 / (2 * kf[1])) * z2 - g1 * z1,
               f2, d2, x2cd, x3d)
        u0 = PR.proposed_elevator(z2, z3, f3, g3, d3, x3cd, k[6], k[7], k[8], eps[2])
        s3 = SS.sat(z3, k[6], eps[2])
        _close(f3 + g3 * u0 + d3 - x3cd, -k[6] * s3 - k[7] * z3 ** 3 - k[8] * z3 - z2,
               f3, d3, x3cd, g3 * u0)


def test_fractional_virtual_controls_give_the_designed_error_dynamics():
    a, b, ez = 0.7, 1.4, 0.01
    for (z1, z2, z3, f1, f2, f3, g1, g3, d1, d2, d3, x1cd, x2cd, x3cd, k, _eps,
         _kf) in _draws():
        x2d = FR.fractional_alpha(z1, f1, g1, d1, x1cd, k[0], k[1], k[2], a, b, ez)
        _close(f1 + g1 * x2d + d1 - x1cd,
               -k[0] * FR.sig_frac(z1, a, ez) - k[1] * FR.sig_pow(z1, b) - k[2] * z1,
               f1, d1, x1cd, g1 * x2d)
        x3d = FR.fractional_q(z1, z2, f2, g1, d2, x2cd, k[3], k[4], k[5], a, b, ez)
        _close(f2 + x3d + d2 - x2cd,
               -k[3] * FR.sig_frac(z2, a, ez) - k[4] * FR.sig_pow(z2, b) - k[5] * z2 - g1 * z1,
               f2, d2, x2cd, x3d)
        u0 = FR.fractional_elevator(z2, z3, f3, g3, d3, x3cd, k[6], k[7], k[8], a, b, ez)
        _close(f3 + g3 * u0 + d3 - x3cd,
               -k[6] * FR.sig_frac(z3, a, ez) - k[7] * FR.sig_pow(z3, b) - k[8] * z3 - z2,
               f3, d3, x3cd, g3 * u0)


@pytest.mark.parametrize("a", [0.5, 0.7, 0.9])
def test_fractional_powers_are_what_they_say(a):
    """sig_pow = |z|^b sign(z); sig_frac = |z|^a sign(z) outside the patch |z| < eps, and
    inside it the C1 quadratic: equal value and slope at |z| = eps, odd, 0 at 0;
    dsig_frac is its derivative (central differences)."""
    eps = 0.01
    for z in (-2.0, -0.3, 0.05, 1.7):
        assert FR.sig_frac(z, a, eps) == pytest.approx(np.sign(z) * abs(z) ** a, rel=1e-14)
        assert FR.sig_pow(z, 1.4) == pytest.approx(np.sign(z) * abs(z) ** 1.4, rel=1e-14)
    for side in (1.0, -1.0):
        e = side * eps
        assert FR.sig_frac(e * (1 - 1e-12), a, eps) == pytest.approx(FR.sig_frac(e, a, eps),
                                                                   rel=1e-9)
        assert FR.dsig_frac(e * (1 - 1e-12), a, eps) == pytest.approx(FR.dsig_frac(e, a, eps),
                                                                    rel=1e-9)
    assert FR.sig_frac(0.0, a, eps) == 0.0
    # without the patch (eps = 0): the slope at 0 is inf below a = 1, 1 at 1, 0 above
    assert FR.dsig_frac(0.0, a, 0.0) == math.inf
    assert FR.dsig_frac(0.0, 1.0, 0.0) == 1.0
    assert FR.dsig_frac(0.0, 1.0 + a, 0.0) == 0.0
    for z in (-0.5, -eps / 2, eps / 3, 0.02, 0.8):
        h = 1e-6 * max(abs(z), eps)
        num = (FR.sig_frac(z + h, a, eps) - FR.sig_frac(z - h, a, eps)) / (2 * h)
        assert FR.dsig_frac(z, a, eps) == pytest.approx(num, rel=1e-6)


def _tick_inputs(law: str):
    """One first tick of a built-in law away from trim (alpha 0.2 rad at gamma 0: the
    model's gamma' = f1 + g1 alpha + d1 is far from 0), and the terms the tick must use."""
    from ftcbed.controller.base import Reference
    from ftcbed.controller.fractional import FractionalController
    from ftcbed.controller.model import ModelParams
    from ftcbed.controller.proposed import ProposedController
    from ftcbed.fdm.jsbsim.airframe import load_airframe
    from ftcbed.fdm.paper_model import model_terms
    from ftcbed.fdm.plant import Observation
    mp = ModelParams.from_airframe(load_airframe())
    ctrl = (FractionalController if law == "fractional" else ProposedController)(mp)
    o = Observation(t_s=0.0, gamma_rad=0.0, alpha_rad=0.2, q_rad_s=0.1, theta_rad=0.2,
                    airspeed_mps=25.0, altitude_m=1000.0, north_m=0.0, rho_kgm3=1.11,
                    elevator_rad=-0.05, throttle=0.4)
    ctrl.update(0.0, o, Reference(0.05, 25.0))
    d = ctrl.diagnostics
    mt = model_terms(o.gamma_rad, o.alpha_rad, o.q_rad_s, o.airspeed_mps, o.rho_kgm3,
                     mp.thrust_max_n * o.throttle, mp)
    gdot = mt.f1 + mt.g1 * o.alpha_rad + d.d_hat[0]
    return ctrl.config.gains, d, mt, gdot


@pytest.mark.parametrize("law", ["proposed", "fractional"])
def test_the_tick_feeds_f2_as_minus_the_models_gamma_rate(law):
    """In the tick, (36)'s f2 is -gamma' of the model (6) with the estimate d1 (g2 = 1): the
    tick's x3d equals the virtual law evaluated by hand with f2 = -(f1 + g1 alpha + d1)
    (first tick: the filters start at their inputs, x2c' = 0)."""
    g, d, mt, gdot = _tick_inputs(law)
    assert abs(gdot) > 0.1
    z1, z2, _ = d.z
    if law == "fractional":
        want = FR.fractional_q(z1, z2, -gdot, mt.g1, d.d_hat[1], 0.0, g.k21, g.k22, g.k23,
                              g.a, g.b, g.eps_z2)
    else:
        want = PR.proposed_q(z1, z2, -gdot, mt.g1, d.d_hat[1], 0.0, g.k21, g.k22, g.k23,
                            g.eps_z2, g.kf33)
    assert d.x3d_rad_s == pytest.approx(want, rel=1e-12)


def _paper_gains_54() -> dict[str, float]:
    """The 'Gains (54):' block of docs/reference/paper-spec.md (the paper's set-up, copied
    from the paper), name -> value; chained names ('k11 = k21 = k31 = 0.1') each get it."""
    import re
    from pathlib import Path
    text = (Path(__file__).resolve().parents[1] / "docs" / "reference" / "paper-spec.md").read_text()
    block = text.split("Gains (54):", 1)[1].split("\n\n", 2)[1]
    out = {}
    for names, value in re.findall(r"((?:[^\s=]+\s*=\s*)+)(-?[0-9.]+(?:e-?[0-9]+)?)", block):
        for n in re.findall(r"([^\s=]+)\s*=", names):
            out[n] = float(value)
    return out


def test_default_gains_are_the_papers_54():
    """ProposedGains() and ObserverGains() against the paper's table (54) as the reference
    document writes it (docs/reference/paper-spec.md): every field, exactly."""
    from ftcbed.controller.observer import ObserverGains
    paper = _paper_gains_54()
    g = PR.ProposedGains()
    for f in g.__slots__:
        key = f.replace("eps_", "ε")
        assert getattr(g, f) == paper[key], f
    obs = {"l1": "λi1", "l2": "λi2", "l3": "λi3", "eps": "ε_i", "delta": "δ_i",
           "a": "σ1i/n_i", "b": "σ2i/n_i²"}
    o = ObserverGains()
    for f, key in obs.items():
        assert getattr(o, f) == paper[key], f


def test_the_backstepping_laws_carry_their_registry_names_and_the_papers_period():
    """ProposedController and FractionalController built directly (as a plug-in or a script
    does) are named after their registry keys (their records' controller_name) and run at
    the paper's 100 Hz (period 0.01 s) unless given another period."""
    from ftcbed.controller.model import ModelParams
    from ftcbed.controllers import CONTROLLER_NAMES
    from ftcbed.fdm.jsbsim.airframe import load_airframe
    mp = ModelParams.from_airframe(load_airframe())
    for cls, key in ((PR.ProposedController, "proposed"), (FR.FractionalController, "fractional")):
        c = cls(mp)
        assert c.name == key and key in CONTROLLER_NAMES
        assert c.period_s == 0.01


def test_observer_input_actuator_model_runs_the_given_servo_model():
    """observer_input 'actuator_model' with a pure rate limit (tau 0, 1 rad/s, travel +-25
    deg): after each tick the law's servo model has moved from its last position towards
    the tick's command by at most 1 rad/s x 0.01 s, exactly as the rate limit says (1e-12
    rad), while the command steps far beyond one tick's reach."""
    from ftcbed.controller.actuator_model import ActuatorParams
    from ftcbed.controller.base import Reference
    from ftcbed.controller.model import ModelParams
    from ftcbed.controller.record import get
    from ftcbed.fdm.ideal import IdealPlant
    from ftcbed.fdm.plant import InitialCondition
    plant = IdealPlant(sim_rate_hz=100.0)
    obs = plant.reset(InitialCondition(), 0)
    act = ActuatorParams(0.0, 1.0, math.radians(-25.0), math.radians(25.0))
    ctrl = PR.ProposedController(ModelParams.from_airframe(plant.af), PR.ProposedConfig(
        observer_input="actuator_model", actuator=act), 0.01)
    pos = obs.elevator_rad
    moved = []
    for k in range(6):
        cmd = ctrl.update(k / 100.0, obs, Reference(math.radians(8.0), 25.0))
        want = pos + max(-0.01, min(0.01, cmd.elevator_cmd_rad - pos))
        pos = float(get(get(ctrl._st[0], "actuator"), "position"))
        assert pos == pytest.approx(want, abs=1e-12), k
        moved.append(abs(cmd.elevator_cmd_rad - want))
    assert max(moved) > 0.01          # the limit acted


@pytest.mark.parametrize("mode", ["command", "surface_sensor", "actuator_model"])
def test_the_observer_sees_the_elevator_its_input_names(mode):
    """observed_elevator (channel 3's elevator): the command held over the period
    (u_prev), the measured surface, or the law's servo model position, by observer_input;
    three distinct values (rad) in the state pick which one was read."""
    from ftcbed.controller import backstepping as BS
    from ftcbed.controller.actuator_model import ActuatorParams
    from ftcbed.controller.model import ModelParams
    from ftcbed.controller.record import get, put
    from ftcbed.fdm.jsbsim.airframe import load_airframe
    act = ActuatorParams(0.05, 1.0, -0.4, 0.4)
    ctrl = PR.ProposedController(ModelParams.from_airframe(load_airframe()), PR.ProposedConfig(
        observer_input=mode, actuator=act if mode == "actuator_model" else None), 0.01)
    st, p = ctrl._st[0], ctrl._p[0]
    put(st, "u_prev", 0.11)
    put(get(st, "actuator"), "position", 0.22)
    want = {"command": 0.11, "surface_sensor": 0.33, "actuator_model": 0.22}[mode]
    assert BS.observed_elevator(st, p, 0.33) == want
