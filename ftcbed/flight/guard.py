"""The guard around a plug-in controller or plant: whatever it does, the flight ends named.

    ctrl = guard(plugin_law, "controller", "pitch_pi:PitchPI")   # at build time, once
    ctrl.update(t_s, obs, ref)    # raises PluginFailure instead of anything else

Every method call of the wrapped object runs with ftcbed's process state kept: numpy's
error state (`np.errstate(all="ignore")` inside, restored after), the working directory,
`sys.stdout` / `sys.stderr` (what the plug-in prints goes to stderr, so that ftcbed's
tables and JSON on stdout stay parseable). Anything the call raises, `SystemExit` and a
`KeyboardInterrupt` raised by its code included (a real Ctrl-C / SIGTERM reaches the CLI as
`Interrupted`, which passes), and any result that does not meet the
protocol (an update that is not a `Command` whose required fields are finite real numbers
of at most MAX_ABS; diagnostics of the wrong type or shape; an observation that is not an
`Observation`) become one `PluginFailure`, whose `line(t_s)` is the one line the CLI
prints: "controller pitch_pi:PitchPI failed in update() at t=12.34 s: ValueError: ...
(law.py:41)". `ftcbed.flight.simulate` turns it into the exit status it names
(controller_error or plant_error for an exception, diverged for a non-finite
command) and keeps what flew. Optional fields left out (None, or a Diagnostics field a law
does not have) are not failures.
"""
from __future__ import annotations

import dataclasses
import math
import os
import sys
import traceback

import numpy as np

from ftcbed.controller.base import Diagnostics
from ftcbed.fdm.plant import Command, Observation
from ftcbed.flight.interrupts import Interrupted

#: |value| above which a required command field is refused as astronomically large
MAX_ABS = 1.0e6

_DIAG_WIDTHS = {"gamma_ref_rad": 1, "gamma_ref_dot_rad_s": 1, "d_hat": 3, "p_hat": 3,
                "z": 3, "y": 2, "x2d_rad": 1, "x3d_rad_s": 1}


class PluginFailure(Exception):
    """A plug-in's method failed. role: "controller" / "plant"; name: its registry name;
    method: e.g. "update()"; what: the exception or the protocol breach, one line;
    status: the ExitStatus value the flight ends with."""

    def __init__(self, role: str, name: str, method: str, what: str, status: str):
        super().__init__(f"{role} {name} failed in {method}: {what}")
        self.role, self.name, self.method, self.what, self.status = (role, name, method,
                                                                     what, status)

    def line(self, t_s: float | None = None) -> str:
        at = f" at t={t_s:.2f} s" if t_s is not None else ""
        return f"{self.role} {self.name} failed in {self.method}{at}: {self.what}"


def describe(e: BaseException) -> str:
    """'Type: message (file:line)' of an exception, the line being the deepest frame."""
    frames = traceback.extract_tb(e.__traceback__)
    at = f" ({frames[-1].filename}:{frames[-1].lineno})" if frames else ""
    msg = str(e).splitlines()[0] if str(e) else ""
    if isinstance(e, SystemExit):
        msg = f"sys.exit({e.code!r})"
    return f"{type(e).__name__}{': ' + msg if msg else ''}{at}"


def describe_import(e: BaseException) -> str:
    """'file:line: Type: message' of an exception raised while importing a plug-in: for a
    SyntaxError the offending line of the plug-in's file, else its deepest frame in a
    file that is neither Python's import machinery, the standard library, an installed
    package nor ftcbed (the plug-in's own code); no such frame: describe(e)."""
    msg = str(e).splitlines()[0] if str(e) else ""
    if isinstance(e, SystemExit):
        msg = f"sys.exit({e.code!r})"
    if isinstance(e, SyntaxError) and e.filename and e.lineno:
        return f"{e.filename}:{e.lineno}: {type(e).__name__}: {e.msg}"
    own = [f for f in traceback.extract_tb(e.__traceback__) if _is_user_file(f.filename)]
    if not own:
        return describe(e)
    return f"{own[-1].filename}:{own[-1].lineno}: {type(e).__name__}{': ' + msg if msg else ''}"


def _is_user_file(filename: str) -> bool:
    import sysconfig  # lazy: only when a plug-in fails to import
    if not filename or filename.startswith("<"):
        return False
    path = os.path.realpath(filename)
    roots = {os.path.realpath(sysconfig.get_paths()[k]) for k in ("stdlib", "purelib", "platlib")}
    for pkg in ("ftcbed", "ftcbed.fdm", "ftcbed.controller"):    # ftcbed's own folders
        roots.update(os.path.realpath(p) for p in getattr(sys.modules.get(pkg), "__path__", ()))
    return not any(path.startswith(r + os.sep) for r in roots)


def _status_of(e: BaseException, role: str) -> str:
    """Any exception raised inside a plug-in is that plug-in's failure (its error line says
    what and where), an arithmetic one too: `diverged` is for a state or a command that ran
    away (non-finite or outside the envelope), which the loop judges itself."""
    del e
    return f"{role}_error"


class _Call:
    """ftcbed's process state around one plug-in call (see the module docstring)."""

    __slots__ = ("cwd", "out", "err", "np_err")

    def __enter__(self):
        self.cwd = os.getcwd()
        self.out, self.err = sys.stdout, sys.stderr
        sys.stdout = self.err
        self.np_err = np.seterr(all="ignore")
        return self

    def __exit__(self, *exc):
        np.seterr(**self.np_err)
        sys.stdout, sys.stderr = self.out, self.err
        try:
            if os.getcwd() != self.cwd:
                os.chdir(self.cwd)
        except OSError:                  # the plug-in removed the folder it was in
            os.chdir(self.cwd)
        return False


ProcessState = _Call     # the context manager, for a call made outside `call`


def call(role: str, name: str, method: str, fn, *args, what=describe):
    """fn(*args) under the guard: its result, or PluginFailure (what(e): its one line)."""
    try:
        with _Call():
            return fn(*args)
    except Interrupted:
        raise
    except BaseException as e:           # noqa: B036 (SystemExit, KeyboardInterrupt: the plug-in's)
        raise PluginFailure(role, name, method, what(e), _status_of(e, role)) from None


def _real(x) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool)


def check_command(cmd, name: str):
    """cmd if it is a Command whose required fields are finite real numbers within
    MAX_ABS (optional fields None or such numbers), else PluginFailure."""
    if not isinstance(cmd, Command):
        raise PluginFailure("controller", name, "update()",
                            f"must return an ftcbed.fdm.plant.Command, got {type(cmd).__name__} "
                            f"{_short(cmd)}", "controller_error")
    for f in dataclasses.fields(cmd):
        v = getattr(cmd, f.name)
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        if v is None and not required:
            continue
        if not _real(v):
            raise PluginFailure("controller", name, "update()",
                                f"Command.{f.name} must be a real number, got "
                                f"{type(v).__name__} {_short(v)}", "controller_error")
        if not math.isfinite(v):
            raise PluginFailure("controller", name, "update()",
                                f"Command.{f.name} = {v!r} is not finite", "diverged")
        if abs(v) > MAX_ABS:
            raise PluginFailure("controller", name, "update()",
                                f"Command.{f.name} = {v!r} is beyond +-{MAX_ABS:g}",
                                "controller_error")
    return cmd


def check_diagnostics(d, name: str):
    """d as an ftcbed.controller.base.Diagnostics (fields it lacks are NaN), or
    PluginFailure for a field of the wrong type or shape."""
    if d is None:
        return Diagnostics()
    kw = {}
    for field, width in _DIAG_WIDTHS.items():
        if not hasattr(d, field):
            continue
        v = getattr(d, field)
        items = (v,) if width == 1 else (tuple(v) if isinstance(v, (tuple, list, np.ndarray))
                                         else None)
        if items is None or len(items) != width or not all(_real(x) for x in items):
            raise PluginFailure("controller", name, "diagnostics",
                                f"Diagnostics.{field} must be {'a float' if width == 1 else f'{width} floats'}"
                                f", got {type(v).__name__} {_short(v)}", "controller_error")
        kw[field] = float(v) if width == 1 else tuple(float(x) for x in items)
    extra = getattr(d, "extra", None)
    if isinstance(extra, dict):
        kw["extra"] = extra
    return Diagnostics(**kw)


def _short(v) -> str:
    r = repr(v)
    return r if len(r) <= 40 else r[:37] + "..."


class GuardedController:
    """A plug-in controller behind the guard (see the module docstring); name, period_s,
    fixed_time_bound_s, capabilities and params are read and checked once, when built."""

    guarded = True

    def __init__(self, inner, name: str):
        self._inner, self._label = inner, name
        got = {a: call("controller", name, a, getattr, inner, a, None)
               for a in ("name", "period_s", "fixed_time_bound_s", "capabilities", "params")}
        self.name = got["name"] if isinstance(got["name"], str) else name
        per = got["period_s"]
        if not (_real(per) and math.isfinite(per) and per > 0):
            raise PluginFailure("controller", name, "period_s",
                                f"must be a positive number of seconds, got {_short(per)}",
                                "controller_error")
        self.period_s = float(per)
        b = got["fixed_time_bound_s"]
        if b is not None and not (_real(b) and math.isfinite(b) and b >= 0):
            raise PluginFailure("controller", name, "fixed_time_bound_s",
                                f"must be None or a finite number of seconds, got {_short(b)}",
                                "controller_error")
        self.fixed_time_bound_s = None if b is None else float(b)
        self.capabilities = got["capabilities"] or ()
        self.params = got["params"]

    def reset(self) -> None:
        call("controller", self._label, "reset()", self._inner.reset)

    def update(self, t_s, observation, reference):
        cmd = call("controller", self._label, "update()", self._inner.update, t_s,
                   observation, reference)
        return check_command(cmd, self._label)

    @property
    def diagnostics(self):
        d = call("controller", self._label, "diagnostics", getattr, self._inner, "diagnostics")
        return check_diagnostics(d, self._label)

    def __getattr__(self, attr):          # anything else a caller asks of the law itself
        return _forward("controller", self, attr)


#: the surfaces a plant's lateral_limits_rad may name
LATERAL_SURFACES = ("aileron", "rudder")


def check_plant_attributes(inner, name: str) -> dict:
    """The optional attributes of plug-in plant `inner`, checked once: {"n_engines": an int
    >= 1 (1 when it has none), "lateral_limits_rad": {surface: (min_rad, max_rad)} of
    LATERAL_SURFACES, two finite floats with min < max (left out when it has none)};
    PluginFailure (plant_error) naming the attribute otherwise."""
    out: dict = {}
    n = call("plant", name, "n_engines", getattr, inner, "n_engines", 1)
    if not (isinstance(n, (int, np.integer)) and not isinstance(n, bool) and n >= 1):
        raise PluginFailure("plant", name, "n_engines",
                            f"must be an int >= 1, got {type(n).__name__} {_short(n)}",
                            "plant_error")
    out["n_engines"] = int(n)
    lat = call("plant", name, "lateral_limits_rad", getattr, inner, "lateral_limits_rad",
               _MISSING)
    if lat is _MISSING:
        return out
    if not hasattr(lat, "items"):
        raise PluginFailure("plant", name, "lateral_limits_rad",
                            f"must be a mapping of {'/'.join(LATERAL_SURFACES)} to (min_rad, "
                            f"max_rad), got {type(lat).__name__} {_short(lat)}", "plant_error")
    limits = {}
    for surface, pair in call("plant", name, "lateral_limits_rad", lambda: list(lat.items())):
        if surface not in LATERAL_SURFACES:
            raise PluginFailure("plant", name, "lateral_limits_rad",
                                f"unknown surface {_short(surface)} (the surfaces: "
                                f"{', '.join(LATERAL_SURFACES)})", "plant_error")
        ok = isinstance(pair, (tuple, list)) and len(pair) == 2 and all(
            _real(x) and math.isfinite(x) for x in pair) and pair[0] < pair[1]
        if not ok:
            raise PluginFailure("plant", name, "lateral_limits_rad",
                                f"{surface} must be two finite numbers min < max (rad), got "
                                f"{_short(pair)}", "plant_error")
        limits[surface] = (float(pair[0]), float(pair[1]))
    out["lateral_limits_rad"] = limits
    return out


class GuardedPlant:
    """A plug-in plant behind the guard: reset / step return an Observation, every method's
    failure is PluginFailure (status plant_error). name, dt_s, capabilities, n_engines and
    lateral_limits_rad are read and checked once, when built (check_plant_attributes)."""

    guarded = True

    def __init__(self, inner, name: str):
        self._inner, self._label = inner, name
        self.name = call("plant", name, "name", getattr, inner, "name", name)
        dt = call("plant", name, "dt_s", getattr, inner, "dt_s", None)
        if not (_real(dt) and math.isfinite(dt) and dt > 0):
            raise PluginFailure("plant", name, "dt_s",
                                f"must be a positive number of seconds, got {_short(dt)}",
                                "plant_error")
        self.dt_s = float(dt)
        self.capabilities = call("plant", name, "capabilities", getattr, inner,
                                 "capabilities", None)
        if call("plant", name, "advance_steps", getattr, inner, "advance_steps", None) is None:
            self.advance_steps = None
        for attr, value in check_plant_attributes(inner, name).items():
            setattr(self, attr, value)

    def _obs(self, method: str, obs):
        if not isinstance(obs, Observation):
            raise PluginFailure("plant", self._label, method,
                                f"must return an ftcbed.fdm.plant.Observation, got "
                                f"{type(obs).__name__} {_short(obs)}", "plant_error")
        return obs

    def reset(self, initial, seed):
        return self._obs("reset()", call("plant", self._label, "reset()", self._inner.reset,
                                         initial, seed))

    def step(self, command, wind):
        return self._obs("step()", call("plant", self._label, "step()", self._inner.step,
                                        command, wind))

    def advance(self, command, wind) -> None:
        call("plant", self._label, "advance()", self._inner.advance, command, wind)

    def advance_steps(self, command, wind, n: int) -> None:
        call("plant", self._label, "advance_steps()", self._inner.advance_steps, command,
             wind, n)

    def apply_faults(self, fault) -> None:
        call("plant", self._label, "apply_faults()", self._inner.apply_faults, fault)

    def trim_command(self):
        c = call("plant", self._label, "trim_command()", self._inner.trim_command)
        if not isinstance(c, Command):
            raise PluginFailure("plant", self._label, "trim_command()",
                                f"must return an ftcbed.fdm.plant.Command, got "
                                f"{type(c).__name__}", "plant_error")
        return c

    def __getattr__(self, attr):
        return _forward("plant", self, attr)


_MISSING = object()


def _forward(role: str, g, attr: str):
    """The wrapped object's attribute (AttributeError stays AttributeError)."""
    if attr.startswith("_"):
        raise AttributeError(attr)
    v = call(role, g._label, attr, getattr, g._inner, attr, _MISSING)
    if v is _MISSING:
        raise AttributeError(attr)
    return v


def guard(obj, kind: str, name: str):
    """obj behind the guard of its kind ("controller" / "plant"); an object already guarded
    is returned as it is. PluginFailure when what it declares (name, period_s, dt_s, ...)
    cannot be read or is wrong."""
    if getattr(type(obj), "guarded", False):
        return obj
    return (GuardedController if kind == "controller" else GuardedPlant)(obj, name)


def needs_guard(obj) -> bool:
    """True for an object that is not one of ftcbed's own classes (those are not guarded:
    their failures are ftcbed's bugs and their calls are the hot path)."""
    mod = type(obj).__module__ or ""
    return not getattr(type(obj), "guarded", False) and not mod.startswith("ftcbed.")
