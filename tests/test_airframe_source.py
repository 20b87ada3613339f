"""The airframe both plants fly against its published source: Beard & McLain, "Small
Unmanned Aircraft" (2012), appendix E, table E.2 (Aerosonde), as restated in the
project's notes (shared/notes/aerosonde.md).

What is checked is `ftcbed.fdm.jsbsim.airframe.load_airframe()`, i.e. the numbers read back THROUGH
JSBSim, not the XML text. Tolerances follow from JSBSim's own unit conversions (its
source, FGXMLElement.cpp / FGJSBBase.h, JSBSim 1.3): the XML gives SI, JSBSim stores
imperial with rounded factors, ftcbed.fdm.jsbsim.airframe converts back with the exact ones:

    length  M -> FT 3.2808399           (exact 3.28083989501...): relative +1.52e-9
    area    M2 -> FT2 3.2808399^2                                   : relative +3.04e-9
    mass    KG -> LBS 1/0.45359237 (exact), LBS -> SLUG 1/32.174049
            (exact g0/ft 32.17404856...)                            : relative -1.38e-8
    inertia KG*M2 -> SLUG*FT2 1/1.35594 (exact 1.35581794...)      : relative -9.00e-5
    dimensionless coefficients: no conversion                       : exact

So each number must equal table E.2 times JSBSim's factor times the exact inverse (to
1e-12 relative: double round-off), and lie within the factor's rounding of the table
value (asserted bounds 2e-9, 4e-9, 2e-8, 1e-4 relative, and 0 for the coefficients).
"""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from ftcbed.fdm.jsbsim.airframe import FT_M, LB_KG, SLUG_KG, SLUGFT2_KGM2, load_airframe

ROOT = Path(__file__).resolve().parent.parent

# JSBSim 1.3's conversion constants (see the module docstring)
JSB_M_FT = 3.2808399
JSB_SLUGTOLB = 32.174049
JSB_SLUGFT2_KGM2 = 1.35594

# Table E.2 (Beard & McLain 2012), SI; the note's names -> (Airframe field, kind)
TABLE_E2 = {
    "m": (13.5, "mass_kg", "mass"),
    "Jx": (0.8244, "ixx_kgm2", "inertia"),
    "Jy": (1.135, "iyy_kgm2", "inertia"),
    "Jz": (1.759, "izz_kgm2", "inertia"),
    "Jxz": (0.1204, "ixz_kgm2", "inertia"),
    "S": (0.55, "wing_area_m2", "area"),
    "b": (2.8956, "span_m", "length"),
    "c": (0.18994, "chord_m", "length"),
    "e": (0.9, "oswald", "coef"),
    "C_L0": (0.28, "CL0", "coef"),
    "C_La": (3.45, "CLalpha", "coef"),
    "C_Lq": (0.0, "CLq", "coef"),
    "C_Lde": (-0.36, "CLde", "coef"),
    "C_Dp": (0.0437, "CDp", "coef"),
    "C_Dq": (0.0, "coef:CDq", "coef"),
    "C_Dde": (0.0, "CDde", "coef"),
    "C_m0": (-0.02338, "Cm0", "coef"),
    "C_ma": (-0.38, "Cmalpha", "coef"),
    "C_mq": (-3.6, "Cmq", "coef"),
    "C_mde": (-0.5, "Cmde", "coef"),
    "M": (50.0, "coef:stall-M", "coef"),
    "alpha0": (0.4712, "coef:stall-alpha0-rad", "coef"),
    "C_Yb": (-0.98, "coef:CYbeta", "coef"),
    "C_Yp": (0.0, "coef:CYp", "coef"),
    "C_Yr": (0.0, "coef:CYr", "coef"),
    "C_lb": (-0.12, "coef:Clbeta", "coef"),
    "C_lp": (-0.26, "coef:Clp", "coef"),
    "C_lr": (0.14, "coef:Clr", "coef"),
    "C_nb": (0.25, "coef:Cnbeta", "coef"),
    "C_np": (0.022, "coef:Cnp", "coef"),
    "C_nr": (-0.35, "coef:Cnr", "coef"),
}

# what JSBSim's rounded factor does to a number, and the bound asserted on it
FACTOR = {
    "length": JSB_M_FT * FT_M,
    "area": (JSB_M_FT * FT_M) ** 2,
    "mass": (1.0 / LB_KG) / JSB_SLUGTOLB * SLUG_KG,
    "inertia": SLUGFT2_KGM2 / JSB_SLUGFT2_KGM2,
    "coef": 1.0,
}
BOUND = {"length": 2e-9, "area": 4e-9, "mass": 2e-8, "inertia": 1e-4, "coef": 0.0}


def _value(af, field):
    if field.startswith("coef:"):
        return af.coef(field[len("coef:"):])
    return getattr(af, field)


@pytest.mark.parametrize("name", sorted(TABLE_E2))
def test_airframe_equals_table_e2_through_jsbsim(name):
    """Each number = table E.2 x JSBSim's conversion round trip (1e-12 relative), and
    within that factor's rounding of the published value (BOUND)."""
    published, field, kind = TABLE_E2[name]
    got = _value(load_airframe(), field)
    assert got == pytest.approx(published * FACTOR[kind], rel=1e-12, abs=0.0)
    if published == 0.0:
        assert got == 0.0
    else:
        assert abs(got / published - 1.0) <= BOUND[kind], (name, got, published)


def test_conversion_bounds_are_what_the_factors_give():
    """The BOUNDs are not loose: each is the factor's actual rounding error (measured
    1.52e-9, 3.04e-9, 1.38e-8, 9.00e-5) rounded up by less than 50 %."""
    for kind, bound in BOUND.items():
        err = abs(FACTOR[kind] - 1.0)
        assert err <= bound and (kind == "coef" or err > bound / 1.5), (kind, err, bound)


def _notes_file():
    for base in (ROOT.parent, ROOT.parent.parent):
        p = base / "shared" / "notes" / "aerosonde.md"
        if p.is_file():
            return p
    return None


def test_table_here_matches_the_projects_notes():
    """The table above is the one in shared/notes/aerosonde.md (when the notes are beside
    the repository, as on the developers' machines and in CI): every `name = value` of
    the note that this test uses has the same value."""
    p = _notes_file()
    if p is None:
        pytest.skip("shared/notes/aerosonde.md is not beside this checkout")
    text = p.read_text()
    found = {m.group(1): float(m.group(2))
             for m in re.finditer(r"\b([A-Za-z_0-9]+) = (-?\d+(?:\.\d+)?)", text)}
    for name, (published, _, _) in TABLE_E2.items():
        assert name in found, name
        assert found[name] == published, (name, found[name], published)
