"""Extension points: name -> entry (spec dataclass, factory, capabilities).

    CONTROLLERS.get("proposed")          # a built-in
    CONTROLLERS.get("mypkg.laws:MyLaw")  # a plug-in class, imported on demand
    CONTROLLERS.get("mylaw")             # an installed package's entry point
                                         # (group "ftcbed.controllers")

A `Registry` holds the built-in entries, described by `entry_of` exactly as a plug-in is
(their factories import the implementation when called: listing names or validating a
scenario imports no law or plant). Plug-ins are
named "module:Class" (the module is imported with the scenario file's folder and the
working directory on sys.path) or registered by installed packages under the entry-point
groups `ftcbed.controllers` and `ftcbed.plants`. A plug-in class declares its parameter
dataclass as `Params` (optional), its capabilities as `capabilities` (optional set of
names) and a plant its `cost_per_sim_s` (optional, default 1.0: the CPU a simulated second
costs, relative to the jsbsim plant at the default rates; an ordering hint, e.g. which runs
a parallel compare starts first). Code asks `entry.capabilities`, never the name. docs/extending.md walks through it.
"""
from __future__ import annotations

import dataclasses
import functools
import importlib
import math
import os
import re
import sys
from dataclasses import dataclass
from typing import Any, Callable

from ftcbed.controller.base import REPORTABLE_DIAGNOSTICS
from ftcbed.fdm.plant import PlantError
from ftcbed.flight.guard import PluginFailure, ProcessState, call, describe, describe_import, guard
from ftcbed.flight.simulate import Interrupted

PLUGIN = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_][\w.]*$")


class RegistryError(ValueError):
    """A name that does not resolve (unknown, import error, not the right kind of object)."""


def _own_package_hint(mod_name: str, module) -> str:
    """A hint when `mod_name` resolved to one of ftcbed's own package folders (a checkout's
    fdm/ or controller/ on sys.path, e.g. the working directory), not to the user's file."""
    where = getattr(module, "__file__", None)
    if not where:
        return ""
    here = os.path.realpath(where)
    for top in ("ftcbed", "ftcbed.fdm", "ftcbed.controller"):
        root = os.path.realpath(importlib.import_module(top).__path__[0])
        if here == root or here.startswith(root + os.sep):
            return (f" ({mod_name!r} is ftcbed's own package {where}, found first on the "
                    f"path: rename your module, e.g. my_{mod_name.split('.')[-1]}.py, or "
                    "run from another folder)")
    return ""


@dataclass(frozen=True)
class Entry:
    """One implementation. factory: a callable or "module:attr" text (imported on first use),
    called as factory(setup, params). spec: the parameter dataclass (None: takes no params).
    capabilities: what it can do (e.g. "actuator_dynamics", "native_turbulence",
    "paper56_terms", "fixed_time_bound", "observer"). diagnostics: the fields of
    `ftcbed.controller.base.Diagnostics` a law reports (its `diagnostics_fields`; empty: it
    reports no internals, and the .tlog and the live stream send none of them).
    cost_per_sim_s: the CPU one simulated second costs, relative to the jsbsim plant at the
    default rates (1.0; a declared order of magnitude, not a measurement: the more costly
    runs of a parallel compare start first). builtin: shipped with ftcbed."""

    name: str
    factory: Any
    spec: type | None = None
    capabilities: frozenset = frozenset()
    description: str = ""
    builtin: bool = True
    diagnostics: frozenset = frozenset()
    cost_per_sim_s: float = 1.0

    def load(self) -> Callable:
        f = self.factory
        if isinstance(f, str):
            f = _import(f)
        return f

    def build(self, kind: str, *args):
        """Call a plug-in's factory (class) with `args` and check the result against the
        `kind` protocol ("controller" or "plant"): RegistryError with one line otherwise."""
        from ftcbed.testing import protocol_problems  # lazy: start-up budget: `ftcbed validate` imports this module, not this import
        try:
            with ProcessState():          # ftcbed's cwd, stdout and numpy state kept
                obj = self.load()(*args)
        except (RegistryError, ValueError, PlantError, Interrupted):
            raise          # a bad parameter, a plant that cannot be built or trimmed, a signal
        except BaseException as e:  # noqa: B036 (SystemExit, KeyboardInterrupt: the plug-in's)
            raise RegistryError(f"{kind} {self.name} failed in __init__(): {describe(e)}") \
                from None
        try:
            bad = call(kind, self.name, "the protocol check", protocol_problems, obj, kind)
            if bad:
                raise RegistryError(f"{self.name} does not meet the {kind} protocol: {bad[0]}")
            if self.builtin:                   # ftcbed's own: its failures are ftcbed's bugs
                return obj
            return guard(obj, kind, self.name)   # every later call behind the guard
        except PluginFailure as e:
            raise RegistryError(e.line()) from None


def _import(target: str, extra_paths: tuple = ()):
    mod_name, _, attr = target.partition(":")
    added = [p for p in extra_paths if p and p not in sys.path]
    sys.path[:0] = added
    try:
        try:   # under the guard: SystemExit at import, a chdir, a print... stay the module's
            obj = call("module", mod_name, "import", importlib.import_module, mod_name,
                       what=describe_import)
        except PluginFailure as e:
            if e.what.startswith(("ModuleNotFoundError", "ImportError")) and \
                    f"No module named {mod_name.split('.')[0]!r}" in e.what:
                where = list(dict.fromkeys(p for p in sys.path if p))[:4]
                raise RegistryError(
                    f"cannot import {mod_name!r}: no module of that name in the scenario's "
                    f"folder, the working directory or sys.path ({', '.join(where)}, ...); "
                    "add its folder to PYTHONPATH") from None
            raise RegistryError(f"importing {mod_name!r} failed: {e.what}") from None
        module = obj
        for part in attr.split("."):
            if not hasattr(obj, part):
                hint = _own_package_hint(mod_name, module)
                if hint:     # ftcbed's own folder imported under a second name: undo it
                    top = mod_name.split(".")[0]
                    for m in [m for m in sys.modules if m == top or m.startswith(top + ".")]:
                        del sys.modules[m]
                raise RegistryError(f"module {mod_name!r} has no {attr!r}{hint}")
            obj = getattr(obj, part)
        return obj
    finally:
        for p in added:
            if p in sys.path:
                sys.path.remove(p)


class Registry:
    """Named entries of one kind ("controller", "plant")."""

    def __init__(self, kind: str, entry_point_group: str):
        self.kind = kind
        self.group = entry_point_group
        self._entries: dict[str, Entry] = {}
        self._plugins: dict[str, Entry] = {}
        self.search_paths: tuple[str, ...] = ()

    def register(self, entry: Entry) -> Entry:
        if entry.name in self._entries:
            raise RegistryError(f"{self.kind} {entry.name!r} is already registered")
        self._entries[entry.name] = entry
        return entry

    def builtin_names(self) -> tuple[str, ...]:
        return tuple(self._entries)

    def names(self) -> tuple[str, ...]:
        """Built-in names, then the names installed packages register."""
        return self.builtin_names() + tuple(n for n in self._entry_points() if n not in self._entries)

    def _entry_points(self) -> dict[str, str]:
        """name -> 'module:attr' of the installed entry points of this group; a name two
        packages register differently maps to None (ambiguous: get() says so)."""
        try:
            from importlib.metadata import entry_points  # lazy: start-up budget: `ftcbed validate` imports this module, not this import
            out: dict = {}
            for ep in entry_points(group=self.group):
                if ep.name in out and out[ep.name] != ep.value:
                    out[ep.name] = None
                else:
                    out.setdefault(ep.name, ep.value)
            return out
        except Exception:  # pragma: no cover - broken metadata must not break ftcbed
            return {}

    def is_known_form(self, name: str) -> bool:
        """True for a built-in name, a 'module:Class' text or an installed entry-point name
        (without importing anything)."""
        return name in self._entries or bool(PLUGIN.match(name)) or name in self._entry_points()

    def get(self, name: str, search_paths: tuple = ()) -> Entry:
        """The entry of `name`: built-in, 'module:Class' plug-in, or entry point."""
        if name in self._entries:
            return self._entries[name]
        if name in self._plugins:          # resolved once per process
            return self._plugins[name]
        eps = self._entry_points()
        if not PLUGIN.match(name) and name in eps and eps[name] is None:
            raise RegistryError(f"{self.kind} {name!r} is registered by two installed packages "
                                f"(entry-point group {self.group}): name it as module:Class")
        target = name if PLUGIN.match(name) else eps.get(name)
        if target is None:
            raise RegistryError(f"unknown {self.kind} {name!r} (built-in: "
                                f"{', '.join(self._entries)}; or a plug-in 'module:Class')")
        obj = _import(target, tuple(search_paths) + self.search_paths)
        entry = entry_of(name, obj, builtin=False)
        self._plugins[name] = entry
        return entry


def entry_of(name: str, obj, builtin: bool) -> Entry:
    """The entry of a class or factory `obj` built as `obj(setup, params)`: its `Params`
    dataclass (optional), its `capabilities` (optional names; a property of the class: none
    here, the built instance's are asked of it, ftcbed.plants.capabilities_of), its
    `diagnostics_fields` (optional names of Diagnostics fields it reports), its
    `cost_per_sim_s` (optional number > 0, default 1.0; Entry) and the first line of its
    docstring. Built-ins and plug-ins are described this way alike."""
    if not callable(obj):
        raise RegistryError(f"{name!r} is not a class or factory")
    spec: type | None = getattr(obj, "Params", None)
    if spec is not None and not dataclasses.is_dataclass(spec):
        raise RegistryError(f"{name}.Params must be a dataclass")
    caps = getattr(obj, "capabilities", ())
    if isinstance(caps, (property, functools.cached_property)):
        caps = ()      # the built instance's own (ftcbed.plants.capabilities_of asks it)
    if isinstance(caps, str):
        caps = (caps,)
    try:
        caps = frozenset(caps)
    except TypeError:
        raise RegistryError(f"{name}.capabilities must be a set of names, got "
                            f"{type(caps).__name__}") from None
    cost = getattr(obj, "cost_per_sim_s", 1.0)
    if isinstance(cost, (property, functools.cached_property)):
        cost = 1.0     # an instance's: not known before it is built (the default)
    if isinstance(cost, bool) or not isinstance(cost, (int, float)) or not 0 < cost < math.inf:
        raise RegistryError(f"{name}.cost_per_sim_s must be a finite number > 0, got {cost!r}")
    return Entry(name, obj, spec, caps, (obj.__doc__ or "").strip().split("\n")[0],
                 builtin=builtin, diagnostics=diagnostics_fields_of(name, obj),
                 cost_per_sim_s=float(cost))


def diagnostics_fields_of(name: str, obj) -> frozenset:
    """The `diagnostics_fields` that `obj` (a law's class, factory or instance) declares,
    checked against the fields of ftcbed.controller.base.Diagnostics (RegistryError naming
    an unknown one); empty when it declares none."""
    fields = getattr(obj, "diagnostics_fields", ())
    if isinstance(fields, str):
        fields = (fields,)
    try:
        fields = frozenset(fields)
    except TypeError:
        raise RegistryError(f"{name}.diagnostics_fields must be a set of names, got "
                            f"{type(fields).__name__}") from None
    bad = sorted(str(f) for f in fields - REPORTABLE_DIAGNOSTICS)
    if bad:
        raise RegistryError(f"{name}.diagnostics_fields: unknown field {bad[0]!r} (the fields "
                            f"of Diagnostics: {', '.join(sorted(REPORTABLE_DIAGNOSTICS))})")
    return fields


CONTROLLERS = Registry("controller", "ftcbed.controllers")
PLANTS = Registry("plant", "ftcbed.plants")
#: lateral-directional laws (aileron, rudder) a controller flies with (controller.lateral;
#: ftcbed.controller.lateral): built as Class(setup, params) like a plug-in controller
LATERAL_LAWS = Registry("lateral law", "ftcbed.lateral_laws")


def add_search_paths(paths) -> None:
    """Folders where later 'module:Class' plug-ins are looked for too (ftcbed adds the folder
    of every scenario file it loads and the working directory)."""
    for reg in (CONTROLLERS, PLANTS, LATERAL_LAWS):
        reg.search_paths = reg.search_paths + tuple(p for p in paths if p not in reg.search_paths)
