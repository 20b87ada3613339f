"""Gliders (issue 24, item 5): an aircraft without engines trims on its glide (throttle
absent), the error at any other flight-path angle names the glide angle, and the glide is
the equilibrium of an independent check: the steady glide's lift-to-drag ratio."""
from __future__ import annotations

import math
import os
import tempfile

import pytest

os.environ.setdefault("FTCBED_CACHE_DIR", tempfile.mkdtemp(prefix="ftcbed-test-cache-"))

from ftcbed.fdm.jsbsim.aircraft import resolve_aircraft  # noqa: E402
from ftcbed.fdm.jsbsim.airframe import c_stdout_silenced  # noqa: E402
from ftcbed.fdm.jsbsim.identify import identify  # noqa: E402
from ftcbed.fdm.jsbsim.trim import LATITUDE_DEG, TrimError, glide_angle, rocket_glider  # noqa: E402

V, H = 21.1, 1000.0


def test_glider_trims_on_its_glide():
    ac = resolve_aircraft("sgs126")
    assert ac.n_engines == 0 and ac.neutral_properties == ()
    with c_stdout_silenced():
        g = glide_angle(ac.new_fdm(1.0 / 120.0), V, H, (ac.elevator.min_rad, ac.elevator.max_rad),
                        ac.alpha_max_rad)
    assert math.radians(-6.0) < g < math.radians(-1.0)
    with pytest.raises(TrimError, match=r"^no steady glide at 8 m/s: residuals udot .* gamma"):
        glide_angle(ac.new_fdm(1.0 / 120.0), 8.0, H, (ac.elevator.min_rad, ac.elevator.max_rad),
                    ac.alpha_max_rad)        # below its stall: no glide, named with residuals
    with pytest.raises(TrimError, match=r"a glider \(no engine.*its glide at 21.1 m/s is gamma"):
        identify("sgs126", V, H, 0.0)
    i = identify("sgs126", V, H, g)
    assert i.trim.method == "glide" and i.trim.throttle == 0.0
    assert i.airframe.thrust_max_n == 0.0
    # steady glide, no thrust: tan(-gamma) = D / L along the flight path (to 1 %)
    cl, cd = i.extra("CL_trim"), i.extra("CD_trim")
    assert math.tan(-g) == pytest.approx(cd / cl, rel=0.01)


@pytest.mark.slow
def test_rocket_aircraft_is_a_glider():
    """Rocket aircraft fly as gliders, their engines not lit (no powered trim exists): the
    X15 (no oxidizer) and the x24b (full tanks) are rocket gliders, the c172x is not.
    The X15's glide (3000 m, 136.2 m/s) trims with the elevator settled through its pitch
    gain scheduled on the surface itself: the glide's L/D is its D/L to 1 % (as the sgs126's)."""
    with c_stdout_silenced():
        flags = {n: rocket_glider(resolve_aircraft(n).new_fdm(1.0 / 120.0))
                 for n in ("X15", "x24b", "c172x")}
    assert flags == {"X15": True, "x24b": True, "c172x": False}
    ac = resolve_aircraft("X15")
    v, h = 136.2, 3000.0
    fdm = ac.new_fdm(1.0 / 120.0)
    fdm["ic/lat-geod-deg"] = LATITUDE_DEG
    with c_stdout_silenced():
        g = glide_angle(fdm, v, h, (ac.elevator.min_rad, ac.elevator.max_rad), ac.alpha_max_rad)
    i = identify("X15", v, h, g)
    assert i.trim.method == "glide" and i.airframe.thrust_max_n == 0.0
    assert max(abs(r) for r in i.trim.residual) <= 1e-3
    cl, cd = i.extra("CL_trim"), i.extra("CD_trim")
    assert math.tan(-g) == pytest.approx(cd / cl, rel=0.01)
    assert i.airframe.Cmde < 0.0


@pytest.mark.slow
def test_rocket_glider_flies_unlit():
    """The x24b carries full tanks (its rocket burns at 40 % throttle and above): flown as a
    glider, its throttle stays at 0 whatever the airspeed hold asks (the servo clips at 0),
    and its rocket gives no thrust."""
    import numpy as np

    import ftcbed
    from ftcbed.resources import scenarios_dir
    ac = resolve_aircraft("x24b")
    v, h = 160.0, 3000.0          # its glide there: -14.2 deg (L/D 4)
    fdm = ac.new_fdm(1.0 / 120.0)
    fdm["ic/lat-geod-deg"] = LATITUDE_DEG
    with c_stdout_silenced():
        g = glide_angle(fdm, v, h, (ac.elevator.min_rad, ac.elevator.max_rad), ac.alpha_max_rad)
    gd = math.degrees(g)
    rec = ftcbed.fly(os.path.join(scenarios_dir(), "paper-calm.yaml"), set={
        "plant.aircraft": "x24b", "initial.airspeed_mps": v, "initial.altitude_m": h,
        "initial.gamma_deg": gd, "reference.initial_deg": gd, "duration_s": 10.0,
        "reference.segments": [], "faults": [],
        # an airspeed command far above the glide's: the hold asks for full throttle
        "reference.airspeed_mps": v + 30.0})
    assert rec.meta.exit_status == "completed"
    assert np.max(rec["throttle_cmd"]) > 0.4           # the hold asks to light it
    assert np.all(np.asarray(rec["throttle"]) == 0.0)
    assert np.all(np.asarray(rec["thrust_n"]) == 0.0)


def test_failed_trim_is_the_plants_with_its_condition_and_keys(tmp_path, capsys):
    """A trim that fails is reported as the plant's, with the condition and what sets it:
    the scenario's keys for run (not 'controller proposed: ...'), the flags for identify."""
    from ftcbed.cli.main import main
    from ftcbed.resources import scenarios_dir
    calm = str(scenarios_dir() / "paper-calm.yaml")
    assert main(["run", calm, "--set", "plant.aircraft=sgs126", "--set",
                 f"initial.airspeed_mps={V}", "--controller", "proposed",
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"ftcbed: error: {calm}: cannot trim the sgs126 at 21.1 m/s, 1000 m, "
                          "gamma 0 deg (initial.airspeed_mps / altitude_m / gamma_deg): a "
                          "glider"), err
    assert "controller" not in err and "its glide at 21.1 m/s is gamma" in err
    assert main(["aircraft", "identify", "sgs126", "--airspeed-mps", str(V),
                 "--altitude-m", str(H)]) == 2
    err = capsys.readouterr().err.strip()
    assert "cannot trim the sgs126 at 21.1 m/s, 1000 m, gamma 0 deg (--airspeed-mps / "\
           "--altitude-m / --gamma-deg): a glider" in err, err
    assert "initial." not in err


def test_validate_refuses_level_flight_of_an_aircraft_without_power(capsys):
    """An aircraft with no engine has no steady flight at gamma >= 0 (no thrust: it
    descends): validate says so at initial.gamma_deg without a trim; its glide validates."""
    from ftcbed.cli.main import main
    from ftcbed.resources import scenarios_dir
    calm = str(scenarios_dir() / "paper-calm.yaml")
    sets = ["--set", "plant.aircraft=sgs126", "--set", f"initial.airspeed_mps={V}"]
    assert main(["validate", calm, *sets]) == 2
    err = capsys.readouterr().err
    assert f"{calm}:13: initial.gamma_deg: the sgs126 has no powered flight" in err, err
    assert main(["validate", calm, *sets, "--set", "initial.gamma_deg=-2.19"]) == 0
    assert main(["validate", calm]) == 0                  # the Aerosonde: powered, level


@pytest.mark.parametrize("name,why", [("sgs126", "no engine"), ("C130", "engines unpowered"),
                                      ("x24b", "rockets not lit"), ("c172x", None)])
def test_every_glider_has_its_throttle_held_at_zero(name, why):
    """One rule (trim.flown_as_glider): any aircraft trimmed as a glider flies with its
    throttle servo clipped at 0 (ftcbed/throttle/max), whatever the law asks, unless the
    scenario sets plant.actuators.throttle; a powered aircraft keeps its full travel."""
    from ftcbed.fdm.jsbsim.plant import JSBSimPlant
    from ftcbed.fdm.jsbsim.trim import flown_as_glider
    from ftcbed.fdm.jsbsim.aircraft import Actuators
    p = JSBSimPlant(name, 120.0)
    assert flown_as_glider(p.fdm) is (why is not None)
    assert p.fdm["ftcbed/throttle/max"] == (0.0 if why else 1.0)
    if why:
        p = JSBSimPlant(name, 120.0, actuators=Actuators(throttle_max=0.6))
        assert p.fdm["ftcbed/throttle/max"] == 0.6           # the scenario's key wins


def _speedbrake_on_throttle_glider(tmp_path):
    """JSBSim's sgs126 whose speedbrake is driven by the throttle command (as the
    Pterosaur's systems drive its wing flapping and gear from fcs/throttle-pos-norm): a
    glider whose drag depends on the throttle."""
    import shutil

    from ftcbed.fdm.jsbsim.aircraft import BUNDLED_ROOT
    d = tmp_path / "sbglider"
    shutil.copytree(BUNDLED_ROOT / "aircraft" / "sgs126", d)
    (d / "sgs126.xml").rename(d / "sbglider.xml")
    main = d / "sbglider.xml"
    text = main.read_text()
    assert text.count("<input>fcs/speedbrake-cmd-norm</input>") == 1
    main.write_text(text.replace("<input>fcs/speedbrake-cmd-norm</input>",
                                 "<input>fcs/throttle-cmd-norm</input>"))
    return resolve_aircraft(str(d))


def _new_fdm_at_the_start(ac):
    """A fresh exec at the scenario's default start (gravity as trim_aircraft sets it)."""
    from ftcbed.fdm.jsbsim.trim import LONGITUDE_DEG
    fdm = ac.new_fdm(1.0 / 120.0)
    fdm["ic/lat-geod-deg"] = LATITUDE_DEG
    fdm["ic/long-gc-deg"] = LONGITUDE_DEG
    return fdm


def test_the_glide_angle_is_the_glide_at_throttle_0(tmp_path):
    """A glider flies with its throttle held at 0 (flown_as_glider), so the glide angle
    glide_angle names is the one at throttle 0: for a glider whose drag depends on the
    throttle (the sgs126 with its speedbrake on the throttle command: full speedbrake adds
    CD 0.01), the named glide (-2.19 deg at 21.1 m/s, the sgs126's own) is where the glide
    trim (throttle 0) holds, residuals inside the tolerances; at full throttle, speedbrake
    out, the glide is steeper (-3.31 deg) and is no trim at throttle 0."""
    from ftcbed.fdm.jsbsim.trim import ACCEL_TOL_MPS2, QDOT_TOL_RAD_S2, trim_aircraft
    ac = _speedbrake_on_throttle_glider(tmp_path)
    lims = (ac.elevator.min_rad, ac.elevator.max_rad)
    with c_stdout_silenced():
        g = glide_angle(_new_fdm_at_the_start(ac), V, H, lims, ac.alpha_max_rad)
        assert math.degrees(g) == pytest.approx(-2.19, abs=0.01)
        fdm = _new_fdm_at_the_start(ac)
        tp = trim_aircraft(fdm, V, H, g, lims, ac.alpha_max_rad)
    assert tp.method == "glide" and tp.throttle == 0.0
    assert fdm["fcs/speedbrake-pos-norm"] == 0.0
    assert abs(tp.residual[0]) <= ACCEL_TOL_MPS2 and abs(tp.residual[1]) <= ACCEL_TOL_MPS2 \
        and abs(tp.residual[2]) <= QDOT_TOL_RAD_S2, tp.residual
    with c_stdout_silenced(), pytest.raises(TrimError, match="its glide at 21.1 m/s is gamma "
                                                            "-2.19 deg"):
        trim_aircraft(_new_fdm_at_the_start(ac), V, H, math.radians(-3.31), lims,
                      ac.alpha_max_rad)


def test_a_glider_trims_exactly_on_its_glide():
    """At its own glide angle (glide_angle: three equations, three unknowns) the glider's
    trim over (alpha, elevator) is an exact equilibrium: the sgs126 at 21.1 m/s, 1000 m
    (no engine: every evaluation is deterministic), residuals at JSBSim's rounding
    (asserted 1e-10: five orders inside the acceptance tolerances, so a solver stopped
    early on its own scaling fails it; docs/testing.md, the trim row, has the figure)."""
    from ftcbed.fdm.jsbsim.trim import trim_aircraft
    ac = resolve_aircraft("sgs126")
    lims = (ac.elevator.min_rad, ac.elevator.max_rad)
    with c_stdout_silenced():
        g = glide_angle(_new_fdm_at_the_start(ac), V, H, lims, ac.alpha_max_rad)
        tp = trim_aircraft(_new_fdm_at_the_start(ac), V, H, g, lims, ac.alpha_max_rad)
    assert tp.method == "glide"
    assert max(abs(r) for r in tp.residual) <= 1e-10, tp.residual


@pytest.mark.slow
def test_a_glide_search_without_a_glide_stops_at_its_budget(monkeypatch):
    """glide_angle's least squares is bounded at 200 evaluations of its residuals (the
    finite differences of its Jacobian aside): the Pterosaur (flown as a glider: its 0 W
    engine; at throttle 0 its gear is down) has no steady glide at 10 m/s, 1000 m; the
    search ends on that budget (status 0, 200 evaluations) and is a TrimError naming the
    residuals."""
    import scipy.optimize
    real, runs = scipy.optimize.least_squares, []

    def recorded(fun, x0, **kw):
        sol = real(fun, x0, **kw)
        runs.append((sol.status, sol.nfev))
        return sol

    monkeypatch.setattr(scipy.optimize, "least_squares", recorded)
    ac = resolve_aircraft("Pterosaur")
    with c_stdout_silenced(), pytest.raises(TrimError, match=r"^no steady glide at 10 m/s: "
                                                            r"residuals udot "):
        glide_angle(_new_fdm_at_the_start(ac), 10.0, H, (ac.elevator.min_rad,
                                                         ac.elevator.max_rad),
                    ac.alpha_max_rad)
    assert runs == [(0, 200)]
