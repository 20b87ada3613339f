"""Trim where JSBSim's fails, and the paper's parameters identified from JSBSim itself."""
from __future__ import annotations

import math
import os
import tempfile

import pytest

os.environ.setdefault("JSBSIM_DEBUG", "0")
os.environ.setdefault("FTCBED_CACHE_DIR", tempfile.mkdtemp(prefix="ftcbed-test-cache-"))

from ftcbed.fdm.jsbsim.aircraft import resolve_aircraft  # noqa: E402
from ftcbed.fdm.jsbsim.airframe import load_airframe  # noqa: E402
from ftcbed.fdm.jsbsim.identify import COEFFICIENTS, identify  # noqa: E402
from ftcbed.fdm.jsbsim.trim import TrimError, evaluate, solve_trim, trim_aircraft  # noqa: E402


def test_aerosonde_identified_equals_declared():
    """Central differences are exact for the Aerosonde's linear CL, Cm and quadratic polar:
    every identified coefficient equals the declared aero/coef/* to 1e-9 absolute (measured
    below 1e-12), thrust_max (T / throttle at trim) to 1e-9 relative; mass, inertia, geometry
    are JSBSim's own numbers (identical)."""
    af = load_airframe()
    i = identify("aerosonde", 25.0, 1000.0)
    for k in COEFFICIENTS:
        assert getattr(i.airframe, k) == pytest.approx(getattr(af, k), abs=1e-9), k
    assert i.airframe.CLq == pytest.approx(af.CLq, abs=1e-9)
    assert i.airframe.thrust_max_n == pytest.approx(af.thrust_max_n, rel=1e-9)
    for k in ("mass_kg", "iyy_kgm2", "wing_area_m2", "chord_m", "span_m"):
        assert getattr(i.airframe, k) == getattr(af, k)
    # the trim is the plant's (docs/aircraft.md: alpha 6.0066 deg, elevator -0.126435 rad)
    assert math.degrees(i.trim.alpha_rad) == pytest.approx(6.0066, abs=1e-4)
    assert i.trim.elevator_rad == pytest.approx(-0.126435, abs=1e-6)


def test_identified_c172x_model_trims_where_jsbsim_does():
    """The paper's model with the c172x's identified numbers: its analytic trim (no C_Lde,
    the paper's model) sits C_Lde de / C_La from JSBSim's alpha (0.13 deg at 45 m/s: within
    0.01 deg of that), needs JSBSim's thrust (1e-6 relative: the polar is tangent to JSBSim's
    CD and T_max = T/throttle, plus the induced drag of the lift C_Lde de that the paper's
    model asks of alpha instead: qS K (CL_i^2 - CL_j^2), to 0.2 %) and its elevator within
    0.5 deg."""
    from ftcbed.fdm.jsbsim.airframe import atmosphere_density_kgm3
    from ftcbed.fdm.ideal import trim as ideal_trim
    i = identify("c172x", 45.0, 1000.0)
    af = i.airframe
    rho = atmosphere_density_kgm3(1000.0)
    a, de, thrust = ideal_trim(af, rho, 45.0, 0.0)
    shift = af.CLde * i.trim.elevator_rad / af.CLalpha
    assert a - i.trim.alpha_rad == pytest.approx(shift, abs=math.radians(0.01))
    k = 1.0 / (math.pi * af.oswald * af.span_m ** 2 / af.wing_area_m2)
    cl_i, cl_j = af.CL0 + af.CLalpha * a, af.CL0 + af.CLalpha * i.trim.alpha_rad
    extra_drag = 0.5 * rho * 45.0 ** 2 * af.wing_area_m2 * k * (cl_i ** 2 - cl_j ** 2)
    assert thrust == pytest.approx(i.extra("thrust_trim_n") + extra_drag, rel=2e-3)
    assert math.degrees(de - i.trim.elevator_rad) == pytest.approx(0.0, abs=0.5)
    assert af.Cmalpha < 0 and af.Cmq < 0 and af.Cmde < 0     # a statically stable airframe


def test_c172x_pitch_damping_is_its_declared_cmq():
    """The c172x declares Cm_q = -12.4 (aero/coefficient/Cmq) besides Cm_alphadot = -5.2. The
    identified C_mq about the CG is the declared one within 1 % (measured -12.30: the C_Lq
    lift acts at the aero reference point, off the CG). Without forces/hold-down the q
    perturbation's own acceleration feeds alpha-dot and C_mq reads -17.3 (the test fails)."""
    i = identify("c172x", 45.0, 1000.0)
    assert i.airframe.Cmq == pytest.approx(-12.4, rel=0.01)


def test_own_solver_matches_jsbsim_trim():
    """ftcbed's least-squares trim (engine settled) lands on JSBSim's trim of the c172x at
    50 m/s: alpha, elevator within 1e-4 deg, throttle within 1e-5; residuals below 1e-3."""
    ac = resolve_aircraft("c172x")
    fdm = ac.new_fdm(1 / 120)
    ref = trim_aircraft(fdm, 50.0, 1000.0, 0.0, (ac.elevator.min_rad, ac.elevator.max_rad),
                        ac.alpha_max_rad)
    assert ref.method == "jsbsim"
    own = solve_trim(fdm, 50.0, 1000.0, 0.0, (ac.elevator.min_rad, ac.elevator.max_rad),
                     ac.alpha_max_rad)          # the ICs (latitude...) stay from the first trim
    assert math.degrees(own.alpha_rad - ref.alpha_rad) == pytest.approx(0.0, abs=1e-4)
    assert math.degrees(own.elevator_rad - ref.elevator_rad) == pytest.approx(0.0, abs=1e-4)
    assert own.throttle == pytest.approx(ref.throttle, abs=1e-5)
    assert max(abs(v) for v in own.residual) < 1e-3


@pytest.mark.slow
def test_own_solver_trims_where_jsbsim_gives_up():
    """JSBSim's trim fails on the c172x at 55 m/s climbing at 4 deg (its udot axis); ftcbed's
    solver trims it (residuals below the 1e-3 tolerance)."""
    ac = resolve_aircraft("c172x")
    fdm = ac.new_fdm(1 / 120)
    tp = trim_aircraft(fdm, 55.0, 1000.0, math.radians(4.0),
                       (ac.elevator.min_rad, ac.elevator.max_rad), ac.alpha_max_rad)
    assert tp.method == "ftcbed"
    r = evaluate(fdm, 55.0, 1000.0, math.radians(4.0), tp.alpha_rad, tp.elevator_rad,
                 tp.throttle)
    assert abs(r[0]) < 1e-3 and abs(r[1]) < 1e-3 and abs(r[2]) < 1e-3


def test_no_trim_names_residuals_and_bound():
    ac = resolve_aircraft("pa28")
    fdm = ac.new_fdm(1 / 120)
    with pytest.raises(TrimError, match=r"no trim: residuals udot .* bound: throttle at its "
                                        r"upper limit 1\.000"):
        trim_aircraft(fdm, 45.0, 1000.0, math.radians(3.0),
                      (ac.elevator.min_rad, ac.elevator.max_rad), ac.alpha_max_rad)


class _JSBSimTrimOff:
    """The c172x's exec whose JSBSim trim (do_trim) lands 0.001 of throttle above its own
    answer: a claimed trim off in one axis (udot 4e-3 m/s^2, qdot 5e-4 rad/s^2, wdot as
    trimmed). Everything else is the exec's own."""

    def __init__(self, fdm):
        self._fdm = fdm

    def __getattr__(self, name):
        return getattr(self._fdm, name)

    def __getitem__(self, key):
        return self._fdm[key]

    def __setitem__(self, key, value):
        self._fdm[key] = value

    def do_trim(self, mode):
        self._fdm.do_trim(mode)
        self._fdm["fcs/throttle-cmd-norm"] += 0.001


def test_a_jsbsim_trim_off_in_udot_alone_is_not_taken():
    """trim_aircraft takes JSBSim's trim only when udot, wdot and qdot all meet their
    tolerances (re-evaluated with the engine settled): one off in udot alone (4x its
    tolerance; wdot and qdot within theirs) is refused and ftcbed's solver trims instead,
    every residual within tolerance."""
    from ftcbed.fdm.jsbsim.trim import ACCEL_TOL_MPS2, QDOT_TOL_RAD_S2
    ac = resolve_aircraft("c172x")
    lims = (ac.elevator.min_rad, ac.elevator.max_rad)
    fdm = _JSBSimTrimOff(ac.new_fdm(1 / 120))
    tp = trim_aircraft(fdm, 50.0, 1000.0, 0.0, lims, ac.alpha_max_rad)
    assert tp.method == "ftcbed"
    assert abs(tp.residual[0]) <= ACCEL_TOL_MPS2 and abs(tp.residual[1]) <= ACCEL_TOL_MPS2
    assert abs(tp.residual[2]) <= QDOT_TOL_RAD_S2


def test_no_trim_above_a_throttle_floor_names_the_lower_limit():
    """The pa28 at 45 m/s level trims at throttle 0.92 (ftcbed's solver); with the throttle
    limited to [0.99, 1] there is none, and the TrimError names the lower limit the
    solution sits on (the solver's throttle starts 0.3 and 0.9 are put inside the limits,
    not handed to least_squares outside them)."""
    ac = resolve_aircraft("pa28")
    fdm = ac.new_fdm(1 / 120)
    lims = (ac.elevator.min_rad, ac.elevator.max_rad)
    assert solve_trim(fdm, 45.0, 1000.0, 0.0, lims, ac.alpha_max_rad).throttle < 0.95
    with pytest.raises(TrimError, match=r"no trim: .* bound: throttle at its lower limit 0\.990$"):
        solve_trim(fdm, 45.0, 1000.0, 0.0, lims, ac.alpha_max_rad, (0.99, 1.0))


def test_identification_is_stored_with_the_run(tmp_path):
    """A wrapped aircraft's record meta carries the identified parameters the controller
    and the ideal model used (and they are the ones the ideal model flew)."""
    from ftcbed import fly
    from ftcbed.scenario.schema import load_scenario
    from pathlib import Path
    sc = load_scenario(Path(__file__).resolve().parent.parent / "scenarios" / "paper-calm.yaml",
                       ("plant.aircraft=J3Cub", "initial.airspeed_mps=25", "duration_s=1",
                        "reference.segments.0.start_s=0.5", "faults.0.start_s=0.5",
                        "faults.1.start_s=0.5"))
    res = fly(sc, plant="ideal")
    m = res.meta["aircraft"]
    assert m["wrapped"] and m["model_params_source"] == "identified"
    ident = identify("J3Cub", 25.0, 1000.0)
    assert m["identification"]["coefficients"]["Cmde"] == ident.airframe.Cmde
    assert m["model_params"]["Cmalpha"] == ident.airframe.Cmalpha
    assert res.exit_status.ok


def test_true_disturbances_of_a_trimmed_wrapped_aircraft():
    """At the trim of the J3Cub the paper's lumped disturbances, with its identified model,
    are what the model leaves out: d1 = qS C_Lde de/(mV) + T (sin a - a)/(mV) (the elevator's
    lift; to 3e-4 rad/s: JSBSim's gravity at the latitude vs g0, and the thrust line), d2 = 0
    (1e-9), d3 = 0 (the moment at trim is the identified one: 1e-3 rad/s^2)."""
    from ftcbed.fdm.jsbsim.plant import JSBSimPlant
    from ftcbed.fdm.plant import InitialCondition
    p = JSBSimPlant("J3Cub", 200.0)
    o = p.reset(InitialCondition(altitude_m=1000.0, airspeed_mps=25.0), seed=1)
    af = p.af
    qs = 0.5 * o.rho_kgm3 * o.airspeed_mps ** 2 * af.wing_area_m2
    mv = af.mass_kg * o.airspeed_mps
    de, a = p.trim_command().elevator_cmd_rad, o.alpha_rad
    want_d1 = (qs * af.CLde * de + o.thrust_n * (math.sin(a) - a)) / mv
    assert o.d_true[0] == pytest.approx(want_d1, abs=3e-4)
    assert abs(o.d_true[1]) < 1e-9
    assert abs(o.d_true[2]) < 1e-3


def test_glider_identified_with_its_engines_as_flown():
    """A glide is trimmed and flown with the engines as they are (the L410's not started,
    its propellers feathered at rest): its derivatives are identified in that state too. The
    L410 declares C_mq = -50 (aero/coefficient/Cmq) and no C_Lq, so its identified C_mq is
    -50 to rounding, and C_mde is its declared -1 + 0.375 Mach (aero/coefficient/Cmde at
    Mach 0.219) plus C_Lde 0.2 times the lift's arm (about -0.1 c), within 2 %. With the
    engines started at every evaluation (init_running and JSBSim's steady state, as for a
    powered trim) the 99 ft propellers add their moments: C_mq read -58.0, C_mde -3.63 and
    C_malpha -3.67 (the test fails)."""
    i = identify("L410", 72.4, 3000.0, math.radians(-6.358012567293837))
    assert i.trim.method == "glide"
    assert i.airframe.Cmq == pytest.approx(-50.0, rel=1e-9)
    mach = 72.4 / 328.58          # the speed of sound at 3000 m (ISA), m/s
    assert i.airframe.Cmde == pytest.approx(-1.0 + 0.375 * mach - 0.2 * 0.1, rel=0.02)
    assert -1.2 < i.airframe.Cmalpha < -0.4


@pytest.mark.parametrize("travel_rad, start_rad", [((0.0, 0.34), 0.0), ((-0.34, 0.0), 0.0),
                                                    ((0.05, 0.35), 0.2), ((-0.4, -0.1), -0.25)])
def test_own_solver_starts_at_zero_elevator_when_the_travel_holds_it(monkeypatch, travel_rad,
                                                                     start_rad):
    """ftcbed's solver (no start given) starts from alpha 3 deg, throttle 0.6 and elevator
    0 rad whenever the travel holds 0, limits included, mid-travel otherwise (the march's
    start too): its first evaluation (the pa28, 45 m/s, 1000 m; the start is kept 1e-9
    inside the bounds), the solver stopped there."""
    from ftcbed.fdm.jsbsim import trim as T
    seen = []

    class Stop(Exception):
        pass

    def record(fdm, airspeed_mps, altitude_m, gamma_rad, alpha_rad, de_rad, throttle, *rest,
               **kw):
        seen.append((alpha_rad, de_rad, throttle))
        raise Stop

    monkeypatch.setattr(T, "evaluate", record)
    ac = resolve_aircraft("pa28")
    with pytest.raises(Stop):
        solve_trim(ac.new_fdm(1 / 120), 45.0, 1000.0, 0.0, travel_rad, ac.alpha_max_rad)
    assert seen == [pytest.approx((math.radians(3.0), start_rad, 0.6), abs=2e-9)]


@pytest.mark.parametrize("limit", ["elevator min", "elevator max", "throttle min",
                                   "throttle max"])
def test_a_jsbsim_trim_on_a_travel_limit_is_taken(limit):
    """JSBSim's trim is taken when it lies within the travel, limits included: the c172x at
    50 m/s, 1000 m, level, trimmed again with the elevator's or the throttle's travel
    ending exactly at JSBSim's trim value is JSBSim's trim again (method "jsbsim", the same
    alpha, elevator and throttle to the bit), not ftcbed's solver."""
    ac = resolve_aircraft("c172x")
    lims = (ac.elevator.min_rad, ac.elevator.max_rad)
    ref = trim_aircraft(ac.new_fdm(1 / 120), 50.0, 1000.0, 0.0, lims, ac.alpha_max_rad)
    assert ref.method == "jsbsim"
    e, t = ref.elevator_rad, ref.throttle
    travel = {"elevator min": ((e, lims[1]), (0.0, 1.0)),
              "elevator max": ((lims[0], e), (0.0, 1.0)),
              "throttle min": (lims, (t, 1.0)), "throttle max": (lims, (0.0, t))}[limit]
    tp = trim_aircraft(ac.new_fdm(1 / 120), 50.0, 1000.0, 0.0, travel[0], ac.alpha_max_rad,
                       travel[1])
    assert (tp.method, tp.alpha_rad, tp.elevator_rad, tp.throttle) == \
        ("jsbsim", ref.alpha_rad, e, t)
