"""Building the frozen dataclasses of every step and tick without their slow constructor.

A frozen dataclass's __init__ stores each field through object.__setattr__, field by field
(its cost: docs/speed.md). `fast_constructor(cls)` returns new(*values) -> a `cls`
instance built by a twin class with the same __slots__ (the same memory layout), whose
__init__ (generated from the field names) stores the values as plain attributes and then
gives the instance the class `cls` (a __class__ assignment, allowed between classes of one
layout). The result is a `cls` like any other (frozen, ==, hash, dataclasses.replace,
pickle; tests/test_fast_constructor.py). What it saves: docs/speed.md ("The speed tricks
that stay"; bench/bench_tricks.py, `dataclass`).

The fallback is the dataclass itself: `fast_constructor(cls, fast=False)`, and whenever
the twin's probe instance is not exactly a `cls` with the values given (an interpreter that
refuses the __class__ assignment), `cls` is returned, the same constructor called the same
way (every field positional, in order), slower (it fills any missing field's default in,
where the twin fills only the trailing ones and raises TypeError).
"""
from __future__ import annotations

from dataclasses import MISSING, fields


def fast_constructor(cls, *, fast: bool = True):
    """new(*values) -> a `cls` instance, every field given positionally in the dataclass's
    order; the trailing fields with a plain default may be left out (a default_factory
    field such as `extra` must be passed, and so must every field before it); a missing or
    extra value raises TypeError as the constructor would. `cls` must be a
    frozen slots dataclass without __post_init__ (TypeError otherwise). fast=False, or a
    twin that does not check out: `cls` itself."""
    names = tuple(f.name for f in fields(cls))
    if tuple(getattr(cls, "__slots__", ())) != names or hasattr(cls, "__post_init__") \
            or not cls.__dataclass_params__.frozen or {"self", "_target_cls"} & set(names):
        raise TypeError(f"fast_constructor: {cls.__name__} is not a frozen slots dataclass "
                        "without __post_init__")
    if not fast:
        return cls
    twin = _twin(cls, names)
    return twin if _checks_out(twin, cls, names) else cls


def _twin(cls, names: tuple[str, ...]):
    """The twin class of `cls`: same __slots__, an __init__ storing the fields in order and
    then setting __class__ to cls."""
    fs = fields(cls)
    params = list(names)
    for i in range(len(names) - 1, -1, -1):      # the trailing run of plain defaults
        if fs[i].default is MISSING:
            break
        params[i] = f"{names[i]}=_d{i}"
    defaults = {f"_d{i}": fs[i].default for i in range(len(names)) if params[i] != names[i]}
    source = (f"def __init__(self, {', '.join(params)}):\n"
              + "".join(f"    self.{n} = {n}\n" for n in names)
              + "    self.__class__ = _target_cls\n")
    env = {"_target_cls": cls, **defaults}
    exec(source, env)   # noqa: S102 (generated from the dataclass's field names only)
    init = env["__init__"]
    init.__qualname__ = f"new_{cls.__name__}.__init__"
    return type(f"new_{cls.__name__}", (), {
        "__slots__": names, "__init__": init, "__module__": cls.__module__,
        "__doc__": f"{cls.__name__}(*values) with every field given, in order, built fast "
                   "(ftcbed.fdm.fast_construct): the instance is a " + cls.__name__ + "."})


def _checks_out(twin, cls, names) -> bool:
    """True when a probe built by `twin` is a `cls` holding exactly the values given."""
    probe = tuple(object() for _ in names)
    try:
        o = twin(*probe)
    except TypeError:
        return False
    return type(o) is cls and all(getattr(o, n) is v for n, v in zip(names, probe))
