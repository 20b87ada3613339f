"""The lateral hold is written once (fdm/lateral_hold.py: LAW and GAINS): the XML JSBSim runs
(aircraft/systems/ftcbed_lateral.xml, and the gains ftcbed_fcs.xml declares) and the Python
law `hold` (ftcbed.controller.lateral.LateralHold) both come from it. Checked: the files are
the generated ones; on JSBSim's Aerosonde the Python law gives JSBSim's own hold command bit
for bit at every step (integral on); a gain or a step changed in the one place changes
both."""
from __future__ import annotations

import dataclasses
import math
import os

import pytest

os.environ.setdefault("JSBSIM_DEBUG", "0")

from ftcbed.controller.base import Reference  # noqa: E402
from ftcbed.controller.lateral import LateralGains, LateralHold  # noqa: E402
from ftcbed.fdm import lateral_hold  # noqa: E402
from ftcbed.fdm.jsbsim.fcs import native_fcs_xml  # noqa: E402
from ftcbed.fdm.jsbsim.plant import JSBSimPlant  # noqa: E402
from ftcbed.fdm.plant import CALM, InitialCondition, WindSample  # noqa: E402
from ftcbed.resources import aircraft_dir  # noqa: E402

RATE_HZ = 120.0


class _Setup:
    period_s = 1.0 / RATE_HZ


def test_lateral_file_is_the_generated_one():
    """aircraft/systems/ftcbed_lateral.xml is lateral_hold.system_xml() (regenerate with
    `python -m ftcbed.fdm.lateral_hold`)."""
    assert (aircraft_dir() / "systems" / "ftcbed_lateral.xml").read_text() == \
        lateral_hold.system_xml()


def test_python_law_is_jsbsims_hold_bit_for_bit():
    """Aerosonde, heading reference 10 deg off, a rolling gust, bank integral on (ki 0.3 in
    both): after every step JSBSim's ftcbed/lateral/{aileron,rudder}-cmd (computed by the
    XML at the state after the run) equal LateralHold.update on that step's observation,
    exactly (==), for 2 s."""
    gains = LateralGains(ki_phi_1_s=0.3)
    plant = JSBSimPlant(sim_rate_hz=RATE_HZ)
    ref = math.radians(10.0)          # inside the bank limit: the heading loop is not clipped
    plant.reset(InitialCondition(), 0)
    fdm = plant.fdm
    fdm["ftcbed/lateral/heading-ref-rad"] = ref
    fdm["ftcbed/lateral/ki-kphi"] = gains.ki_phi_1_s
    law = LateralHold(_Setup(), gains)
    reference = Reference(0.0, 25.0, heading_cmd_rad=ref)
    cmd = plant.trim_command()
    n_integral = 0
    for k in range(240):
        o = plant.step(cmd, WindSample(gust_pqr_rad_s=(0.3, 0.0, 0.1)) if k < 30 else CALM)
        ail, rud = law.update(k / RATE_HZ, o, reference)
        assert (ail, rud) == (fdm["ftcbed/lateral/aileron-cmd"], fdm["ftcbed/lateral/rudder-cmd"])
        assert law._integral == fdm["ftcbed/lateral/integral"]
        n_integral += abs(law._integral) > 1e-4
    assert n_integral > 100           # the integral term took part


def test_a_gain_changed_in_the_one_place_changes_both(monkeypatch):
    """Planted: the Aerosonde's k_phi 0.2 -> 0.3 in GAINS only. The FCS file generated for
    JSBSim declares 0.3 and the Python law's default gains are 0.3; the rudder step of LAW
    doubled changes both the generated XML and the Python command."""
    i = next(j for j, g in enumerate(lateral_hold.GAINS) if g.field == "k_phi")
    planted = list(lateral_hold.GAINS)
    planted[i] = dataclasses.replace(planted[i], aerosonde=0.3)
    monkeypatch.setattr(lateral_hold, "GAINS", tuple(planted))
    assert '<property value="0.3"> ftcbed/lateral/k-phi </property>' in native_fcs_xml()
    assert LateralGains().k_phi == 0.3
    obs = type("O", (), {"phi_rad": 0.1, "psi_rad": 0.0, "p_rad_s": 0.0, "r_rad_s": 0.2})()
    before_xml = lateral_hold.system_xml()
    before = LateralHold(_Setup()).update(0.0, obs, Reference(0.0, 25.0, heading_cmd_rad=0.0))
    assert before[0] == pytest.approx(-0.3 * 0.1, abs=1e-15)
    law = list(lateral_hold.LAW)
    out, expr, clip = law[-1]
    assert out == lateral_hold.RUDDER
    law[-1] = (out, expr + (("property", "two"),), clip)
    monkeypatch.setattr(lateral_hold, "LAW", tuple(law))
    assert "<property>two</property>" in lateral_hold.system_xml() != before_xml
    h = LateralHold(_Setup())
    h._gains["two"] = 2.0
    after = h.update(0.0, obs, Reference(0.0, 25.0, heading_cmd_rad=0.0))
    assert after == (before[0], 2.0 * before[1])
