"""The third trim method: fly to equilibrium in time with a stabilising loop, then polish
(ftcbed.fdm.jsbsim.trim.march_trim). Issue 24, item 2 and its must-show case: an aircraft
whose engine only starts after steps, where JSBSim's trim and the least-squares trim fail."""
from __future__ import annotations

import math
import os
import shutil
import tempfile

import pytest

os.environ.setdefault("FTCBED_CACHE_DIR", tempfile.mkdtemp(prefix="ftcbed-test-cache-"))

from ftcbed.fdm.jsbsim import aircraft as acm  # noqa: E402
from ftcbed.fdm.jsbsim.airframe import c_stdout_silenced  # noqa: E402
from ftcbed.fdm.jsbsim.trim import (ACCEL_TOL_MPS2, MARCH_UDOT_TOL_MPS2,  # noqa: E402
                                    QDOT_TOL_RAD_S2, TrimError, solve_trim, trim_aircraft)

LATE_START = """<?xml version="1.0"?>
<system name="late start">
  <channel name="fuel after 2 s">
    <switch name="late/mixture">
      <default value="0"/>
      <test value="1"> simulation/sim-time-sec GE 2.0 </test>
      <output>fcs/mixture-pos-norm</output>
    </switch>
  </channel>
</system>
"""
V, H = 45.0, 1000.0


def _late_pa28(tmp_path):
    """JSBSim's pa28 whose mixture is 0 until 2 s of simulated time: in trim mode (time
    stands still) its engine makes no power; flown, it runs from 2 s on."""
    d = tmp_path / "latepa28"
    shutil.copytree(acm.BUNDLED_ROOT / "aircraft" / "pa28", d)
    (d / "pa28.xml").rename(d / "latepa28.xml")
    (d / "Systems").mkdir(exist_ok=True)
    (d / "Systems" / "late_start.xml").write_text(LATE_START)
    main = d / "latepa28.xml"
    main.write_text(main.read_text().replace(
        "</fdm_config>", '  <system file="late_start"/>\n</fdm_config>'))
    return d


def _trim(ac, fdm):
    with c_stdout_silenced():
        return trim_aircraft(fdm, V, H, 0.0, (ac.elevator.min_rad, ac.elevator.max_rad),
                             ac.alpha_max_rad)


def test_engine_that_starts_after_steps_trims_by_flying(tmp_path):
    ac = acm.resolve_aircraft(str(_late_pa28(tmp_path)))
    fdm = ac.new_fdm(1.0 / 120.0)
    # the two static methods fail: JSBSim's trim, then least squares (no throttle helps)
    with c_stdout_silenced():
        with pytest.raises(RuntimeError):
            fdm.do_trim(0)
        fdm.reset_to_initial_conditions(0)
        with pytest.raises(TrimError, match="no trim"):
            solve_trim(fdm, V, H, 0.0, (ac.elevator.min_rad, ac.elevator.max_rad),
                       ac.alpha_max_rad)
    fdm = ac.new_fdm(1.0 / 120.0)
    tp = _trim(ac, fdm)
    assert tp.method == "time-march"
    # the march's wings-level loop is gone: the lateral commands are left neutral
    assert fdm["fcs/aileron-cmd-norm"] == 0.0 and fdm["fcs/rudder-cmd-norm"] == 0.0
    r = tp.residual
    assert abs(r[0]) <= MARCH_UDOT_TOL_MPS2 and abs(r[1]) <= ACCEL_TOL_MPS2 \
        and abs(r[2]) <= QDOT_TOL_RAD_S2, r
    assert fdm["propulsion/engine/set-running"] == 1.0
    assert fdm["propulsion/engine/thrust-lbs"] > 100.0        # ~290 lbf at the trim
    assert fdm["fcs/mixture-pos-norm"] == 1.0
    # the same equilibrium as JSBSim's own trim of the unmodified pa28 (independent method)
    ref_ac = acm.resolve_aircraft("pa28")
    ref = _trim(ref_ac, ref_ac.new_fdm(1.0 / 120.0))
    assert ref.method == "jsbsim"
    assert abs(math.degrees(tp.alpha_rad - ref.alpha_rad)) < 0.1
    assert abs(math.degrees(tp.elevator_rad - ref.elevator_rad)) < 0.2
    assert abs(tp.throttle - ref.throttle) < 0.01


def test_a_ground_roll_is_no_trim():
    """The B17 (unsupercharged engines: no level flight at 75.9 m/s, 1000 m, full throttle)
    descends under the stabilising loop until it rolls on its wheels, where the accelerations
    settle (gamma 0, udot ~1e-4 m/s^2 at 42.8 m/s): that ground roll is not a trim. The loop
    stops at the first ground reaction and says so."""
    from ftcbed.fdm.jsbsim.trim import march_trim
    ac = acm.resolve_aircraft("B17")
    fdm = ac.new_fdm(1.0 / 120.0)
    with c_stdout_silenced(), pytest.raises(TrimError) as ei:
        march_trim(fdm, 75.9, H, 0.0, (ac.elevator.min_rad, ac.elevator.max_rad),
                   ac.alpha_max_rad, (0.0, 1.0), 0.0)
    msg = str(ei.value)
    assert "reached the ground" in msg and "throttle 1.000" in msg, msg
    # it stopped at the touchdown, not after the loop's 400 s: 1000 m lost well before
    t_s = float(msg.split("after ")[1].split(" s")[0])
    assert 30.0 < t_s < 300.0 and fdm["position/h-agl-ft"] < 30.0


def test_a_polish_off_in_wdot_alone_is_refused(monkeypatch):
    """march_trim takes the polished point only when udot, wdot and qdot all meet their
    tolerances: the pa28 marched to equilibrium (45 m/s, 1000 m, level), its polish shifted
    to settle 5e-3 m/s^2 off in wdot (5x ACCEL_TOL_MPS2; qdot still driven to 0, udot left
    inside MARCH_UDOT_TOL_MPS2) is a TrimError whose message states those residuals. Only
    the polish's target moves: the march, the acceptance and JSBSim are the real ones."""
    import scipy.optimize
    from ftcbed.fdm.jsbsim.trim import march_trim
    real = scipy.optimize.least_squares
    wdot_off_mps2 = 5e-3

    def settles_off_in_wdot(fun, x0, **kw):   # fun: (wdot, qdot) / their tolerances
        return real(lambda x: fun(x) - [wdot_off_mps2 / ACCEL_TOL_MPS2, 0.0], x0, **kw)

    monkeypatch.setattr(scipy.optimize, "least_squares", settles_off_in_wdot)
    ac = acm.resolve_aircraft("pa28")
    fdm = ac.new_fdm(1.0 / 120.0)
    with c_stdout_silenced(), pytest.raises(TrimError, match="polished residuals") as ei:
        march_trim(fdm, V, H, 0.0, (ac.elevator.min_rad, ac.elevator.max_rad), ac.alpha_max_rad,
                   (0.0, 1.0), 0.0)
    msg = str(ei.value)
    udot, wdot, qdot = (float(msg.split(f"{k} ")[-1].split(" ")[0])
                        for k in ("udot", "wdot", "qdot"))
    assert abs(udot) <= MARCH_UDOT_TOL_MPS2, msg
    assert wdot == pytest.approx(wdot_off_mps2, rel=1e-2), msg
    assert abs(qdot) <= 1e-2 * QDOT_TOL_RAD_S2, msg


@pytest.mark.parametrize("travel_rad, start_rad", [((0.0, 0.34), 0.0), ((-0.34, 0.0), 0.0),
                                                    ((0.05, 0.35), 0.2)])
def test_march_starts_at_zero_elevator_when_the_travel_holds_it(monkeypatch, travel_rad,
                                                                start_rad):
    """The march's starting elevator is 0 rad whenever the travel holds 0, limits included
    (a travel from exactly 0 rad starts at 0, not mid-travel), mid-travel otherwise: the
    elevator at which the march measures the c172x's control power (50 m/s, 1000 m), the
    march stopped there. Flown from that travel (0, 0.34) the c172x's march does not settle
    in 400 s from either start (docs/testing.md, the trim verdicts)."""
    from ftcbed.fdm.jsbsim import trim as T
    seen = []

    class Stop(Exception):
        pass

    def record(fdm, airspeed_mps, altitude_m, gamma_rad, alpha_rad, de_rad, *rest):
        seen.append(de_rad)
        raise Stop

    monkeypatch.setattr(T, "_control_power", record)
    ac = acm.resolve_aircraft("c172x")
    with c_stdout_silenced(), pytest.raises(Stop):
        T.march_trim(ac.new_fdm(1.0 / 120.0), 50.0, H, 0.0, travel_rad, ac.alpha_max_rad,
                     (0.0, 1.0), 0.0)
    assert seen == [pytest.approx(start_rad, abs=1e-15)]


def test_an_altitude_error_closes_at_one_over_20_s():
    """The march's altitude loop (docs/aircraft.md: the altitude error closes through the
    flight path at 1/20 s): an aircraft that flies the flight-path command exactly
    (h' = V sin(gamma_cmd), a level reference at 1000 m) closes a 5 m altitude error as
    exp(-t / 20 s): its time constant from the response, ln(e(0) / e(t)) / t over 60 s
    (explicit Euler, 0.01 s), is 20 s to 0.5 % (the sine and the Euler step move it a
    little below 20 s: docs/testing.md, the trim row);
    on either side of the reference and at 30 and 90 m/s. A large error climbs at the
    command's limit, 0.05 rad."""
    from ftcbed.fdm.jsbsim.trim import flight_path_command_rad
    dt, n = 0.01, 6000
    for v_mps in (30.0, 90.0):
        for e0_m in (5.0, -5.0):
            h = 1000.0 - e0_m
            for _ in range(n):
                h += v_mps * math.sin(flight_path_command_rad(0.0, 1000.0 - h, v_mps)) * dt
            tau_s = n * dt / math.log(e0_m / (1000.0 - h))
            assert tau_s == pytest.approx(20.0, rel=5e-3), (v_mps, e0_m, tau_s)
    assert flight_path_command_rad(0.0, 500.0, 45.0) == 0.05
    assert flight_path_command_rad(0.0, -500.0, 45.0) == -0.05
    assert flight_path_command_rad(math.radians(3.0), 0.0, 45.0) == math.radians(3.0)


class _Watched:
    """A JSBSim exec whose reads (key, value) and writes ("=" + key, value) are logged in
    order, as the march makes them; everything else is the exec's own."""

    def __init__(self, fdm):
        self.__dict__.update(_fdm=fdm, reads=[])

    def __getattr__(self, name):
        return getattr(self._fdm, name)

    def __getitem__(self, key):
        v = self._fdm[key]
        self.reads.append((key, v))
        return v

    def __setitem__(self, key, value):
        self.reads.append(("=" + key, value))
        self._fdm[key] = value


def test_the_march_stops_when_its_settle_criteria_have_held_2_s():
    """The march stops at the first step at which udot (within 1e-3 m/s^2), wdot and qdot
    (within 10x their tolerances), the airspeed (within 0.01 m/s) and gamma (within
    0.005 deg) have held for MARCH_HOLD_S = 2 s (docs/aircraft.md): the criteria
    re-evaluated from what the loop read each step (airspeed and gamma before the step,
    the accelerations after it), the pa28 at 45 m/s, 1000 m, level; the loop's steps are
    exactly those up to that first step."""
    from ftcbed.fdm.jsbsim.trim import MARCH_HOLD_S, march_trim
    from ftcbed.fdm.units import FT_M
    ac = acm.resolve_aircraft("pa28")
    dt = 1.0 / 120.0
    fdm = _Watched(ac.new_fdm(dt))
    with c_stdout_silenced():
        tp = march_trim(fdm, V, H, 0.0, (ac.elevator.min_rad, ac.elevator.max_rad),
                        ac.alpha_max_rad, (0.0, 1.0), 0.0)
    assert tp.method == "time-march"
    steps, cur = [], None          # per loop step: airspeed, gamma (before), udot, wdot, qdot
    for key, v in fdm.reads:
        if key == "velocities/vt-fps":
            cur = {"V": v * FT_M}
            steps.append(cur)
        elif cur is not None and key == "flight-path/gamma-rad" and "gam" not in cur:
            cur["gam"] = v
        elif cur is not None and key.startswith("accelerations/") and key not in cur:
            cur[key] = v
    held, stop = 0.0, None
    for k, s in enumerate(steps):
        ok = (abs(s["accelerations/udot-ft_sec2"] * FT_M) <= 1e-3
              and abs(s["accelerations/wdot-ft_sec2"] * FT_M) <= 1e-2
              and abs(s["accelerations/qdot-rad_sec2"]) <= 1e-2
              and abs(V - s["V"]) <= 0.01 and abs(s["gam"]) <= math.radians(0.005))
        held = held + dt if ok else 0.0
        if held >= MARCH_HOLD_S:
            stop = k
            break
    assert MARCH_HOLD_S == 2.0
    assert stop is not None and len(steps) == stop + 1, (stop, len(steps))
    assert 5.0 < stop * dt < 400.0


def test_the_march_levels_the_wings_by_bank_its_integral_and_roll_rate():
    """The march's wings-level loop (docs/aircraft.md) is a PID on bank: aileron =
    -k (phi + 0.5 x the integral of phi + 0.8 s x p), the integral within +-0.5 rad s,
    k from the measured roll control power (natural frequency 2 rad/s, damping 0.8: the
    rate weight 2 x 0.8 / 2 s): the pa28 at 45 m/s, 1000 m, level (its propeller's torque
    banks it); one k fitted by least squares to every unclipped aileron command the loop
    wrote, from the bank and roll rate it read that step, leaves residuals at rounding
    (asserted 1e-9 of the largest command; docs/aircraft.md, time-march, has the figure)."""
    import numpy as np
    from ftcbed.fdm.jsbsim.trim import march_trim
    ac = acm.resolve_aircraft("pa28")
    dt = 1.0 / 120.0
    fdm = _Watched(ac.new_fdm(dt))
    with c_stdout_silenced():
        march_trim(fdm, V, H, 0.0, (ac.elevator.min_rad, ac.elevator.max_rad),
                   ac.alpha_max_rad, (0.0, 1.0), 0.0)
    rows, cur, phi_int = [], None, 0.0
    for key, v in fdm.reads:
        if key == "velocities/vt-fps":
            cur = {}
        elif cur is None:
            continue
        elif key == "attitude/phi-rad" and "phi" not in cur:
            cur["phi"] = v
            phi_int = max(-0.5, min(0.5, phi_int + v * dt))
            cur["phi_int"] = phi_int
        elif key == "velocities/p-rad_sec" and "p" not in cur:
            cur["p"] = v
        elif key == "=fcs/aileron-cmd-norm" and "a" not in cur and "p" in cur:
            cur["a"] = v
            rows.append(cur)
    x = np.array([r["phi"] + 0.5 * r["phi_int"] + 0.8 * r["p"] for r in rows])
    a = np.array([r["a"] for r in rows])
    free = np.abs(a) < 1.0
    assert free.sum() > 1000 and np.max(np.abs(a[free])) > 1e-4
    k = -np.dot(x[free], a[free]) / np.dot(x[free], x[free])
    assert k > 0.0
    assert np.max(np.abs(a[free] + k * x[free])) <= 1e-9 * np.max(np.abs(a[free]))


def test_the_march_pitch_loop_has_its_natural_frequency():
    """The march's pitch loop (docs/aircraft.md): elevator = its integral (PITCH_KI_1_S of
    the proportional gain) - k_th (theta - theta_cmd) - k_q q, theta_cmd = theta0 + GAMMA_KP
    x the flight-path error + its integral (GAMMA_KI_1_S), with k_th = (wn^2 + |M_alpha|) /
    M_de and k_q = 2 x 0.8 sqrt(wn^2 + |M_alpha|) / M_de, wn = 2 rad/s: the pa28 at 45 m/s,
    1000 m, level; (k_th, k_q and the start) fitted by least squares to every elevator
    command the loop wrote, from what it read that step (residuals at rounding, asserted
    1e-10), give wn^2 + |M_alpha| = (1.6 k_th / k_q)^2; with |M_alpha| measured here
    (central differences of JSBSim's qdot, +-0.5 deg of alpha at the march's start) wn is
    2 rad/s to 0.5 % (not exactly: the loop's own differences are +-1 deg; the figures in
    docs/aircraft.md, time-march)."""
    import numpy as np
    from ftcbed.fdm.jsbsim.trim import (GAMMA_KI_1_S, GAMMA_KP, PITCH_KI_1_S, evaluate,
                                        flight_path_command_rad, march_trim)
    from ftcbed.fdm.units import FT_M
    ac = acm.resolve_aircraft("pa28")
    dt = 1.0 / 120.0
    fdm = _Watched(ac.new_fdm(dt))
    lims = (ac.elevator.min_rad, ac.elevator.max_rad)
    with c_stdout_silenced():
        march_trim(fdm, V, H, 0.0, lims, ac.alpha_max_rad, (0.0, 1.0), 0.0)
    rows, cur = [], None
    for key, v in fdm.reads:
        if key == "velocities/vt-fps":
            cur = {"V": v * FT_M}
        elif cur is None:
            continue
        elif key in ("position/h-sl-ft", "flight-path/gamma-rad", "attitude/theta-rad",
                     "velocities/q-rad_sec") and key not in cur:
            cur[key] = v
        elif key == "=ftcbed/elevator-cmd-in-rad" and "de" not in cur and \
                "velocities/q-rad_sec" in cur:
            cur["de"] = v
            rows.append(cur)
    theta0, g_int, th_err, q, de, s_err = math.radians(3.0), 0.0, [], [], [], 0.0
    for r in rows:
        h_err = H - r["position/h-sl-ft"] * FT_M
        g_err = flight_path_command_rad(0.0, h_err, r["V"]) - r["flight-path/gamma-rad"]
        g_int = max(-0.3, min(0.3, g_int + GAMMA_KI_1_S * g_err * dt))
        e = r["attitude/theta-rad"] - (theta0 + GAMMA_KP * g_err + g_int)
        s_err += e
        th_err.append(PITCH_KI_1_S * dt * s_err + e)
        q.append(r["velocities/q-rad_sec"])
        de.append(r["de"])
    de = np.array(de)
    free = (de > lims[0]) & (de < lims[1])
    assert free.all()
    a = np.column_stack([np.ones(len(de)), -np.array(th_err), -np.array(q)])
    (de0, k_th, k_q), *_ = np.linalg.lstsq(a, de, rcond=None)
    assert np.max(np.abs(a @ [de0, k_th, k_q] - de)) <= 1e-10
    d = math.radians(0.5)
    with c_stdout_silenced():
        qp, qm = (evaluate(ac.new_fdm(dt), V, H, 0.0, math.radians(3.0) + s * d, 0.0, 0.5,
                           settle_engine=False)[2] for s in (1, -1))
    m_alpha = (qp - qm) / (2 * d)
    wn2 = (1.6 * k_th / k_q) ** 2 - abs(m_alpha)
    assert math.sqrt(wn2) == pytest.approx(2.0, rel=5e-3), (k_th, k_q, m_alpha, wn2)


def test_a_polish_that_cannot_converge_stops_at_its_budget_of_60_and_says_so(monkeypatch):
    """The march's polish makes at most 60 evaluations of its residual (docs/aircraft.md,
    time-march); one that stops there unconverged is named in the TrimError. The pa28 marched
    to equilibrium (45 m/s, 1000 m, level), its polish made degenerate: (wdot, qdot) each to
    the 11th power (a flat root, where a Gauss-Newton step closes 1/11 of the way) and started
    1 deg off in alpha. It cannot converge in 60 (least_squares' status 0, the wdot left
    outside its tolerance: docs/aircraft.md, time-march); the march, the acceptance and
    JSBSim are the real ones."""
    import scipy.optimize
    from ftcbed.fdm.jsbsim.trim import march_trim
    real = scipy.optimize.least_squares
    seen = []

    def degenerate(fun, x0, **kw):
        sol = real(lambda x: fun(x) ** 11, x0 + [math.radians(1.0), 0.0], **kw)
        seen.append(sol)
        return sol

    monkeypatch.setattr(scipy.optimize, "least_squares", degenerate)
    ac = acm.resolve_aircraft("pa28")
    fdm = ac.new_fdm(1.0 / 120.0)
    with c_stdout_silenced(), pytest.raises(TrimError, match="polished residuals") as ei:
        march_trim(fdm, V, H, 0.0, (ac.elevator.min_rad, ac.elevator.max_rad), ac.alpha_max_rad,
                   (0.0, 1.0), 0.0)
    (sol,) = seen
    assert sol.status == 0 and sol.nfev == 60, (sol.status, sol.nfev)   # the budget reached
    msg = str(ei.value)
    assert msg.endswith("the polish stopped unconverged at its budget of 60 evaluations"), msg
    wdot = float(msg.split("wdot ")[-1].split(" ")[0])
    assert abs(wdot) > ACCEL_TOL_MPS2, msg


def test_a_march_started_at_its_equilibrium_still_holds_the_criteria_2_s():
    """The settle window is 2 s of held criteria whatever the start: a march whose very first
    step already meets all five (docs/aircraft.md) flies exactly MARCH_HOLD_S / dt steps
    before it stops (241: the held time is summed step by step), not fewer. The start is made an equilibrium: the sgs126 (a glider: no
    engine to start) at the march's fixed start alpha 3 deg, its airspeed, flight path and
    elevator solved by least squares on JSBSim's (udot, wdot, qdot) (residuals < 1e-10; the
    solution in docs/aircraft.md, time-march), the elevator travel centred on that elevator
    (the march starts mid-travel). The march's steps are counted from what it read."""
    import numpy as np
    from scipy.optimize import least_squares
    from ftcbed.fdm.jsbsim.trim import MARCH_HOLD_S, evaluate, march_trim
    from ftcbed.fdm.units import FT_M
    ac = acm.resolve_aircraft("sgs126")
    dt = 1.0 / 120.0
    alpha0 = math.radians(3.0)
    probe = ac.new_fdm(dt)

    def acc(x):
        v_mps, gamma_rad, de_rad = x
        return np.array(evaluate(probe, v_mps, H, gamma_rad, alpha0, de_rad, 0.5,
                                 settle_engine=False)) / 1e-3

    with c_stdout_silenced():
        sol = least_squares(acc, [25.0, -0.05, 0.0], x_scale=[1.0, 0.05, 0.05], diff_step=1e-6,
                            xtol=1e-14, ftol=1e-14, gtol=1e-14)
    v_mps, gamma_rad, de_rad = sol.x
    assert np.max(np.abs(sol.fun)) * 1e-3 < 1e-10 and abs(de_rad) > 0.01, sol
    fdm = _Watched(ac.new_fdm(dt))
    half = 0.5 * abs(de_rad)
    with c_stdout_silenced():
        tp = march_trim(fdm, v_mps, H, gamma_rad, (de_rad - half, de_rad + half),
                        ac.alpha_max_rad, (0.0, 1.0), 0.0)
    assert tp.alpha_rad == pytest.approx(alpha0, abs=1e-9)
    assert tp.elevator_rad == pytest.approx(de_rad, abs=1e-9)
    steps, cur = [], None          # per loop step: airspeed, gamma (before), udot, wdot, qdot
    for key, v in fdm.reads:
        if key == "velocities/vt-fps":
            cur = {"V": v * FT_M}
            steps.append(cur)
        elif cur is not None and key == "flight-path/gamma-rad" and "gam" not in cur:
            cur["gam"] = v
        elif cur is not None and key.startswith("accelerations/") and key not in cur:
            cur[key] = v
    first = steps[0]           # the criteria held from the first step on
    assert abs(first["accelerations/udot-ft_sec2"] * FT_M) <= 1e-3
    assert abs(first["accelerations/wdot-ft_sec2"] * FT_M) <= 1e-2
    assert abs(first["accelerations/qdot-rad_sec2"]) <= 1e-2
    assert abs(v_mps - first["V"]) <= 0.01 and abs(first["gam"] - gamma_rad) <= math.radians(0.005)
    assert MARCH_HOLD_S == 2.0
    # the window summed step by step (240 x 1/120 s rounds just below 2 s: one step more)
    assert MARCH_HOLD_S <= len(steps) * dt <= MARCH_HOLD_S + 1.5 * dt, len(steps)
