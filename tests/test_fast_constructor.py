"""ftcbed.fdm.plant.fast_constructor: the objects built once per step or tick (Observation, Command,
Diagnostics, FaultState) through a twin class are the dataclass's own instances, indistinguishable from
constructed ones (type, ==, hash, repr, frozen, dataclasses.replace, copy, pickle), and a
class the trick does not fit is refused."""
from __future__ import annotations

import copy
import dataclasses
import pickle
import random

import pytest

from ftcbed.controller.base import Diagnostics, new_diagnostics
from ftcbed.fdm.plant import (Command, FaultState, Observation, fast_constructor, new_command,
                       new_fault_state, new_observation)

TYPES = {"Observation": (Observation, new_observation), "Command": (Command, new_command),
         "Diagnostics": (Diagnostics, new_diagnostics), "FaultState": (FaultState, new_fault_state)}


def _values(cls, seed=0):
    """One distinct value per field, of the kind the field holds (tuples of its default's
    length, a dict for `extra`, a bool for a bool default)."""
    rnd = random.Random(seed)
    out = []
    for f in dataclasses.fields(cls):
        d = f.default
        if f.default_factory is not dataclasses.MISSING:
            out.append({"x": rnd.random()})
        elif isinstance(d, tuple):
            out.append(tuple(rnd.uniform(-1.0, 1.0) for _ in d))
        elif isinstance(d, bool):
            out.append(True)
        else:
            out.append(rnd.uniform(-1.0, 1.0))
    return out


@pytest.mark.parametrize("name", sorted(TYPES))
def test_fast_instance_is_the_constructed_instance(name):
    cls, new = TYPES[name]
    vals = _values(cls)
    fast, slow = new(*vals), cls(*vals)
    assert type(fast) is cls and not isinstance(fast, new)
    assert fast == slow and hash_or_none(fast) == hash_or_none(slow)
    assert repr(fast) == repr(slow)
    assert [getattr(fast, f.name) for f in dataclasses.fields(cls)] == vals
    assert dataclasses.astuple(fast) == dataclasses.astuple(slow)
    # a different value in any one field makes it unequal (the values really are stored)
    for i, f in enumerate(dataclasses.fields(cls)):
        other = list(vals)
        other[i] = "other"
        assert new(*other) != slow, f.name


def hash_or_none(o):
    """hash(o), None when the instance is unhashable (a dict field)."""
    try:
        return hash(o)
    except TypeError:
        return None


@pytest.mark.parametrize("name", sorted(TYPES))
def test_fast_instance_is_frozen_replaceable_and_picklable(name):
    cls, new = TYPES[name]
    vals = _values(cls, 1)
    o = new(*vals)
    first = dataclasses.fields(cls)[0].name
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(o, first, 0.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        delattr(o, first)
    with pytest.raises((AttributeError, TypeError)):
        o.not_a_field = 1.0
    r = dataclasses.replace(o, **{first: 0.25})
    assert type(r) is cls and getattr(r, first) == 0.25 and r != o
    assert pickle.loads(pickle.dumps(o)) == o and type(pickle.loads(pickle.dumps(o))) is cls
    assert copy.deepcopy(o) == o and copy.copy(o) == o


@pytest.mark.parametrize("name", sorted(TYPES))
def test_fast_constructor_needs_every_field(name):
    """Every field up to the trailing run of plain defaults is required (those may be left
    out and then take their defaults, as the dataclass's own constructor does); one value
    too many is a TypeError."""
    cls, new = TYPES[name]
    vals = _values(cls, 2)
    fs = dataclasses.fields(cls)
    n_req = len(fs)
    while n_req and fs[n_req - 1].default is not dataclasses.MISSING:
        n_req -= 1
    if n_req:
        with pytest.raises(TypeError):
            new(*vals[:n_req - 1])
    if n_req < len(fs):
        assert new(*vals[:n_req]) == cls(*vals[:n_req])
    with pytest.raises(TypeError):
        new(*vals, 0.0)


def test_a_class_the_trick_does_not_fit_is_refused():
    @dataclasses.dataclass(frozen=True)          # no slots: another layout
    class NoSlots:
        a: float

    @dataclasses.dataclass(slots=True)           # not frozen
    class Mutable:
        a: float

    @dataclasses.dataclass(frozen=True, slots=True)
    class PostInit:
        a: float

        def __post_init__(self):
            pass

    for cls in (NoSlots, Mutable, PostInit):
        with pytest.raises(TypeError):
            fast_constructor(cls)
