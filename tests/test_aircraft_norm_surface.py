"""An aircraft whose elevator exists only as a normalised position (the T38: its FCS writes
fcs/elevator-pos-norm, its aerodynamics read it, nothing writes fcs/elevator-pos-rad): the
wrapper gives the position an angle of NORM_SURFACE_RAD_PER_UNIT rad per unit, so the travel
is the FCS's own aerosurface_scale range, the identified Cm_de / CL_de are the aircraft's own
coefficients per unit of that position, and the faults act on the position the aerodynamics
read; an aircraft with a radian surface (c172x) gets no such channel."""
from __future__ import annotations

import os
import tempfile
import xml.etree.ElementTree as ET

import pytest

os.environ.setdefault("JSBSIM_DEBUG", "0")
os.environ.setdefault("FTCBED_CACHE_DIR", tempfile.mkdtemp(prefix="ftcbed-test-cache-"))

from ftcbed.fdm.jsbsim.aircraft import norm_only_elevator, resolve_aircraft  # noqa: E402
from ftcbed.fdm.jsbsim.fcs import NORM_SURFACE_RAD_PER_UNIT  # noqa: E402
from ftcbed.fdm.jsbsim.fgfdm import c_stdout_silenced  # noqa: E402
from ftcbed.fdm.jsbsim.identify import identify  # noqa: E402

#: T38.xml: aerosurface_scale "Elevator Control" range -1.0 .. 0.583; CLde 0.06, Cmde -0.195
T38_RANGE = (-1.0, 0.583)
T38_CLDE, T38_CMDE = 0.06, -0.195


def test_t38_elevator_angle_is_its_normalised_position():
    ac = resolve_aircraft("T38")
    m = ac.elevator
    assert not m.pilot and m.sign == 1
    assert (m.min_rad, m.max_rad) == pytest.approx(
        tuple(NORM_SURFACE_RAD_PER_UNIT * r for r in T38_RANGE), abs=1e-12)
    fdm = ac.new_fdm(1 / 120)
    fdm["ic/h-sl-ft"] = 10000.0
    fdm["ic/vt-fps"] = 500.0
    assert fdm.run_ic()
    fdm["ftcbed/elevator-cmd-in-rad"] = -0.4
    fdm["ftcbed/fault/elevator-effectiveness"] = 0.5      # the fault before the aircraft's FCS
    for _ in range(5):
        fdm.run()
    assert fdm["fcs/elevator-pos-norm"] == pytest.approx(-0.2 / NORM_SURFACE_RAD_PER_UNIT,
                                                         abs=1e-9)
    assert fdm["fcs/elevator-pos-rad"] == pytest.approx(-0.2, abs=1e-9)


def test_t38_identified_elevator_power_is_its_own_coefficient():
    """CL_de to 1e-6 (a linear term on the norm); Cm_de to 2 % (the XML's -0.195 about its
    moment reference; the identification's about the CG adds CL_de x the CG-to-reference arm)."""
    i = identify("T38", 125.0, 1000.0, 0.0)
    assert max(abs(r) for r in i.trim.residual) <= 1e-3
    assert i.airframe.CLde == pytest.approx(T38_CLDE / NORM_SURFACE_RAD_PER_UNIT, rel=1e-6)
    assert i.airframe.Cmde == pytest.approx(T38_CMDE / NORM_SURFACE_RAD_PER_UNIT, rel=0.02)


def test_radian_surface_gets_no_angle_channel():
    with c_stdout_silenced():
        assert norm_only_elevator(resolve_aircraft("c172x")) is False
    text = next((resolve_aircraft("c172x").root / "aircraft" / "c172x").glob("c172x.xml")).read_text()
    assert "ftcbed elevator angle" not in text


def test_t38_angle_is_written_once_as_the_declared_function():
    """The wrapped T38's file read with ElementTree (not JSBSim's parser): in its
    <flight_control> exactly one component outputs fcs/elevator-pos-rad (the T38's own FCS
    writes none), an fcs_function fcs/elevator-pos-norm x NORM_SURFACE_RAD_PER_UNIT; flown
    at two commands, JSBSim's fcs/elevator-pos-rad is that product of its own
    fcs/elevator-pos-norm exactly. Behaviour only: the channel's and the function's names
    (labels nothing reads) and whitespace or stray text (JSBSim's parser drops character
    data between elements) are not pinned (docs/testing.md, the fcs_norm verdicts)."""
    ac = resolve_aircraft("T38")
    (fc,) = ET.parse(ac.root / "aircraft" / "T38" / "T38.xml").getroot().iter("flight_control")
    (fn,) = [e for e in fc.iter() if any(o.tag == "output" and (o.text or "").strip()
                                         == "fcs/elevator-pos-rad" for o in e)]
    assert fn.tag == "fcs_function"
    (prod,) = list(fn.find("function"))
    assert prod.tag == "product"
    (prop, val) = list(prod)
    assert (prop.tag, prop.text.strip(), val.tag) == ("property", "fcs/elevator-pos-norm", "value")
    assert float(val.text) == NORM_SURFACE_RAD_PER_UNIT
    fdm = ac.new_fdm(1 / 120)
    assert fdm.run_ic()
    for cmd_rad in (-0.3, 0.2):
        fdm["ftcbed/elevator-cmd-in-rad"] = cmd_rad
        for _ in range(5):
            fdm.run()
        assert fdm["fcs/elevator-pos-norm"] != 0.0
        assert fdm["fcs/elevator-pos-rad"] == NORM_SURFACE_RAD_PER_UNIT * fdm["fcs/elevator-pos-norm"]
