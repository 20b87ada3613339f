"""The aircraft survey on a few aircraft (the full survey is run by hand: docs/aircraft.md),
and ControllerSetup's trim point and linear model (issue 24, items 3 and 8)."""
from __future__ import annotations

import os
import tempfile

import pytest

os.environ.setdefault("FTCBED_CACHE_DIR", tempfile.mkdtemp(prefix="ftcbed-test-cache-"))

from ftcbed.campaign import aircraft_survey as sv  # noqa: E402


@pytest.mark.slow
def test_survey_rows_and_table(tmp_path):
    rows = [sv.survey_one("c172x", "bundled"), sv.survey_one("ball", "bundled")]
    c, ball = rows
    assert ball.kind == "test object (sphere)" and not ball.flights
    # a condition of its own: between its stall speed and its envelope's maximum
    assert c.stall_speed_mps < c.airspeed_mps < 3.5 * c.stall_speed_mps
    assert c.trim_method == "jsbsim" and not c.sanity
    assert set(c.flights) == {"paper", "pi"} and c.flies
    for f in c.flights.values():
        assert f["status"] == "completed" and f["e1_max_deg"] < sv.FLY_E1_MAX_DEG
    s = sv.summary(rows)
    assert s["fixed_wing"] == 1 and s["fly"] == 1 and s["excluded"] == {"ball": ball.kind}
    doc = tmp_path / "a.md"
    doc.write_text(f"# x\n{sv.BEGIN}\nold\n{sv.END}\ntail\n")
    sv.write_markdown(doc, rows)
    text = doc.read_text()
    assert "old" not in text and text.endswith(f"{sv.END}\ntail\n")
    assert "| c172x |" in text and "1 of 1 fixed-wing" in text


def test_failure_reason_is_kept_whole():
    long_reason = "x" * 500
    row = sv.SurveyRow("a", "bundled", error=long_reason, stall_speed_mps=20.0)
    assert long_reason in sv.markdown([row])
    assert not row.flies


def test_sanity_signs():
    good = {"CLalpha": 5.0, "Cmalpha": -1.0, "Cmq": -10.0, "Cmde": -1.2}
    assert sv._sanity(good) == []
    assert sv._sanity({**good, "Cmalpha": 0.2}) == ["Cmalpha +0.2 (< 0 expected)"]


@pytest.mark.slow
def test_controller_setup_carries_trim_and_linear_model():
    from ftcbed.flight.assemble import controller_setup
    from ftcbed.resources import scenarios_dir
    from ftcbed.scenario.schema import load_scenario
    sc = load_scenario(scenarios_dir() / "j3cub-calm.yaml")
    setup = controller_setup(sc)
    assert setup.trim_point.method in ("jsbsim", "ftcbed", "time-march")
    m = setup.linear_model()
    assert m is setup.linear_model()                   # computed once
    assert m.airspeed_mps == sc.initial.airspeed_mps and m.A.shape == (5, 5)
    assert m.u0[0] == pytest.approx(setup.trim_point.elevator_rad, abs=1e-12)
    native = controller_setup(load_scenario(scenarios_dir() / "paper-calm.yaml"))
    assert native.trim_point is None
    full = native.linear_model(full=True)         # the Aerosonde's, radian lateral inputs
    assert full.aircraft == "aerosonde" and full.A.shape == (10, 10)
    assert full.inputs[2:] == ("aileron_rad", "rudder_rad") and full is native.linear_model(full=True)


@pytest.mark.slow
def test_no_level_flight_flies_a_powered_descent():
    """The B17's unsupercharged engines (472 of 1200 hp at 1000 m) hold level flight at no
    survey speed: its condition is a steady powered descent (POWERED_DESCENT_DEG), trimmed
    with the throttle inside its range, and the calm case flies from it."""
    row = sv.survey_one("B17", "bundled")
    assert row.error is None and row.descent and "no trim" in row.descent
    assert row.gamma_deg in sv.POWERED_DESCENT_DEG and not row.glider
    assert row.stall_speed_mps < row.airspeed_mps < 3.5 * row.stall_speed_mps
    assert max(abs(r) for r in row.trim_residual[:2]) <= 1e-3
    assert 0.0 < row.throttle < 1.0
    assert row.flies
    assert f"descent {row.gamma_deg:g} deg" in sv.markdown([row])


def test_normalised_elevator_is_stated_in_the_row():
    """A row of an aircraft whose elevator is a normalised position (Aircraft.elevator_unit
    "norm", the T38) says so in the table; a radian one's does not."""
    def row(unit):
        return sv.SurveyRow("T38", "bundled", airspeed_mps=120.6, stall_speed_mps=80.0,
                            trim_method="jsbsim", alpha_deg=3.0, elevator_deg=-5.0,
                            throttle=0.5, elevator_unit=unit)
    note = "The elevator column is its normalised position, 1 rad per unit: it declares no angle."
    assert note in sv.markdown([row("norm")])
    assert "normalised" not in sv.markdown([row("rad")])


def test_a_survey_of_some_aircraft_merges_into_the_stored_rows(tmp_path):
    """`--markdown` with names: their rows replace theirs among the stored ones (the rows file
    beside the page), the others and the counts are kept; without names the table is the
    survey's alone."""
    def row(name, e1):
        r = sv.SurveyRow(name, "jsbsim", airspeed_mps=50.0, stall_speed_mps=30.0,
                         trim_method="jsbsim", alpha_deg=2.0, elevator_deg=-1.0, throttle=0.5)
        r.flights = {"paper": {"status": "completed", "e1_max_deg": e1,
                               "flies": e1 < sv.FLY_E1_MAX_DEG, "reason": f"max |e1| {e1:g} deg",
                               "saturated_s": 0.0, "limit_cycle": False,
                               "limit_cycle_hz": None}}
        return r
    doc = tmp_path / "a.md"
    doc.write_text(f"# x\n{sv.BEGIN}\nold\n{sv.END}\ntail\n")
    sv.write_markdown(doc, [row("A", 1.0), row("B", 9.0), row("C", 2.0)])
    assert sv.rows_path(doc) == tmp_path / "a-survey.json"
    assert "2 of 3 fixed-wing" in doc.read_text()
    shown = sv.write_markdown(doc, [row("B", 1.5), row("D", 3.0)], merge=True)
    assert [r.name for r in shown] == ["A", "B", "C", "D"]
    text = doc.read_text()
    assert "4 of 4 fixed-wing" in text and "| B |" in text and "flies (1.50;" in text
    assert "flies (1.00;" in text and "flies (2.00;" in text and text.endswith("tail\n")
    assert [r.name for r in sv.load_rows(sv.rows_path(doc))] == ["A", "B", "C", "D"]
    sv.write_markdown(doc, [row("C", 2.0)])
    assert "1 of 1 fixed-wing" in doc.read_text()


def test_a_flight_that_flies_states_its_saturation_and_limit_cycle():
    """The table states, beside "flies", the time the command is beyond the travel and the
    limit-cycle verdict (fly_calm's saturated_s, limit_cycle, limit_cycle_hz); a row stored
    without them says they are not yet measured."""
    f = {"status": "completed", "e1_max_deg": 2.1669, "flies": True, "reason": "",
         "saturated_s": 35.92, "limit_cycle": True, "limit_cycle_hz": 4.3458}
    assert sv._cell(f) == "flies (2.17; saturated 36 s, limit cycle 4.3 Hz)"
    calm = dict(f, saturated_s=0.0, limit_cycle=False, limit_cycle_hz=None)
    assert sv._cell(calm) == "flies (2.17; saturated 0 s, no limit cycle)"
    bad = dict(calm, flies=False, reason="post-step max |e1| 7.00 deg >= 6")
    assert sv._cell(bad) == "post-step max /e1/ 7.00 deg >= 6 (saturated 0 s, no limit cycle)"
    old = {k: v for k, v in f.items() if k not in ("saturated_s", "limit_cycle", "limit_cycle_hz")}
    assert sv._cell(old) == "flies (2.17; saturation, limit cycle not yet measured)"
    row = sv.SurveyRow("T38", "bundled", airspeed_mps=120.6, stall_speed_mps=80.0,
                       trim_method="jsbsim", alpha_deg=3.0, elevator_deg=-5.0, throttle=0.5)
    row.flights = {"paper": f}
    assert "not yet measured for" not in sv.markdown([row])
    row.flights = {"paper": f, "pi": old}
    assert "Saturation and limit cycle not yet measured for 1 of 1 rows" in sv.markdown([row])


@pytest.mark.slow
def test_the_survey_flight_states_what_the_run_summary_states():
    """fly_calm's saturation time and limit-cycle verdict are those `ftcbed run` computes for
    the same flight (compute_metrics' run window, as metrics.json and the summary's WARNING
    line give them): the T38's paper-law calm case "flies" (post-step max |e1| < 6 deg) with
    its elevator command beyond the travel most of the run and a limit cycle; the PI law's
    does neither."""
    import ftcbed
    from ftcbed.flight.metrics import compute_metrics
    from ftcbed.resources import scenarios_dir
    f = sv.fly_calm("T38", 120.6, sv.ALTITUDE_M, "proposed")
    rec = ftcbed.fly(scenarios_dir() / "paper-calm.yaml", set={
        "plant.aircraft": "T38", "initial.airspeed_mps": 120.6, "faults": []})
    run = compute_metrics(rec, rec.meta)["windows"]["run"]
    assert f["flies"] and f["limit_cycle"] is True and run["limit_cycle"] is True
    assert f["saturated_s"] == run["elevator_saturated_s"] > 30.0
    assert f["limit_cycle_hz"] == run["limit_cycle_freq_hz"]
