"""The ideal model (fdm/ideal.py) against references that do not reuse its code.

- Short period: the open-loop eigenvalues of a hand linearisation of the paper's model
  (1)-(3) (formulas written out below from docs/SPEC, not from ftcbed.fdm.ideal) against the
  eigenvalues of a numerical (central-difference) Jacobian of ftcbed.fdm.ideal.dynamics.
- Trim: ftcbed.fdm.ideal.trim against hand force and moment balances, and the state derivative
  of ftcbed.fdm.ideal.dynamics at the trim state (< 1e-9).
- Integration: the plant's RK4 against scipy's DOP853 (rtol 1e-12), and its order of
  convergence (error ratio ~16 per step halving).
- Speed model 'dynamic': V' and gamma' against a vector sum of the forces (lift normal to
  and drag along the AIR-relative velocity, thrust along the body axis, weight), in calm
  air and in a steady wind.

Airframe numbers: ftcbed.fdm.jsbsim.airframe.load_airframe (what both plants fly).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ftcbed.fdm.jsbsim.airframe import atmosphere_density_kgm3, load_airframe
from ftcbed.fdm.ideal import G0_MPS2, IdealParams, IdealPlant, dynamics, trim
from ftcbed.fdm.plant import CALM, Command, InitialCondition

AF = load_airframe()
RHO = atmosphere_density_kgm3(1000.0)
CASES = [(25.0, 0.0), (30.0, 0.0), (25.0, math.radians(3.0)), (20.0, math.radians(-2.0))]


def hand_short_period(v, gamma0):
    """The paper's model (1)-(3) at constant V, linearised by hand about trim.

    Variables (gamma, alpha, q), alpha = theta - gamma, thrust and elevator held:
        d gamma' = Z (alpha) + (g/V) sin(gamma0) (gamma)
        d alpha' = q - d gamma'
        d q'     = M_a alpha + M_q q
    with Z = (qbar S CLa + T0 cos a0)/(m V), M_a = qbar S c Cma / Iyy and the pitch
    damping M_q = qbar S c Cmq (c / (2 V)) / Iyy. Returns (A, wn, zeta) of the 2x2 block
    [alpha, q] (exact when gamma0 = 0: the gamma column then vanishes)."""
    a0, _, t0 = trim(AF, RHO, v, gamma0)
    qs = 0.5 * RHO * v * v * AF.wing_area_m2
    z = (qs * AF.CLalpha + t0 * math.cos(a0)) / (AF.mass_kg * v)
    gs = G0_MPS2 / v * math.sin(gamma0)
    m_a = qs * AF.chord_m * AF.Cmalpha / AF.iyy_kgm2
    m_q = qs * AF.chord_m * AF.Cmq * (AF.chord_m / (2.0 * v)) / AF.iyy_kgm2
    A = np.array([[gs, z, 0.0],
                  [-gs, -z, 1.0],
                  [0.0, m_a, m_q]])
    wn = math.sqrt(-z * m_q - m_a)
    zeta = (z - m_q) / (2.0 * wn)
    return A, wn, zeta


def numeric_jacobian(v, gamma0, h=1e-6):
    """Central-difference Jacobian of ftcbed.fdm.ideal.dynamics in (gamma, alpha, q) at trim."""
    a0, de0, t0 = trim(AF, RHO, v, gamma0)
    p = IdealParams(AF, RHO, "constant")
    u = (de0, t0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    def f(y):  # y = (gamma, alpha, q) -> (gamma', alpha', q')
        g, a, q = y
        xd = dynamics(0.0, (g, g + a, q, v, 0.0, 1000.0), u, p)
        return np.array([xd[0], xd[1] - xd[0], xd[2]])

    y0 = np.array([gamma0, a0, 0.0])
    J = np.empty((3, 3))
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        J[:, j] = (f(y0 + e) - f(y0 - e)) / (2 * h)
    return J


@pytest.mark.parametrize("v, gamma0", CASES)
def test_short_period_matches_hand_linearisation(v, gamma0):
    """Jacobian of ftcbed.fdm.ideal.dynamics equals the hand linearisation entry by entry and in
    its eigenvalues. Central differences at h = 1e-6: truncation h^2 |f'''| / 6 ~ 1e-11,
    round-off ~1e-16 / 1e-6 = 1e-10 (relative to entries O(1..10)); measured max
    |J - A| 2.7e-11 .. 1.8e-10 (entries up to 17.5). Tolerance 1e-7 absolute, 1e-7
    relative on wn and zeta. At 25 m/s level: wn = 3.608 rad/s, zeta = 0.3355 (pitch
    damping M_q = -0.437 1/s). Mutant M2 (c/(2V) -> c/V in the pitch damping) doubles
    M_q: J[2, 2] = -0.875 against -0.437, zeta 0.3355 -> 0.38."""
    A, wn, zeta = hand_short_period(v, gamma0)
    J = numeric_jacobian(v, gamma0)
    np.testing.assert_allclose(J, A, atol=1e-7, rtol=0)
    ev = np.linalg.eigvals(J)
    sp = ev[np.abs(ev.imag) > 1e-9]                  # the complex pair: the short period
    assert sp.size == 2
    wn_num = abs(sp[0])
    zeta_num = -sp[0].real / wn_num
    if gamma0 == 0.0:   # gamma decouples exactly: the 2x2 closed form holds
        assert wn_num == pytest.approx(wn, rel=1e-7)
        assert zeta_num == pytest.approx(zeta, rel=1e-7)
    else:               # (g/V) sin(gamma0) couples gamma weakly: compare to the hand 3x3
        ev_h = np.sort_complex(np.linalg.eigvals(A))
        np.testing.assert_allclose(np.sort_complex(ev), ev_h, rtol=1e-7, atol=1e-9)
        assert wn_num == pytest.approx(wn, rel=0.02)   # and near the 2x2 (coupling < 2 %)


def test_short_period_numbers_at_the_reference_point():
    """The reference point (25 m/s, level, 1000 m) in numbers, so that a change of the
    airframe or of the model shows here first: wn and zeta of the short period measured
    3.6082 rad/s and 0.33554 (hand formulas). Tolerance 1e-4 relative (the trim alpha and
    thrust enter through Z = (qbar S CLa + T cos a)/(m V))."""
    _, wn, zeta = hand_short_period(25.0, 0.0)
    assert wn == pytest.approx(3.6082, rel=1e-4)
    assert zeta == pytest.approx(0.33554, rel=1e-4)
    # the pitch damping alone: qbar S c^2 Cmq / (2 V Iyy), a number from table E.2
    qs = 0.5 * RHO * 25.0 ** 2 * AF.wing_area_m2
    m_q = qs * AF.chord_m ** 2 * AF.Cmq / (2 * 25.0 * AF.iyy_kgm2)
    J = numeric_jacobian(25.0, 0.0)
    assert J[2, 2] == pytest.approx(m_q, rel=1e-8)


def test_pitch_damping_uses_half_chord_over_v_and_the_gust_rate():
    """dq'/dq = qbar S c Cmq (c/(2 V_air)) / Iyy exactly at another airspeed, and the
    pitch-rate gust enters as q - q_g (dq'/dq_g = -dq'/dq): the aerodynamics see the body
    rate relative to the air."""
    v = 31.0
    a0, de0, t0 = trim(AF, RHO, v, 0.0)
    p = IdealParams(AF, RHO, "constant")
    x = (0.0, a0, 0.0, v, 0.0, 1000.0)
    h = 1e-5

    def qdot(q, qg):
        return dynamics(0.0, (x[0], x[1], q, v, 0.0, 1000.0),
                        (de0, t0, 0.0, 0.0, qg, 0.0, 0.0, 0.0), p)[2]

    dq = (qdot(h, 0.0) - qdot(-h, 0.0)) / (2 * h)
    dqg = (qdot(0.0, h) - qdot(0.0, -h)) / (2 * h)
    qs = 0.5 * RHO * v * v * AF.wing_area_m2
    expect = qs * AF.chord_m * AF.Cmq * AF.chord_m / (2.0 * v) / AF.iyy_kgm2
    assert dq == pytest.approx(expect, rel=1e-8)
    assert dqg == pytest.approx(-expect, rel=1e-8)


# ------------------------------------------------------------------------ trim

@pytest.mark.parametrize("v, gamma0", CASES)
def test_trim_balances_forces_and_moment_by_hand(v, gamma0):
    """ftcbed.fdm.ideal.trim against the balances written out here: normal to the path
    qbar S CL + T sin a = m g cos(gamma), along it T cos a = D + m g sin(gamma) with
    D = qbar S (CDp + CL^2/(pi e AR)), and Cm = 0. Residuals measured <= 3e-14 N
    (forces ~130 N): tolerance 1e-9 N and 1e-12 on Cm."""
    a, de, t = trim(AF, RHO, v, gamma0)
    qs = 0.5 * RHO * v * v * AF.wing_area_m2
    cl = AF.CL0 + AF.CLalpha * a
    ar = AF.span_m ** 2 / AF.wing_area_m2
    drag = qs * (AF.CDp + cl * cl / (math.pi * AF.oswald * ar))
    w = AF.mass_kg * G0_MPS2
    assert abs(qs * cl + t * math.sin(a) - w * math.cos(gamma0)) < 1e-9
    assert abs(t * math.cos(a) - drag - w * math.sin(gamma0)) < 1e-9
    assert abs(AF.Cm0 + AF.Cmalpha * a + AF.Cmde * de) < 1e-12
    assert 0.0 < t < AF.thrust_max_n and 0.0 < a < math.radians(15.0)


@pytest.mark.parametrize("speed_model", ["constant", "dynamic"])
@pytest.mark.parametrize("v, gamma0", CASES)
def test_trim_is_an_equilibrium_of_the_dynamics(v, gamma0, speed_model):
    """At the trim state with the trim elevator and thrust, gamma', theta', q' (and V' with
    the drag polar of 'dynamic') are below 1e-9 (measured <= 1.2e-16)."""
    a, de, t = trim(AF, RHO, v, gamma0)
    p = IdealParams(AF, RHO, speed_model)
    xd = dynamics(0.0, (gamma0, gamma0 + a, 0.0, v, 0.0, 1000.0),
                  (de, t, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), p)
    assert max(abs(xd[0]), abs(xd[1]), abs(xd[2]), abs(xd[3])) < 1e-9
    assert xd[4] == pytest.approx(v * math.cos(gamma0), rel=1e-15)
    assert xd[5] == pytest.approx(v * math.sin(gamma0), rel=1e-15, abs=1e-15)


@pytest.mark.parametrize("speed_model", ["constant", "dynamic"])
def test_trimmed_plant_stays_trimmed(speed_model):
    """IdealPlant started trimmed and held at its trim command: after 2 s (2000 RK4 steps)
    gamma, alpha, q and V have moved less than 1e-9 (measured ~1e-13)."""
    plant = IdealPlant(sim_rate_hz=1000.0, speed_model=speed_model)
    o0 = plant.reset(InitialCondition(gamma_rad=math.radians(2.0)), 0)
    cmd = plant.trim_command()
    for _ in range(1999):
        plant.advance(cmd, CALM)
    o = plant.step(cmd, CALM)
    assert o.t_s == pytest.approx(2.0)
    for k in ("gamma_rad", "alpha_rad", "q_rad_s", "airspeed_mps", "theta_rad"):
        assert abs(getattr(o, k) - getattr(o0, k)) < 1e-9, k


# ------------------------------------------------------------------------ RK4

def _open_loop(rate_hz, t_end=1.0, speed_model="constant"):
    """IdealPlant from trim, elevator trim + 2 deg held (excites the short period)."""
    plant = IdealPlant(sim_rate_hz=rate_hz, speed_model=speed_model)
    plant.reset(InitialCondition(), 0)
    tc = plant.trim_command()
    cmd = Command(tc.elevator_cmd_rad + math.radians(2.0), tc.throttle_cmd)
    for _ in range(int(round(t_end * rate_hz))):
        plant.advance(cmd, CALM)
    return np.array(plant.x), plant


def _reference(plant, t_end=1.0):
    """The same open-loop flight by scipy's DOP853 (rtol 1e-13) on ftcbed.fdm.ideal.dynamics."""
    p = plant.params
    u = (plant._de, plant._thrust, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    tc = plant.trim_command()
    ic = InitialCondition()
    a0 = trim(AF, p.rho_kgm3, ic.airspeed_mps, ic.gamma_rad)[0]
    x0 = (0.0, a0, 0.0, ic.airspeed_mps, 0.0, ic.altitude_m)
    assert u[0] == pytest.approx(tc.elevator_cmd_rad + math.radians(2.0))
    sol = solve_ivp(lambda t, x: dynamics(t, tuple(x), u, p), (0.0, t_end), x0,
                    method="DOP853", rtol=1e-13, atol=1e-14)
    assert sol.success
    return sol.y[:, -1]


@pytest.mark.parametrize("speed_model", ["constant", "dynamic"])
def test_rk4_fourth_order_against_dop853(speed_model):
    """Global error at t = 1 s (gamma, theta, q, V) against DOP853 at 50, 100, 200 Hz:
    each halving of the step divides it by 2^4 = 16 for a 4th-order method. Measured
    errors 9.2e-9, 5.8e-10, 3.6e-11 (constant), ratios 15.9-16.0 for both speed models;
    the reference's own error is ~1e-13 (at 1 kHz the RK4 error, 5.6e-13, already meets
    it, so finer steps are not used). Asserted 14 < ratio < 18, and the 100 Hz error
    below 1e-8 (a 2nd-order integrator would give ~1e-5 and ratio 4)."""
    errs = []
    ref = None
    for rate in (50.0, 100.0, 200.0):
        x, plant = _open_loop(rate, speed_model=speed_model)
        if ref is None:
            ref = _reference(plant)
        errs.append(np.max(np.abs(x[:4] - ref[:4])))
    assert errs[1] < 1e-8
    for e_coarse, e_fine in zip(errs[:-1], errs[1:]):
        assert 14.0 < e_coarse / e_fine < 18.0, errs
    # the response is not trivial: 2 deg of elevator moves q by degrees per second
    assert abs(ref[2]) > math.radians(0.5)


# ------------------------------------------------------------------------ speed model

def force_balance(x, de, thrust, wind_x, wind_up, drag_on):
    """(gamma', V') from the vector sum of the forces in the vertical plane (x forward
    along track, z up): lift qbar S CL normal to the air-relative velocity (rotated +90
    deg), drag qbar S CD against it, thrust along the body axis (angle theta), weight
    -m g. gamma' = a . n / V, V' = a . e with e, n the unit vectors along and normal to
    the inertial velocity. Written without any function of ftcbed.fdm.ideal."""
    gamma, theta, q, v = x[:4]
    vel = np.array([v * math.cos(gamma), v * math.sin(gamma)])
    air = vel - np.array([wind_x, wind_up])
    va = float(np.hypot(*air))
    ea = air / va
    alpha = theta - math.atan2(air[1], air[0])
    qs = 0.5 * RHO * va * va * AF.wing_area_m2
    cl = AF.CL0 + AF.CLalpha * alpha
    cd = AF.CDp + cl * cl / (math.pi * AF.oswald * AF.span_m ** 2 / AF.wing_area_m2)
    lift = qs * cl * np.array([-ea[1], ea[0]])
    drag = -qs * cd * ea if drag_on else np.zeros(2)
    thr = thrust * np.array([math.cos(theta), math.sin(theta)])
    weight = np.array([0.0, -AF.mass_kg * G0_MPS2])
    acc = (lift + drag + thr + weight) / AF.mass_kg
    e = vel / v
    n = np.array([-e[1], e[0]])
    return float(acc @ n) / v, float(acc @ e)


@pytest.mark.parametrize("wind_x, wind_up", [(0.0, 0.0), (-5.0, 0.0), (4.0, 0.0),
                                             (0.0, 1.5), (-3.0, -2.0)])
def test_dynamic_speed_equation_against_force_balance(wind_x, wind_up):
    """speed_model 'dynamic' off trim (gamma 3 deg, theta 10 deg, V 27 m/s, 40 N thrust):
    V' = (T cos a - D)/m - g sin(gamma) in calm air, and in a steady wind (head-, tail-,
    up-, downdraft) the force-balance projection above. Same double arithmetic up to the
    order of operations: measured agreement 1e-15; tolerance 1e-12 m/s^2 and rad/s.
    'constant' keeps V' = 0 and leaves drag out of gamma' (the paper's model)."""
    x = (math.radians(3.0), math.radians(10.0), 0.05, 27.0, 0.0, 1000.0)
    de, thrust = -0.1, 40.0
    u = (de, thrust, wind_x, wind_up, 0.0, 0.0, 0.0, 0.0)
    xd = dynamics(0.0, x, u, IdealParams(AF, RHO, "dynamic"))
    gd, vd = force_balance(x, de, thrust, wind_x, wind_up, drag_on=True)
    assert xd[3] == pytest.approx(vd, abs=1e-12)
    assert xd[0] == pytest.approx(gd, abs=1e-12)
    xc = dynamics(0.0, x, u, IdealParams(AF, RHO, "constant"))
    assert xc[3] == 0.0
    gd_c, _ = force_balance(x, de, thrust, wind_x, wind_up, drag_on=False)
    assert xc[0] == pytest.approx(gd_c, abs=1e-12)
    if wind_x == wind_up == 0.0:    # the plain textbook form in calm air
        a = x[1] - x[0]
        qs = 0.5 * RHO * 27.0 ** 2 * AF.wing_area_m2
        cl = AF.CL0 + AF.CLalpha * a
        d = qs * (AF.CDp + cl ** 2 / (math.pi * AF.oswald * AF.aspect_ratio))
        hand = (thrust * math.cos(a) - d) / AF.mass_kg - G0_MPS2 * math.sin(x[0])
        assert xd[3] == pytest.approx(hand, abs=1e-12)
        assert abs(hand) > 0.5            # far from equilibrium: the check has teeth


def test_dynamic_speed_model_loses_speed_in_a_held_climb():
    """Physics of the speed equation in flight: from level trim at 25 m/s, with the trim
    throttle held and the nose raised (elevator -3 deg from trim), the dynamic model
    climbs and bleeds airspeed (energy: thrust fixed, more potential energy), while the
    constant model keeps V = 25 m/s exactly. Measured after 3 s: V 20.86 m/s, +9.4 m."""
    def fly(speed_model):
        plant = IdealPlant(sim_rate_hz=200.0, speed_model=speed_model)
        plant.reset(InitialCondition(), 0)
        tc = plant.trim_command()
        cmd = Command(tc.elevator_cmd_rad - math.radians(3.0), tc.throttle_cmd)
        for _ in range(599):
            plant.advance(cmd, CALM)
        return plant.step(cmd, CALM)
    od, oc = fly("dynamic"), fly("constant")
    assert oc.airspeed_mps == 25.0
    assert od.airspeed_mps < 24.5
    assert od.altitude_m > 1000.5


@pytest.mark.parametrize("speed_model", ["constant", "dynamic"])
def test_rk4_positions_against_dop853(speed_model):
    """North and altitude (m), integrated by the same RK4 step as the attitude states,
    against DOP853 at t = 1 s at 100 Hz: north' = V cos(gamma), h' = V sin(gamma) of the
    reference. Measured errors 2e-10 m (north) and 2e-9 m (altitude) of 25 m flown; asserted < 1e-7 m (an
    integrator that mixed the two rates would be metres off)."""
    x, plant = _open_loop(100.0, speed_model=speed_model)
    ref = _reference(plant)
    assert ref[4] > 20.0 and abs(ref[5] - InitialCondition().altitude_m) > 1e-3
    np.testing.assert_allclose(x[4:], ref[4:], rtol=0.0, atol=1e-7)
