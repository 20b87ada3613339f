"""ftcbed.fdm.jsbsim.airframe: the airframe numbers come from the JSBSim model, once, and JSBSim's
aerodynamics are exactly the formulas the ideal model uses with those numbers."""
from __future__ import annotations

import dataclasses
import math
import os
import xml.etree.ElementTree as ET

import pytest

os.environ.setdefault("JSBSIM_DEBUG", "0")

from ftcbed.fdm.jsbsim.airframe import (AIRCRAFT_ROOT, FT_M, SLUGFT3_KGM3, Airframe,  # noqa: E402
                          atmosphere_density_kgm3, load_airframe, new_fdm)

XML = AIRCRAFT_ROOT / "aircraft" / "aerosonde" / "aerosonde.xml"
SYSTEMS = AIRCRAFT_ROOT / "aircraft" / "systems" / "ftcbed_fcs.xml"


def _declared(path):
    """{property name: value} of every <property value=...> in an XML file."""
    out = {}
    for el in ET.parse(path).iter("property"):
        if "value" in el.attrib:
            out[el.text.strip()] = float(el.attrib["value"])
    return out


def test_load_airframe_is_cached_and_frozen():
    af = load_airframe()
    assert load_airframe() is af
    assert load_airframe("aerosonde") is af
    with pytest.raises(dataclasses.FrozenInstanceError):
        af.CLalpha = 1.0  # type: ignore[misc]


def test_coefficients_are_the_xml_declarations_exactly():
    """Every aero/coef/* declared in the XML reaches Python unchanged (tolerance 0: a
    declared value is stored as a double and read back, no unit conversion)."""
    decl = {k[len("aero/coef/"):]: v for k, v in _declared(XML).items()
            if k.startswith("aero/coef/")}
    af = load_airframe()
    assert dict(af.coefficients) == decl
    for name in ("CL0", "CLalpha", "CLq", "CLde", "CDp", "oswald", "Cm0", "Cmalpha", "Cmq",
                 "Cmde", "CDde"):
        assert getattr(af, name) == decl[name]
    for name in ("CYbeta", "CYdr", "Clbeta", "Clp", "Clr", "Clda", "Cldr", "Cnbeta", "Cnp",
                 "Cnr", "Cnda", "Cndr"):
        assert af.coef(name) == decl[name]
    with pytest.raises(KeyError):
        af.coef("CLnope")


def test_mass_geometry_actuator_match_the_xml_text():
    """Mass, inertia and geometry are written in metric units in the XML and read back
    through JSBSim's imperial properties. Tolerance 2e-4 relative: JSBSim's own KG*M2 ->
    SLUG*FT2 factor is 9e-5 off the exact one (mass and lengths agree to 2e-8); the
    Airframe carries what JSBSim flies. Actuator/thrust properties: exact (no unit change
    for rad; thrust lbf -> N with the exact factor)."""
    root = ET.parse(XML).getroot()
    mb, me = root.find("mass_balance"), root.find("metrics")
    af = load_airframe()
    pairs = [(af.mass_kg, mb.find("emptywt")), (af.ixx_kgm2, mb.find("ixx")),
             (af.iyy_kgm2, mb.find("iyy")), (af.izz_kgm2, mb.find("izz")),
             (af.ixz_kgm2, mb.find("ixz")), (af.wing_area_m2, me.find("wingarea")),
             (af.span_m, me.find("wingspan")), (af.chord_m, me.find("chord"))]
    for value, el in pairs:
        assert el.attrib["unit"] in ("KG", "KG*M2", "M2", "M")
        assert value == pytest.approx(float(el.text), rel=2e-4)
    assert mb.attrib.get("negated_crossproduct_inertia") == "false"
    assert af.ixz_kgm2 > 0  # Beard's J_xz sign
    sysdecl = _declared(SYSTEMS)
    assert af.elevator_min_rad == sysdecl["ftcbed/elevator/min-rad"]
    assert af.elevator_max_rad == sysdecl["ftcbed/elevator/max-rad"]
    assert af.elevator_rate_max_rad_s == sysdecl["ftcbed/elevator/rate-max-rad_sec"]
    assert af.elevator_tau_s == sysdecl["ftcbed/elevator/tau-sec"]
    lbf = _declared(XML)["propulsion/thrust-max-lbf"]
    assert af.thrust_max_n == pytest.approx(lbf * 4.4482216152605, rel=1e-15)


def test_unit_motor_gives_thrust_max_at_full_throttle():
    """The unit motor + direct thruster turn the applied throttle into
    throttle * thrust_max exactly (tolerance 1e-12 relative: JSBSim's 745.7 W/hp and 550
    ft*lbf/s/hp round trip)."""
    af = load_airframe()
    fdm = new_fdm()
    fdm["ic/h-sl-ft"] = 1000.0 / FT_M
    fdm["ic/vt-fps"] = 25.0 / FT_M
    for thr in (1.0, 0.37):
        fdm["fcs/throttle-cmd-norm"] = thr
        assert fdm.run_ic()
        assert fdm["ftcbed/throttle-applied-norm"] == thr
        thrust_n = fdm["propulsion/engine/thrust-lbs"] * 4.4482216152605
        assert thrust_n == pytest.approx(thr * af.thrust_max_n, rel=1e-12)


STATES = [  # alpha rad, q rad/s, elevator command rad, pitch-rate gust rad/s
    (0.0, 0.0, 0.0, 0.0),
    (0.105, 0.0, -0.126, 0.0),
    (-0.05, 0.3, 0.2, 0.0),
    (0.15, -0.2, -0.3, 0.05),
    (0.02, 0.1, 0.05, -0.08),
]


@pytest.mark.parametrize("alpha,q,de_cmd,qg", STATES)
def test_jsbsim_CL_CD_Cm_equal_the_airframe_formulas(alpha, q, de_cmd, qg):
    """(a) Same source. At a state set through JSBSim's ICs, the CL, CD, Cm JSBSim computes
    (its coefficient functions, and the lift and pitching moment it applies) equal
      CL = CL0 + CLalpha a + CLq c q_a/2V + CLde de,
      CD = CDp + (CL0 + CLalpha a)^2/(pi e AR) + CDde |de|,
      Cm = Cm0 + Cmalpha a + Cmq c q_a/2V + Cmde de,   q_a = q - q_gust,
    evaluated with load_airframe() numbers and the alpha, q, V, surface JSBSim reports.
    Tolerance 1e-9 relative (+1e-12 absolute for values near 0): the same doubles are
    multiplied in a different order; only rounding may differ."""
    af = load_airframe()
    fdm = new_fdm()
    fdm["ic/h-sl-ft"] = 1000.0 / FT_M
    fdm["ic/vt-fps"] = 25.0 / FT_M
    fdm["ic/alpha-rad"] = alpha
    fdm["ic/q-rad_sec"] = q
    fdm["ftcbed/elevator-cmd-in-rad"] = de_cmd
    fdm["ftcbed/gust/q-rad_sec"] = qg
    for _ in range(3):  # let the actuator move off zero (run_ic runs the FCS once)
        assert fdm.run_ic()
    a = fdm["aero/alpha-rad"]
    de = fdm["fcs/elevator-pos-rad"]
    v = fdm["velocities/vt-fps"] * FT_M
    qa = fdm["velocities/q-aero-rad_sec"] - qg
    assert a == pytest.approx(alpha, abs=1e-12)
    if de_cmd:
        assert de != 0.0
    assert fdm["aero/ftcbed/stall-sigma"] == 0.0
    k = af.chord_m / (2.0 * v)
    cl = af.CL0 + af.CLalpha * a + af.CLq * k * qa + af.CLde * de
    cd = af.CDp + (af.CL0 + af.CLalpha * a) ** 2 / (math.pi * af.oswald * af.aspect_ratio) \
        + af.CDde * abs(de)
    cm = af.Cm0 + af.Cmalpha * a + af.Cmq * k * qa + af.Cmde * de
    qbar_s = fdm["aero/qbar-psf"] * fdm["metrics/Sw-sqft"]
    tol = dict(rel=1e-9, abs=1e-12)
    assert fdm["aero/ftcbed/CL"] == pytest.approx(cl, **tol)
    assert fdm["aero/ftcbed/CD"] == pytest.approx(cd, **tol)
    assert fdm["aero/ftcbed/Cm"] == pytest.approx(cm, **tol)
    # what JSBSim actually applies (wind-axis lift, body pitching moment about the CG)
    # (JSBSim reports the wind-axis forces as positive lift and positive drag)
    assert fdm["forces/fwz-aero-lbs"] / qbar_s == pytest.approx(cl, **tol)
    assert fdm["forces/fwx-aero-lbs"] / qbar_s == pytest.approx(cd, **tol)
    assert fdm["moments/m-aero-lbsft"] / (qbar_s * fdm["metrics/cbarw-ft"]) == \
        pytest.approx(cm, **tol)
    # and the dynamic pressure is 1/2 rho V^2 with JSBSim's rho and true airspeed
    rho = fdm["atmosphere/rho-slugs_ft3"] * SLUGFT3_KGM3
    assert fdm["aero/qbar-psf"] * 4.4482216152605 / FT_M ** 2 == \
        pytest.approx(0.5 * rho * v * v, rel=1e-12)


def test_stall_blending_only_beyond_the_linear_range():
    """Beard's sigma (M = 50, alpha0 = 0.4712), floored at 1e-6: exactly 0 up to ~11 deg,
    then rising (0.5 at alpha0). Tolerance 1e-6 on sigma(alpha0) = 0.5 (the floor)."""
    fdm = new_fdm()
    fdm["ic/h-sl-ft"] = 1000.0 / FT_M
    fdm["ic/vt-fps"] = 25.0 / FT_M
    sig = {}
    for a in (0.0, 0.19, 0.30, 0.4712, 0.6):
        fdm["ic/alpha-rad"] = a
        assert fdm.run_ic()
        sig[a] = fdm["aero/ftcbed/stall-sigma"]
    assert sig[0.0] == 0.0 and sig[0.19] == 0.0
    assert 0.0 < sig[0.30] < 1e-3
    assert sig[0.4712] == pytest.approx(0.5, abs=1e-6)
    assert sig[0.6] > 0.99


def test_atmosphere_density_from_jsbsim():
    """Density is JSBSim's standard atmosphere: 1.2250 kg/m^3 at sea level and 1.1117 at
    1000 m (ISA; tolerance 1e-4 relative), decreasing with altitude, and cached: a second
    call at the same altitude is a cache hit (JSBSim is not asked again), and the shared
    FDM the densities are read from carries no state from one altitude to the next (a
    fresh read after others gives the same bits)."""
    from ftcbed.fdm.jsbsim.airframe import _density
    assert atmosphere_density_kgm3(0.0) == pytest.approx(1.2250, rel=1e-4)
    assert atmosphere_density_kgm3(1000.0) == pytest.approx(1.11166, rel=1e-4)
    assert atmosphere_density_kgm3(2000.0) < atmosphere_density_kgm3(1000.0)
    first = atmosphere_density_kgm3(1234.5)
    info = _density.cache_info()
    assert atmosphere_density_kgm3(1234.5) == first
    after = _density.cache_info()
    assert (after.hits, after.misses) == (info.hits + 1, info.misses)
    atmosphere_density_kgm3(3000.0)
    _density.cache_clear()
    assert atmosphere_density_kgm3(1234.5) == first


def test_airframe_fields_are_the_contract():
    names = [f.name for f in dataclasses.fields(Airframe)]
    expected = ["name", "mass_kg", "ixx_kgm2", "iyy_kgm2", "izz_kgm2", "ixz_kgm2",
                "wing_area_m2", "span_m", "chord_m", "CL0", "CLalpha", "CLq", "CLde", "CDp",
                "oswald", "Cm0", "Cmalpha", "Cmq", "Cmde", "thrust_max_n", "elevator_min_rad",
                "elevator_max_rad", "elevator_rate_max_rad_s", "elevator_tau_s"]
    assert names[:len(expected)] == expected
