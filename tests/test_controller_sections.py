"""The scenario's `controller:` sections are derived from the registry: every field of every
built-in law's Params is a section (ftcbed.controllers.derive_controller_spec), validated
by the strict loader as a plug-in's `params:` are (unknown key: file:line, did-you-mean),
and every scenario and example file of today still loads."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from ftcbed.controllers import ControllerSpec, derive_controller_spec
from ftcbed.registry import CONTROLLERS, Registry, entry_of
from ftcbed.scenario.config import ConfigError, from_data, parse_yaml
from ftcbed.scenario.schema import Scenario, load_scenario

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class _Gains:
    kp_gamma: float = 1.0
    ki_gamma: float = 0.1


@dataclass(frozen=True)
class _ParamsA:
    hold: _Gains = field(default_factory=_Gains)


@dataclass(frozen=True)
class _ParamsB:
    hold: _Gains = field(default_factory=_Gains)
    tuned: _Gains = field(default_factory=_Gains)


def _law_a(setup, params):
    """law a"""


def _law_b(setup, params):
    """law b"""


_law_a.Params, _law_b.Params = _ParamsA, _ParamsB


def _registry() -> Registry:
    reg = Registry("controller", "ftcbed.test-none")
    reg.register(entry_of("a", _law_a, builtin=True))
    reg.register(entry_of("b", _law_b, builtin=True))
    return reg


def test_the_sections_are_the_fields_of_the_registered_laws_params():
    """A registry of two laws gives name, their Params' fields (a shared one once), params and
    lateral; ftcbed's own spec has exactly its built-in laws' Params fields."""
    cls = derive_controller_spec(_registry())
    assert [f.name for f in dataclasses.fields(cls)] == ["name", "hold", "tuned", "params",
                                                         "lateral"]
    own = {f.name for law in CONTROLLERS.builtin_names()
           for f in dataclasses.fields(CONTROLLERS.get(law).spec)}
    assert {f.name for f in dataclasses.fields(ControllerSpec)} == own | {"name", "params",
                                                                          "lateral"}


def test_a_section_two_laws_declare_differently_is_refused():
    @dataclass(frozen=True)
    class Other:
        hold: float = 1.0

    def law_c(setup, params):
        """law c"""
    law_c.Params = Other
    reg = _registry()
    reg.register(entry_of("c", law_c, builtin=True))
    with pytest.raises(TypeError, match="'hold'.*'a' and 'c'"):
        derive_controller_spec(reg)


def _error(text: str) -> str:
    data, tree = parse_yaml(text, "s.yaml")
    with pytest.raises(ConfigError) as e:
        from_data(Scenario, data, tree)
    return str(e.value)


def test_an_unknown_key_of_a_builtin_section_is_named_with_its_line_and_a_guess():
    """controller.pid.kp_gama (line 5) and controller.gainz (line 6): the key, its line and
    the closest field, as for a plug-in's params."""
    text = ("name: t\nduration_s: 1.0\ncontroller:\n  pid:\n    kp_gama: 1.0\n"
            "  gainz:\n    k11: 0.1\n")
    msg = _error(text)
    assert "s.yaml:5: controller.pid.kp_gama: unknown key (did you mean 'kp_gamma'?)" in msg
    assert "s.yaml:6: controller.gainz: unknown key (did you mean 'gains'?)" in msg


def test_a_builtin_params_check_is_reported_at_its_key():
    """ProposedParams' own check (use_observer false with the sign observer) names the key
    with its line, through the derived spec's __post_init__."""
    text = ("name: t\nduration_s: 1.0\ncontroller:\n  observer_kind: sign\n"
            "  use_observer: false\n")
    assert "s.yaml:5: controller.use_observer: false contradicts" in _error(text)


FILES = sorted((ROOT / "scenarios").glob("*.yaml")) + sorted((ROOT / "examples").rglob("*.yaml"))


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_scenario_and_example_file_of_today_loads(path):
    sc = load_scenario(path)
    assert sc.controller.is_plugin or isinstance(sc.controller.law_params(),
                                                 CONTROLLERS.get(sc.controller.name).spec)
