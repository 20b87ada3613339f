"""The JSBSim plant: trim, open-loop hold, short period, faults inside JSBSim's FCS,
property-name checking, determinism, d_true recovery."""
from __future__ import annotations

import math
import os

import numpy as np
import pytest
from scipy.optimize import brentq, curve_fit

os.environ.setdefault("JSBSIM_DEBUG", "0")

from ftcbed.fdm.jsbsim.airframe import G0_MPS2, atmosphere_density_kgm3, load_airframe  # noqa: E402
from ftcbed.fdm.jsbsim.plant import PROPERTIES, JSBSimPlant  # noqa: E402
from ftcbed.fdm.plant import (CALM, NOMINAL, Command, FaultState, InitialCondition,  # noqa: E402
                       Observation, Plant, PlantError, WindSample)

IC = InitialCondition(altitude_m=1000.0, airspeed_mps=25.0)


@pytest.fixture(scope="module")
def plant():
    return JSBSimPlant()


def _fly(plant, n, cmd=None, wind=CALM):
    cmd = cmd or plant.trim_command()
    return [plant.step(cmd, wind) for _ in range(n)]


def _analytic_trim(af, rho, v, gamma, with_clde):
    """Level/climbing trim of L + T sin a = m g cos(gamma), T cos a = D + m g sin(gamma),
    Cm = 0 (q = 0) with the Airframe numbers; the drag polar gives T."""
    qs = 0.5 * rho * v * v * af.wing_area_m2
    w = af.mass_kg * G0_MPS2

    def de_of(a):
        return -(af.Cm0 + af.Cmalpha * a) / af.Cmde

    def t_of(a):
        drag = qs * (af.CDp + (af.CL0 + af.CLalpha * a) ** 2 / (math.pi * af.oswald * af.aspect_ratio))
        return (drag + w * math.sin(gamma)) / math.cos(a)

    def res(a):
        cl = af.CL0 + af.CLalpha * a + (af.CLde * de_of(a) if with_clde else 0.0)
        return cl * qs - (w * math.cos(gamma) - t_of(a) * math.sin(a))

    a = brentq(res, -0.2, 0.4, xtol=1e-14)
    return a, de_of(a), t_of(a) / af.thrust_max_n


def test_is_a_plant(plant):
    assert isinstance(plant, Plant)
    assert plant.dt_s == 1.0 / 120.0


def test_trim_matches_the_analytic_trim(plant):
    """(b) Trim at 25 m/s, 1000 m. The paper's model (C_L = CL0 + CLalpha a, no CLde) needs
    ~0.74 deg more alpha than JSBSim, because JSBSim's lift also has CLde*de = -0.36 x
    (-0.126 rad) = +0.045, and hence a ~0.56 deg less negative elevator (Cm = 0 along
    de = -(Cm0 + Cmalpha a)/Cmde): tolerance 1 deg (alpha) and 0.8 deg (elevator), with the
    sign checked. The same analytic trim WITH CLde, the drag polar, the thrust on the body
    x axis through the CG and g0 matches JSBSim to 0.01 deg (what is left: JSBSim's
    WGS84 gravity minus the Earth's centrifugal term vs g0, ~1e-3 deg) and the throttle to
    1e-4."""
    obs = plant.reset(IC, 0)
    tc = plant.trim_command()
    af = load_airframe()
    rho = atmosphere_density_kgm3(IC.altitude_m)
    assert obs.rho_kgm3 == rho
    assert obs.airspeed_mps == pytest.approx(25.0, abs=1e-9)
    assert obs.altitude_m == pytest.approx(1000.0, abs=1e-6)
    assert abs(obs.gamma_rad) < 1e-9 and abs(obs.q_rad_s) < 1e-12
    # the trim elevator is the surface position at trim, and (nominal faults) the command
    assert tc.elevator_cmd_rad == obs.elevator_rad
    assert obs.extra["elevator_cmd_rad"] == tc.elevator_cmd_rad
    assert obs.throttle == tc.throttle_cmd
    a_p, de_p, _ = _analytic_trim(af, rho, 25.0, 0.0, with_clde=False)
    a_f, de_f, thr_f = _analytic_trim(af, rho, 25.0, 0.0, with_clde=True)
    d = math.degrees
    assert 0.0 < d(a_p - obs.alpha_rad) < 1.0
    assert 0.0 < d(tc.elevator_cmd_rad - de_p) < 0.8
    assert d(obs.alpha_rad) == pytest.approx(d(a_f), abs=0.01)
    assert d(tc.elevator_cmd_rad) == pytest.approx(d(de_f), abs=0.01)
    assert tc.throttle_cmd == pytest.approx(thr_f, abs=1e-4)
    # engine sizing: trim throttle near mid-range, a 5 deg climb reachable
    assert 0.3 < tc.throttle_cmd < 0.6
    plant.reset(InitialCondition(gamma_rad=math.radians(5.0)), 0)
    assert plant.trim_command().throttle_cmd < 0.9


def test_open_loop_from_trim_holds_altitude(plant):
    """(b) 30 s open loop at the trim command: altitude within 0.01 m, airspeed within
    0.01 m/s (measured: ~2 mm; what moves it is the Earth's rotation, which JSBSim
    models and the trim ignores), wings level within 0.01 rad thanks to the lateral hold,
    and the ground track straight north."""
    obs0 = plant.reset(IC, 0)
    obs = _fly(plant, int(30.0 / plant.dt_s))
    h = np.array([o.altitude_m for o in obs])
    assert np.abs(h - obs0.altitude_m).max() < 0.01
    assert abs(obs[-1].airspeed_mps - 25.0) < 0.01
    assert max(abs(o.phi_rad) for o in obs) < 0.01
    assert obs[-1].t_s == pytest.approx(30.0, abs=1e-9)
    assert obs[-1].north_m == pytest.approx(750.0, abs=1.0)
    assert abs(obs[-1].east_m) < 1.0
    assert obs[-1].groundspeed_mps == pytest.approx(25.0, abs=0.01)


def test_x0_zero_start(plant):
    """ic.trim False: the paper's x(0) = 0 (gamma = alpha = theta = q = 0) at the trim
    speed and height, with the trimmed elevator and throttle already applied (exact)."""
    obs = plant.reset(InitialCondition(trim=False), 0)
    tc = plant.trim_command()
    for v in (obs.gamma_rad, obs.alpha_rad, obs.theta_rad, obs.q_rad_s):
        assert abs(v) < 1e-12
    assert obs.airspeed_mps == pytest.approx(25.0, abs=1e-9)
    assert obs.elevator_rad == tc.elevator_cmd_rad and obs.throttle == tc.throttle_cmd
    o = _fly(plant, 12)
    assert o[-1].elevator_rad == tc.elevator_cmd_rad
    assert o[-1].alpha_rad > 0.0  # recovering towards the trim alpha


def test_short_period_matches_the_linearised_ideal_model(plant):
    """(c) Elevator doublet (+-1 deg, 0.5 s each) from trim; fit q(t) over 4 s of free
    response to A e^(-s t) cos(wd t + ph) + c0 + c1 t (the linear part absorbs the slow
    phugoid). The paper's model linearised at the trim (constant V) has the short period
      A = [[-Z_a, 1], [M_a, M_q]],  Z_a = (qS CLalpha + T)/(m V),
      M_a = qS c Cmalpha / Iyy,  M_q = qS c Cmq c/(2V) / Iyy.
    Measured: wn 3.625 vs 3.608 rad/s, zeta 0.325 vs 0.335. Tolerance 2 % on wn and 0.02
    on zeta: JSBSim has the speed degree of freedom and the drag (phugoid coupling) the
    ideal model lacks."""
    obs0 = plant.reset(IC, 0)
    tc = plant.trim_command()
    dt = plant.dt_s
    amp = math.radians(1.0)
    t, q = [], []
    for k in range(int(5.0 / dt)):
        tk = k * dt
        de = tc.elevator_cmd_rad + (amp if tk < 0.5 else (-amp if tk < 1.0 else 0.0))
        o = plant.step(Command(de, tc.throttle_cmd), CALM)
        t.append(o.t_s)
        q.append(o.q_rad_s)
    t, q = np.array(t), np.array(q)
    m = (t > 1.05) & (t < 5.0)
    tt = t[m] - t[m][0]

    def model(x, a, s, w, ph, c0, c1):
        return a * np.exp(-s * x) * np.cos(w * x + ph) + c0 + c1 * x

    p, _ = curve_fit(model, tt, q[m], p0=[0.05, 1.0, 3.0, 0.0, 0.0, 0.0])
    s, wd = p[1], abs(p[2])
    wn_j, z_j = math.hypot(s, wd), s / math.hypot(s, wd)

    af = load_airframe()
    v = obs0.airspeed_mps
    qs = 0.5 * obs0.rho_kgm3 * v * v * af.wing_area_m2
    za = (qs * af.CLalpha + obs0.thrust_n) / (af.mass_kg * v)
    ma = qs * af.chord_m * af.Cmalpha / af.iyy_kgm2
    mq = qs * af.chord_m * af.Cmq * af.chord_m / (2 * v) / af.iyy_kgm2
    ev = np.linalg.eigvals(np.array([[-za, 1.0], [ma, mq]]))
    assert np.iscomplex(ev[0])
    wn_i = abs(ev[0])
    z_i = -ev[0].real / wn_i
    assert wn_j == pytest.approx(wn_i, rel=0.02)
    assert z_j == pytest.approx(z_i, abs=0.02)


def _actuator_reference(af, dt, u_in, x0, rate_scale=1.0):
    """JSBSim's FGActuator, re-done: Tustin lag C/(s+C), C = 1/tau, then the rate limit,
    then the position clip; all states start at x0 (trim)."""
    lam = 1.0 / af.elevator_tau_s
    ca = dt * lam / (2.0 + dt * lam)
    cb = (2.0 - dt * lam) / (2.0 + dt * lam)
    pin = plag = prl = x0
    rate = af.elevator_rate_max_rad_s * rate_scale
    out = []
    for u in u_in:
        lag = ca * (u + pin) + cb * plag
        pin, plag = u, lag
        y = lag
        if y - prl > dt * rate:
            y = prl + rate * dt
        if y - prl < -dt * rate:
            y = prl - rate * dt
        prl = y
        out.append(min(max(y, af.elevator_min_rad), af.elevator_max_rad))
    return np.array(out)


def test_effectiveness_and_bias_inside_jsbsim(plant):
    """(d) p1 = 0.7, b = 0.07 rad: the surface follows JSBSim's actuator driven by
    0.7 u0 + 0.07 at every step (lag + rate limit; reference re-computed here, tolerance
    1e-12 rad: the same arithmetic), settles to 0.7 u0 + 0.07 (1e-12 rad), and the
    pitching moment follows it: q' - f3 = g3 * surface, i.e. d3 = g3 (surface - u0)
    (tolerance 1e-6 rad/s^2; only the tiny Earth-rate body rates p, r enter q')."""
    plant.reset(IC, 0)
    tc = plant.trim_command()
    af = load_airframe()
    fault = FaultState(elevator_effectiveness=0.7, elevator_bias_rad=0.07)
    plant.apply_faults(fault)
    n = int(1.5 / plant.dt_s)
    obs = _fly(plant, n)
    u0 = tc.elevator_cmd_rad
    target = 0.7 * u0 + 0.07
    ref = _actuator_reference(af, plant.dt_s, [target] * n, u0)
    pos = np.array([o.elevator_rad for o in obs])
    assert np.abs(pos - ref).max() < 1e-12
    # the rate limit is never exceeded (the lag alone may stay below it)
    assert np.abs(np.diff(pos)).max() <= af.elevator_rate_max_rad_s * plant.dt_s * (1 + 1e-9)
    assert abs(pos[-1] - target) < 1e-12
    for o in obs:
        assert o.extra["elevator_faulted_cmd_rad"] == target
        v = o.airspeed_mps
        g3 = 0.5 * o.rho_kgm3 * v * v * af.wing_area_m2 * af.chord_m * af.Cmde / af.iyy_kgm2
        assert o.d_true[2] == pytest.approx(g3 * (o.elevator_rad - u0), abs=1e-6)
    # back to nominal: the surface returns to the command
    plant.apply_faults(NOMINAL)
    obs = _fly(plant, n)
    assert abs(obs[-1].elevator_rad - u0) < 1e-12


def test_stuck_hardover_zero_and_rate_scale(plant):
    """(d) JSBSim's built-in actuator malfunctions. Stuck: the surface stays exactly where
    it was while the command moves 5 deg. Hardover +1/-1: the surface runs (rate limited,
    then through the lag's tail) to the position limit of that sign (1e-12 rad after 1.5 s = 30 lag
    time constants). Zero: floats to 0 (1e-12 rad). Rate scale 0.1:
    the surface slews at exactly 0.1 x the rate limit (1e-9 relative)."""
    af = load_airframe()
    dt = plant.dt_s
    plant.reset(IC, 0)
    tc = plant.trim_command()
    _fly(plant, 5)
    held = plant.step(tc, CALM).elevator_rad
    plant.apply_faults(FaultState(elevator_stuck=True))
    moved = Command(tc.elevator_cmd_rad + math.radians(5.0), tc.throttle_cmd)
    assert all(o.elevator_rad == held for o in _fly(plant, 60, moved))
    for sign, limit in ((1, af.elevator_max_rad), (-1, af.elevator_min_rad)):
        plant.reset(IC, 0)
        plant.apply_faults(FaultState(elevator_hardover=sign))
        obs = _fly(plant, 180)
        assert abs(obs[-1].elevator_rad - limit) < 1e-12
        assert all(abs(o.elevator_rad) <= abs(limit) for o in obs)
        assert abs(obs[1].elevator_rad - obs[0].elevator_rad) <= af.elevator_rate_max_rad_s * dt * (1 + 1e-9)
    plant.reset(IC, 0)
    plant.apply_faults(FaultState(elevator_zero=True))
    assert abs(_fly(plant, 180)[-1].elevator_rad) < 1e-12
    plant.reset(IC, 0)
    plant.apply_faults(FaultState(elevator_rate_limit_scale=0.1))
    pos = np.array([o.elevator_rad for o in _fly(plant, 24, moved)])
    np.testing.assert_allclose(np.diff(pos), 0.1 * af.elevator_rate_max_rad_s * dt, rtol=1e-9)


def test_throttle_faults(plant):
    """Throttle effectiveness 0.5 and bias 0.1: applied = 0.5 cmd + 0.1 exactly (no throttle
    dynamics), thrust = applied x thrust_max (1e-12 relative); stuck holds it exactly."""
    af = load_airframe()
    plant.reset(IC, 0)
    tc = plant.trim_command()
    plant.apply_faults(FaultState(throttle_effectiveness=0.5, throttle_bias=0.1))
    o = plant.step(tc, CALM)
    assert o.throttle == 0.5 * tc.throttle_cmd + 0.1
    assert o.thrust_n == pytest.approx(o.throttle * af.thrust_max_n, rel=1e-12)
    plant.apply_faults(FaultState(throttle_stuck=True))
    o2 = plant.step(Command(tc.elevator_cmd_rad, 1.0), CALM)
    assert o2.throttle == o.throttle
    plant.apply_faults(NOMINAL)
    assert plant.step(Command(tc.elevator_cmd_rad, 1.7), CALM).throttle == 1.0  # clipped


def test_misspelled_property_raises_plant_error():
    """(e) A name JSBSim does not know fails loudly at construction, naming it."""
    class Bad(JSBSimPlant):
        @classmethod
        def property_map(cls):
            return dict(PROPERTIES, q="velocities/q-rad_sc")

    with pytest.raises(PlantError, match="velocities/q-rad_sc"):
        Bad()
    with pytest.raises(PlantError):
        JSBSimPlant(native_turbulence={"type": "karman", "severity": 3, "w20_mps": 5.0})
    with pytest.raises(PlantError):
        JSBSimPlant(sim_rate_hz=0.0)


def test_trim_failure_is_a_plant_error(plant):
    with pytest.raises(PlantError, match="trim"):
        plant.reset(InitialCondition(gamma_rad=math.radians(15.0)), 0)


def test_determinism_with_native_turbulence():
    """(f) Two resets + runs with the same seed are bit-identical (every observation
    field), with JSBSim's Milspec turbulence on; another seed gives another wind. The
    turbulence is on (after the trim) and reported as the wind JSBSim applies."""
    p = JSBSimPlant(native_turbulence={"type": "milspec", "severity": 3, "w20_mps": 7.6})

    def run(seed):
        obs = [p.reset(IC, seed)]
        tc = p.trim_command()
        obs += [p.step(tc, WindSample(wind_ned_mps=(1.0, -0.5, 0.2))) for _ in range(360)]
        return np.array([[o.t_s, o.gamma_rad, o.alpha_rad, o.q_rad_s, o.altitude_m,
                          o.elevator_rad, *o.d_true, *o.wind_ned_mps] for o in obs])

    a, b, c = run(11), run(11), run(12)
    assert np.array_equal(a, b)
    assert np.abs(a[0, -3:]).max() < 1e-9      # no turbulence during/at trim
    assert np.abs(a[1:, -3:] - c[1:, -3:]).max() > 0.1
    assert np.std(a[1:, -3:] - [1.0, -0.5, 0.2], axis=0).min() > 0.01


def test_wind_is_written_and_reported(plant):
    """The runner's wind goes into JSBSim's gust-* and acts in the same run(): a 2 m/s
    updraft raises alpha by atan(2/25) on that step (1e-6 rad: the state moves over one
    dt), and is reported back exactly (1e-12 m/s)."""
    obs0 = plant.reset(IC, 0)
    tc = plant.trim_command()
    o = plant.step(tc, WindSample(wind_ned_mps=(0.0, 0.0, -2.0)))
    assert o.wind_ned_mps == pytest.approx((0.0, 0.0, -2.0), abs=1e-12)
    assert o.alpha_rad - obs0.alpha_rad == pytest.approx(math.atan(2.0 / 25.0), abs=1e-6)
    o = plant.step(tc, WindSample(gust_pqr_rad_s=(0.0, 0.1, 0.0)))
    assert o.extra["q_aero_rad_s"] == pytest.approx(o.q_rad_s - 0.1, abs=1e-15)


def test_d_true_recovery_in_calm_air(plant):
    """d_true from JSBSim's own derivatives. In calm, wings-level flight alpha = theta -
    gamma, so d2 = alpha' + gamma' - q vanishes (tolerance 1e-6 rad/s: Earth-rate terms);
    d1 is the lift the paper's model lacks, qS CLde de/(mV) + T (sin a - a)/(mV)
    (tolerance 1e-4 rad/s: JSBSim's gravity minus centrifugal vs g0), and d3 = g3(de - u0)
    (the actuator lag; 1e-6 rad/s^2) during a doublet."""
    obs0 = plant.reset(IC, 0)
    tc = plant.trim_command()
    af = load_airframe()
    amp = math.radians(2.0)
    for k in range(240):
        de = tc.elevator_cmd_rad + (amp if k < 60 else (-amp if k < 120 else 0.0))
        o = plant.step(Command(de, tc.throttle_cmd), CALM)
        v = o.airspeed_mps
        qs = 0.5 * o.rho_kgm3 * v * v * af.wing_area_m2
        mv = af.mass_kg * v
        d1 = (qs * af.CLde * o.elevator_rad + o.thrust_n * (math.sin(o.alpha_rad) - o.alpha_rad)) / mv
        g3 = qs * af.chord_m * af.Cmde / af.iyy_kgm2
        assert abs(o.d_true[1]) < 1e-6
        assert o.d_true[0] == pytest.approx(d1, abs=1e-4)
        assert o.d_true[2] == pytest.approx(g3 * (o.elevator_rad - de), abs=1e-6)
    assert obs0.d_true[0] == pytest.approx(
        0.5 * obs0.rho_kgm3 * 625.0 * af.wing_area_m2 * af.CLde * obs0.elevator_rad
        / (af.mass_kg * 25.0), abs=2e-4)


def test_observation_units(plant):
    """SI observation: specific force ~ (T - D... , 0, -g cos) in body axes at trim,
    latitude/longitude at the start point, thrust = throttle x thrust_max."""
    obs = plant.reset(IC, 0)
    assert isinstance(obs, Observation)
    ax, ay, az = obs.accel_body_mps2
    assert az == pytest.approx(-G0_MPS2 * math.cos(obs.theta_rad), rel=0.01)
    assert abs(ay) < 1e-6
    assert obs.latitude_deg == pytest.approx(IC.latitude_deg, abs=1e-9)
    assert obs.longitude_deg == pytest.approx(IC.longitude_deg, abs=1e-9)
    assert obs.north_m == 0.0 and obs.east_m == 0.0
    assert obs.thrust_n == pytest.approx(obs.throttle * load_airframe().thrust_max_n, rel=1e-12)


def test_same_source_holds_in_flight(plant):
    """(a, in flight) Over a doublet in gusty air (vertical gust, pitch-rate gust), JSBSim's
    CL and Cm at EVERY step equal the Airframe formulas at the alpha, q - q_gust, V and
    surface of that step (1e-9 relative + 1e-12 absolute). Guards against stale inputs in
    the aerodynamic functions (JSBSim's own aero/ci2vel is one frame old there)."""
    af = load_airframe()
    plant.reset(IC, 0)
    tc = plant.trim_command()
    f = plant.fdm
    for k in range(120):
        de = tc.elevator_cmd_rad + (0.05 if k < 40 else (-0.05 if k < 80 else 0.0))
        wind = WindSample(wind_ned_mps=(0.0, 0.0, 1.5 * math.sin(0.2 * k)),
                          gust_pqr_rad_s=(0.0, 0.05 * math.cos(0.3 * k), 0.0))
        o = plant.step(Command(de, tc.throttle_cmd), wind)
        k_c = af.chord_m / (2.0 * o.airspeed_mps)
        qa = o.q_rad_s - wind.gust_pqr_rad_s[1]
        cl = af.CL0 + af.CLalpha * o.alpha_rad + af.CLq * k_c * qa + af.CLde * o.elevator_rad
        cm = af.Cm0 + af.Cmalpha * o.alpha_rad + af.Cmq * k_c * qa + af.Cmde * o.elevator_rad
        assert f["aero/ftcbed/CL"] == pytest.approx(cl, rel=1e-9, abs=1e-12)
        assert f["aero/ftcbed/Cm"] == pytest.approx(cm, rel=1e-9, abs=1e-12)


def test_lateral_hold_keeps_wings_level_and_heading(plant):
    """The plant's lateral pilot: flying east, a 3 m/s crosswind step from the south (air
    moving north: sideslip, dihedral roll) is held to |phi| < 5 deg, and after 20 s the aircraft is wings level (< 0.5 deg)
    on its heading (< 1 deg)."""
    ic = InitialCondition(heading_rad=math.radians(90.0))
    obs0 = plant.reset(ic, 0)
    assert obs0.psi_rad == pytest.approx(math.radians(90.0), abs=1e-9)
    obs = _fly(plant, int(20.0 / plant.dt_s), wind=WindSample(wind_ned_mps=(3.0, 0.0, 0.0)))
    assert max(abs(o.phi_rad) for o in obs) < math.radians(5.0)
    assert abs(obs[-1].phi_rad) < math.radians(0.5)
    assert abs(obs[-1].psi_rad - math.radians(90.0)) < math.radians(1.0)
    assert obs[-1].east_m == pytest.approx(25.0 * 20.0, rel=0.02)
    assert obs[-1].north_m == pytest.approx(3.0 * 20.0, abs=10.0)  # drifts with the air
    assert abs(obs[-1].altitude_m - 1000.0) < 5.0
