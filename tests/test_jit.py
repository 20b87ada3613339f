"""The compiled kernels (ftcbed.fdm.jit, Numba) give the same numbers as the same source run as
Python (FTCBED_JIT=0), bit for bit, and a diverging input still diverges with either.

1. every scalar kernel of the laws (the kernels of ftcbed.controller's modules) against its
   own `.py_func` on randomised inputs (bitwise, NaN = NaN);
2. whole controllers (proposed and fractional, every observer kind and observer input,
   both prefilters, the ablation) flown in closed loop on the ideal plant, in this
   process and in a child with FTCBED_JIT=0: every command and every diagnostic, bitwise;
3. runaway inputs: the update raises an arithmetic error or returns a non-finite command
   (what ftcbed/flight/simulate.py counts as diverged) with either backend.
"""
from __future__ import annotations

import json
import math
import os
import random
import struct
import subprocess
import sys
import types
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _bits(x) -> str:
    """The float's bytes (any NaN is one NaN), for bitwise comparison."""
    x = float(x)
    return "nan" if math.isnan(x) else struct.pack("<d", x).hex()


def _flat(v):
    if isinstance(v, tuple):
        return [b for e in v for b in _flat(e)]
    return [_bits(v)]


# ------------------------------------------------------------------ 1. scalar kernels

def _call(fn, args):
    """The bits of fn(*args), or the name of the arithmetic error it raised."""
    try:
        return _flat(fn(*args))
    except (OverflowError, ZeroDivisionError, ValueError) as e:
        return type(e).__name__

# kernel name -> a function of rng giving one argument tuple (values of the sizes the laws see)
def _args():
    z = lambda r: r.choice((0.0, 1e-9, -1e-6)) if r.random() < 0.05 else r.gauss(0.0, 0.3)  # noqa: E731
    pos = lambda r, lo=0.01, hi=20.0: r.uniform(lo, hi)  # noqa: E731
    return {
        "sat": lambda r: (z(r), pos(r), pos(r)),
        "dsat_dz": lambda r: (z(r), pos(r), pos(r)),
        "observer_output": lambda r: (z(r), pos(r, 0.0, 2.0), pos(r), pos(r), pos(r), pos(r), pos(r)),
        "bound_rate": lambda r: (z(r), pos(r, 0.0, 2.0), pos(r), pos(r, 0.0, 0.1)),
        "observer_heun": lambda r: (z(r), pos(r, 0.0, 1.0), z(r), z(r), z(r), z(r), 0.01,
                                    10.0, 0.5, 0.5, 0.5, 0.5, 10.0, 0.01),
        "sign_implicit_step": lambda r: (z(r) * 0.01, pos(r, 0.0, 1.0), pos(r), r.choice((0.0, 0.02)), 0.01),
        "sign_observer_step": lambda r: (z(r), z(r), z(r), z(r), 0.01, pos(r), pos(r, 0.0, 1.0),
                                         r.choice((0.0, 0.02))),
        "filter_h": lambda r: (z(r), pos(r), pos(r), pos(r), pos(r, 1e-4, 0.1)),
        "filter_slope_at_zero": lambda r: (pos(r), pos(r), pos(r, 1e-4, 0.1)),
        "filter_dh": lambda r: (z(r), pos(r), pos(r), pos(r), pos(r, 1e-4, 0.1)),
        "implicit_euler_error": lambda r: (z(r), 0.01, *r.choice(((10.0, 1.0, 10.0, 0.1),
                                                                   (1.0, 0.001, 10.0, 0.0001)))),
        "filter_step": lambda r: r.choice((
            (r.choice((0, 1)), z(r), z(r), 0.01, 10.0, 1.0, 10.0, 0.1),
            (r.choice((0, 1)), z(r), z(r), 0.01, 1.0, 0.001, 10.0, 0.0001),
            (2, z(r), z(r), 0.01, 0.122, 0.0, 0.0, 0.0))),
        "prefilter_step": lambda r: (r.random() < 0.5, 5.0, z(r), z(r), z(r), 0.01),
        "prefilter_output": lambda r: (r.random() < 0.5, 5.0, z(r), z(r), z(r)),
        "hold_step": lambda r: (pos(r, -0.2, 1.2), 25.0, 25.0 + z(r) * 10, 0.01, 0.08, 0.04),
        "actuator_step": lambda r: (z(r), z(r), z(r), 0.01, r.choice((0.0, 0.05)), 1.0, -0.4, 0.4, 10),
        "proposed_alpha": lambda r: (z(r), z(r), pos(r), z(r), z(r), *_gains(r, 5)),
        "proposed_q": lambda r: (z(r), z(r), z(r), pos(r), z(r), z(r), *_gains(r, 5)),
        "proposed_elevator": lambda r: (z(r), z(r), z(r), -pos(r), z(r), z(r), *_gains(r, 4)),
        "sig_frac": lambda r: (z(r) * 0.03, 0.9, r.choice((0.0, 0.005))),
        "dsig_frac": lambda r: (z(r) * 0.03, 0.9, r.choice((0.0, 0.005))),
        "sig_pow": lambda r: (z(r), 1.14),
        "fractional_alpha": lambda r: (z(r), z(r), pos(r), z(r), z(r), *_gains(r, 3), 0.9, 1.14,
                                       r.choice((0.0, 0.005))),
        "fractional_q": lambda r: (z(r), z(r), z(r), pos(r), z(r), z(r), *_gains(r, 3), 0.9, 1.14,
                                   r.choice((0.0, 0.005))),
        "fractional_elevator": lambda r: (z(r), z(r), z(r), -pos(r), z(r), z(r), *_gains(r, 3),
                                          0.9, 1.14, r.choice((0.0, 0.01))),
        "terms": lambda r: (z(r), z(r), z(r), pos(r, 15.0, 40.0), 1.2, pos(r, 0.0, 40.0), 0.8,
                            13.5, 0.3, 5.1, 0.3, -0.8, 0.05, -12.0, -1.1, 1.1, 9.80665),
    }


def _gains(rng, n):
    """n positive gains spread over 1e-3 .. 1e2 (so that each term of a law dominates in
    some draws and a difference of one rounding shows)."""
    return tuple(10.0 ** rng.uniform(-3.0, 2.0) for _ in range(n))


def _kernels() -> dict:
    """name -> compiled kernel, for every kernel defined in a module of ftcbed.controller."""
    import importlib
    import pkgutil

    import ftcbed.controller
    from ftcbed.fdm import jit
    if not jit.enabled():
        pytest.skip("Numba is off (FTCBED_JIT=0 or not installed): nothing compiled to compare")
    out = {}
    for info in pkgutil.iter_modules(ftcbed.controller.__path__):
        mod = importlib.import_module(f"ftcbed.controller.{info.name}")
        for name, v in vars(mod).items():
            py = getattr(v, "py_func", None)
            # the laws' kernels, and the model terms (6) compiled from ftcbed.fdm.paper_model
            if py is not None and py.__module__.startswith(("ftcbed.controller",
                                                            "ftcbed.fdm.paper_model")):
                assert name not in out or out[name] is v, name
                out[name] = v
    return out


@pytest.mark.parametrize("name", sorted(_args()))
def test_each_kernel_equals_its_python_source_bitwise(name):
    fn = _kernels()[name]
    gen = _args()[name]
    rng = random.Random(name)
    for _ in range(3000):
        args = gen(rng)
        assert _call(fn, args) == _call(fn.py_func, args), (name, args)


#: the kernels that take records (the ticks and their steps): covered by the closed-loop test
COMPOSITE = {"model_at", "observer_correct", "observer_commit", "filter_update",
             "prefilter_update", "hold_update", "actuator_update", "observed_elevator",
             "tick_observe", "tick_commit", "proposed_tick", "fractional_tick",
             "proposed_tick_one", "fractional_tick_one", "tick_diagnostics",
             "prefilter_run"}    # (tests/test_prefilter.py: both forms against Prefilter.update)


def test_every_kernel_of_the_module_is_covered():
    from ftcbed.fdm.jit import enabled
    scalar = set(_kernels())
    assert enabled()
    assert scalar - COMPOSITE == set(_args())


def test_the_kernels_are_declared_kernels_in_either_mode():
    """What the compiled test above checks (every kernel of ftcbed.controller's modules is
    compiled and covered), in either mode: the functions decorated @kernel in those modules'
    source, and the names bound there to kernel(fn) (the model terms), are exactly the
    scalar kernels of `_args` and COMPOSITE. (In Python mode kernel(fn) is fn, so a dropped @kernel runs the same; compiled,
    a tick calling an undecorated function does not compile.)"""
    import ast
    import importlib
    import pkgutil

    import ftcbed.controller

    def is_kernel(e):       # `kernel` or `kernel(...)`
        e = e.func if isinstance(e, ast.Call) else e
        return isinstance(e, ast.Name) and e.id == "kernel"

    def declared(path):     # @kernel functions, and names bound to kernel(fn)
        out = set()
        for node in ast.parse(Path(path).read_text()).body:
            if isinstance(node, ast.FunctionDef) and any(map(is_kernel, node.decorator_list)):
                out.add(node.name)
            elif isinstance(node, ast.Assign) and isinstance(node.value, ast.Call) \
                    and is_kernel(node.value):
                out |= {t.id for t in node.targets if isinstance(t, ast.Name)}
        return out

    names = set()
    for info in pkgutil.iter_modules(ftcbed.controller.__path__):
        names |= declared(importlib.import_module(f"ftcbed.controller.{info.name}").__file__)
    assert names == set(_args()) | COMPOSITE


#: the kernels of the modules outside ftcbed.controller that use `kernel`, by module: what
#: their own tests compile and compare (test_ideal_kernel.py, test_jsbsim_kernel.py,
#: test_batch*.py); a kernel added or removed there is added or removed here
OTHER_KERNELS = {
    "ftcbed.fdm.ideal": {"_advance", "_advance_steps", "_clip", "_disturbances", "_hypot",
                         "_hypot_cpython", "_observe", "_rhs", "_rhs_air", "_rk4", "_step",
                         "_surface", "_terms", "_thrust", "air_path_angle", "air_relative",
                         "air_velocity"},
    "ftcbed.fdm.jsbsim.observation": {"_disturbances", "_terms", "observation_fields", "observe"},
    "ftcbed.flight.batch": {"_exit_code", "_full_row", "aircraft_command", "aircraft_tick",
                            "batch_run", "batch_tick", "flat_diagnostics", "flat_observation"},
}


def _kernel_modules():
    """{module name: source path} of every ftcbed module that imports `kernel` from
    ftcbed.fdm.jit (found in the installed namespace's folders, not listed by hand)."""
    import ast

    import ftcbed
    import ftcbed.controller
    import ftcbed.fdm
    out = {}
    for pkg in (ftcbed, ftcbed.fdm, ftcbed.controller):
        for base in map(Path, pkg.__path__):
            for path in base.rglob("*.py"):
                rel = path.relative_to(base).with_suffix("").parts
                name = ".".join((pkg.__name__,) + rel)
                if name.endswith(".__init__") or name == "ftcbed.fdm.jit":
                    continue
                tree = ast.parse(path.read_text())
                if any(isinstance(n, ast.ImportFrom) and n.module == "ftcbed.fdm.jit"
                       and any(a.name == "kernel" for a in n.names) for n in ast.walk(tree)):
                    out[name] = path
    return out


def _declared(path):
    """The @kernel functions of a module's source, and the names bound there to kernel(fn)."""
    import ast

    def is_kernel(e):
        e = e.func if isinstance(e, ast.Call) else e
        return isinstance(e, ast.Name) and e.id == "kernel"
    out = {}
    for node in ast.parse(Path(path).read_text()).body:
        if isinstance(node, ast.FunctionDef) and any(map(is_kernel, node.decorator_list)):
            out[node.name] = node
        elif isinstance(node, ast.Assign) and isinstance(node.value, ast.Call) \
                and is_kernel(node.value):
            out.update((t.id, None) for t in node.targets if isinstance(t, ast.Name))
    return out


def test_every_module_using_kernel_declares_its_kernels_in_either_mode():
    """Beyond ftcbed.controller (above): each module using `kernel` declares exactly the
    kernels of OTHER_KERNELS (a dropped @kernel on an entry point would run as Python,
    slower, the same numbers), and every ftcbed function a declared kernel calls is a
    declared kernel itself (a dropped @kernel on a callee runs the same as Python, but
    the compiled caller does not compile), in every module using it, controller included."""
    import ast
    import importlib
    mods = _kernel_modules()
    assert set(OTHER_KERNELS) | {"ftcbed.controller.observer", "ftcbed.controller.proposed"} \
        <= set(mods)
    declared = {m: _declared(p) for m, p in mods.items()}
    for m, want in OTHER_KERNELS.items():
        assert set(declared[m]) == want, m
    kernels = {(m, n) for m, d in declared.items() for n in d}

    def source_of(v):       # (module, name) of an ftcbed function or kernel, else None
        fn = getattr(v, "py_func", v)
        if isinstance(fn, types.FunctionType) and fn.__module__.split(".")[0] == "ftcbed":
            return fn.__module__, fn.__name__
        return None

    for m, d in declared.items():
        mod = importlib.import_module(m)
        for name, node in d.items():
            if node is None:
                continue
            for call in (c for c in ast.walk(node) if isinstance(c, ast.Call)):
                chain, f = [], call.func
                while isinstance(f, ast.Attribute):
                    chain.insert(0, f.attr)
                    f = f.value
                if not isinstance(f, ast.Name) or f.id not in vars(mod):
                    continue
                v = vars(mod)[f.id]
                for a in chain:
                    v = getattr(v, a, None)
                src = source_of(v)
                if src is None:
                    continue
                # a name bound to kernel(fn) in the module calling it is declared there
                assert src in kernels or (m, f.id) in kernels and not chain, \
                    f"{m}.{name} calls {src[0]}.{src[1]}, not a declared kernel"


# ------------------------------------------------------------------ 2. whole controllers

CASES = {
    "proposed": {},
    "proposed-second-order": {"prefilter": "second_order"},
    "proposed-no-observer": {"use_observer": False},
    "proposed-sign": {"observer_kind": "sign"},
    "proposed-surface-sensor": {"observer_input": "surface_sensor"},
    "proposed-actuator-model": {"observer_input": "actuator_model"},
    "fractional": {"law": "fractional"},
    "fractional-sign": {"law": "fractional", "observer_kind": "sign"},
    "fractional-none": {"law": "fractional", "observer_kind": "none"},
}


def _controller(case: dict, af, dt_s: float):
    from ftcbed.controller.actuator_model import ActuatorParams
    from ftcbed.controller.fractional import FractionalConfig, FractionalController
    from ftcbed.controller.model import ModelParams
    from ftcbed.controller.proposed import ProposedConfig, ProposedController
    from ftcbed.controller.sign_observer import SignObserverGains
    mp = ModelParams.from_airframe(af)
    act = (ActuatorParams(0.05, math.radians(60.0), math.radians(-25.0), math.radians(25.0))
           if case.get("observer_input") == "actuator_model" else None)
    common = dict(prefilter=case.get("prefilter", "first_order"),
                  observer_input=case.get("observer_input", "command"), actuator=act)
    if case.get("law") == "fractional":
        return FractionalController(mp, FractionalConfig(
            observer_kind=case.get("observer_kind", "adaptive"), **common), dt_s)
    obs = SignObserverGains() if case.get("observer_kind") == "sign" else None
    return ProposedController(mp, ProposedConfig(use_observer=case.get("use_observer", True),
                                                 **common), dt_s, observer=obs)


def streams(n_ticks: int = 300) -> dict:
    """Per case: the bits of every command and diagnostic of a closed-loop flight on the
    ideal plant (100 Hz plant, 3 s, a 3-deg climb command; an elevator loss of 50 %
    at 1.5 s so that the observer and the filters work)."""
    from ftcbed.controller.base import Reference
    from ftcbed.fdm.ideal import IdealPlant
    from ftcbed.fdm.plant import CALM, Command, InitialCondition
    out = {}
    for name, case in CASES.items():
        plant = IdealPlant(sim_rate_hz=100.0)
        obs = plant.reset(InitialCondition(), 0)
        ctrl = _controller(case, plant.af, 0.01)
        bits = []
        for k in range(n_ticks):
            ref = Reference(math.radians(3.0 if k >= 20 else 0.0), 25.0 + (1.0 if k >= 150 else 0.0))
            cmd = ctrl.update(k / 100.0, obs, ref)
            d = ctrl.diagnostics
            bits += _flat((cmd.elevator_cmd_rad, cmd.throttle_cmd, d.gamma_ref_rad,
                           d.gamma_ref_dot_rad_s, *d.d_hat, *d.p_hat, *d.z, *d.y, d.x2d_rad,
                           d.x3d_rad_s))
            applied = cmd if k < 150 else Command(0.5 * cmd.elevator_cmd_rad, cmd.throttle_cmd)
            obs = plant.step(applied, CALM)
        out[name] = bits
    return out


def _python_streams() -> dict:
    env = dict(os.environ, FTCBED_JIT="0")
    code = ("import json, sys; sys.path.insert(0, 'tests'); import test_jit; "
            "from ftcbed.fdm import jit; assert not jit.enabled(); "
            "print(json.dumps(test_jit.streams()))")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True,
                       text=True, check=True)
    return json.loads(r.stdout)


def test_closed_loop_controllers_compiled_equal_python_bitwise():
    _kernels()
    compiled = streams()
    python = _python_streams()
    assert set(python) == set(CASES)
    for name in CASES:
        a, b = compiled[name], python[name]
        assert len(a) == len(b)
        diff = [i for i, (x, y) in enumerate(zip(a, b)) if x != y]
        assert not diff, f"{name}: {len(diff)} of {len(a)} numbers differ, first at {diff[0]}"
        assert len(set(a)) > 100       # the flight did something


# ------------------------------------------------------------------ 3. divergence

def _diverges(ctrl, obs, ref) -> bool:
    """What ftcbed/flight/simulate.py counts as diverged for one update."""
    try:
        cmd = ctrl.update(0.0, obs, ref)
    except (OverflowError, ZeroDivisionError, ValueError):
        return True
    return not (math.isfinite(cmd.elevator_cmd_rad) and math.isfinite(cmd.throttle_cmd))


RUNAWAY = {"airspeed_mps": 0.0, "gamma_rad": math.inf, "q_rad_s": math.nan,
           "alpha_rad": 1e200}


def divergence_verdicts() -> dict:
    """Per runaway observation field and case: does the second update diverge?"""
    import dataclasses
    from ftcbed.controller.base import Reference
    from ftcbed.fdm.ideal import IdealPlant
    from ftcbed.fdm.plant import InitialCondition
    out = {}
    for field, value in RUNAWAY.items():
        for name in ("proposed", "fractional", "proposed-sign"):
            plant = IdealPlant(sim_rate_hz=100.0)
            obs = plant.reset(InitialCondition(), 0)
            ctrl = _controller(CASES[name], plant.af, 0.01)
            ref = Reference(0.05, 25.0)
            ctrl.update(0.0, obs, ref)
            out[f"{field}/{name}"] = _diverges(ctrl, dataclasses.replace(obs, **{field: value}), ref)
    return out


def test_a_runaway_state_diverges_with_either_backend():
    here = divergence_verdicts()
    assert all(here.values()), here
    env = dict(os.environ, FTCBED_JIT="0")
    code = ("import json, sys; sys.path.insert(0, 'tests'); import test_jit; "
            "print(json.dumps(test_jit.divergence_verdicts()))")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True,
                       text=True, check=True)
    assert json.loads(r.stdout) == here


# ------------------------------------------------------------------ 4. direct entry points

def test_entry_point_of_a_python_function_or_a_dispatcher_without_overloads_is_itself():
    from ftcbed.fdm.jit import entry_point

    def f(x):
        return x + 1.0
    assert entry_point(f, "(float64,)") is f

    class OldDispatcher:          # a Numba whose results have no `entry_point`
        overloads: dict = {}

        def compile(self, sig):
            self.overloads[(object(),)] = object()

        def __call__(self, x):
            return x
    d = OldDispatcher()
    assert entry_point(d, "(float64,)") is d


def _recording(entry, dispatcher, seen):
    """entry, noting the Numba types of every call's arguments in `seen` and checking that
    the dispatcher, called on copies of the same arguments, gives the same numbers bit for
    bit (its result and the vectors it updates in place)."""
    import numba
    import numpy as np

    def call(*args):
        seen.add(tuple(numba.typeof(a) for a in args))
        copies = [a.copy() if isinstance(a, np.ndarray) else a for a in args]
        want = dispatcher(*copies)
        got = entry(*args)
        assert (got is None and want is None) or _flat(got) == _flat(want)
        for a, c in zip(args, copies):
            if isinstance(a, np.ndarray) and a.dtype.names:       # a record array: its bytes
                assert a.tobytes() == c.tobytes()
            elif isinstance(a, np.ndarray):
                assert [_bits(v) for v in a] == [_bits(v) for v in c]
        return got
    return call


@pytest.mark.parametrize("plant_name", ["ideal", "jsbsim"])
@pytest.mark.slow
def test_the_hot_calls_pass_the_types_of_their_entry_points(plant_name):
    """The signatures given to ftcbed.fdm.jit.entry_point are the types the dispatcher would find
    for what the plant and the controller really pass (a short closed-loop flight, faults
    included), and the entry points give the dispatcher's numbers at every call."""
    _kernels()
    from ftcbed.controller.proposed import proposed_tick_one
    from ftcbed.fdm import ideal
    from ftcbed.fdm.jsbsim import observation as jsbsim_kernel
    from ftcbed.flight.assemble import assemble
    from ftcbed.scenario.schema import load_scenario
    sc = load_scenario(ROOT / "scenarios" / "paper-case15.yaml",
                       ("sim_rate_hz=200", "control_rate_hz=100"))
    flight = assemble(sc, plant_name)
    plant, ctrl = flight.plant, flight.controller
    hot = [(ctrl, "_tick", proposed_tick_one)]
    if plant_name == "ideal":
        hot += [(plant, "_step_k", ideal._step), (plant, "_advance_k", ideal._advance)]
    else:
        plant._observe_fn = plant._observer()     # made at the first reset: make it now
        hot += [(plant, "_observe_fn", jsbsim_kernel.observe)]
    seen = {}
    for obj, attr, dispatcher in hot:
        entry = obj[attr] if isinstance(obj, dict) else getattr(obj, attr)
        assert entry is not dispatcher and type(entry).__name__ == "builtin_function_or_method"
        (sig,) = [s for s, cres in dispatcher.overloads.items() if cres.entry_point is entry]
        seen[attr] = set()
        wrapped = _recording(entry, dispatcher, seen[attr])
        if isinstance(obj, dict):
            obj[attr] = wrapped
        else:
            setattr(obj, attr, wrapped)
        seen[attr, "sig"] = sig
    rec = flight.fly()
    assert rec.meta.exit_status == "completed" and len(rec.arrays["t_s"]) > 1000
    for _obj, attr, _ in hot:
        assert seen[attr] == {seen[attr, "sig"]}, (attr, seen[attr], seen[attr, "sig"])
