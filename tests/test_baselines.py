"""The baselines (docs/baselines.md): sign-function observer, fractional-power fixed-time
backstepping, cascaded PID; their YAML selection and their closed loops on paper-calm.

Tolerances are stated in each test. Closed loops fly scenarios/paper-calm.yaml through
ftcbed.fly on the ideal plant (about 1 s each); the JSBSim ones are marked slow.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("JSBSIM_DEBUG", "0")

from ftcbed.controller.base import Controller, Reference  # noqa: E402
from ftcbed.controller.fractional import (FractionalController, FractionalGains,  # noqa: E402
                                   dsig_frac, sig_frac, sig_pow)
from law_parts import Observer  # noqa: E402
from ftcbed.controller.pid import PidConfig, PidController, PidGains  # noqa: E402
from ftcbed.controller.proposed import ProposedController  # noqa: E402
from ftcbed.controller.sign_observer import SignObserverGains, sign_implicit_step  # noqa: E402
from ftcbed.fdm.jsbsim.airframe import load_airframe  # noqa: E402
from ftcbed.fdm.plant import Observation  # noqa: E402
from ftcbed.scenario.config import ConfigError  # noqa: E402
from ftcbed.flight.assemble import controller_for as build_controller  # noqa: E402
from ftcbed.controllers import CONTROLLER_NAMES, ControllerSpec  # noqa: E402
from ftcbed import fly  # noqa: E402
from ftcbed.scenario.schema import load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PAPER_CALM = ROOT / "scenarios" / "paper-calm.yaml"
DT = 0.01


# ----------------------------------------------------------------------------- helpers
def _fly(overrides=(), plant="ideal", path=PAPER_CALM):
    sc = load_scenario(path, tuple(overrides))
    return sc, fly(sc, plant=plant)


def _e1_deg(a):
    return np.degrees(a["gamma_rad"] - a["gamma_ref_rad"])


def _obs(**kw) -> Observation:
    base = dict(t_s=0.0, gamma_rad=0.0, alpha_rad=0.1, q_rad_s=0.0, theta_rad=0.1,
                airspeed_mps=25.0, altitude_m=1000.0, north_m=0.0, rho_kgm3=1.11,
                elevator_rad=-0.13, throttle=0.4)
    base.update(kw)
    return Observation(**base)


class _Channel:
    """x' = F + d(t) with F constant (the trapezoid drift is then exact) and
    d(t) = d0 + A sin(w t): |d| <= |d0| + A, |d'| <= A w. x is integrated exactly."""

    def __init__(self, F=0.3, d0=0.4, A=0.8, w=2.0, x0=0.1):
        self.F, self.d0, self.A, self.w, self.x0 = F, d0, A, w, x0

    def d(self, t):
        return self.d0 + self.A * math.sin(self.w * t)

    def x(self, t):
        return self.x0 + (self.F + self.d0) * t + self.A / self.w * (1.0 - math.cos(self.w * t))

    @property
    def bound(self):
        return abs(self.d0) + self.A

    @property
    def rate_bound(self):
        return self.A * self.w


def _run_observer(obs, ch, n, i=1, kick=0.0):
    """Drive channel i for n ticks; after the first tick shift s_i by -kick (pi = kick)."""
    out = []
    for k in range(n):
        t = k * DT
        x = ch.x(t)
        d_hat = obs.correct(i, x, ch.F, DT)
        obs.commit(i, x, ch.F)
        if k == 0 and kick:
            obs.shift_s(i, -kick)
        out.append((t, d_hat, obs.pi(i), ch.d(t)))
    return np.array(out)


# --------------------------------------------------------------- sign-function observer
def test_sign_observer_runs_on_the_adaptive_observers_state():
    """The sign observer runs in the tick on the same ObserverState as the adaptive one;
    the backstepping controller marks its p_hat NaN (no adaptive bound) and returns it so."""
    sc = load_scenario(PAPER_CALM, ("controller.observer_kind=sign",))
    c = build_controller(sc)
    obs = _obs()
    c.update(0.0, obs, Reference(0.05, 25.0))
    c.update(0.01, obs, Reference(0.05, 25.0))
    d = c.diagnostics
    assert len(d.d_hat) == 3 and all(math.isnan(p) for p in d.p_hat)
    assert all(math.isfinite(x) for x in d.d_hat)


@pytest.mark.parametrize("phi", [0.0, 0.01, 0.5])
@pytest.mark.parametrize("l", [0.0, 10.0])
def test_implicit_step_solves_the_inclusion(phi, l):
    """(1 + l dt) pi + k dt sigma = a with sigma = sign(pi) (|sigma| <= 1 at pi = 0) or
    sat(pi/phi): residual < 1e-15, sigma consistent with pi."""
    k = 2.0
    for a in np.linspace(-0.2, 0.2, 81):
        pi, sig = sign_implicit_step(float(a), l, k, phi, DT)
        assert abs((1 + l * DT) * pi + k * DT * sig - a) < 1e-15
        assert -1.0 <= sig <= 1.0
        if phi == 0.0:
            assert pi == 0.0 or sig == math.copysign(1.0, pi)
        elif abs(pi) < phi:
            assert sig == pytest.approx(pi / phi, abs=1e-14)
        else:
            assert abs(sig) == pytest.approx(1.0, abs=1e-12)


def test_sign_observer_exact_sign_reaches_and_holds_sliding():
    """phi = 0, |d| <= D = 1.2 < k = 2: from pi = 0.05 the sliding set pi = 0 is reached
    within the analytic |pi0| / ((k - D) dt) ticks (6.25 -> 7), stays exactly there, and
    then |d_hat - d(t_k)| <= L dt / 2 (L = 1.6: 0.008) to 1e-9. No chattering: the total
    variation of d_hat is within 1 % of that of d."""
    ch = _Channel()
    g = SignObserverGains(k=(2.0, 2.0, 2.0), l=(0.0, 0.0, 0.0), phi=(0.0, 0.0, 0.0))
    obs = Observer(g)
    kick = 0.05
    r = _run_observer(obs, ch, 600, kick=kick)
    n_reach = math.ceil(kick / ((g.k[1] - ch.bound) * DT))
    assert g.reach_time_s(1, kick, ch.bound) == pytest.approx(kick / 0.8)
    pis = r[1:, 2]
    first = int(np.argmax(pis == 0.0)) + 1
    assert pis[first - 1] == 0.0 and first <= n_reach + 1
    assert np.all(r[first:, 2] == 0.0)
    err = np.abs(r[first + 1:, 1] - r[first + 1:, 3])
    bound = g.error_bound(1, ch.rate_bound, DT)
    assert bound == pytest.approx(ch.rate_bound * DT / 2)
    assert err.max() <= bound + 1e-9
    tv_hat = np.abs(np.diff(r[first + 1:, 1])).sum()
    tv_d = np.abs(np.diff(r[first + 1:, 3])).sum()
    assert tv_hat == pytest.approx(tv_d, rel=0.01)


def test_sign_observer_boundary_layer_error_bound():
    """phi > 0 (default rule: l = 0, k/phi = 10.5 1/s): from pi = 0.5 the layer |pi| <= phi
    is reached within (|pi0| - phi)/((k - D) dt) ticks, is never left again, and after
    5 layer time constants |d_hat - d(t_k)| <= L/lam + L dt/2 (0.160 here)."""
    ch = _Channel()
    g = SignObserverGains(k=(2.0, 2.0, 2.0), l=(0.0, 0.0, 0.0), phi=(2 / 10.5,) * 3)
    lam = g.layer_pole(1)
    assert lam == pytest.approx(10.5)
    obs = Observer(g)
    kick = 0.5
    r = _run_observer(obs, ch, 1000, kick=kick)
    phi = g.phi[1]
    inside = np.abs(r[1:, 2]) <= phi + 1e-15
    first = int(np.argmax(inside)) + 1
    assert first <= math.ceil((kick - phi) / ((g.k[1] - ch.bound) * DT)) + 1
    assert inside[first - 1:].all()
    settle = first + int(math.ceil(5.0 / lam / DT))
    err = np.abs(r[settle:, 1] - r[settle:, 3])
    bound = g.error_bound(1, ch.rate_bound, DT)
    assert bound == pytest.approx(1.6 / 10.5 + 0.008)
    assert err.max() <= bound
    assert err.max() > 0.3 * bound  # the bound is not vacuous: the lag is real


def test_sign_observer_estimate_never_exceeds_the_bound_it_was_given():
    """l = 0: d_hat = k sat(pi/phi) stays within [-k, k] even when |d| > k (the known-bound
    assumption violated): 0.5 <= k=0.5 exactly, pi then drifts away."""
    ch = _Channel(d0=1.0, A=0.0)
    g = SignObserverGains(k=(0.5,) * 3, l=(0.0,) * 3, phi=(0.0,) * 3)
    r = _run_observer(Observer(g), ch, 300)
    assert np.abs(r[:, 1]).max() <= 0.5 + 1e-12
    assert r[-1, 2] > 1.0  # pi grows like (d - k) t: the estimate lost the disturbance


def test_sign_observer_gains_validation():
    with pytest.raises(ValueError, match=r"^k:"):
        SignObserverGains(k=(0.2, 0.0, 6.0))
    with pytest.raises(ValueError, match=r"^phi:"):
        SignObserverGains(phi=(0.1, -0.1, 0.1))
    with pytest.raises(ValueError, match=r"^l:"):
        SignObserverGains(l=(1.0, 1.0))


# ------------------------------------------------------------------ fractional powers
@pytest.mark.parametrize("a", [0.3, 0.6, 0.9])
@pytest.mark.parametrize("eps", [0.001, 0.01, 0.1])
def test_fractional_patch_is_exactly_the_documented_c1_patch(a, eps):
    """Inside |z| < eps: (2-a) eps^(a-1) z + (a-1) eps^(a-2) z|z| (to 1e-15 relative);
    outside: |z|^a sign(z) exactly; value and slope continuous at |z| = eps (1e-9
    relative); odd; strictly increasing; slope at 0 = (2-a) eps^(a-1), finite."""
    zs = np.linspace(-3 * eps, 3 * eps, 601)
    for z in zs:
        z = float(z)
        v = sig_frac(z, a, eps)
        if abs(z) < eps:
            ref = (2 - a) * eps ** (a - 1) * z + (a - 1) * eps ** (a - 2) * z * abs(z)
        else:
            ref = math.copysign(abs(z) ** a, z)
        assert v == pytest.approx(ref, rel=1e-15, abs=1e-300)
        assert sig_frac(-z, a, eps) == -v
    for side in (eps, -eps):
        lo, hi = side * (1 - 1e-12), side * (1 + 1e-12)
        assert sig_frac(lo, a, eps) == pytest.approx(sig_frac(hi, a, eps), rel=1e-9)
        assert dsig_frac(lo, a, eps) == pytest.approx(dsig_frac(hi, a, eps), rel=1e-9)
        assert dsig_frac(hi, a, eps) == pytest.approx(a * eps ** (a - 1), rel=1e-9)
    assert dsig_frac(0.0, a, eps) == pytest.approx((2 - a) * eps ** (a - 1), rel=1e-15)
    vals = [sig_frac(float(z), a, eps) for z in zs]
    assert np.all(np.diff(vals) > 0)
    slopes = [dsig_frac(float(z), a, eps) for z in zs]
    assert max(slopes) == pytest.approx((2 - a) * eps ** (a - 1), rel=1e-12)  # at z = 0
    # numerical derivative agrees with dsig everywhere (C1, no kink)
    h = eps * 1e-6
    for z in zs[1:-1:7]:
        num = (sig_frac(float(z) + h, a, eps) - sig_frac(float(z) - h, a, eps)) / (2 * h)
        assert num == pytest.approx(dsig_frac(float(z), a, eps), rel=1e-5)


def test_unpatched_power_is_singular_and_high_power_is_c1():
    a = 0.6
    assert math.isinf(dsig_frac(0.0, a, 0.0))
    assert dsig_frac(1e-12, a, 0.0) == pytest.approx(a * 1e-12 ** (a - 1)) and dsig_frac(1e-12, a, 0.0) > 3e4
    assert sig_frac(1e-12, a, 0.0) == pytest.approx(1e-12 ** a)
    assert sig_frac(0.0, a, 0.0) == 0.0 and sig_frac(-1e-12, a, 0.0) == -sig_frac(1e-12, a, 0.0)
    assert sig_pow(-0.3, 1.4) == pytest.approx(-(0.3 ** 1.4))
    assert sig_pow(0.0, 1.4) == 0.0


def test_fractional_gains_validation():
    with pytest.raises(ValueError, match=r"^a:"):
        FractionalGains(a=1.0)
    with pytest.raises(ValueError, match=r"^b:"):
        FractionalGains(b=1.0)
    with pytest.raises(ValueError, match=r"^tau3:"):
        FractionalGains(tau3=0.0)
    with pytest.raises(ValueError, match=r"^eps_z2:"):
        FractionalGains(eps_z2=-1e-3)
    with pytest.raises(ValueError, match=r"^k21:"):
        FractionalGains(k21=-0.1)
    for bad in ({"k11": math.nan}, {"k32": math.inf}, {"eps_z1": math.nan}, {"tau2": math.inf},
                {"k13": True}):
        with pytest.raises(ValueError, match=rf"^{next(iter(bad))}: must be a finite number"):
            FractionalGains(**bad)
    g = FractionalGains()
    assert math.isfinite(g.fixed_time_bound_s()) and g.fixed_time_bound_s() > 0


def test_fractional_defaults_are_the_tuned_gains_docs_baselines_lists():
    """FractionalGains() is the tuned set of docs/baselines.md's table (row `fractional`:
    "k11 = k12 = 0.0331, ..., a = 0.9, b = 1.14"), every gain it lists."""
    from pathlib import Path
    text = (Path(__file__).resolve().parents[1] / "docs" / "baselines.md").read_text()
    row = next(line for line in text.splitlines() if line.startswith("| fractional | k11"))
    listed = {}
    for item in row.split("|")[2].split(","):
        *names, value = (p.strip() for p in item.split("="))
        listed.update({n: float(value.split()[0]) for n in names})
    assert len(listed) == 13
    g = FractionalGains()
    assert {n: getattr(g, n) for n in listed} == listed


@pytest.mark.parametrize("a, b", [(0.9, 1.14), (0.5, 1.5), (0.2, 3.0)])
def test_fixed_time_bound_is_lemma_3_with_the_best_constants(a, b):
    """fixed_time_bound_s, from its definition: with V = sum z_i^2 / 2 the z-subsystem gives
    V' <= -sum k_i1 |z_i|^(1+a) - sum k_i2 |z_i|^(1+b); mu1, mu2 are the largest constants
    with sum k_i1 |z_i|^(1+a) >= mu1 V^al and sum k_i2 |z_i|^(1+b) >= mu2 V^be (al =
    (1+a)/2, be = (1+b)/2), found here as the smallest ratio over 2000 random directions,
    the three axes and the diagonal (where the minima lie for equal gains), and
    T = 1/(mu1 (1-al)) + 1/(mu2 (be-1)) (Lemma 3) to 1e-9; unequal gains give the bound of
    their smallest ones."""
    k1, k2 = 0.2, 0.3
    g = FractionalGains(k11=k1, k21=k1, k31=k1, k12=k2, k22=k2, k32=k2, a=a, b=b)
    al, be = 0.5 * (1 + a), 0.5 * (1 + b)
    rng = np.random.default_rng(3)
    dirs = np.vstack([rng.normal(size=(2000, 3)), np.eye(3), np.ones((1, 3))])
    z = dirs / np.linalg.norm(dirs, axis=1, keepdims=True) * 0.7
    V = 0.5 * np.sum(z * z, axis=1)
    mu1 = np.min(k1 * np.sum(np.abs(z) ** (1 + a), axis=1) / V ** al)
    mu2 = np.min(k2 * np.sum(np.abs(z) ** (1 + b), axis=1) / V ** be)
    want = 1.0 / (mu1 * (1 - al)) + 1.0 / (mu2 * (be - 1))
    assert g.fixed_time_bound_s() == pytest.approx(want, rel=1e-9)
    uneven = FractionalGains(k11=k1, k21=2 * k1, k31=3 * k1, k12=5 * k2, k22=k2, k32=4 * k2,
                             a=a, b=b)
    assert uneven.fixed_time_bound_s() == g.fixed_time_bound_s()
    assert FractionalGains(k21=0.0, a=a, b=b).fixed_time_bound_s() == math.inf


def test_fractional_patch_removes_the_sampled_limit_cycle():
    """a = 0.5 at 100 Hz on the ideal plant, paper-calm, steady climb 10-19.9 s: unpatched
    (eps = 0) the infinite gain at z = 0 sustains a limit cycle (z3 peak-to-peak over the
    last 3 s > 1e-5 rad/s, elevator TV > 0.05 deg/s); with the documented patch widths
    (0.005 rad, 0.005 rad, 0.01 rad/s) it is gone (< 1e-9 rad/s, < 1e-4 deg/s)."""
    res = {}
    for eps in (0.0, None):
        ov = ["controller.name=fractional", "controller.fractional.a=0.5", "duration_s=20.5"]
        if eps is not None:
            ov += [f"controller.fractional.eps_z{i}={eps}" for i in (1, 2, 3)]
        sc, r = _fly(ov)
        a = r.arrays
        sel = (a["t_s"] > 10.0) & (a["t_s"] < 19.9)
        de = np.degrees(a["elevator_cmd_rad"][sel])
        tv = np.abs(np.diff(de)).sum() / 9.9
        res[eps] = (np.ptp(a["z"][sel][-300:, 2]), tv)
    assert res[0.0][0] > 1e-5 and res[0.0][1] > 0.05
    assert res[None][0] < 1e-9 and res[None][1] < 1e-4


# ------------------------------------------------------------------------------ PID
def _pid(kt=None):
    af = load_airframe()
    g = PidGains() if kt is None else PidGains(kt=kt)
    return PidController(af.elevator_min_rad, af.elevator_max_rad, af.Cmde, PidConfig(gains=g), DT)


def test_pid_gains_and_period_are_checked_as_documented():
    """PidGains' ranges at their edges: tau_d_s > 0; theta_cmd_limit_deg in [2, 90], a value
    below 2 deg hinted as radians; kt dt < 1 (back-calculation pole 1 - kt dt >= 0 is
    refused at 0, as the message says); the default period is the 100 Hz control tick."""
    with pytest.raises(ValueError, match="tau_d_s"):
        PidGains(tau_d_s=0.0)
    for ok in (2.0, 90.0):
        assert PidGains(theta_cmd_limit_deg=ok).theta_cmd_limit_deg == ok
    with pytest.raises(ValueError, match=r"theta_cmd_limit_deg: .*got 1.99 \(is it in radians\?\)$"):
        PidGains(theta_cmd_limit_deg=1.99)
    with pytest.raises(ValueError, match=r"got 90.5$"):
        PidGains(theta_cmd_limit_deg=90.5)
    af = load_airframe()
    with pytest.raises(ValueError, match="kt dt < 1"):
        PidController(af.elevator_min_rad, af.elevator_max_rad, af.Cmde,
                      PidConfig(gains=PidGains(kt=100.0)), 0.01)     # kt dt = 1 exactly
    c = PidController(af.elevator_min_rad, af.elevator_max_rad, af.Cmde)
    assert c.period_s == 0.01
    d = c.diagnostics                          # before the first update: all NaN, (3,), (2,)
    assert (len(d.d_hat), len(d.p_hat), len(d.z), len(d.y)) == (3, 3, 3, 2)
    assert all(math.isnan(v) for v in (*d.d_hat, *d.p_hat, *d.z, *d.y, d.gamma_ref_rad))


def test_pid_back_calculation_bounds_the_integrator_and_recovers():
    """The pitch attitude held 20 deg below the command for 5 s saturates the elevator
    (nose-up limit -25 deg). With back-calculation (kt = 1.51 1/s) the inner integrator
    settles where ki e + kt (v_sat - v) = 0 (|v - v_sat| <= ki e / kt + 1e-3) and, once the
    error reverses, the elevator leaves the limit within 0.1 s. Without (kt = 0) the
    integrator grows by ki e T (> 5 rad) and the elevator stays saturated > 2 s."""
    af = load_airframe()
    out = {}
    for kt in (None, 0.0):
        c = _pid(kt)
        g = c.config.gains
        ref = Reference(0.0, 25.0)
        c.update(0.0, _obs(), ref)                     # trim: alpha0 = 0.1, theta = 0.1
        low = _obs(theta_rad=0.1 - math.radians(20.0))
        for k in range(1, 501):
            cmd = c.update(k * DT, low, ref)
        assert cmd.elevator_cmd_rad == af.elevator_min_rad  # saturated nose-up
        d = c.diagnostics.extra
        e = d["theta_err_rad"]
        v_raw = g.kp_theta * e + d["i_theta_rad"]
        v_sat = -(af.elevator_min_rad - (-0.13))
        wound = v_raw - v_sat
        high = _obs(theta_rad=0.1 + math.radians(20.0))
        t_rec = None
        for k in range(501, 1501):
            cmd = c.update(k * DT, high, ref)
            if cmd.elevator_cmd_rad > af.elevator_min_rad:
                t_rec = (k - 500) * DT
                break
        out[kt] = (wound, t_rec, g)
    wound, t_rec, g = out[None]
    assert wound <= g.ki_theta * math.radians(20.0) / g.kt + 1e-3
    assert t_rec is not None and t_rec <= 0.1
    wound0, t_rec0, g0 = out[0.0]
    assert wound0 > g0.ki_theta * math.radians(20.0) * 5.0 * 0.9
    assert t_rec0 is None or t_rec0 > 2.0


def test_pid_outer_integrator_is_frozen_while_saturated():
    """Conditional integration: while the elevator is saturated in the direction the gamma
    error asks for, i_gamma does not move (exactly)."""
    c = _pid()
    ref = Reference(math.radians(10.0), 25.0)
    c.update(0.0, _obs(), ref)
    low = _obs(theta_rad=0.1 - math.radians(20.0))
    c.update(DT, low, ref)
    i0 = c.i_gamma
    for k in range(2, 200):
        c.update(k * DT, low, ref)
        assert c.diagnostics.extra["elevator_saturated"] == 1.0
    assert c.i_gamma == i0


SATURATING_FAULT = """
name: pid-saturation
duration_s: 15.0
initial: {altitude_m: 1000.0, airspeed_mps: 25.0}
reference: {initial_deg: 0.0, prefilter: first_order}
controller: {name: pid}
plant: {name: ideal, elevator_limits: true}
faults:
  - {target: elevator, kind: bias, start_s: 5.0, end_s: 8.0, magnitude: 0.32}
"""


def test_pid_recovers_from_a_saturating_fault_in_closed_loop(tmp_path):
    """Ideal plant with the airframe's elevator limits: a 0.32 rad elevator bias from 5 to
    8 s needs more than the 25 deg nose-up command available: the command sits on its
    limit and gamma sinks to about -9.5 deg. With back-calculation the command leaves the
    limit within 0.5 s of the bias going, and |e1| < 0.5 deg from 11 s on (3 s after).
    The same flight with kt = 0 (no back-calculation; the outer clamp kept) keeps the
    wound-up command on the limit after the bias goes and stalls (alpha > 25 deg)."""
    p = tmp_path / "sat.yaml"
    p.write_text(SATURATING_FAULT)
    sc, r = _fly([], plant="ideal", path=p)
    assert r.exit_status.ok
    a = r.arrays
    t = a["t_s"]
    af = load_airframe()
    sat = np.isclose(a["elevator_cmd_rad"], af.elevator_min_rad, rtol=0, atol=1e-12)
    assert sat[(t > 5.5) & (t < 8.0)].all()
    assert t[sat].max() < 8.5
    assert np.abs(_e1_deg(a)[t >= 11.0]).max() < 0.5
    sc, r0 = _fly(["controller.pid.kt=0.0"], plant="ideal", path=p)
    assert r0.exit_status.value == "stall" and r0.meta["exit_time_s"] < 9.0


# ---------------------------------------------------------- selection and the protocol
def test_controller_spec_selection_and_validation(tmp_path):
    assert CONTROLLER_NAMES == ("proposed", "fractional", "pid")
    sc = load_scenario(PAPER_CALM, ("controller={name: fractional, observer_kind: sign}",))
    assert sc.controller.name == "fractional" and sc.controller.observer_kind == "sign"
    c = build_controller(sc)
    assert isinstance(c, FractionalController) and isinstance(c._observer, SignObserverGains)
    assert isinstance(build_controller(sc, name="pid"), PidController)
    sc = load_scenario(PAPER_CALM, ("controller.name=pid",))
    assert isinstance(build_controller(sc), PidController)
    assert sc.controller.fixed_time_bound_s() is None
    sc = load_scenario(PAPER_CALM, ("controller.observer_kind=sign",))
    c = build_controller(sc)
    assert isinstance(c, ProposedController) and isinstance(c._observer, SignObserverGains)
    assert sc.controller.fixed_time_bound_s() == pytest.approx(2 / (math.sqrt(2) * 0.1) + 250)
    with pytest.raises(ConfigError, match="observer_kind"):
        load_scenario(PAPER_CALM, ("controller.name=pid", "controller.observer_kind=sign"))
    with pytest.raises(ConfigError, match="controller.fractional.*a"):
        load_scenario(PAPER_CALM, ("controller.fractional.a=1.5",))
    with pytest.raises(ConfigError, match="kind"):
        load_scenario(PAPER_CALM, ("controller.observer_kind=kalman",))
    with pytest.raises(ConfigError, match="use_observer"):
        load_scenario(PAPER_CALM, ("controller.use_observer=false",
                                   "controller.observer_kind=sign"))
    assert ControllerSpec(use_observer=False).effective_observer_kind == "none"


@pytest.mark.parametrize("name,kind", [("fractional", "adaptive"), ("fractional", "sign"),
                                       ("fractional", "none"), ("pid", "adaptive"),
                                       ("proposed", "sign")])
def test_reset_gives_bit_identical_reruns(name, kind):
    """Controller protocol; two runs of the same controller object after reset() are
    bit-identical (every recorded array, NaN where a law has no such quantity)."""
    sc = load_scenario(PAPER_CALM, (f"controller.name={name}", f"controller.observer_kind={kind}",
                                    "duration_s=22"))
    c = build_controller(sc)
    assert isinstance(c, Controller)
    r1 = fly(sc, plant="ideal", controller=c)
    r2 = fly(sc, plant="ideal", controller=c)
    for k, v in r1.arrays.items():
        assert np.array_equal(v, r2.arrays[k], equal_nan=True), k
    if name == "pid":
        assert np.isnan(r1.arrays["d_hat"]).all() and np.isnan(r1.arrays["x2d_rad"]).all()
    elif kind == "sign":
        assert np.isnan(r1.arrays["p_hat"]).all() and np.isfinite(r1.arrays["d_hat"]).all()


# ------------------------------------------------------------- closed loops, paper-calm
# post-fault RMS e1 bound (deg) on the ideal plant; measured values in docs/baselines.md
CLOSED_LOOP = [
    ("fractional", "adaptive", 0.25),
    ("fractional", "sign", 0.25),
    ("pid", "adaptive", 0.40),
    ("proposed", "sign", 0.80),
]


@pytest.mark.parametrize("name,kind,rms_bound", CLOSED_LOOP)
def test_closed_loop_paper_calm_ideal(name, kind, rms_bound):
    """Paper-calm on the ideal plant: completes; tracks gamma_d = 3 deg before the fault
    (|gamma - 3 deg| < 0.05 deg over 15-20 s) and 5 deg after it (< 0.1 deg over 35-40 s);
    post-fault RMS e1 below the stated bound."""
    sc, r = _fly([f"controller.name={name}", f"controller.observer_kind={kind}"])
    a = r.arrays
    t = a["t_s"]
    assert r.exit_status.ok
    g = np.degrees(a["gamma_rad"])
    pre = (t >= 15.0) & (t < 20.0)
    end = t >= 35.0
    assert np.abs(g[pre] - 3.0).max() < 0.05
    assert np.abs(g[end] - 5.0).max() < 0.1
    post = t >= 20.0
    rms = float(np.sqrt(np.mean(_e1_deg(a)[post] ** 2)))
    assert rms < rms_bound


def test_fractional_without_observer_keeps_a_steady_error():
    """Ablation: observer_kind none leaves the law without integral action: it tracks
    before the fault (|gamma - 3 deg| < 0.05 deg over 15-20 s) but the fault's moment
    leaves gamma more than 3 deg off 5 deg at the end (6.2 deg measured)."""
    sc, r = _fly(["controller.name=fractional", "controller.observer_kind=none"])
    a = r.arrays
    t = a["t_s"]
    assert r.exit_status.ok
    g = np.degrees(a["gamma_rad"])
    assert np.abs(g[(t >= 15.0) & (t < 20.0)] - 3.0).max() < 0.05
    assert np.abs(g[t >= 35.0] - 5.0).min() > 3.0
    assert np.isnan(a["d_hat"]).all()


@pytest.mark.slow
@pytest.mark.parametrize("name,kind,rms_bound", [("fractional", "adaptive", 0.25),
                                                 ("fractional", "sign", 0.25),
                                                 ("pid", "adaptive", 0.40)])
def test_closed_loop_paper_calm_jsbsim(name, kind, rms_bound):
    """The same on JSBSim (servo lag 0.05 s, rate and position limits, CLde): completes,
    post-fault RMS e1 below the bound, gamma within 0.15 deg of 5 deg over 35-40 s."""
    sc, r = _fly([f"controller.name={name}", f"controller.observer_kind={kind}"], plant="jsbsim")
    a = r.arrays
    t = a["t_s"]
    assert r.exit_status.ok
    assert np.abs(np.degrees(a["gamma_rad"][t >= 35.0]) - 5.0).max() < 0.15
    rms = float(np.sqrt(np.mean(_e1_deg(a)[t >= 20.0] ** 2)))
    assert rms < rms_bound
