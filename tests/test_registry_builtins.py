"""The built-in laws and plants are registry entries like any plug-in: a factory with its
Params dataclass and capabilities (ftcbed.registry.entry_of), built through Entry.build."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from ftcbed import fly
from ftcbed.controllers import ControllerSpec
from ftcbed.plants import PLANTS
from ftcbed.registry import CONTROLLERS
from ftcbed.scenario.schema import PlantSpec

CALM = Path(__file__).resolve().parent.parent / "scenarios" / "paper-calm.yaml"


def test_every_builtin_declares_params_read_from_its_scenario_section():
    """Each built-in's Params fields are keys of its scenario section (the files of today
    keep their sections), and its capabilities are the factory's own."""
    for reg, section in ((CONTROLLERS, ControllerSpec), (PLANTS, PlantSpec)):
        keys = {f.name for f in dataclasses.fields(section)}
        for name in reg.builtin_names():
            e = reg.get(name)
            assert e.builtin and dataclasses.is_dataclass(e.spec), name
            assert {f.name for f in dataclasses.fields(e.spec)} <= keys, name
            assert e.capabilities == e.factory.capabilities and e.description, name


def test_a_builtin_law_named_as_a_plugin_flies_the_same_bits():
    """'pid' and the same factory named as a plug-in ('ftcbed.controllers:pid', its gains
    through params:) fly bit-identical records on the ideal plant (through the fault at 20 s)."""
    a = fly(CALM, plant="ideal", set={"duration_s": 22, "controller.name": "pid",
                                      "controller.pid.kt": 1.2})
    b = fly(CALM, plant="ideal", set={"duration_s": 22, "controller.name": "ftcbed.controllers:pid",
                                      "controller.params": {"pid": {"kt": 1.2}}})
    assert CONTROLLERS.get("ftcbed.controllers:pid").spec is CONTROLLERS.get("pid").spec
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=True), k
    c = fly(CALM, plant="ideal", set={"duration_s": 22, "controller.name": "pid"})
    assert not np.array_equal(a["elevator_cmd_rad"], c["elevator_cmd_rad"])   # kt flew


def test_plant_cost_per_sim_s_is_declared_by_the_builtins_and_checked_for_plugins():
    """The built-in plants declare cost_per_sim_s on the factory as a plug-in does (jsbsim
    the unit, ideal below it); a plug-in without one gets 1.0; a non-number, 0, a negative,
    inf, nan or a bool is a RegistryError naming the attribute."""
    import pytest

    from ftcbed.registry import RegistryError, entry_of
    jsb, ideal = PLANTS.get("jsbsim"), PLANTS.get("ideal")
    assert jsb.cost_per_sim_s == jsb.factory.cost_per_sim_s == 1.0
    assert ideal.cost_per_sim_s == ideal.factory.cost_per_sim_s < jsb.cost_per_sim_s

    class Plain:
        pass
    assert entry_of("p", Plain, builtin=False).cost_per_sim_s == 1.0
    for bad in ("fast", 0, -1.0, float("inf"), float("nan"), True):
        cls = type("Bad", (), {"cost_per_sim_s": bad})
        with pytest.raises(RegistryError, match="cost_per_sim_s"):
            entry_of("b", cls, builtin=False)
    assert entry_of("c", type("C", (), {"cost_per_sim_s": 3}), False).cost_per_sim_s == 3.0
