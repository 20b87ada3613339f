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



def test_t38_elevator_unit_is_read_back_and_stated_in_every_run():
    """Aircraft.elevator_unit is "norm" for the T38 as built and as read back from the
    wrapper cache's ftcbed-wrapper.json ("rad" for the c172x); the notes of either plant (and
    so compare's) and the aircraft list row state that its elevator columns are a position."""
    import dataclasses
    import json

    from ftcbed.fdm.jsbsim.aircraft import elevator_unit_note
    from ftcbed.flight.assemble import plant_notes
    from ftcbed.resources import scenario_file
    from ftcbed.scenario.schema import load_scenario
    ac = resolve_aircraft("T38")
    assert ac.elevator_unit == "norm"
    meta = json.loads((ac.root / "ftcbed-wrapper.json").read_text())
    assert meta["elevator_from_norm"] is True
    assert resolve_aircraft.__wrapped__("T38").elevator_unit == "norm"   # read from the cache
    assert resolve_aircraft("c172x").elevator_unit == "rad"
    want = ("the elevator columns of this aircraft (T38) are its normalised position, "
            f"{NORM_SURFACE_RAD_PER_UNIT:g} rad per unit: it declares no angle")
    assert elevator_unit_note("T38") == want
    assert elevator_unit_note("c172x") == "" and elevator_unit_note("aerosonde") == ""
    sc = load_scenario(scenario_file("paper-calm.yaml"), overrides=(
        "plant.aircraft=T38", "initial.airspeed_mps=150", "initial.altitude_m=3000"))
    for caps, plant in ((frozenset({"six_dof"}), "jsbsim"), (frozenset(), "ideal")):
        assert f"plant.aircraft: {want}" in plant_notes(sc, caps, plant), plant
    sc = dataclasses.replace(sc, plant=dataclasses.replace(sc.plant, aircraft="c172x"))
    assert not any("normalised" in n for n in plant_notes(sc, frozenset({"six_dof"}), "jsbsim"))


def test_aircraft_list_row_states_a_normalised_elevator(monkeypatch, capsys):
    """`ftcbed aircraft list` prints the unit of a "norm" elevator's travel in its row, not
    of a radian one's (the rows as fleet.aircraft_list gives them: its T38 row from
    resolve_aircraft, the c172x's made up)."""
    from ftcbed.cli.main import main
    from ftcbed.fdm.jsbsim import fleet
    t38 = resolve_aircraft("T38")
    rows = [{"name": "T38", "origin": "bundled", "engines": t38.n_engines,
             "elevator_unit": t38.elevator_unit, "elevator_min_rad": t38.elevator.min_rad,
             "elevator_max_rad": t38.elevator.max_rad},
            {"name": "c172x", "origin": "bundled", "engines": 1, "elevator_unit": "rad",
             "elevator_min_rad": -0.4, "elevator_max_rad": 0.3}]
    monkeypatch.setattr(fleet, "aircraft_list", lambda **kw: rows)
    assert main(["aircraft", "list"]) == 0
    out = capsys.readouterr().out.splitlines()
    t38_line = next(x for x in out if x.startswith("T38"))
    assert t38_line.endswith("(normalised position x 1 rad: no angle)")
    assert "normalised" not in next(x for x in out if x.startswith("c172x"))


# a T38 scenario whose elevator values carry no angle unit; the test adds one line to it
_NO_ANGLE = """name: t38-units
duration_s: 10.0
initial: {altitude_m: 3000.0, airspeed_mps: 150.0, gamma_deg: 0.0, start: trim}
plant:
  name: jsbsim
  aircraft: AIRCRAFT
  actuators:
    elevator: {tau_s: 0.02}
faults:
  - {target: elevator, kind: effectiveness, start_s: 2.0, end_s: 4.0, magnitude: 0.7}
  - {target: elevator, kind: position_limit, start_s: 3.0, end_s: 4.0, magnitude: 0.5}
  - {target: throttle, kind: bias, start_s: 4.0, magnitude: 0.1}
"""
#: (key the error names, the text that gives it, the line it is on in the file)
_ANGLE_VALUED = [
    ("plant.actuators.elevator.min_deg", ("{tau_s: 0.02}", "{tau_s: 0.02, min_deg: -20.0}"), 8),
    ("plant.actuators.elevator.max_deg", ("{tau_s: 0.02}", "{max_deg: 15.0}"), 8),
    ("plant.actuators.elevator.rate_limit_deg_s",
     ("{tau_s: 0.02}", "{rate_limit_deg_s: 60.0}"), 8),
    ("faults.3.magnitude", ("magnitude: 0.1}\n", "magnitude: 0.1}\n  - {target: elevator, "
                            "kind: bias, start_s: 5.0, magnitude: 0.05}\n"), 13),
    ("faults.3.magnitude", ("magnitude: 0.1}\n", "magnitude: 0.1}\n  - {target: elevator, "
                            "kind: runaway, start_s: 5.0, magnitude: 0.1}\n"), 13),
]


def _validate(tmp_path, text: str, capsys):
    from ftcbed.cli.main import main
    path = tmp_path / "t38.yaml"
    path.write_text(text)
    code = main(["validate", str(path)])
    out, err = capsys.readouterr()
    return code, out, [ln for ln in err.splitlines() if ln.strip()], path


@pytest.mark.parametrize("key, edit, line", _ANGLE_VALUED)
def test_an_angle_for_the_t38_elevator_is_refused_with_its_line(tmp_path, capsys, key, edit,
                                                                line):
    """An elevator value in deg, rad or rad/s on an aircraft whose elevator is a normalised
    position (Aircraft.elevator_unit "norm") is bad input: exit 2, one line naming the file,
    the key's line, the key and what to give instead. The same file on the c172x (a radian
    elevator) and without the angle on the T38 validates. Before: every one validated
    (exit 0); the run's notes stated the unit."""
    base = _NO_ANGLE.replace("AIRCRAFT", "T38")
    code, out, err, path = _validate(tmp_path, base.replace(*edit), capsys)
    assert code == 2 and out == "", (code, out, err)
    assert len(err) == 1, err
    assert err[0].startswith(f"ftcbed: error: {path}:{line}: {key}: the T38's elevator is a "
                             "normalised position (-1 .. +0.583, flown as 1 rad per unit), "
                             "not an angle"), err[0]
    assert ("position_limit" in err[0]) != ("rate_limit_deg_s" in key)     # what to give instead
    assert "Traceback" not in err[0]
    assert _validate(tmp_path, base, capsys)[0] == 0                   # no angle: flies
    radian = _NO_ANGLE.replace("AIRCRAFT", "c172x").replace("150.0", "45.0")
    assert _validate(tmp_path, radian.replace(*edit), capsys)[0] == 0  # a radian elevator


def test_fly_refuses_an_angle_for_the_t38_elevator_before_building_it(monkeypatch):
    """ftcbed.fly (every campaign and benchmark run) refuses it too, before the plant is
    built: PlantError naming the key (a campaign or benchmark run: plant_error)."""
    import ftcbed
    from ftcbed.fdm.plant import PlantError
    from ftcbed.flight import assemble

    def no_build(*a, **kw):
        raise AssertionError("the plant was built")
    monkeypatch.setattr(assemble, "build_plant", no_build)
    sets = {"plant.aircraft": "T38", "initial.airspeed_mps": 150.0,
            "initial.altitude_m": 3000.0}
    with pytest.raises(PlantError, match=r"^faults\.1\.magnitude: the T38's elevator is a "
                                         r"normalised position"):
        ftcbed.fly("scenarios/paper-calm.yaml", set=sets)            # its bias, 0.07 rad
    for plant in ("jsbsim", "ideal"):
        with pytest.raises(PlantError, match=r"^plant\.actuators\.elevator\.max_deg: "):
            ftcbed.fly("scenarios/paper-calm.yaml", plant=plant, set={
                **sets, "faults": [], "plant.actuators.elevator.max_deg": 10.0})


def test_every_angle_for_the_t38_elevator_is_refused_at_once(tmp_path, capsys):
    """Several angle-valued T38 elevator keys in one file: one line each, sorted by line, in
    one run (docs/scenarios.md, "Errors": every mistake of a file at once). Before: only the
    first (the min_deg line)."""
    text = _NO_ANGLE.replace("AIRCRAFT", "T38").replace(
        "{tau_s: 0.02}", "{tau_s: 0.02, min_deg: -20.0, rate_limit_deg_s: 60.0}").replace(
        "magnitude: 0.1}\n", "magnitude: 0.1}\n  - {target: elevator, kind: bias, start_s: "
        "5.0, magnitude: 0.05}\n")
    code, out, err, path = _validate(tmp_path, text, capsys)
    assert code == 2 and out == "", (code, out, err)
    assert [ln.split(": ")[2:4] for ln in err] == [
        [f"{path}:8", "plant.actuators.elevator.min_deg"],
        [f"{path}:8", "plant.actuators.elevator.rate_limit_deg_s"],
        [f"{path}:13", "faults.3.magnitude"]], err
    assert all("normalised position" in ln for ln in err)


@pytest.mark.slow
def test_t38_elevator_values_in_deg_carry_the_normalised_note(tmp_path, capsys):
    """Where the T38's elevator is printed in deg or rad (the run summary's elevator line,
    fig_elevator's axis and limits legend, `aircraft identify`'s trim, `aircraft
    linearize`'s input unit), the one note (ftcbed.fdm.jsbsim.fcs.elevator_value_note) says
    it is a normalised position; a radian elevator's (c172x, the Aerosonde) carries none.
    Before: none of them did."""
    import ftcbed
    from ftcbed.cli.main import main
    from ftcbed.fdm.jsbsim.aircraft import elevator_unit_of, record_elevator_note
    from ftcbed.fdm.jsbsim.fcs import elevator_value_note
    from ftcbed.outputs.figures import run_figure
    note = elevator_value_note("norm")
    assert note == f" (normalised position, {NORM_SURFACE_RAD_PER_UNIT:g} rad per unit)"
    assert elevator_value_note("rad") == ""
    assert elevator_unit_of("c172x") == "rad" and elevator_unit_of("aerosonde") == "rad"
    sets = ["plant.aircraft=T38", "initial.airspeed_mps=150", "initial.altitude_m=3000",
            "faults=[]", "duration_s=2", "reference.segments=[]"]
    assert main(["run", "scenarios/paper-calm.yaml", "--no-figures", "--out",
                 str(tmp_path / "t38")] + [a for s in sets for a in ("--set", s)]) == 0
    out = capsys.readouterr().out
    assert f"  elevator{note} max |cmd| " in out, out
    rec = ftcbed.load(tmp_path / "t38" / "record.npz")
    assert record_elevator_note(rec.meta) == note
    assert record_elevator_note({"scenario": {"plant": {"aircraft": "aerosonde"}}}) == ""
    assert record_elevator_note({"scenario": {"plant": {"name": "mine:Plant"}}}) == ""
    ax = run_figure("fig_elevator", rec, rec.meta).axes[0]
    assert note.strip() in ax.get_ylabel()
    legend = [" ".join(t.get_text().split()) for t in ax.get_legend().get_texts()]  # wrapped
    assert any(t.startswith("surface limits") and t.endswith(note) for t in legend), legend
    assert main(["aircraft", "identify", "T38", "--airspeed-mps", "150",
                 "--altitude-m", "3000"]) == 0
    assert f" deg{note}, throttle " in capsys.readouterr().out
    assert main(["aircraft", "linearize", "T38", "--airspeed-mps", "150",
                 "--altitude-m", "3000"]) == 0
    assert f"inputs: elevator_rad [rad]{note}, " in capsys.readouterr().out


def test_a_campaign_refusal_of_several_t38_angles_is_one_cell():
    """A campaign run refused for several angle-valued T38 elevator keys gets one line (the
    runs table's `error` cell: every key, '; '-joined), not a cell with newlines. Before:
    the PlantError's lines went into the cell as they were."""
    import json as _json

    from ftcbed.campaign.orchestrate import plant_refusals
    from ftcbed.campaign.sweep import RunSpec
    from ftcbed.resources import scenario_file
    from ftcbed.scenario.schema import load_scenario
    sc = load_scenario(scenario_file("paper-calm.yaml"), overrides=(
        "plant.aircraft=T38", "initial.airspeed_mps=150", "initial.altitude_m=3000",
        "plant.actuators.elevator.max_deg=10"))
    data = _json.loads(_json.dumps(sc.to_dict(), default=str))
    why = plant_refusals([RunSpec(0, (), 0, "jsbsim", "proposed", data)])[0]
    assert "\n" not in why
    assert why.startswith("plant.actuators.elevator.max_deg: ") and "; faults.1.magnitude: " in why
