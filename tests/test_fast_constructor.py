"""ftcbed.fdm.fast_construct.fast_constructor: the objects built once per step or tick
(Observation, Command, Diagnostics, FaultState) through a twin class are the dataclass's own
instances, indistinguishable from constructed ones (type, ==, hash, repr, frozen,
dataclasses.replace, copy, pickle); so are those of its fallback (the dataclass itself,
fast=False or a twin that does not check out); a class the trick does not fit is refused."""
from __future__ import annotations

import copy
import dataclasses
import pickle
import random

import pytest

from ftcbed.controller.base import Diagnostics, new_diagnostics
from ftcbed.fdm import fast_construct
from ftcbed.fdm.fast_construct import fast_constructor
from ftcbed.fdm.plant import (Command, FaultState, Observation, new_command, new_fault_state,
                              new_observation)

TYPES = {"Observation": (Observation, new_observation), "Command": (Command, new_command),
         "Diagnostics": (Diagnostics, new_diagnostics), "FaultState": (FaultState, new_fault_state)}
# the same checks on the fallback: the dataclass's own constructor
TYPES.update({f"{k}-fallback": (c, fast_constructor(c, fast=False)) for k, (c, _) in list(TYPES.items())})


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
    assert type(fast) is cls and (new is cls or not isinstance(fast, new))
    if not name.endswith("-fallback"):
        assert new is not cls                # the fast form is in use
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
    if new is not cls and n_req:        # the fallback is the dataclass: it fills defaults in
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


def test_a_twin_that_does_not_check_out_falls_back_to_the_dataclass(monkeypatch):
    """When the twin's probe is not exactly a `cls` with its values (an interpreter that
    refuses the __class__ assignment), fast_constructor returns the dataclass itself."""
    real = fast_construct._twin

    def no_class_swap(cls, names):
        twin = real(cls, names)

        class Broken(twin):
            __slots__ = ()

            def __init__(self, *values):
                raise TypeError("__class__ assignment only supported for ...")
        return Broken
    monkeypatch.setattr(fast_construct, "_twin", no_class_swap)
    assert fast_constructor(Command) is Command
    monkeypatch.setattr(fast_construct, "_twin", lambda cls, names: type("Other", (), {
        "__slots__": names, "__init__": lambda self, *v: None}))
    assert fast_constructor(Command) is Command     # a probe that is not a Command
