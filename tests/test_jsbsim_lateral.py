"""The lateral hold inside JSBSim's FCS (aircraft/systems/ftcbed_lateral.xml): the law with
the gains the XML declares, its one-step timing (the command acting over a step is the law at
the state before the step), heading recovery after a disturbance, the wrapped aircraft's
placed gains, and names that fail loudly."""
from __future__ import annotations

import math
import os
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

os.environ.setdefault("JSBSIM_DEBUG", "0")

from ftcbed.fdm.jsbsim.plant import (PROPERTIES, ROLL_KI_1_S, ROLL_WN_RAD_S,  # noqa: E402
                              YAW_DAMPING_1_S, JSBSimPlant)
from ftcbed.fdm.plant import CALM, InitialCondition, PlantError, WindSample  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
FCS_XML = ROOT / "aircraft" / "systems" / "ftcbed_fcs.xml"


def _declared(xml: Path) -> dict[str, float]:
    """The <property value=...> declarations of a system file (read without JSBSim)."""
    return {p.text.strip(): float(p.get("value")) for p in ET.parse(xml).getroot().iter("property")
            if p.get("value") is not None}


def _law(gains: dict[str, float], heading_ref_rad: float, phi, psi, p, r) -> tuple[float, float]:
    """The hold of the header of ftcbed_lateral.xml without integral (the Aerosonde's):
    written here from the header, as the independent reference."""
    e = heading_ref_rad - psi
    e = math.atan2(math.sin(e), math.cos(e))
    phi_cmd = min(max(gains["ftcbed/lateral/k-psi"] * e, gains["ftcbed/lateral/phi-min-rad"]),
                  gains["ftcbed/lateral/phi-max-rad"])
    ail = gains["ftcbed/lateral/k-phi"] * (phi_cmd - phi) - gains["ftcbed/lateral/k-p"] * p
    return ail, gains["ftcbed/lateral/k-r"] * r


@pytest.fixture(scope="module")
def plant():
    return JSBSimPlant(sim_rate_hz=120.0)


def test_fcs_hold_is_the_declared_law_one_step_late(plant):
    """Flying east through a rolling gust: after every step the hold's command equals the
    law (gains read from ftcbed_fcs.xml) at the observed state to 1e-15, and the aileron and
    rudder inputs the actuators take in the NEXT step are exactly that command (the timing
    of a command written before run())."""
    gains = _declared(FCS_XML)
    assert gains["ftcbed/lateral/k-phi"] == 0.2 and gains["ftcbed/lateral/k-r"] == 0.1
    ref = math.radians(90.0)
    plant.reset(InitialCondition(heading_rad=ref), 0)
    fdm = plant.fdm
    cmd = plant.trim_command()
    prev = None
    n_moving = 0
    for k in range(240):
        wind = WindSample(gust_pqr_rad_s=(0.3, 0.0, 0.1)) if k < 30 else CALM
        o = plant.step(cmd, wind)
        if prev is not None:     # consumed in this step: the command after the last one
            assert fdm["ftcbed/aileron-in-rad"] == prev[0]
            assert fdm["ftcbed/rudder-in-rad"] == prev[1]
        ail, rud = _law(gains, ref, o.phi_rad, o.psi_rad, o.p_rad_s, o.r_rad_s)
        prev = (fdm["ftcbed/lateral/aileron-cmd"], fdm["ftcbed/lateral/rudder-cmd"])
        assert prev[0] == pytest.approx(ail, abs=1e-15)
        assert prev[1] == pytest.approx(rud, abs=1e-15)
        n_moving += abs(ail) > 1e-4
    assert n_moving > 100        # the gust made the hold work


def test_fcs_hold_recovers_heading_after_a_roll_gust(plant):
    """A roll gust of -0.5 rad/s for 0.5 s, flying east: bank < 10 deg and heading within
    3 deg during the recovery (measured 7.6 and 1.9 deg); 10 s after the gust wings level
    and on the heading within 0.1 deg (measured 0.034 and 0.024 deg)."""
    ref = math.radians(90.0)
    plant.reset(InitialCondition(heading_rad=ref), 0)
    cmd = plant.trim_command()
    n = round(1.0 / plant.dt_s)
    gust = WindSample(gust_pqr_rad_s=(-0.5, 0.0, 0.0))
    obs = [plant.step(cmd, gust) for _ in range(n // 2)]
    obs += [plant.step(cmd, CALM) for _ in range(10 * n)]
    assert max(abs(o.phi_rad) for o in obs) > math.radians(3.0)    # it was disturbed
    assert max(abs(o.phi_rad) for o in obs) < math.radians(10.0)
    assert max(abs(o.psi_rad - ref) for o in obs) < math.radians(3.0)
    assert abs(obs[-1].phi_rad) < math.radians(0.1)
    assert abs(obs[-1].psi_rad - ref) < math.radians(0.1)


def test_hold_is_off_in_the_trim_and_on_in_flight(plant):
    """The trim sees the plain command inputs (hold-on 0 while trimming); reset() switches
    the hold on, with this flight's heading and dt."""
    ic = InitialCondition(heading_rad=1.0)
    p = JSBSimPlant(sim_rate_hz=120.0)
    fdm = p.fdm
    assert fdm["ftcbed/lateral/hold-on"] == 0.0
    p.reset(ic, 0)
    assert fdm["ftcbed/lateral/hold-on"] == 1.0
    assert fdm["ftcbed/lateral/heading-ref-rad"] == 1.0
    assert fdm["ftcbed/lateral/dt-sec"] == p.dt_s


def test_wrapped_aircraft_gains_are_the_placed_ones():
    """A wrapped c172x: the hold's gains in JSBSim place the roll loop at wn (k_phi L_da =
    wn^2), the yaw damper adds YAW_DAMPING_1_S (-k_r N_dr), the bank integral is
    ROLL_KI_1_S of k_phi, the commands are normalised (+-1); relative 1e-12."""
    p = JSBSimPlant("c172x", 200.0)
    p.reset(InitialCondition(altitude_m=1000.0, airspeed_mps=45.0), seed=1)
    ex = dict(p.identification.extras)
    f = p.fdm
    k_phi = f["ftcbed/lateral/k-phi"]
    assert k_phi * ex["Lda_rad_s2"] == pytest.approx(ROLL_WN_RAD_S ** 2, rel=1e-12)
    assert -f["ftcbed/lateral/k-r"] * ex["Ndr_rad_s2"] == pytest.approx(YAW_DAMPING_1_S, rel=1e-12)
    assert f["ftcbed/lateral/ki-kphi"] == pytest.approx(ROLL_KI_1_S * k_phi, rel=1e-12)
    assert (f["ftcbed/lateral/min-cmd"], f["ftcbed/lateral/max-cmd"]) == (-1.0, 1.0)
    assert f["ftcbed/lateral/hold-on"] == 1.0
    # the hold flies the aircraft's own command inputs, one step late
    cmd = p.trim_command()
    p.step(cmd, WindSample(gust_pqr_rad_s=(0.2, 0.0, 0.0)))
    a = f["ftcbed/lateral/aileron-cmd"]
    p.step(cmd, CALM)
    assert f["fcs/aileron-cmd-norm"] == a != 0.0


def test_misspelled_hold_property_fails_at_start_up():
    """A hold property the plant resolves, misspelled, fails at construction naming it."""
    class Bad(JSBSimPlant):
        @classmethod
        def property_map(cls):
            return dict(PROPERTIES, k_phi="ftcbed/lateral/k-phii")

    with pytest.raises(PlantError, match="ftcbed/lateral/k-phii"):
        Bad()


def test_misspelled_state_in_the_law_fails_at_the_first_run_ic(tmp_path):
    """A state property misspelled inside ftcbed_lateral.xml is not created silently: JSBSim
    raises at the first run_ic (the start of reset), naming it."""
    import jsbsim
    shutil.copytree(ROOT / "aircraft", tmp_path / "aircraft")
    f = tmp_path / "aircraft" / "systems" / "ftcbed_lateral.xml"
    text = f.read_text()
    assert "<property>attitude/phi-rad</property>" in text
    f.write_text(text.replace("<property>attitude/phi-rad</property>",
                              "<property>attitude/phi-radd</property>"))
    fdm = jsbsim.FGFDMExec(str(tmp_path))
    fdm.set_engine_path("aircraft/engine")
    fdm.set_systems_path("aircraft/systems")
    assert fdm.load_model("aerosonde")
    with pytest.raises(Exception, match="attitude/phi-radd"):
        fdm.run_ic()
