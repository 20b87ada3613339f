"""A law that subclasses a built-in backstepping law, in a module of its own (this one),
builds and flies with the built-in's tick kernel: the compiled one when the process
compiles (controller/backstepping.py ObserverBackstepping.tick_kernel)."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

import ftcbed.controller.proposed as proposed_module
from ftcbed import fly
from ftcbed.controller.proposed import ProposedConfig, ProposedController, ProposedGains
from ftcbed.controller.record import put
from ftcbed.fdm.jit import enabled
from ftcbed.flight.assemble import controller_setup
from ftcbed.scenario.schema import load_scenario

MINI = Path(__file__).resolve().parent / "data" / "mini.yaml"     # 4 s, ideal plant
K33 = 3.0 * ProposedGains().k33


class Tweaked(ProposedController):
    """The proposed law with k33 tripled, set in an overridden fill_law."""

    name = "tweaked"

    def fill_law(self, p, law) -> None:
        super().fill_law(p, law)
        put(law, "k33", K33)


def _law(cls, gains: ProposedGains | None = None):
    gains = gains if gains is not None else ProposedGains()
    setup = controller_setup(load_scenario(MINI))
    return cls(setup.model, ProposedConfig(gains=gains), setup.period_s)


def test_the_subclass_ticks_with_the_builtin_kernel_in_its_chosen_form():
    law = _law(Tweaked)
    assert Tweaked.tick_kernel() is proposed_module.proposed_tick_one
    # compiled: the Numba dispatcher the module holds since the choice, not the Python form
    assert hasattr(Tweaked.tick_kernel(), "overloads") == enabled()
    assert law.period_s == 0.01


def test_the_subclass_flies_its_own_gain_bit_for_bit_as_the_same_gain_configured():
    """The overridden method takes effect (the flight differs from the paper's gains) and is
    the same arithmetic as the built-in law given that gain (identical elevator columns)."""
    tweaked = fly(str(MINI), controller=_law(Tweaked))
    same = fly(str(MINI), controller=_law(ProposedController,
                                          dataclasses.replace(ProposedGains(), k33=K33)))
    paper = fly(str(MINI), controller=_law(ProposedController))
    assert tweaked.meta.exit_status == "completed"
    e_t, e_s, e_p = (r.arrays["elevator_cmd_rad"] for r in (tweaked, same, paper))
    assert np.array_equal(e_t, e_s)
    assert np.max(np.abs(e_t - e_p)) > 1e-6
