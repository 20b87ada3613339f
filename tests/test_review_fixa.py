"""Defects of a new-user review (one test each): validate checks the plant's axes as run does,
a campaign whose runs cannot fly, the stop message's count, every mistake at once, a
--set's mistake blamed on the --set."""
from __future__ import annotations

from pathlib import Path

import pytest

from ftcbed.cli.main import main
from ftcbed.scenario.config import ConfigError
from ftcbed.scenario.schema import load_scenario, scenario_from_text

ROOT = Path(__file__).resolve().parent.parent
CALM = ROOT / "scenarios" / "paper-calm.yaml"


def _err(capsys) -> list[str]:
    return [e for e in capsys.readouterr().err.splitlines() if e.strip()]


def test_4_a_bad_seed_and_a_bad_section_value_are_both_reported():
    with pytest.raises(ConfigError) as e:
        scenario_from_text("name: t\nduration_s: 10\nseed: -3\n"
                           "initial: {airspeed_mps: \"25\"}\n", "m.yaml")
    assert [x.text.split(":")[:3] for x in e.value.errors] == [
        ["m.yaml", "3", " seed"], ["m.yaml", "4", " initial.airspeed_mps"]]


def test_4_a_rejected_field_gives_no_cascade_from_its_default():
    # the plant is rejected: the default (aerosonde) envelope must not judge 45 m/s, and a
    # check naming two fields (control_rate_hz with sim_rate_hz) is left for later
    with pytest.raises(ConfigError) as e:
        scenario_from_text("name: t\nduration_s: 10\nseed: -3\nsim_rate_hz: 10\n"
                           "initial: {airspeed_mps: 45.0}\nplant: {name: 3}\n", "m.yaml")
    keys = [x.key for x in e.value.errors]
    assert keys == ["seed", "sim_rate_hz", "plant.name"], keys


def test_5_a_cross_field_mistake_of_a_set_names_the_set(capsys):
    with pytest.raises(ConfigError) as e:
        load_scenario(CALM, ("sim_rate_hz=333",))
    assert e.value.where == "--set sim_rate_hz=333" and e.value.key == "control_rate_hz"
    assert main(["validate", str(CALM), "--set", "sim_rate_hz=333"]) == 2
    assert _err(capsys)[0].startswith("ftcbed: error: --set sim_rate_hz=333: control_rate_hz: ")
    # the file's own mistake still names its line
    with pytest.raises(ConfigError) as e:
        load_scenario(CALM, ("control_rate_hz=333",))
    assert e.value.where == "--set" and e.value.key == "control_rate_hz"
