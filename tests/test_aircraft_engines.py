"""Engines of every kind running at the trim (issue 24, item 1): per engine type, a bundled
aircraft that has it trims with the engine reporting running and nonzero thrust. Piston:
c172x (JSBSim's trim) and p51d (its propeller is at rest after init_running and its
autothrottle writes the throttle: trimmed by flying), turbine: T37, turboprop: DHC6,
electric: JSBSim bundles no fixed-wing with a working electric engine (the Pterosaur's
'dummy' has 0 W), so the pa28 with JSBSim's electric147kW. Rocket: the bundled X15 carries
no oxidizer (a glider as bundled); a copy with its tanks filled burns in flight, its thrust
the rocket equation's. A rocket has no trim: JSBSim's static evaluation (integration
suspended, dt 0) has no propellant flow, and in flight the X-15 loses 197 lb/s at full
throttle (its mass 0.6 % a second)."""
from __future__ import annotations

import os
import shutil
import tempfile

import pytest

os.environ.setdefault("FTCBED_CACHE_DIR", tempfile.mkdtemp(prefix="ftcbed-test-cache-"))

from ftcbed.fdm.jsbsim import aircraft as acm  # noqa: E402
from ftcbed.fdm.jsbsim.airframe import c_stdout_silenced  # noqa: E402
from ftcbed.fdm.jsbsim.trim import trim_aircraft  # noqa: E402

LBF_N = 4.4482216152605


def _trim(spec, v, h):
    ac = acm.resolve_aircraft(spec)
    fdm = ac.new_fdm(1.0 / 120.0)
    with c_stdout_silenced():
        tp = trim_aircraft(fdm, v, h, 0.0, (ac.elevator.min_rad, ac.elevator.max_rad),
                           ac.alpha_max_rad)
    n = fdm.get_propulsion().get_num_engines()
    return ac, fdm, tp, n


def _engine_type(ac, i=0) -> str:
    text = acm._strip_comments((ac.root / "aircraft" / ac.name / f"{ac.name}.xml").read_text())
    import re
    name = re.findall(r'<engine\s+file="([^"]+)"', text)[i]
    for d in (ac.root / "aircraft" / ac.name / "Engines", acm.BUNDLED_ROOT / "engine"):
        f = d / f"{name}.xml"
        if f.is_file():
            return re.search(r"<(\w+_engine)\b", f.read_text()).group(1)
    raise AssertionError(name)


@pytest.mark.parametrize("spec, v, h, kind, method", [
    ("c172x", 45.0, 1000.0, "piston_engine", "jsbsim"),
    ("p51d", 110.0, 2000.0, "piston_engine", "time-march"),
    ("T37", 100.0, 2000.0, "turbine_engine", "jsbsim"),
    ("DHC6", 60.0, 1000.0, "turboprop_engine", "jsbsim"),
])
def test_engine_runs_at_the_trim(spec, v, h, kind, method):
    ac, fdm, tp, n = _trim(spec, v, h)
    assert _engine_type(ac) == kind
    assert tp.method == method
    for i in range(n):
        assert fdm[f"propulsion/engine[{i}]/set-running"] == 1.0, i
        assert fdm[f"propulsion/engine[{i}]/thrust-lbs"] * LBF_N > 100.0, i
    pm = fdm.get_property_manager()
    if pm.hasNode("propulsion/engine/engine-rpm"):
        assert fdm["propulsion/engine/engine-rpm"] > 300.0
    # the engines see ftcbed's throttle (the p51d's own autothrottle writes it too)
    assert fdm["fcs/throttle-pos-norm"] == pytest.approx(tp.throttle, abs=1e-9)


def test_electric_engine_runs_at_the_trim(tmp_path):
    d = tmp_path / "epa28"
    shutil.copytree(acm.BUNDLED_ROOT / "aircraft" / "pa28", d)
    main = d / "pa28.xml"
    text = main.read_text()
    assert '<engine file="engIO360C">' in text
    (d / "epa28.xml").write_text(text.replace('<engine file="engIO360C">',
                                              '<engine file="electric147kW">'))
    main.unlink()
    ac, fdm, tp, n = _trim(str(d), 45.0, 1000.0)
    assert _engine_type(ac) == "electric_engine"
    # JSBSim's FGElectric keeps no running flag (set-running reads 0): it runs when it
    # draws power
    assert fdm["propulsion/engine/thrust-lbs"] * LBF_N > 100.0
    assert fdm["propulsion/engine/power-hp"] > 10.0


def test_rocket_burns_with_its_tanks_filled(tmp_path):
    """The X15 with its tanks filled (a copy): after start_engines, in flight at full
    throttle, thrust = Isp (fuel + oxidizer flow) - p_ambient A_exit (FGRocket with the
    XLR-99's nozzle, 8.04 ft^2) to 1e-9, the flows the engine file's sea-level maxima;
    below the rocket's minimum throttle (0.4) no thrust."""
    import math
    from ftcbed.fdm.jsbsim.trim import _set_ic, start_engines
    d = tmp_path / "X15f"
    shutil.copytree(acm.BUNDLED_ROOT / "aircraft" / "X15", d)
    text = (d / "X15.xml").read_text()
    for cap, old in (("9470", "0"), ("8236", "6")):
        was = f'<capacity unit="LBS"> {cap} </capacity>\n            <contents unit="LBS"> {old} </contents>'
        assert was in text
        text = text.replace(was, was.replace(f"> {old} </contents>", f"> {cap} </contents>"))
    (d / "X15f.xml").write_text(text)
    (d / "X15.xml").unlink()
    ac = acm.resolve_aircraft(str(d))
    assert _engine_type(ac) == "rocket_engine"

    def burn(throttle):
        fdm = ac.new_fdm(1.0 / 120.0)
        _set_ic(fdm, 200.0, 3000.0, math.radians(30.0), math.radians(3.0))
        with c_stdout_silenced():
            assert fdm.run_ic()
            start_engines(fdm)
            for _ in range(120):
                fdm["fcs/throttle-cmd-norm"] = throttle
                fdm.run()
        return fdm

    fdm = burn(1.0)
    e = "propulsion/engine/"
    flow = fdm[e + "fuel-flow-rate-pps"] + fdm[e + "oxi-flow-rate-pps"]
    assert fdm[e + "fuel-flow-rate-pps"] == pytest.approx(91.5, rel=1e-9)
    assert fdm[e + "oxi-flow-rate-pps"] == pytest.approx(105.2, rel=1e-9)
    expect_lbf = 260.0 * flow - fdm["atmosphere/P-psf"] * 8.04
    assert fdm[e + "thrust-lbs"] == pytest.approx(expect_lbf, rel=1e-9)
    assert fdm[e + "thrust-lbs"] * LBF_N > 1.5e5
    assert burn(0.3)[e + "thrust-lbs"] == 0.0


def test_engines_without_usable_thrust_make_a_glider():
    """The C130's t56 is a turbine (jet) engine model driving a propeller: flown at full
    throttle its four engines give ~140 lbf of its 109 807 lbf (JSBSim's FGTurbine hands its
    thrust to FGPropeller, which takes it as shaft power). The wrapper measures that
    (trim.unpowered_engines: under 2 % of the weight at rest and flying) and the trim glides
    (throttle 0, steady at the glide angle). The same check leaves an engine that works (the
    c172x) and one whose engines starve after 6 s (the Concorde: 14 % of its weight as a mean
    over 1..10 s) powered."""
    import math
    from ftcbed.fdm.jsbsim.trim import (LATITUDE_DEG, LONGITUDE_DEG, UNPOWERED_PROPERTY,
                                        UNPOWERED_THRUST_TO_WEIGHT, full_throttle_thrust_lbf,
                                        glide_angle)
    ac = acm.resolve_aircraft("C130")
    assert ac.unpowered and "no usable thrust" in ac.unpowered
    with c_stdout_silenced():
        flown, w = full_throttle_thrust_lbf(ac.new_fdm(1.0 / 120.0), 70.8, 1000.0, False,
                                            False)
    assert 0.0 < flown < UNPOWERED_THRUST_TO_WEIGHT * w
    fdm = ac.new_fdm(1.0 / 120.0)
    assert fdm[UNPOWERED_PROPERTY] == 1.0
    fdm["ic/lat-geod-deg"], fdm["ic/long-gc-deg"] = LATITUDE_DEG, LONGITUDE_DEG  # the trim's
    with c_stdout_silenced():
        g = glide_angle(fdm, 82.2, 3000.0, (ac.elevator.min_rad, ac.elevator.max_rad),
                        ac.alpha_max_rad)
        tp = trim_aircraft(fdm, 82.2, 3000.0, g, (ac.elevator.min_rad, ac.elevator.max_rad),
                           ac.alpha_max_rad)
    assert tp.method == "glide" and tp.throttle == 0.0 and -10.0 < math.degrees(g) < -3.0
    assert max(abs(r) for r in tp.residual) <= 1e-3
    for name in ("c172x", "Concorde"):
        other = acm.resolve_aircraft(name)
        assert other.unpowered is None, name
        assert not other.new_fdm(1.0 / 120.0).get_property_manager().hasNode(UNPOWERED_PROPERTY)


def test_unpowered_propellers_are_feathered_and_the_glide_holds():
    """The L410's vrtule2 propeller gives its diameter as a bare '99' (no unit): JSBSim reads
    feet, a 99 ft propeller on a 2.84 slug ft^2 hub, so its M601 engines cannot turn it
    (unpowered, a glider). At rest on its 15 deg fine stop its power coefficient beyond the
    table's last advance ratio is -0.0178 (windmilling): JSBSim's explicit RPM step spins it
    up eightfold a step and the glide trim's pitching moment reached Mach 7 within 0.18 s.
    Feathered (the blade at its <maxpitch> 83 deg, power coefficient +0.5) the propeller
    stays at rest: flown 2 s from the glide trim with the controls held, both propellers
    stay at 0 rpm with no propeller moment and qdot inside the trim's tolerance."""
    import math
    from ftcbed.fdm.jsbsim.trim import FEATHERED_PITCH_PROPERTY, QDOT_TOL_RAD_S2, glide_angle
    origin, folder, xml = acm.locate("L410")
    assert acm.feathered_pitches_deg(folder, xml) == (83.0, 83.0)
    c172 = acm.locate("c172x")
    assert acm.feathered_pitches_deg(c172[1], c172[2]) == (None,)    # a fixed-pitch propeller
    ac = acm.resolve_aircraft("L410")
    assert ac.unpowered and "no usable thrust" in ac.unpowered
    fdm = ac.new_fdm(1.0 / 120.0)
    lim = (ac.elevator.min_rad, ac.elevator.max_rad)
    with c_stdout_silenced():
        g = glide_angle(fdm, 72.4, 3000.0, lim, ac.alpha_max_rad)
        tp = trim_aircraft(fdm, 72.4, 3000.0, g, lim, ac.alpha_max_rad)
    assert tp.method == "glide" and -8.0 < math.degrees(g) < -5.0
    for i in range(2):
        assert fdm[FEATHERED_PITCH_PROPERTY.format(i=i)] == 83.0
        assert fdm[f"propulsion/engine[{i}]/blade-angle"] == 83.0
    for _ in range(240):
        fdm.run()
        assert fdm["propulsion/engine[0]/propeller-rpm"] == 0.0
        assert fdm["propulsion/engine[1]/propeller-rpm"] == 0.0
        assert fdm["moments/m-prop-lbsft"] == 0.0
        assert abs(fdm["accelerations/qdot-rad_sec2"]) <= QDOT_TOL_RAD_S2


def test_an_engine_just_above_the_usable_thrust_threshold_is_powered(tmp_path):
    """The threshold of usable thrust is 2 % of the weight (1 / (L/D) at L/D 50: below it
    no fixed-wing holds level flight): the pa28 with a 3 kW electric motor (a copy) gives
    2 to 3 % of its weight held at rest (flying at 45 m/s it windmills: below 0; the figures
    in docs/aircraft.md), so its engine is usable (trim.unpowered_engines: None), not flown
    as a glider."""
    from ftcbed.fdm.jsbsim.trim import full_throttle_thrust_lbf, unpowered_engines
    d = tmp_path / "wpa28"
    shutil.copytree(acm.BUNDLED_ROOT / "aircraft" / "pa28", d)
    (d / "Engines").mkdir()
    (d / "Engines" / "weak.xml").write_text(
        '<?xml version="1.0"?>\n<electric_engine name="weak">\n'
        ' <power unit="WATTS"> 3000 </power>\n</electric_engine>\n')
    text = (d / "pa28.xml").read_text()
    assert '<engine file="engIO360C">' in text
    (d / "wpa28.xml").write_text(text.replace('<engine file="engIO360C">',
                                              '<engine file="weak">'))
    (d / "pa28.xml").unlink()
    ac = acm.resolve_aircraft(str(d))
    with c_stdout_silenced():
        rest, w = full_throttle_thrust_lbf(ac.new_fdm(1.0 / 120.0), 45.0, 1000.0, True, False)
        why = unpowered_engines(lambda: ac.new_fdm(1.0 / 120.0), 45.0, 1000.0)
    assert 0.02 < rest / w < 0.03, (rest, w)
    assert why is None, why
