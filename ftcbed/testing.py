"""Conformance checkers for controllers and plants (in the spirit of Gymnasium's env checker).

    from ftcbed.testing import check_controller, check_plant
    check_controller(MyLaw(setup, params))     # raises ConformanceError listing every problem
    check_plant(MyPlant(setup, None))

ftcbed runs them over every registered implementation and the examples (tests/
test_conformance.py); researchers call them in their own tests.

controller: the protocol, the period contract, finite commands around a trim point, units
  sanity at trim, reset determinism, diagnostics shapes, the lateral and per-engine
  commands.
plant: the protocol, a finite observation at reset, units sanity at trim, reset
  determinism, advance == step and advance_steps == n advance() bit for bit, and with the
  `lateral_commands` capability the same with an aileron and rudder command.
Every check in detail: docs/extending.md ("How ftcbed/testing.py checks").
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import fields, is_dataclass

from ftcbed.controller.base import Reference
from ftcbed.fdm.plant import CALM, InitialCondition, Command, LATERAL_COMMANDS, Observation

_CONTROLLER_ATTRS = ("name", "period_s", "reset", "update", "diagnostics")
_PLANT_ATTRS = ("name", "dt_s", "reset", "apply_faults", "step", "advance", "trim_command")


class ConformanceError(AssertionError):
    """An implementation does not meet ftcbed's contract; .problems lists every finding."""

    def __init__(self, what: str, problems: list[str]):
        self.problems = problems
        super().__init__(f"{what}: " + "; ".join(problems))


def protocol_problems(obj, kind: str) -> list[str]:
    """Missing attributes of the controller or plant protocol (no call is made)."""
    attrs = _CONTROLLER_ATTRS if kind == "controller" else _PLANT_ATTRS
    out = []
    for a in attrs:
        if not hasattr(type(obj), a) and not hasattr(obj, a):
            out.append(f"no attribute {a!r}")
    for a in ("reset", "update") if kind == "controller" else ("reset", "step", "advance",
                                                                "apply_faults", "trim_command"):
        if hasattr(obj, a) and not callable(getattr(obj, a)):
            out.append(f"{a} is not callable")
    return out


def _finite(x) -> bool:
    try:
        return math.isfinite(float(x))
    except (TypeError, ValueError):
        return False


def _trim_observation(airspeed_mps=25.0, alpha_rad=0.105, throttle=0.38):
    return Observation(t_s=0.0, gamma_rad=0.0, alpha_rad=alpha_rad, q_rad_s=0.0,
                       theta_rad=alpha_rad, airspeed_mps=airspeed_mps, altitude_m=1000.0,
                       north_m=0.0, rho_kgm3=1.1117, elevator_rad=-0.126, throttle=throttle,
                       thrust_n=throttle * 60.0, groundspeed_mps=airspeed_mps)


def _script(n: int, period_s: float, base):
    """Observations around `base`: a small pitch oscillation and gamma drift."""
    obs = []
    for k in range(n):
        t = k * period_s
        s = math.sin(2 * math.pi * 0.5 * t)
        c = math.cos(2 * math.pi * 0.5 * t)
        obs.append(dataclasses.replace(base, t_s=t, gamma_rad=base.gamma_rad + 0.01 * s,
                                       alpha_rad=base.alpha_rad + 0.005 * s,
                                       theta_rad=base.theta_rad + 0.015 * s,
                                       q_rad_s=0.03 * c, phi_rad=0.02 * s, p_rad_s=0.06 * c,
                                       psi_rad=0.01 * s, r_rad_s=0.03 * c))
    return obs


def controller_problems(ctrl, *, period_s: float | None = None, observation=None,
                        n_ticks: int = 200) -> list[str]:
    """Every problem check_controller finds (empty: conformant). period_s: the control
    period it was built for (default: its own period_s); observation: a trim observation
    of its airframe (default: an Aerosonde-like trim at 25 m/s)."""
    bad = protocol_problems(ctrl, "controller")
    if bad:
        return bad
    if not isinstance(ctrl.name, str) or not ctrl.name:
        bad.append("name must be a non-empty string")
    per = getattr(ctrl, "period_s", None)
    if not _finite(per) or not per > 0:
        bad.append(f"period_s must be a positive number of seconds, got {per!r}")
        return bad
    if period_s is not None and abs(per - period_s) > 1e-9 * period_s:
        bad.append(f"period contract: built for {period_s:g} s but period_s is {per:g} s")
    base = observation or _trim_observation()
    ref = Reference(base.gamma_rad, base.airspeed_mps, heading_cmd_rad=0.0)
    seq = _script(n_ticks, per, base)

    def fly():
        ctrl.reset()
        out = []
        for o in seq:
            c = ctrl.update(o.t_s, o, ref)
            out.append((float(c.elevator_cmd_rad), float(c.throttle_cmd),
                        getattr(c, "aileron_cmd_rad", None), getattr(c, "rudder_cmd_rad", None),
                        getattr(c, "engine_throttle_cmds", None), ctrl.diagnostics))
        return out

    try:
        a = fly()
    except Exception as e:
        bad.append(f"update raised {type(e).__name__}: {e}")
        return bad
    first = a[0]
    if not all(_finite(x[0]) and _finite(x[1]) for x in a):
        bad.append("non-finite command on a calm scripted sequence")
    elif abs(first[0]) > 1.0:
        bad.append(f"units at trim: elevator command {first[0]:g} rad (> 1 rad: degrees?)")
    if not all(0.0 <= x[1] <= 1.0 for x in a if _finite(x[1])):
        bad.append("throttle command outside [0, 1]")
    bad.extend(_lateral_problems(a, ctrl))
    try:
        b = fly()
    except Exception as e:
        bad.append(f"update raised after reset(): {type(e).__name__}: {e}")
        return bad
    if [x[:5] for x in a] != [x[:5] for x in b]:
        k = next(i for i, (x, y) in enumerate(zip(a, b)) if x[:5] != y[:5])
        bad.append(f"reset determinism: commands differ after reset() (first at tick {k})")
    bad.extend(_diagnostics_problems(a[-1][5]))
    return bad


def _lateral_problems(ticks, ctrl) -> list[str]:
    """The lateral and per-engine commands of (elevator, throttle, aileron, rudder, engines,
    diagnostics) ticks (see the module docstring)."""
    out = []
    for i, name in ((2, "aileron_cmd_rad"), (3, "rudder_cmd_rad")):
        vals = [x[i] for x in ticks if x[i] is not None]
        if any(not _finite(v) for v in vals):
            out.append(f"{name}: non-finite on a calm scripted sequence")
        elif vals and max(abs(float(v)) for v in vals) > 1.0:
            out.append(f"units: {name} {max(vals, key=abs):g} rad (> 1 rad: degrees?)")
    engines = [x[4] for x in ticks if x[4] is not None]
    if any(not isinstance(e, tuple) or not all(_finite(v) and 0.0 <= v <= 1.0 for v in e)
           for e in engines):
        out.append("engine_throttle_cmds: must be a tuple of floats in [0, 1] (or None)")
    if LATERAL_COMMANDS in frozenset(getattr(ctrl, "capabilities", ())) and \
            all(x[2] is None and x[3] is None for x in ticks):
        out.append("lateral_commands capability, but no aileron or rudder command was given")
    return out


def _diagnostics_problems(d) -> list[str]:
    out = []
    for name, n in (("d_hat", 3), ("p_hat", 3), ("z", 3), ("y", 2)):
        v = getattr(d, name, None)
        try:
            ok = v is not None and len(v) == n and all(isinstance(float(x), float) for x in v)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            out.append(f"diagnostics.{name} must be {n} floats (NaN where the law has none), "
                       f"got {v!r}")
    for name in ("gamma_ref_rad", "gamma_ref_dot_rad_s", "x2d_rad", "x3d_rad_s"):
        v = getattr(d, name, None)
        try:
            float(v)
        except (TypeError, ValueError):
            out.append(f"diagnostics.{name} must be a float (NaN where the law has none), got {v!r}")
    return out


def check_controller(ctrl, **kw) -> None:
    """Raise ConformanceError listing every problem of `ctrl` (see controller_problems)."""
    bad = controller_problems(ctrl, **kw)
    if bad:
        raise ConformanceError(f"controller {getattr(ctrl, 'name', ctrl)!r}", bad)


def plant_problems(plant, initial=None, *, seed: int = 0, steps_per_control: int = 10) -> list[str]:
    """Every problem check_plant finds (empty: conformant). initial: the
    ftcbed.fdm.plant.InitialCondition to reset to (default: trimmed level flight at 25 m/s, 1000 m)."""
    bad = protocol_problems(plant, "plant")
    if bad:
        return bad
    dt = getattr(plant, "dt_s", None)
    if not _finite(dt) or not dt > 0:
        return [f"dt_s must be a positive number of seconds, got {dt!r}"]
    ic = initial or InitialCondition()
    try:
        o0 = plant.reset(ic, seed)
    except Exception as e:
        return [f"reset raised {type(e).__name__}: {e}"]
    vals = _obs_values(o0)
    if not all(_finite(v) for v in vals.values()):
        bad.append("non-finite observation at reset: "
                   + ", ".join(k for k, v in vals.items() if not _finite(v)))
        return bad
    if abs(o0.airspeed_mps - ic.airspeed_mps) > 0.01 * ic.airspeed_mps:
        bad.append(f"units at trim: airspeed {o0.airspeed_mps:g} for a requested "
                   f"{ic.airspeed_mps:g} m/s")
    if abs(o0.altitude_m - ic.altitude_m) > 1.0:
        bad.append(f"units at trim: altitude {o0.altitude_m:g} for a requested {ic.altitude_m:g} m")
    if abs(o0.alpha_rad) > 0.5 or abs(o0.gamma_rad) > 0.5:
        bad.append(f"units at trim: alpha {o0.alpha_rad:g}, gamma {o0.gamma_rad:g} (rad expected)")
    trim = plant.trim_command()
    if not (0.0 <= trim.throttle_cmd <= 1.0):
        bad.append(f"trim throttle {trim.throttle_cmd:g} outside [0, 1]")
    if not abs(trim.elevator_cmd_rad) <= 1.0:
        bad.append(f"trim elevator {trim.elevator_cmd_rad:g} rad (> 1 rad: degrees?)")
    m = max(2, int(steps_per_control))
    n = max(m, int(round(1.0 / dt)) // m * m)

    def fly(use_advance: bool):
        plant.reset(ic, seed)
        out = []
        for k in range(n):
            if use_advance and (k + 1) % m:
                plant.advance(trim, CALM)
            else:
                out.append(_obs_values(plant.step(trim, CALM)))
        return out

    def fly_batched():
        plant.reset(ic, seed)
        out = []
        for _ in range(n // m):
            plant.advance_steps(trim, CALM, m - 1)
            out.append(_obs_values(plant.step(trim, CALM)))
        return out

    batched = callable(getattr(plant, "advance_steps", None))
    try:
        a = fly(False)
        b = fly(False)
        c = fly(True)
        d = fly_batched() if batched else None
    except Exception as e:
        bad.append(f"stepping raised {type(e).__name__}: {e}")
        return bad
    caps = frozenset(getattr(plant, "capabilities", ()))
    if LATERAL_COMMANDS in caps:
        untouched = a
        trim = Command(trim.elevator_cmd_rad, trim.throttle_cmd, aileron_cmd_rad=0.02,
                       rudder_cmd_rad=-0.01)
        try:
            la, lb, lc = fly(False), fly(False), fly(True)
        except Exception as e:
            bad.append(f"stepping with a lateral command raised {type(e).__name__}: {e}")
            return bad
        if la != lb:
            bad.append("reset determinism: a lateral command gave different observations")
        if [la[i] for i in range(m - 1, n, m)] != lc:
            bad.append("advance == step: differ with a lateral command")
        if not all(_finite(v) for v in la[-1].values()):
            bad.append("non-finite observation under a lateral command")
        elif la[-1].get("phi_rad") == untouched[-1].get("phi_rad"):
            bad.append("lateral_commands capability, but an aileron command does not move the "
                       "bank (ignored?)")
        trim = plant.trim_command()
    if a != b:
        bad.append("reset determinism: the same seed and commands gave different observations")
    if [a[i] for i in range(m - 1, n, m)] != c:
        bad.append(f"advance == step: {m - 1} advance() + step() differ from {m} step() calls")
    if batched and d != c:
        bad.append(f"advance_steps == advance: advance_steps(..., {m - 1}) + step() differ from "
                   f"{m - 1} advance() + step()")
    g_end = a[-1]["gamma_rad"]
    if _finite(g_end) and abs(g_end - ic.gamma_rad) > math.radians(1.0):
        bad.append(f"trim: holding the trim command for {n * dt:g} s moves gamma by "
                   f"{math.degrees(g_end - ic.gamma_rad):.2f} deg")
    return bad


def _obs_values(o) -> dict:
    if is_dataclass(o):
        return {f.name: getattr(o, f.name) for f in fields(o)
                if isinstance(getattr(o, f.name), (int, float))}
    return {}


def check_plant(plant, initial=None, **kw) -> None:
    """Raise ConformanceError listing every problem of `plant` (see plant_problems)."""
    bad = plant_problems(plant, initial, **kw)
    if bad:
        raise ConformanceError(f"plant {getattr(plant, 'name', plant)!r}", bad)
