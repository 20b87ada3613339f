"""The law's named records (controller/record.py): layouts derived from the gains
dataclasses by field name, and the batch axis (a tick called on item i of record arrays
holding N aircraft gives, bit for bit, what N separate controllers give).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ftcbed.controller.backstepping import BacksteppingState
from ftcbed.controller.base import Reference
from ftcbed.controller.model import ModelParams
from ftcbed.controller.observer import AdaptiveGains, ObserverGains
from ftcbed.controller.proposed import (ProposedConfig, ProposedController, ProposedGains,
                                        ProposedLaw, proposed_tick)
from ftcbed.controller.record import allocate, dtype_of, fields_of, fill, get
from ftcbed.fdm.ideal import IdealPlant
from ftcbed.fdm.jit import enabled
from ftcbed.fdm.plant import CALM, InitialCondition


def test_a_record_of_a_dataclass_has_its_fields_by_name():
    """ProposedLaw holds ProposedGains' fields in their order; AdaptiveGains one entry per
    observer channel of each ObserverGains field; both forms (NumPy dtype, Python object)
    have the same fields, and `fill` copies every value."""
    names = tuple(f.name for f in dataclasses.fields(ProposedGains))
    assert fields_of(ProposedLaw) == names == dtype_of(ProposedLaw).names
    og = tuple(f.name for f in dataclasses.fields(ObserverGains))
    assert fields_of(AdaptiveGains) == og
    assert all(dtype_of(AdaptiveGains)[n].shape == (3,) for n in og)
    g = ProposedGains(k11=0.3, kf33=7.0)
    for compiled in (False, True):
        rec = allocate(ProposedLaw, compiled)[0]
        fill(rec, g)
        assert [float(get(rec, n)) for n in names] == [getattr(g, n) for n in names]


def test_fill_refuses_a_field_the_record_lacks():
    with pytest.raises(KeyError, match="k11"):
        fill(allocate(AdaptiveGains, False)[0], ProposedGains())


def _stack(parts):
    """Record arrays (or lists of record objects) of one aircraft each -> one of N."""
    if isinstance(parts[0], np.ndarray):
        return np.concatenate(parts)
    return [p for part in parts for p in part]


def test_a_batch_on_one_record_array_equals_separate_controllers_bitwise():
    """Three aircraft (ideal plant, 100 Hz, 2 s, gamma commands 1, 2, 3 deg, the second one
    with the sign observer): proposed_tick on item i of record arrays of N = 3 gives
    exactly the commands and diagnostics of three ProposedControllers. A tick that mixed up
    the items (e.g. always item 0's state) would fail it."""
    from ftcbed.controller.sign_observer import SignObserverGains
    plants = [IdealPlant(sim_rate_hz=100.0) for _ in range(3)]
    obs = [p.reset(InitialCondition(), 0) for p in plants]
    mp = ModelParams.from_airframe(plants[0].af)
    ctrls = [ProposedController(mp, ProposedConfig(), 0.01,
                                observer=SignObserverGains() if i == 1 else None)
             for i in range(3)]
    states = allocate(BacksteppingState, enabled(), 3)
    params = _stack([c._p for c in ctrls])
    laws = _stack([c._law for c in ctrls])
    for k in range(200):
        for i in range(3):
            ref = Reference(math.radians(1.0 + i), 25.0)
            cmd = ctrls[i].update(k / 100.0, obs[i], ref)
            o = obs[i]
            u0, thr, diag = proposed_tick(
                states[i], params[i], laws[i], o.gamma_rad, o.alpha_rad, o.q_rad_s,
                o.airspeed_mps, o.rho_kgm3, o.elevator_rad, o.throttle, ref.gamma_cmd_rad,
                ref.airspeed_cmd_mps)
            assert (u0, thr) == (cmd.elevator_cmd_rad, cmd.throttle_cmd)
            assert np.array_equal(np.array(diag[3] + diag[5]),
                                  np.array(ctrls[i]._tick_diag[3] + ctrls[i]._tick_diag[5]))
            obs[i] = plants[i].step(cmd, CALM)
    assert len({round(c.diagnostics.gamma_ref_rad, 6) for c in ctrls}) == 3
