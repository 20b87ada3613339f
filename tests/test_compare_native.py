"""compare --jobs builds the wind field in its own process only for JSBSim's native
turbulence: the configuration-level test must agree with the built field."""
from __future__ import annotations

import pytest

from ftcbed.flight.compare import scenario_wind_field, uses_native_turbulence
from ftcbed.resources import scenarios_dir
from ftcbed.scenario.schema import load_scenario

PATHS = sorted(scenarios_dir().glob("*.yaml"))


@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_native_turbulence_is_told_from_the_configuration(path):
    sc = load_scenario(path)
    built = getattr(scenario_wind_field(sc), "native_turbulence", None) is not None
    assert uses_native_turbulence(sc) == built


def test_both_answers_occur():
    assert any(uses_native_turbulence(load_scenario(p)) for p in PATHS)
    assert not all(uses_native_turbulence(load_scenario(p)) for p in PATHS)
