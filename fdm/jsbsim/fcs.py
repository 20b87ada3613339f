"""ftcbed's flight-control system inside JSBSim, generated: the one source of both FCS files.

    native_fcs_xml()                       -> aircraft/systems/ftcbed_fcs.xml (the Aerosonde)
    wrapper_fcs_xml(table, n_engines, ...) -> ftcbed_wrap.xml of a wrapped aircraft

Every fault acts here, inside JSBSim's FCS, through one chain per actuator (`_fault_chain`):

    command -> faulted = hardover-dir (+1/-1) while a hard-over or runaway is set,
                         else effectiveness * command + bias              (fault model (4))
            -> actuator: lag 1/tau, rate limit rate-max * rate-scale, clip (min..max) x
               limit-scale, JSBSim's malfunctions fail_stuck / fail_hardover / fail_zero
            -> the surface (rad)

with its hooks `ftcbed/fault/<surface>-{effectiveness,bias-rad,rate-scale,hardover-dir,
limit-scale}` written by the plant (JSBSimPlant.apply_faults); engines have their own
chain (`_engine_chain`). With the nominal hooks every chain passes its command on bit for
bit. Which surfaces each kind of aircraft gets: docs/aircraft.md ("How fdm/jsbsim/fcs.py
works"). `python -m ftcbed.fdm.jsbsim.fcs` rewrites aircraft/systems/ftcbed_fcs.xml; a test
holds the file equal to `native_fcs_xml()`.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass

from ftcbed.fdm import lateral_hold
from ftcbed.fdm.lateral_hold import gain_values
from ftcbed.resources import aircraft_dir

NO_RATE_LIMIT = "1e9"       # rad/s (1/s for a throttle): never binds over a plant step


@dataclass(frozen=True)
class Servo:
    """One surface's actuator of the native FCS: travel (rad), lag tau (s), rate limit
    (rad/s, None: none)."""

    min_rad: float
    max_rad: float
    tau_s: float
    rate_max_rad_s: float | None = None


_DEG25 = math.radians(25.0)
#: the Aerosonde's actuators (docs/aircraft.md)
AEROSONDE_SERVOS = {
    "elevator": Servo(-_DEG25, _DEG25, 0.05, math.radians(200.0)),
    "aileron": Servo(-_DEG25, _DEG25, 0.02, math.radians(200.0)),
    "rudder": Servo(-_DEG25, _DEG25, 0.02, math.radians(200.0)),
}


def _number(v: float) -> str:
    """A property value as XML text: repr, 1e9 for the 'no clip' bounds."""
    return repr(v) if abs(v) < 1e6 else f"{v:.0e}".replace("e+0", "e").replace("e+", "e")


def hold_declarations(values: dict[str, float]) -> list[str]:
    """The lateral hold's switch, gains (values: field -> value of
    ftcbed.fdm.lateral_hold.GAINS, the lower bounds negated) and outputs as property
    declarations: the consumer's side of systems/ftcbed_lateral.xml."""
    out = [_p("0.0", lateral_hold.P + "hold-on", "1: the hold flies")]
    for name, v in gain_values(values).items():
        unit = next((g.unit for g in lateral_hold.GAINS if g.prop == name), "")
        out.append(_p(_number(v), name, unit))
    return out + [_p("0.0", lateral_hold.AILERON, "outputs of the hold"),
                  _p("0.0", lateral_hold.RUDDER)]


def aerosonde_hold() -> dict[str, float]:
    """The Aerosonde's lateral hold gains (ftcbed.fdm.lateral_hold.GAINS), field -> value."""
    return {g.field: g.aerosonde for g in lateral_hold.GAINS}


#: a wrapped aircraft's hold gains before the plant places them (the loops' 0, commands
#: normalised: clipped at +-1); the heading loop's are the Aerosonde's
WRAPPED_HOLD_PLACED = {"k_phi": 0.0, "k_p": 0.0, "k_r": 0.0, "ki_phi_1_s": 0.0, "max_cmd": 1.0}
LATERAL_SURFACES = ("aileron", "rudder")


# ------------------------------------------------------------------ XML pieces

def _p(value, name: str, note: str = "") -> str:
    c = f"   <!-- {note} -->" if note else ""
    return f'  <property value="{value}"> {name} </property>{c}'


def _fn(out: str, body: str, name: str | None = None, outputs: tuple[str, ...] = ()) -> str:
    outs = "".join(f"\n      <output>{o}</output>" for o in (outputs or (out,)))
    return (f'    <fcs_function name="{name or out}">\n      <function>{body}</function>'
            f"{outs}\n    </fcs_function>")


def _prop(name: str) -> str:
    return f"<property>{name}</property>"


def _product(a: str, b: str) -> str:
    return f"<product>{a}{b}</product>"


def _select(flag: str, on: str, off: str) -> str:
    """`on` while the property `flag` is not 0, else `off`."""
    return (f"<ifthen><nq>{_prop(flag)}<value>0.0</value></nq>{on}{off}</ifthen>")


def _fault_hooks(surface: str) -> list[str]:
    f = f"ftcbed/fault/{surface}"
    return [_p("1.0", f"{f}-effectiveness"), _p("0.0", f"{f}-bias-rad"),
            _p("1.0", f"{f}-rate-scale"), _p("0.0", f"{f}-hardover-dir"),
            _p("1.0", f"{f}-limit-scale", "reduced position limits")]


def _fault_chain(s: str, command: str, actuator: str, surface_out: str,
                 lagged: bool, guarded_lag: bool) -> list[str]:
    """The fault model (4) and the actuator of surface `s` (see the module docstring):
    ftcbed/<s>-faulted-cmd-rad from the property `command`, then the actuator `actuator`
    (lag when `lagged`; guarded_lag: tau 0 means no lag, else 1/tau) into `surface_out`."""
    f, a = f"ftcbed/fault/{s}", f"ftcbed/{s}"
    faulted = _select(f"{f}-hardover-dir", _prop(f"{f}-hardover-dir"),
                      "<sum>" + _product(_prop(f"{f}-effectiveness"), _prop(command))
                      + _prop(f"{f}-bias-rad") + "</sum>")
    out = [_fn(f"{a}-faulted-cmd-rad", faulted),
           _fn(f"{a}/rate-limit-rad_sec", _product(_prop(f"{a}/rate-max-rad_sec"),
                                                     _prop(f"{f}-rate-scale")))]
    if lagged:
        tau = (f"<max>{_prop(f'{a}/tau-sec')}<value>1e-6</value></max>" if guarded_lag
               else _prop(f"{a}/tau-sec"))
        out.append(_fn(f"{a}/lag-1_sec", f"<quotient><value>1.0</value>{tau}</quotient>"))
    out += [_fn(f"{a}/fault-min-rad", _product(_prop(f"{a}/min-rad"), _prop(f"{f}-limit-scale"))),
            _fn(f"{a}/fault-max-rad", _product(_prop(f"{a}/max-rad"), _prop(f"{f}-limit-scale")))]
    lag = f"\n      <lag>{a}/lag-1_sec</lag>" if lagged and not guarded_lag else ""
    out.append(f'    <actuator name="{actuator}">\n      <input>{a}-servo-in-rad</input>'
               if guarded_lag else
               f'    <actuator name="{actuator}">\n      <input>{a}-faulted-cmd-rad</input>')
    out[-1] += (f"{lag}\n      <rate_limit>{a}/rate-limit-rad_sec</rate_limit>\n      <clipto>\n"
                f"        <min>{a}/fault-min-rad</min>\n        <max>{a}/fault-max-rad</max>\n"
                f"      </clipto>\n      <output>{surface_out}</output>\n    </actuator>")
    if guarded_lag:     # a lag stage of its own, bypassed at tau 0 (a wrapped aircraft's servo)
        out[-1:-1] = [
            f'    <actuator name="{a}-lag">\n      <input>{a}-faulted-cmd-rad</input>\n'
            f"      <lag>{a}/lag-1_sec</lag>\n      <output>{a}-lagged-rad</output>\n"
            "    </actuator>",
            _fn(f"{a}-servo-in-rad", f"<ifthen><gt>{_prop(f'{a}/tau-sec')}<value>0.0</value>"
                f"</gt>{_prop(f'{a}-lagged-rad')}{_prop(f'{a}-faulted-cmd-rad')}</ifthen>")]
    return out


def _engine_hooks(i: int) -> list[str]:
    return [_p("1.0", f"ftcbed/fault/engine{i}-effectiveness"),
            _p("0.0", f"ftcbed/fault/engine{i}-bias"),
            _p("0.0", f"ftcbed/engine{i}/cmd-on", "1: the law's own throttle of this engine"),
            _p("0.0", f"ftcbed/engine{i}/throttle-cmd-norm")]


def _engine_chain(i: int, shared: str) -> list[str]:
    """Engine i: the shared applied throttle (or the law's own for this engine), its fault
    (effectiveness, bias), a clip 0..1 with fail_stuck -> ftcbed/engine<i>/applied-norm."""
    e, f = f"ftcbed/engine{i}", f"ftcbed/fault/engine{i}"
    cmd = _select(f"{e}/cmd-on", _prop(f"{e}/throttle-cmd-norm"), _prop(shared))
    return [_fn(f"{e}/cmd-norm", cmd),
            _fn(f"{e}/faulted-cmd-norm", "<sum>" + _product(_prop(f"{f}-effectiveness"),
                                                            _prop(f"{e}/cmd-norm"))
                + _prop(f"{f}-bias") + "</sum>"),
            f'    <actuator name="{e}/servo">\n      <input>{e}/faulted-cmd-norm</input>\n'
            "      <clipto>\n        <min>0.0</min>\n        <max>1.0</max>\n      </clipto>\n"
            f"      <output>{e}/applied-norm</output>\n    </actuator>"]


def _throttle_fault() -> str:
    return _fn("ftcbed/throttle-faulted-cmd-norm",
               "<sum>" + _product(_prop("ftcbed/fault/throttle-effectiveness"),
                                  _prop("fcs/throttle-cmd-norm"))
               + _prop("ftcbed/fault/throttle-bias") + "</sum>")


def _channel(name: str, parts: list[str]) -> str:
    return f'  <channel name="{name}">\n' + "\n".join(parts) + "\n  </channel>"


def _lateral_input(s: str, hold_cmd: str) -> str:
    """The lateral surface's command: the law's ftcbed/<s>-cmd-rad while ftcbed/<s>/law-on
    is 1, else the hold's command of the previous run() while the hold is on, else the law's
    input (0: the trim)."""
    law = _prop(f"ftcbed/{s}-cmd-rad")
    return _fn(f"ftcbed/{s}-in-rad",
               _select(f"ftcbed/{s}/law-on", law,
                       _select("ftcbed/lateral/hold-on", _prop(hold_cmd), law)))


# ------------------------------------------------------------------ the two systems

_NATIVE_HEADER = """<?xml version="1.0"?>
<!--
  Generated by ftcbed (python -m ftcbed.fdm.jsbsim.fcs, from fdm/jsbsim/fcs.py): do not edit.
  ftcbed flight-control system of the Aerosonde: actuators and every actuator-fault hook.
  All faults are applied HERE, inside JSBSim's FCS (nothing is faulted in Python); the chain
  of each surface and engine is described in fdm/jsbsim/fcs.py.

    elevator:  ftcbed/elevator-cmd-in-rad + (fcs/elevator-cmd-norm + fcs/pitch-trim-cmd-norm)
               * ftcbed/elevator/max-rad (JSBSim's trim adjusts the pitch trim; the plant moves
               it into elevator-cmd-in-rad, bit-exactly) -> ftcbed/elevator-cmd-rad (u0)
               -> fault -> fcs/elevator-actuator -> fcs/elevator-pos-rad
    throttle:  fcs/throttle-cmd-norm -> fault -> fcs/throttle-actuator (clip 0..1, fail_stuck)
               -> ftcbed/throttle-applied-norm -> engine 0 (ftcbed/engine0/servo)
               -> ftcbed/engine0/applied-norm * propulsion/thrust-max-lbf -> fcs/throttle-pos-norm
               (the unit motor gives 1 lbf per unit)
    aileron / rudder: the law's ftcbed/{aileron,rudder}-cmd-rad while ftcbed/{..}/law-on is 1,
               else the lateral hold's command (systems/ftcbed_lateral.xml, computed in the
               PREVIOUS run()) while ftcbed/lateral/hold-on is 1, else the law's input (0)
               -> ftcbed/{aileron,rudder}-in-rad -> fault -> fcs/{aileron,rudder}-actuator
               -> fcs/{aileron,rudder}-pos-rad

  The lateral hold's gains are declared below, from ftcbed.fdm.lateral_hold.GAINS (the
  law and its gains written once: fdm/lateral_hold.py); no bank integral and no command
  clip (the actuators clip).
-->
"""


def native_fcs_xml(servos: dict[str, Servo] | None = None) -> str:
    """The native (Aerosonde) FCS, aircraft/systems/ftcbed_fcs.xml."""
    sv = AEROSONDE_SERVOS if servos is None else servos
    el = sv["elevator"]
    decl = [_p(repr(el.min_rad), "ftcbed/elevator/min-rad"),
            _p(repr(el.max_rad), "ftcbed/elevator/max-rad"),
            _p(repr(el.rate_max_rad_s), "ftcbed/elevator/rate-max-rad_sec"),
            _p(repr(el.tau_s), "ftcbed/elevator/tau-sec")]
    for s in LATERAL_SURFACES:
        v = sv[s]
        decl += [_p(repr(v.min_rad), f"ftcbed/{s}/min-rad"), _p(repr(v.max_rad), f"ftcbed/{s}/max-rad"),
                 _p(repr(v.rate_max_rad_s) if v.rate_max_rad_s else NO_RATE_LIMIT,
                    f"ftcbed/{s}/rate-max-rad_sec"), _p(repr(v.tau_s), f"ftcbed/{s}/tau-sec")]
    hooks = _fault_hooks("elevator") + [_p("1.0", "ftcbed/fault/throttle-effectiveness"),
                                        _p("0.0", "ftcbed/fault/throttle-bias")]
    hooks += _engine_hooks(0)
    for s in LATERAL_SURFACES:
        hooks += _fault_hooks(s)
    inputs = [_p("0.0", "ftcbed/elevator-cmd-in-rad")]
    for s in LATERAL_SURFACES:
        inputs += [_p("0.0", f"ftcbed/{s}-cmd-rad"),
                   _p("0.0", f"ftcbed/{s}/law-on", f"1: the law flies the {s}")]
    hold = hold_declarations(aerosonde_hold())
    gust = [_p("0.0", f"ftcbed/gust/{c}-rad_sec") for c in "pqr"]
    u0 = ("<sum>" + _prop("ftcbed/elevator-cmd-in-rad") + _product(
        "<sum>" + _prop("fcs/elevator-cmd-norm") + _prop("fcs/pitch-trim-cmd-norm") + "</sum>",
        _prop("ftcbed/elevator/max-rad")) + "</sum>")
    elevator = [_fn("ftcbed/elevator-cmd-rad", u0)] + _fault_chain(
        "elevator", "ftcbed/elevator-cmd-rad", "fcs/elevator-actuator", "fcs/elevator-pos-rad",
        lagged=True, guarded_lag=False)
    throttle = [_throttle_fault(),
                '    <actuator name="fcs/throttle-actuator">\n'
                "      <input>ftcbed/throttle-faulted-cmd-norm</input>\n      <clipto>\n"
                "        <min>0.0</min>\n        <max>1.0</max>\n      </clipto>\n"
                "      <output>ftcbed/throttle-applied-norm</output>\n    </actuator>"]
    throttle += _engine_chain(0, "ftcbed/throttle-applied-norm")
    throttle.append(_fn("fcs/throttle-pos-norm",
                        _product(_prop("ftcbed/engine0/applied-norm"),
                                 _prop("propulsion/thrust-max-lbf")),
                        name="ftcbed/thrust-demand-lbf"))
    lateral = [_lateral_input(s, f"ftcbed/lateral/{s}-cmd") for s in LATERAL_SURFACES]
    for s in LATERAL_SURFACES:
        lateral += _fault_chain(s, f"ftcbed/{s}-in-rad", f"fcs/{s}-actuator",
                                f"fcs/{s}-pos-rad", lagged=True, guarded_lag=False)
    return (_NATIVE_HEADER + '<system name="ftcbed_fcs">\n\n'
            "  <!-- actuator parameters -->\n" + "\n".join(decl) + "\n\n"
            "  <!-- fault hooks (written by the plant's apply_faults) -->\n" + "\n".join(hooks)
            + "\n\n  <!-- inputs written by the plant -->\n" + "\n".join(inputs) + "\n\n"
            "  <!-- the lateral hold's gains (the law: systems/ftcbed_lateral.xml) -->\n"
            + "\n".join(hold) + "\n\n"
            "  <!-- rotational gust (body axes); the aerodynamics see body rates minus these -->\n"
            + "\n".join(gust) + "\n\n"
            + _channel("elevator", elevator) + "\n\n" + _channel("throttle", throttle) + "\n\n"
            "  <!-- first in the run(): the hold's command of the previous run() -->\n"
            + _channel("lateral", lateral) + "\n\n</system>\n")


def _table(independent: str, rows: list[tuple[float, float]]) -> str:
    """A JSBSim 1-D table of `independent` (clamped at its ends) as a function body."""
    data = "\n".join(f"          {r!r} {m!r}" for r, m in rows)
    return (f"\n        <table>\n          <independentVar>{independent}</independentVar>\n"
            f"          <tableData>\n{data}\n          </tableData>\n        </table>\n      ")


def wrapper_fcs_xml(elevator_table: list[tuple[float, float]], elevator_travel: tuple[float, float],
                    n_engines: int, version: int, lateral_system: str,
                    lateral_tables: dict[str, list[tuple[float, float]]] | None = None,
                    pilot: bool = False) -> str:
    """A wrapped aircraft's FCS (ftcbed_wrap.xml): its elevator servo (tau 0 = no lag, rate
    1e9 = none, travel its own) and the inverse `elevator_table` (rad, norm) of its static
    map into fcs/elevator-cmd-norm; the shared throttle's fault and servo, then one engine
    chain per engine into fcs/throttle-pos-norm[i]; the lateral hold's command passed to
    fcs/{aileron,rudder}-cmd-norm while it is on (gains 0 until the plant places them), or,
    for a surface in `lateral_tables` ({"aileron" | "rudder": (rad, norm) rows, the inverse
    of its measured static map}), the law's ftcbed/<s>-cmd-rad through that table while
    ftcbed/<s>/law-on is 1. pilot (a fly-by-wire pitch channel): the law's elevator command
    goes through `elevator_table` (the pilot input's map) straight into fcs/elevator-cmd-norm,
    with no servo and no fault here: the elevator's servo settings and fault chain are those
    of surface_fault_channel, on the aircraft's own surface."""
    lo, hi = elevator_travel
    n = max(1, n_engines)
    tables = lateral_tables or {}
    decl = [_p(repr(lo), "ftcbed/elevator/min-rad"), _p(repr(hi), "ftcbed/elevator/max-rad"),
            _p(NO_RATE_LIMIT, "ftcbed/elevator/rate-max-rad_sec"),
            _p("0.0", "ftcbed/elevator/tau-sec"), _p("0.0", "ftcbed/throttle/min"),
            _p("1.0", "ftcbed/throttle/max"), _p(NO_RATE_LIMIT, "ftcbed/throttle/rate-max-1_sec"),
            _p("0.0", "ftcbed/throttle/tau-sec")]
    hooks = _fault_hooks("elevator") + [_p("1.0", "ftcbed/fault/throttle-effectiveness"),
                                        _p("0.0", "ftcbed/fault/throttle-bias")]
    if pilot:       # declared by surface_fault_channel with the surface's own fault chain;
        # tau stays, at 0: the surface's lag is the aircraft's own actuator
        decl, hooks = decl[3:], hooks[5:]
    for i in range(n):
        hooks += _engine_hooks(i)
    inputs = [_p("0.0", "ftcbed/elevator-cmd-in-rad")] + \
        [_p("0.0", f"ftcbed/gust/{c}-rad_sec") for c in "pqr"]
    hold = hold_declarations({**aerosonde_hold(), **WRAPPED_HOLD_PLACED})
    lateral = []
    for s in LATERAL_SURFACES:
        held = _select("ftcbed/lateral/hold-on", _prop(f"ftcbed/lateral/{s}-cmd"),
                       _prop(f"fcs/{s}-cmd-norm"))
        if s in tables:     # the law's radian command, through the inverse static map
            inputs += [_p("0.0", f"ftcbed/{s}-cmd-rad"),
                       _p("0.0", f"ftcbed/{s}/law-on", f"1: the law flies the {s}")]
            lateral.append(_fn(f"ftcbed/{s}-law-norm", _table(f"ftcbed/{s}-cmd-rad", tables[s])))
            held = _select(f"ftcbed/{s}/law-on", _prop(f"ftcbed/{s}-law-norm"), held)
        lateral.append(_fn(f"fcs/{s}-cmd-norm", held, name=f"ftcbed/lateral/{s}-in-norm"))
    elevator = [_fn("ftcbed/elevator-cmd-rad", _prop("ftcbed/elevator-cmd-in-rad"))]
    if pilot:
        elevator.append(_fn("fcs/elevator-cmd-norm", _table("ftcbed/elevator-cmd-rad",
                                                            elevator_table),
                            name="ftcbed/elevator-pilot-norm"))
    else:
        elevator += _fault_chain("elevator", "ftcbed/elevator-cmd-rad", "ftcbed/elevator-servo",
                                 "ftcbed/elevator-servo-rad", lagged=True, guarded_lag=True)
        elevator.append(_fn("fcs/elevator-cmd-norm",
                            _table("ftcbed/elevator-servo-rad", elevator_table),
                            name="ftcbed/elevator-cmd-norm"))
    thr = "ftcbed/throttle"
    throttle = [_throttle_fault(),
                _fn(f"{thr}/lag-1_sec", "<quotient><value>1.0</value><max>"
                    + _prop(f"{thr}/tau-sec") + "<value>1e-6</value></max></quotient>"),
                f'    <actuator name="{thr}-lag">\n      <input>{thr}-faulted-cmd-norm</input>\n'
                f"      <lag>{thr}/lag-1_sec</lag>\n      <output>{thr}-lagged-norm</output>\n"
                "    </actuator>",
                _fn(f"{thr}-servo-in-norm", f"<ifthen><gt>{_prop(f'{thr}/tau-sec')}<value>0.0"
                    f"</value></gt>{_prop(f'{thr}-lagged-norm')}"
                    f"{_prop(f'{thr}-faulted-cmd-norm')}</ifthen>"),
                f'    <actuator name="{thr}-servo">\n      <input>{thr}-servo-in-norm</input>\n'
                f"      <rate_limit>{thr}/rate-max-1_sec</rate_limit>\n      <clipto>\n"
                f"        <min>{thr}/min</min>\n        <max>{thr}/max</max>\n      </clipto>\n"
                f"      <output>{thr}-applied-norm</output>\n    </actuator>"]
    for i in range(n):
        throttle += _engine_chain(i, f"{thr}-applied-norm")
        throttle.append(_fn(f"fcs/throttle-pos-norm[{i}]", _prop(f"ftcbed/engine{i}/applied-norm"),
                            name=f"ftcbed/engine{i}/throttle-pos-norm"))
    return (f'<?xml version="1.0"?>\n<!-- Generated by ftcbed (fdm/jsbsim/fcs.py, wrapper '
            f"v{version}): do not edit; delete the\n     cache folder to rebuild. Faults and "
            "servos between ftcbed's commands and the aircraft's\n     own command inputs. -->\n"
            '<system name="ftcbed_wrap">\n' + "\n".join(decl + hooks + inputs) + "\n\n"
            f"  <!-- lateral hold ({lateral_system}.xml): off until the plant switches it on "
            "after the trim;\n       gains 0 until the plant places them; normalised commands"
            " -->\n" + "\n".join(hold) + "\n\n"
            "  <!-- first: the hold's command of the previous run() while it is on; off, the "
            "aircraft's\n       command inputs keep what was written to them -->\n"
            + _channel("ftcbed lateral", lateral) + "\n\n"
            + _channel("ftcbed elevator", elevator) + "\n\n"
            + _channel("ftcbed throttle", throttle) + "\n</system>\n")


#: a wrapped aircraft's surfaces ftcbed can fault: (target, the aircraft's own position)
WRAPPED_SURFACES = (("aileron_left", "fcs/left-aileron-pos-rad"),
                    ("aileron_right", "fcs/right-aileron-pos-rad"),
                    ("rudder", "fcs/rudder-pos-rad"))


def surface_fault_channel(surfaces: list[tuple[str, str, float, float]]) -> str:
    """The property declarations and the channel appended to a wrapped aircraft's own
    <flight_control> (after all its channels): for each (target, position property, min_rad,
    max_rad) the aircraft's own surface position goes through the fault chain (no lag, rate
    limit 1e9 x rate scale, the travel min..max as measured x limit scale) and is written
    back to that property, which the aerodynamics read."""
    decl, parts = [], []
    for s, prop, lo, hi in surfaces:
        a = f"ftcbed/{s}"
        decl += [_p(repr(lo), f"{a}/min-rad"), _p(repr(hi), f"{a}/max-rad"),
                 _p(NO_RATE_LIMIT, f"{a}/rate-max-rad_sec")] + _fault_hooks(s)
        parts.append(_fn(f"{a}-own-rad", _prop(prop)))
        parts += _fault_chain(s, f"{a}-own-rad", f"{a}-fault-servo", prop, lagged=False,
                              guarded_lag=False)
    head = "  <!-- added by ftcbed (fdm/jsbsim/fcs.py): faults on the aircraft's own surfaces -->"
    return "\n".join([head] + decl + [_channel("ftcbed surface faults", parts)]) + "\n"


#: an aircraft whose aerodynamics read only its normalised elevator position: the
#: angle ftcbed gives that position, rad per unit of fcs/elevator-pos-norm (it declares none)
NORM_SURFACE_RAD_PER_UNIT = 1.0


def elevator_value_note(unit: str) -> str:
    """What follows an elevator value shown in deg or rad (a command, a travel, a trim, an
    input's unit) of an aircraft whose elevator unit (Aircraft.elevator_unit) is "norm":
    ' (normalised position, 1 rad per unit)'; '' for "rad" (an angle)."""
    if unit != "norm":
        return ""
    return f" (normalised position, {NORM_SURFACE_RAD_PER_UNIT:g} rad per unit)"


def norm_surface_channel(norm_prop: str = "fcs/elevator-pos-norm",
                         rad_prop: str = "fcs/elevator-pos-rad") -> str:
    """The channel appended to the <flight_control> of an aircraft whose elevator exists only
    as a normalised position (nothing writes fcs/elevator-pos-rad): the position as an angle,
    NORM_SURFACE_RAD_PER_UNIT rad per unit, so the identified Cm_de is the aircraft's own
    coefficient per unit of that position."""
    head = ("  <!-- added by ftcbed (fdm/jsbsim/fcs.py): the normalised elevator position as "
            "an angle -->")
    return "\n".join([head, _channel("ftcbed elevator angle", [
        _fn(rad_prop, _product(_prop(norm_prop), f"<value>{NORM_SURFACE_RAD_PER_UNIT!r}</value>"),
            name="ftcbed/elevator-pos-from-norm")])]) + "\n"


#: a fly-by-wire pitch integrator's preset (fdm/jsbsim/aircraft.py, integrator_presets): the
#: offset added to the integrator's output (the unit of the integrator's own output), which
#: sets the state the FBW computes with (JSBSim gives no write to a filter's state); its
#: bounds (the integrator's own clip), and the integrator's own output (its state, clipped)
FBW_PRESET = "ftcbed/fbw/integrator-offset"
FBW_PRESET_MIN = FBW_PRESET + "-min"
FBW_PRESET_MAX = FBW_PRESET + "-max"
FBW_PRESET_RAW = FBW_PRESET + "-raw"


def integrator_preset_declarations(offset: str, lo: float, hi: float) -> str:
    """The preset's properties, declared at the top of the aircraft's FCS element: the offset
    (0: the aircraft's own integrator bit for bit) and its bounds lo..hi."""
    return "\n".join(["  <!-- added by ftcbed (fdm/jsbsim/fcs.py): a fly-by-wire integrator's "
                      "preset -->", _p("0.0", offset), _p(repr(lo), offset + "-min"),
                      _p(repr(hi), offset + "-max")]) + "\n"


def integrator_preset(offset: str, outputs: tuple[str, ...], clip_xml: str) -> str:
    """The summer placed right after an <integrator> of the aircraft's FCS (which also
    writes its output to `offset`-raw): the integrator's output properties rewritten as
    raw + `offset`, clipped as the integrator clips (clip_xml, its own <clipto> element),
    before any later component reads them. The integrator's internal state is untouched;
    with the offset 0 the outputs are the integrator's bit for bit (x + 0.0 = x, a second
    clip of a clipped value changes nothing)."""
    outs = "".join(f"\n      <output>{o}</output>" for o in outputs)
    return (f'\n    <summer name="{offset}-preset">\n      <input>{offset}-raw</input>\n'
            f"      <input>{offset}</input>\n      {clip_xml}{outs}\n    </summer>")


def main(argv: list[str] | None = None) -> int:
    """Write aircraft/systems/ftcbed_fcs.xml from native_fcs_xml()."""
    path = aircraft_dir() / "systems" / "ftcbed_fcs.xml"
    path.write_text(native_fcs_xml())
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
