"""The same aircraft on both plants (issue 24, item 6): the ideal model of an identified
aircraft clips its surface at that aircraft's JSBSim travel (the measured elevator map's
ends) unless the scenario says `plant.elevator_limits: false`; the native Aerosonde's paper
model keeps no limits (its records unchanged); compare's notes say what differs."""
from __future__ import annotations

import math
import os
import tempfile

import pytest

os.environ.setdefault("FTCBED_CACHE_DIR", tempfile.mkdtemp(prefix="ftcbed-test-cache-"))

from ftcbed.fdm.ideal import IdealPlant, surface  # noqa: E402
from ftcbed.fdm.jsbsim.aircraft import resolve_aircraft  # noqa: E402
from ftcbed.fdm.plant import NOMINAL, InitialCondition  # noqa: E402


def test_native_keeps_the_papers_unlimited_surface():
    assert "elevator_limits" not in IdealPlant("aerosonde").capabilities
    assert "elevator_limits" in IdealPlant("aerosonde", elevator_limits=True).capabilities


@pytest.mark.slow
def test_identified_aircraft_stops_at_its_jsbsim_travel():
    ac = resolve_aircraft("J3Cub")
    lo, hi = ac.elevator.min_rad, ac.elevator.max_rad
    plant = IdealPlant("J3Cub", 1000.0)
    assert "elevator_limits" in plant.capabilities
    plant.reset(InitialCondition(airspeed_mps=25.0, altitude_m=1000.0), seed=1)
    # a command of 1 rad (57 deg) meets the J3Cub's +-8 deg travel, as on JSBSim
    assert surface(1.0, NOMINAL, 0.0, plant.params) == pytest.approx(hi, abs=1e-12)
    assert surface(-1.0, NOMINAL, 0.0, plant.params) == pytest.approx(lo, abs=1e-12)
    assert math.degrees(hi) < 10.0
    free = IdealPlant("J3Cub", 1000.0, elevator_limits=False)
    assert "elevator_limits" not in free.capabilities


def test_compare_notes_say_what_differs():
    from ftcbed.flight.assemble import plant_notes
    from ftcbed.plants import PLANTS
    from ftcbed.resources import scenarios_dir
    from ftcbed.scenario.schema import load_scenario
    sc = load_scenario(scenarios_dir() / "j3cub-calm.yaml")
    notes = plant_notes(sc, PLANTS.get("ideal").capabilities, "ideal")
    assert any("travel -8.02..8.02 deg" in n and "lag 0.05 s" in n for n in notes)
    assert not any("travel" in n for n in plant_notes(sc, PLANTS.get("jsbsim").capabilities,
                                                      "jsbsim"))
