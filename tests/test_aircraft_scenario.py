"""Per-aircraft envelope defaults, plant.actuators keys, and `ftcbed aircraft list|identify`."""
from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path

import pytest

os.environ.setdefault("JSBSIM_DEBUG", "0")
os.environ.setdefault("FTCBED_CACHE_DIR", tempfile.mkdtemp(prefix="ftcbed-test-cache-"))

from ftcbed.scenario.config import ConfigError  # noqa: E402
from ftcbed.scenario.schema import load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CALM = ROOT / "scenarios" / "paper-calm.yaml"


def test_aerosonde_envelope_comes_from_its_xml_unchanged():
    """The Aerosonde's 25 deg, 10 and 50 m/s now live in its XML (ftcbed/envelope/*): the
    resolved scenario is the one before (same numbers, same sha256 of the resolved dict)."""
    s = load_scenario(CALM)
    env = s.envelope
    assert (env.alpha_stall_deg, env.airspeed_min_mps, env.airspeed_max_mps) == (25.0, 10.0, 50.0)
    assert s.to_dict()["envelope"]["airspeed_max_mps"] == 50.0


def test_wrapped_envelope_from_the_aircraft_and_scenario_wins():
    """c172x: <alphalimits> max 0.28 rad; minimum = its 1-g stall speed at sea level,
    sqrt(2 W / (rho0 S CL(0.28))), maximum 3.5 x that. A scenario's own value wins."""
    from ftcbed.fdm.jsbsim.aircraft import aircraft_ranges
    s = load_scenario(CALM, ("plant.aircraft=c172x", "initial.airspeed_mps=45"))
    r = aircraft_ranges("c172x")
    assert s.envelope.alpha_stall_deg == pytest.approx(math.degrees(0.28), abs=1e-12)
    assert s.envelope.airspeed_min_mps == r.airspeed_min_mps
    assert s.envelope.airspeed_max_mps == pytest.approx(3.5 * r.airspeed_min_mps)
    assert 15.0 < r.airspeed_min_mps < 30.0      # a light aircraft's stall speed
    s2 = load_scenario(CALM, ("plant.aircraft=c172x", "initial.airspeed_mps=45",
                              "envelope.airspeed_max_mps=60"))
    assert s2.envelope.airspeed_max_mps == 60.0
    with pytest.raises(ConfigError, match="outside the envelope"):
        load_scenario(CALM, ("plant.aircraft=c172x", "initial.airspeed_mps=12"))


@pytest.mark.parametrize("override, message", [
    ("plant.actuators.elevator.tau_s=-0.1", "tau_s: must be in [0, 1]"),
    ("plant.actuators.elevator.rate_limit_deg_s=0.5", "is it in rad/s?"),
    ("plant.actuators.elevator.min_deg=10", "min_deg: 10.0 is not below max_deg"),
    ("plant.actuators.elevator.tau_s=0.0005", "shorter than two plant steps"),
    ("plant.actuators.throttle.tau_s=0.5", "has no throttle servo"),
    ("plant.actuators.elevator.lag_s=0.1", "lag_s"),
    ("plant.aircraft=./no/such/folder", "no such folder"),
])
def test_actuator_and_aircraft_keys_are_checked(override, message):
    extra = ("plant.actuators.elevator.max_deg=5",) if "min_deg" in override else ()
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("?", r"\?")
                       .replace("(", r"\(")) as e:
        load_scenario(CALM, (override,) + extra)
    assert "--set" in str(e.value) or "paper-calm.yaml:" in str(e.value)


def test_aerosonde_servo_keys_write_its_properties():
    """plant.actuators on the Aerosonde set ftcbed_fcs's own properties (not set: unchanged)."""
    from ftcbed.fdm.jsbsim.aircraft import Actuators
    from ftcbed.fdm.jsbsim.plant import JSBSimPlant
    p = JSBSimPlant("aerosonde", 120.0)
    assert p.fdm["ftcbed/elevator/tau-sec"] == 0.05
    p = JSBSimPlant("aerosonde", 120.0, actuators=Actuators(elevator_tau_s=0.08,
                                                           elevator_max_rad=0.3))
    assert p.fdm["ftcbed/elevator/tau-sec"] == 0.08
    assert p.fdm["ftcbed/elevator/max-rad"] == 0.3
    assert p.af.elevator_max_rad == 0.3 and p.af.elevator_tau_s == 0.08


@pytest.mark.slow
def test_cli_aircraft_list_and_identify(capsys):
    from ftcbed.cli.main import main
    assert main(["aircraft", "list"]) == 0
    out = capsys.readouterr().out
    rows = {ln.split()[0]: ln for ln in out.splitlines()[1:]}
    assert "project" in rows["aerosonde"] and "bundled" in rows["c172x"]
    assert "-19.5 .. +19.5" in rows["c172x"]            # +-0.34 rad
    # its surface exists only normalised (-1 .. 0.583): an angle of 1 rad per unit
    assert "-57.3 .. +33.4" in rows["T38"] and "cannot fly" not in rows["T38"]
    assert "cannot fly" not in rows["f16"]               # fly-by-wire: driven at its pilot input
    # the gliders are listed and marked (before: left out, no <engine>), as is a rocket glider
    for g in ("SGS", "minisgs", "sgs126", "sgs233"):
        assert rows[g].endswith("glider (no engine)"), rows[g]
    assert rows["X15"].endswith("glider (rockets only, not lit)")
    assert "glider" not in rows["c172x"] + rows["aerosonde"]
    # the non-aeroplanes are left out by the one table the survey uses too (before: the
    # airships, which have an elevator, an engine and no rotor, were listed as fixed-wings)
    from ftcbed.fdm.jsbsim.aircraft import EXCLUDED, bundled_names
    assert {"Submarine_Scout", "ZLT-NT"} <= set(bundled_names()) & set(EXCLUDED)
    assert not set(rows) & set(EXCLUDED), sorted(set(rows) & set(EXCLUDED))
    assert main(["aircraft", "identify", "aerosonde", "--airspeed-mps", "25",
                 "--altitude-m", "1000"]) == 0
    out = capsys.readouterr().out
    assert "Cmalpha" in out and "-0.38" in out and "trim (jsbsim)" in out
    assert main(["aircraft", "identify", "nope", "--airspeed-mps", "25",
                 "--altitude-m", "1000"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not in the project's aircraft" in err


def test_a_flight_writes_no_jsbsim_output_file(tmp_path, monkeypatch):
    """c172x's XML asks JSBSim for JSBout172B.csv (JSBSim writes it in its root folder: a
    copy was once committed at the repository's root); ftcbed's flights write no such file
    in the working folder or in a JSBSim root they load from. Fails with both guards
    removed from ftcbed.fdm.jsbsim.aircraft (fdm.disable_output() in Aircraft.new_fdm and the
    stripping of the top-level <output> directives)."""
    import time

    import ftcbed
    from ftcbed.fdm.jsbsim.aircraft import AIRCRAFT_ROOT, resolve_aircraft
    monkeypatch.chdir(tmp_path)
    t0 = time.time() - 1.0
    rec = ftcbed.fly(ROOT / "scenarios" / "paper-calm.yaml",
                     set={"plant.aircraft": "c172x", "initial.airspeed_mps": 45.0,
                          "duration_s": 1.0, "faults": [], "reference.segments": []})
    assert rec.meta.exit_status == "completed"
    roots = {tmp_path, Path(AIRCRAFT_ROOT), Path(resolve_aircraft("c172x").root)}
    written = [p for r in roots for p in r.glob("JSBout*.csv") if p.stat().st_mtime >= t0]
    assert written == []


def test_the_list_is_the_survey_s_fixed_wings_and_the_docs_count_them():
    """`ftcbed aircraft list` lists every aircraft the survey flies as a fixed-wing (the
    project's and every bundled one not EXCLUDED), the gliders included, and
    docs/aircraft.md's count is that list's. Before: the four sailplanes (no <engine>) were
    left out, 44 listed, the docs said 46."""
    import re

    from ftcbed.campaign import aircraft_survey as sv
    from ftcbed.fdm.jsbsim.aircraft import EXCLUDED
    from ftcbed.fdm.jsbsim.fleet import listed_names
    listed = [n for n, _ in listed_names()]
    assert {"SGS", "minisgs", "sgs126", "sgs233"} <= set(listed)
    assert listed == [n for n, _ in sv._names() if n not in EXCLUDED]
    doc = (Path(__file__).resolve().parent.parent / "docs" / "aircraft.md").read_text()
    said = re.search(r"bundled aircraft folders\): (\d+)\s+fixed-wings listed", doc)
    assert said and int(said.group(1)) == len(listed), (said and said.group(0), len(listed))
