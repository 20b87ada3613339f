"""Named records: the state and the parameters the control kernels work on, one
description serving the compiled kernels and plain Python.

A record class lists its fields with their types, as a dataclass would:

    @record
    class FilterState:
        xc: float        # filter output
        xc_dot: float
        y: float

Field types: `float` (float64), `int` (int64), `tuple[float, ...]` of n floats (a vector
of n: one entry per observer channel, indexed 0..n-1), or another record class (nested).
`record_of(SomeDataclass)` derives a record from a frozen dataclass's own fields (the
law's gains), so the kernel reads `g.k11` under the name the user configured.

The kernels read and write fields by name (`st.filter2.xc`, `st.observer.s[i]`); the same
source runs on either form `allocate` returns:
- compiled kernels: a NumPy structured array of `dtype_of(cls)`, shape (n,) (Numba passes
  its items by reference: `states[i]` is aircraft i's record);
- Python kernels: a list of n instances of the record class itself (slots; vectors are
  lists of floats, so the arithmetic is Python's float arithmetic, the same bits).
The leading axis is the batch axis: a batched loop calls a kernel on `states[i]`.
"""
from __future__ import annotations

import dataclasses
import typing

import numpy as np

_SCALARS = {float: np.float64, int: np.int64, bool: np.int64}


def _field_kind(tp):
    """('scalar', type) | ('vector', n) | ('record', cls) of one annotation."""
    if tp in _SCALARS:
        return "scalar", tp
    if getattr(tp, "__record_fields__", None) is not None:
        return "record", tp
    args = typing.get_args(tp)
    if typing.get_origin(tp) is tuple and args and all(a is float for a in args):
        return "vector", len(args)
    raise TypeError(f"record field type {tp!r}: expected float, int, bool, tuple[float, ...] "
                    f"or a record class")


def _init(self):
    for name, (kind, arg) in self.__record_fields__.items():
        if kind == "scalar":
            setattr(self, name, arg())
        elif kind == "vector":
            setattr(self, name, [0.0] * arg)
        else:
            setattr(self, name, arg())


def _repr(self):
    inner = ", ".join(f"{n}={getattr(self, n)!r}" for n in self.__record_fields__)
    return f"{type(self).__name__}({inner})"


def _make(name: str, doc: str | None, module: str, hints: dict):
    fields = {n: _field_kind(tp) for n, tp in hints.items()}
    dtype = np.dtype([(n, _SCALARS[arg]) if kind == "scalar"
                      else (n, np.float64, (arg,)) if kind == "vector"
                      else (n, arg.__record_dtype__)
                      for n, (kind, arg) in fields.items()])
    return type(name, (), {"__slots__": tuple(fields), "__doc__": doc, "__module__": module,
                           "__record_fields__": fields, "__record_dtype__": dtype,
                           "__init__": _init, "__repr__": _repr})


def record(cls):
    """The record class described by cls's annotated fields (see the module docstring)."""
    return _make(cls.__name__, cls.__doc__, cls.__module__, typing.get_type_hints(cls))


def record_of(datacls, channels: int | None = None, name: str | None = None):
    """A record with the fields of the dataclass `datacls` (same names, same order).
    channels: make every scalar float field a vector of that many entries (one per
    observer channel)."""
    hints = typing.get_type_hints(datacls)
    out = {}
    for f in dataclasses.fields(datacls):
        tp = hints[f.name]
        if channels is not None and tp is float:
            tp = tuple[(float,) * channels]  # type: ignore[misc]  # a tuple type built at run time
        out[f.name] = tp
    return _make(name or f"{datacls.__name__}Record", f"Kernel record of {datacls.__name__}.",
                 datacls.__module__, out)


def dtype_of(cls) -> np.dtype:
    """The NumPy structured dtype of a record class (nested records nest)."""
    return cls.__record_dtype__


def fields_of(cls) -> tuple[str, ...]:
    """The field names of a record class, in order."""
    return tuple(cls.__record_fields__)


def allocate(cls, compiled: bool, n: int = 1):
    """n zeroed records of cls: a structured array (compiled kernels) or a list of record
    objects (Python kernels). Item i is aircraft i's record."""
    if compiled:
        return np.zeros(n, dtype_of(cls))
    return [cls() for _ in range(n)]


def fill(rec, source, channel: int | None = None) -> None:
    """Copy every field of the dataclass instance `source` into the same-named field of
    the record `rec` (either form), into entry `channel` of a vector field when given.
    KeyError for a field of `source` the record lacks."""
    is_void = isinstance(rec, np.void)
    names = rec.dtype.names if is_void else rec.__record_fields__
    for f in dataclasses.fields(source):
        if f.name not in names:
            raise KeyError(f"record has no field {f.name!r} of {type(source).__name__}")
        v = getattr(source, f.name)
        if channel is not None or isinstance(v, tuple):
            vec = rec[f.name] if is_void else getattr(rec, f.name)
            for i, x in ([(channel, v)] if channel is not None else enumerate(v)):
                vec[i] = float(x)
        elif is_void:
            rec[f.name] = v
        else:      # the Python float or int the field holds
            setattr(rec, f.name, names[f.name][1](v))


def get(rec, name: str):
    """Field `name` of a record of either form (a nested record or a vector by reference)."""
    return rec[name] if isinstance(rec, np.void) else getattr(rec, name)


def put(rec, name: str, value) -> None:
    """Set scalar field `name` of a record of either form."""
    if isinstance(rec, np.void):
        rec[name] = value
    else:
        setattr(rec, name, value)
