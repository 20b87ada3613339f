"""Lateral laws: the registered bank/heading hold flown on its own (controller.lateral:
{name: hold}) to a heading and to a bank reference, the example full-axis plug-in, and the
conformance checker on lateral commands (a law and a plant that pass, and the planted
mistakes it must name)."""
from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("JSBSIM_DEBUG", "0")

import ftcbed  # noqa: E402
from ftcbed.controller.lateral import FullAxis, LateralGains, LateralHold  # noqa: E402
from ftcbed.fdm.jsbsim.plant import JSBSimPlant  # noqa: E402
from ftcbed.scenario.schema import load_scenario  # noqa: E402
from ftcbed.testing import check_plant, controller_problems, plant_problems  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CALM = ROOT / "scenarios" / "paper-calm.yaml"


def _setup(period_s=0.01):
    from ftcbed.flight.assemble import controller_setup
    return dataclasses.replace(controller_setup(load_scenario(CALM)), period_s=period_s)


def _full_axis(lateral):
    from ftcbed.flight.assemble import controller_for
    return FullAxis(controller_for(load_scenario(CALM)), lateral)


def test_hold_law_turns_to_a_heading_reference():
    """The registered hold (Aerosonde gains: k_psi 1, bank limit 0.35 rad) turns the
    Aerosonde from 0 to the reference's 30 deg: bank at its 20 deg limit during the turn
    (within 1 deg), heading within 1 deg of 30 and wings within 1 deg of level from 25 s on;
    the flight path stays within 1.5 deg of the prefiltered reference after 2 s (the
    turn, 1.06 deg of it here, is a disturbance to the longitudinal law)."""
    rec = ftcbed.fly(CALM, set={"controller.lateral": {"name": "hold"},
                                "reference.heading_deg": 30.0, "faults": [],
                                "duration_s": 35.0})
    t = np.asarray(rec["t_s"])
    phi, psi = np.degrees(rec["phi_rad"]), np.degrees(rec["psi_rad"])
    assert rec.meta.exit_status == "completed"
    assert np.max(phi) == pytest.approx(math.degrees(0.35), abs=1.0)
    late = t >= 25.0
    assert np.abs(psi[late] - 30.0).max() < 1.0 and np.abs(phi[late]).max() < 1.0
    assert np.all(np.isfinite(rec["aileron_cmd_rad"])) and np.all(np.isfinite(rec["heading_cmd_rad"]))
    assert np.degrees(np.abs(np.asarray(rec["gamma_rad"]) - rec["gamma_ref_rad"]))[t > 2].max() < 1.5


def test_hold_law_holds_a_bank_reference():
    """bank_deg 15: the bank settles to 15 deg (within 1.5 deg: the hold has no bank
    integral by default, the steady error is what k_phi leaves) and the heading turns right."""
    rec = ftcbed.fly(CALM, set={"controller.lateral": {"name": "hold"},
                                "reference.bank_deg": 15.0, "faults": [], "reference.segments": [],
                                "duration_s": 20.0})
    t = np.asarray(rec["t_s"])
    phi = np.degrees(rec["phi_rad"])[t >= 10.0]
    assert np.abs(phi - 15.0).max() < 1.5
    assert np.degrees(rec["psi_rad"][-1]) > 20.0


def test_full_axis_laws_conform():
    for lateral in (LateralHold(_setup()), _example_lateral()):
        assert controller_problems(_full_axis(lateral), period_s=0.01) == []


def _example_lateral():
    import sys
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        from full_axis import RudderAssistLateral
    finally:
        sys.path.remove(str(ROOT / "examples"))
    return RudderAssistLateral(_setup())


class _Degrees(LateralHold):
    def update(self, t_s, obs, reference):
        a, r = super().update(t_s, obs, reference)
        return math.degrees(a) * 50, r


class _Forgetful(LateralHold):
    """Planted: reset() leaves the integral."""
    def reset(self):
        if not hasattr(self, "_integral"):
            self._integral = 0.0


class _Silent(LateralHold):
    def update(self, t_s, obs, reference):
        return None, None


def test_checker_names_lateral_mistakes():
    s = _setup()
    gains = LateralGains(ki_phi_1_s=5.0)
    assert any("units: aileron_cmd_rad" in p
               for p in controller_problems(_full_axis(_Degrees(s)), period_s=0.01))
    assert any("reset determinism" in p
               for p in controller_problems(_full_axis(_Forgetful(s, gains)), period_s=0.01))
    assert any("no aileron or rudder command" in p
               for p in controller_problems(_full_axis(_Silent(s)), period_s=0.01))


class _IgnoresLateral(JSBSimPlant):
    """Planted: claims lateral_commands but drops them."""
    def _write_extra_commands(self, command):
        pass


def test_checker_on_plants_with_lateral_commands():
    check_plant(JSBSimPlant(sim_rate_hz=1000.0))
    bad = plant_problems(_IgnoresLateral(sim_rate_hz=1000.0))
    assert any("does not move the bank" in p for p in bad)


def test_lateral_metrics_against_closed_forms():
    """A synthetic record: heading 0.1 rad off a 0 command (error max = rms = 5.7296 deg),
    bank 0.2 sin(t) (max on the 0.01 s grid: 0.2 sin(1.57)), a bank command of
    0.1 rad on the second half (error max: max |0.1 - 0.2 sin t| over 5..10 s), a constant
    aileron 0.1 rad held over 10 s (effort 10 x 5.7296^2 deg^2 s), no rudder column in
    force (NaN), sideslip -0.05 rad, roll rate 0.2 cos(t)."""
    from ftcbed.flight.metrics import lateral_metrics
    t = np.arange(0, 1001) * 0.01
    bank = np.where(t >= 5.0, 0.1, np.nan)
    a = {"t_s": t, "phi_rad": 0.2 * np.sin(t), "psi_rad": np.full_like(t, 0.1),
         "heading_cmd_rad": np.zeros_like(t), "bank_cmd_rad": bank,
         "beta_rad": np.full_like(t, -0.05), "p_rad_s": 0.2 * np.cos(t),
         "aileron_rad": np.full_like(t, 0.1), "rudder_rad": np.full_like(t, np.nan)}
    m = lateral_metrics(a, np.ones(t.size, bool), t)
    assert m["heading_error_max_abs_deg"] == pytest.approx(math.degrees(0.1), rel=1e-12)
    assert m["heading_error_rms_deg"] == pytest.approx(math.degrees(0.1), rel=1e-12)
    assert m["bank_max_abs_deg"] == pytest.approx(math.degrees(0.2 * math.sin(1.57)), rel=1e-12)
    late = t >= 5.0
    assert m["bank_error_max_abs_deg"] == pytest.approx(
        math.degrees(np.max(np.abs(0.1 - 0.2 * np.sin(t[late])))), rel=1e-12)
    assert m["sideslip_max_abs_deg"] == pytest.approx(math.degrees(0.05), rel=1e-12)
    assert m["roll_rate_peak_deg_s"] == pytest.approx(math.degrees(0.2), rel=1e-12)
    assert m["aileron_effort_deg2_s"] == pytest.approx(10.0 * math.degrees(0.1) ** 2, rel=1e-9)
    assert math.isnan(m["rudder_effort_deg2_s"])


@pytest.mark.slow
def test_lateral_figure_only_for_flights_that_use_the_lateral_axis(tmp_path):
    """plot_run writes fig_lateral for a record with a law's aileron command or a lateral
    fault in its meta, and not for a longitudinal one (the paper's figures are unchanged)."""
    from ftcbed.outputs.figures import LATERAL_FIGURE, plot_run, uses_lateral_axis
    t = np.arange(0, 201) * 0.05
    base = {"t_s": t, "phi_rad": 0.1 * np.sin(t), "psi_rad": 0.01 * t, "beta_rad": 0 * t,
            "p_rad_s": 0.1 * np.cos(t), "heading_cmd_rad": 0 * t, "gamma_rad": 0 * t,
            "aileron_rad": 0.01 + 0 * t, "rudder_rad": 0 * t}
    nan = np.full(t.size, np.nan)
    longitudinal = dict(base, aileron_cmd_rad=nan, rudder_cmd_rad=nan)
    lateral = dict(base, aileron_cmd_rad=0.01 + 0 * t, rudder_cmd_rad=nan)
    meta = {"scenario_name": "s", "plant": "jsbsim", "controller": "c", "exit_status": "completed"}
    assert not uses_lateral_axis(longitudinal, meta) and uses_lateral_axis(lateral, meta)
    assert uses_lateral_axis(longitudinal, dict(meta, fault_events=[
        {"target": "rudder", "kind": "zero", "start_s": 1.0}]))
    for name, arrays in (("lon", longitudinal), ("lat", lateral)):
        paths = plot_run(arrays, meta, tmp_path / name)
        assert (LATERAL_FIGURE in [p.name for p in paths]) == (name == "lat")
