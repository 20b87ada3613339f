"""Actuator fault events, the fault-kind registry, and the schedule that turns events
into a `FaultState`.

Targets: `elevator`, `throttle` (the shared throttle of every engine), and on a plant with
the `lateral_faults` capability `aileron` (`aileron_left`, `aileron_right` where the aircraft
has them separately), `rudder` and `engine[i]` (one engine, 0 first; its own throttle after
the shared one): the plant's `fault_targets` says which it has. A surface takes every kind
as the elevator does (bias in rad); an engine the throttle's kinds (hardover: full or idle;
zero: flame-out, its throttle 0).
Kinds (magnitudes and their units: docs/scenarios.md):
effectiveness (the paper's p1), bias, stuck (GUAM's hold-last), hardover, zero,
rate_limit, intermittent, reversal, runaway, position_limit. Each event is in force for
start_s <= t < end_s (end_s None: to the end of the run); kinds that ramp move linearly
from nominal to `magnitude` over ramp_s (0: a step). Throttle hard-over and zero are
effectiveness 0 plus a bias of 1 or 0 (both plants apply throttle = effectiveness *
command + bias, clipped to [0, 1]).

Every kind is one `FaultKind` entry of `FAULT_KINDS` (name -> targets, magnitude rule,
ramp/varying flags, and `apply`, which folds an active event into a FaultState). The
schema, the schedule, the notes and the docs read that table; a new kind is one
`register_fault_kind(...)` call (plus plant physics if it needs a FaultState field the
plants do not model yet: docs/extending.md).

Validation follows ftcbed/scenario/config.py's convention: ValueError("field: message"), and
`check_conflicts` names the later event's path ("faults.3: ...").
"""
from __future__ import annotations

import dataclasses
import difflib
import math
import re
from dataclasses import dataclass, fields
from operator import attrgetter
from typing import Callable, ClassVar

from ftcbed.fdm.jsbsim.catalog import add_entry
from ftcbed.fdm.plant import NO_SURFACE_FAULT, NOMINAL, FaultState, new_fault_state

MAX_ELEVATOR_BIAS_RAD = math.radians(30.0)  # more than any small-UAV elevator's travel


#: FaultState's field names in order: a kind's `set_values` writes into a list of the state's
#: values at these positions (_INDEX[name])
FAULT_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(FaultState))
_INDEX = {name: i for i, name in enumerate(FAULT_FIELDS)}
_state_values = attrgetter(*FAULT_FIELDS)   # FaultState -> its values, in FAULT_FIELDS order
_NOMINAL_VALUES = _state_values(NOMINAL)

#: the targets of FaultState's own fields (every plant has them)
LONGITUDINAL_TARGETS = frozenset({"elevator", "throttle"})
#: control surfaces beyond the elevator (FaultState.surfaces; every kind of the elevator);
#: aileron_left / aileron_right: one side where the aircraft has them separately ("aileron"
#: then acts on both sides, a side's own fault in its place)
SURFACE_TARGETS = frozenset({"aileron", "rudder"})
AILERON_SIDES = frozenset({"aileron_left", "aileron_right"})
_ENGINE = re.compile(r"engine\[(\d+)\]")


def target_family(target) -> str | None:
    """What a fault target is: 'elevator', 'throttle', 'aileron' (also for 'aileron_left',
    'aileron_right'), 'rudder', 'engine' (for 'engine[i]'), None for a name that is no
    target."""
    if not isinstance(target, str):
        return None
    if target in LONGITUDINAL_TARGETS or target in SURFACE_TARGETS:
        return target
    if target in AILERON_SIDES:
        return "aileron"
    return "engine" if _ENGINE.fullmatch(target) else None


def engine_index(target: str) -> int | None:
    """i of 'engine[i]' (None: not an engine target)."""
    m = _ENGINE.fullmatch(target)
    return int(m.group(1)) if m else None


def _channel(v, target: str, **changes) -> None:
    """Set fields of target's SurfaceFault in the FaultState values `v` (FaultState.surfaces
    kept sorted by target, so equal faults compare equal whatever the events' order)."""
    i = _INDEX["surfaces"]
    cur = dict(v[i])
    cur[target] = dataclasses.replace(cur.get(target, NO_SURFACE_FAULT), **changes)
    v[i] = tuple(sorted(cur.items()))


@dataclass(frozen=True)
class FaultKind:
    """One fault kind: what it acts on and how it changes the FaultState.

    targets: the actuators it applies to. magnitude: None (takes no magnitude) or the
    meaning and unit of `magnitude` (docs). check(event): raise ValueError("field: ...")
    for a bad magnitude (called only when a magnitude is required and given).
    ramps: may ramp over ramp_s. varies: changes continuously while active (re-evaluated
    every plant step). positional: takes the surface over (no other fault may overlap).
    apply(state, event, t_s, ramp): the state with this active event folded in; ramp in
    [0, 1] is the ramp fraction (1 without a ramp). needs: capabilities a plant must
    have for the kind to act (e.g. "actuator_dynamics"); a plant without them flies it
    with no effect and the run says so in its notes. angle_unit: the unit of its magnitude
    on a surface when that is an angle or an angular rate ("rad", "rad/s"; None: not an
    angle): such a kind is refused on an elevator that has no angle
    (ftcbed.flight.preflight.check_elevator_unit).
    Optional, for speed (the built-in kinds have them; a kind without them works as well):
    set_values(values, event, t_s, ramp): what `apply` does, written in place into
    `values`, the list of a FaultState's field values in FAULT_FIELDS order (the schedule
    folds the kinds that have it without building a FaultState per event; the built-in
    kinds' `apply` is made from it, `_apply_from`). constant_until(event, t_s), for a
    varying kind in force at t_s: a time u such that `apply` gives the same values, bit for
    bit, at every t_s <= t' < u (u <= t_s: no claim; FaultSchedule.constant_until); a
    varying kind without it is re-evaluated at every plant step while it is in force.
    """

    name: str
    targets: frozenset
    magnitude: str | None
    apply: Callable[[FaultState, "FaultEvent", float, float], FaultState]
    check: Callable[["FaultEvent"], None] | None = None
    ramps: bool = False
    varies: bool = False
    positional: bool = False
    needs: frozenset = frozenset()
    description: str = ""
    set_values: Callable[[list, "FaultEvent", float, float], None] | None = None
    constant_until: Callable[["FaultEvent", float], float] | None = None
    angle_unit: str | None = None


FAULT_KINDS: dict[str, FaultKind] = {}


def register_fault_kind(kind: FaultKind) -> FaultKind:
    """Add a fault kind (ValueError if the name is taken)."""
    return add_entry(FAULT_KINDS, kind, "fault kind")


def _apply_from(set_values):
    """The `apply` of a kind written as `set_values`: a FaultState with the state's values
    and the ones the event sets (what dataclasses.replace of those fields gives)."""
    def apply(state: FaultState, event, t_s: float, ramp: float) -> FaultState:
        values = list(_state_values(state))
        set_values(values, event, t_s, ramp)
        return new_fault_state(*values)
    return apply


def _at(event, elevator_field: str, throttle_field: str) -> int:
    """The position (in FAULT_FIELDS) of the field the event's target uses (elevator or
    throttle)."""
    return _INDEX[elevator_field if event.target == "elevator" else throttle_field]


def _longitudinal(e) -> bool:
    return e.target in LONGITUDINAL_TARGETS


def _check_fraction(what: str):
    def check(e):
        m = e.magnitude
        if not 0.0 < m <= 1.0:
            raise ValueError(f"magnitude: the {what} must be in (0, 1], got {m:g}"
                             + (" (a percentage? 70 % is 0.7)" if 1.0 < m <= 100.0 else ""))
    return check


def _check_bias(e):
    m = e.magnitude
    if e.target not in ("throttle",) and engine_index(e.target) is None \
            and abs(m) > MAX_ELEVATOR_BIAS_RAD:
        raise ValueError(f"magnitude: an {e.target} bias of {m:g} rad ({math.degrees(m):.0f} deg) "
                         f"exceeds {math.degrees(MAX_ELEVATOR_BIAS_RAD):.0f} deg: the bias is "
                         f"in rad (was it given in degrees? {m:g} deg = "
                         f"{math.radians(m):.4f} rad)")
    if (e.target == "throttle" or engine_index(e.target) is not None) and abs(m) > 1.0:
        raise ValueError(f"magnitude: a throttle bias is a fraction of full throttle in "
                         f"[-1, 1], got {m:g}")


def _check_direction(e):
    if e.magnitude not in (1.0, -1.0):
        raise ValueError(f"magnitude: hardover takes +1 or -1 (the direction), got {e.magnitude:g}")


# the built-in kinds' set_values(values, event, t_s, ramp) (FaultKind): the fields each sets
# (a target beyond elevator and throttle: its SurfaceFault's field of the same meaning)
def _effectiveness(v, e, t, ramp):
    value = 1.0 + (e.magnitude - 1.0) * ramp
    if _longitudinal(e):
        v[_at(e, "elevator_effectiveness", "throttle_effectiveness")] = value
    else:
        _channel(v, e.target, effectiveness=value)


def _bias(v, e, t, ramp):
    if _longitudinal(e):
        v[_at(e, "elevator_bias_rad", "throttle_bias")] = e.magnitude * ramp
    else:
        _channel(v, e.target, bias=e.magnitude * ramp)


def _rate_limit(v, e, t, ramp):
    if _longitudinal(e):
        v[_INDEX["elevator_rate_limit_scale"]] = 1.0 + (e.magnitude - 1.0) * ramp
    else:
        _channel(v, e.target, rate_limit_scale=1.0 + (e.magnitude - 1.0) * ramp)


def _stuck(v, e, t, ramp):
    if _longitudinal(e):
        v[_at(e, "elevator_stuck", "throttle_stuck")] = True
    else:
        _channel(v, e.target, stuck=True)


def _hardover(v, e, t, ramp):
    if e.target == "elevator":
        v[_INDEX["elevator_hardover"]] = int(e.magnitude)
    elif e.target == "throttle":   # throttle runaway: full (+1) or idle (-1)
        v[_INDEX["throttle_effectiveness"]] = 0.0
        v[_INDEX["throttle_bias"]] = 1.0 if e.magnitude > 0 else 0.0
    elif engine_index(e.target) is not None:    # that engine to full or idle
        _channel(v, e.target, effectiveness=0.0, bias=1.0 if e.magnitude > 0 else 0.0)
    else:
        _channel(v, e.target, hardover=int(e.magnitude))


def _zero(v, e, t, ramp):
    if e.target == "elevator":
        v[_INDEX["elevator_zero"]] = True
    elif e.target == "throttle":   # engine out
        v[_INDEX["throttle_effectiveness"]] = 0.0
        v[_INDEX["throttle_bias"]] = 0.0
    elif engine_index(e.target) is not None:    # flame-out of that engine
        _channel(v, e.target, effectiveness=0.0, bias=0.0)
    else:
        _channel(v, e.target, zero=True)


def _intermittent(v, e, t, ramp):
    phase = ((t - e.start_s) % e.period_s) / e.period_s
    if phase < e.duty:
        if _longitudinal(e):
            v[_at(e, "elevator_effectiveness", "throttle_effectiveness")] = e.magnitude
        else:
            _channel(v, e.target, effectiveness=e.magnitude)


def _intermittent_until(e, t: float) -> float:
    """How long the intermittent event e (in force at t) keeps its phase (FaultKind.
    constant_until): to a margin of 1e-9 (1 + |t| + period_s) s before the end of the
    current on or off part of its period; no claim (t) within that margin of a switch.
    Exact: inside one period (the same floor((t - start_s) / period_s)) the phase that
    `_intermittent` computes never decreases with t (t - start_s, an exact fmod, a
    division: each monotonic), so it crosses `duty` once; the margin is far above the
    round-off of the switching times computed here (a few ulp of t)."""
    p = e.period_s
    lo = e.start_s + math.floor((t - e.start_s) / p) * p   # the start of t's period
    off = lo + e.duty * p                                  # its switch to nominal
    margin = 1e-9 * (1.0 + abs(t) + p)
    if lo + margin <= t < off - margin:
        return off - margin
    if off + margin <= t < lo + p - margin:
        return lo + p - margin
    return t


def _reversal(v, e, t, ramp):
    if _longitudinal(e):
        v[_INDEX["elevator_effectiveness"]] = -e.magnitude
    else:
        _channel(v, e.target, effectiveness=-e.magnitude)


MAX_RUNAWAY_RATE_RAD_S = 3.0     # below the Aerosonde actuator's 200 deg/s (3.49 rad/s)


def _check_runaway(e):
    m = e.magnitude
    if m == 0.0 or abs(m) > MAX_RUNAWAY_RATE_RAD_S:
        raise ValueError(f"magnitude: a runaway rate is a nonzero rate in rad/s with "
                         f"|rate| <= {MAX_RUNAWAY_RATE_RAD_S:g}, got {m:g}"
                         + (" (in deg/s?)" if abs(m) > MAX_RUNAWAY_RATE_RAD_S else ""))


def _runaway(v, e, t, ramp):
    if _longitudinal(e):
        v[_INDEX["elevator_runaway_rate_rad_s"]] = float(e.magnitude)
    else:
        _channel(v, e.target, runaway_rate_rad_s=float(e.magnitude))


def _position_limit(v, e, t, ramp):
    if _longitudinal(e):
        v[_INDEX["elevator_limit_scale"]] = float(e.magnitude)
    else:
        _channel(v, e.target, limit_scale=float(e.magnitude))


def _builtin(name, targets, magnitude, set_values, check=None, **kw) -> FaultKind:
    """A built-in kind: its `apply` made from its `set_values` (one formula per kind)."""
    return FaultKind(name, targets, magnitude, _apply_from(set_values), check,
                     set_values=set_values, **kw)


# the targets of a kind ("engine": every engine[i])
_BOTH = frozenset({"elevator", "throttle", "engine"}) | SURFACE_TARGETS
_SURFACES = frozenset({"elevator"}) | SURFACE_TARGETS
for _k in (
    _builtin("effectiveness", _BOTH, "remaining effectiveness p1 in (0, 1]", _effectiveness,
             _check_fraction("remaining effectiveness p1"), ramps=True,
             description="surface = p1 x command (the paper's p1)"),
    _builtin("bias", _BOTH, "elevator: rad; throttle: fraction of full throttle", _bias,
             _check_bias, ramps=True, angle_unit="rad",
             description="surface = command + b (the paper's b_f1)"),
    _builtin("stuck", _BOTH, None, _stuck, positional=True,
             description="holds the position it had at onset (GUAM's hold-last)"),
    _builtin("hardover", _BOTH, "direction +1 or -1", _hardover, _check_direction,
             positional=True, description="elevator to a travel limit; throttle to full/idle"),
    _builtin("zero", _BOTH, None, _zero, positional=True,
             description="elevator floats to 0 rad; throttle: engine out"),
    _builtin("rate_limit", _SURFACES, "rate-limit scale in (0, 1]", _rate_limit,
             _check_fraction("rate-limit scale"), ramps=True,
             needs=frozenset({"actuator_dynamics"}),
             description="actuator rate limit x magnitude"),
    _builtin("intermittent", _BOTH, "remaining effectiveness in (0, 1]", _intermittent,
             _check_fraction("remaining effectiveness p1"), varies=True,
             constant_until=_intermittent_until,
             description="effectiveness `magnitude` for the first `duty` of each `period_s`"),
    _builtin("reversal", _SURFACES, "reversed effectiveness in (0, 1]",
             _reversal, _check_fraction("reversed effectiveness"),
             description="surface = -magnitude x command (control reversal, GUAM's "
                         "negative pre-scale)"),
    _builtin("runaway", _SURFACES, "drift rate in rad/s (sign = direction)",
             _runaway, _check_runaway, positional=True, angle_unit="rad/s",
             description="the surface drifts from where it is at this rate to a travel "
                         "limit, whatever the command (GUAM's runaway)"),
    _builtin("position_limit", _SURFACES, "fraction of the travel limits in (0, 1]",
             _position_limit, _check_fraction("fraction of the travel limits"),
             description="both travel limits x magnitude (GUAM's position limits)"),
):
    register_fault_kind(_k)

# kinds that set the effectiveness (two of them cannot overlap on one actuator)
EFFECTIVENESS_KINDS = frozenset({"effectiveness", "intermittent", "reversal"})


@dataclass(frozen=True, slots=True)
class FaultEvent:
    """One fault event on one actuator (see module docstring for units by kind)."""

    # names of other configurations for a field: an unknown key's error suggests the field
    # (ftcbed.scenario.config.from_data); onset_s is gym faults= and campaign fault_suite's
    KEY_HINTS: ClassVar[dict[str, str]] = {"onset_s": "start_s", "onset": "start_s"}

    target: str     # elevator, throttle, aileron(_left/_right), rudder or engine[i]
    kind: str
    start_s: float
    end_s: float | None = None
    ramp_s: float = 0.0
    magnitude: float | None = None
    period_s: float | None = None
    duty: float | None = None  # intermittent only; default 0.5

    def __post_init__(self):
        info = FAULT_KINDS.get(self.kind)
        if info is None:
            close = difflib.get_close_matches(self.kind.replace("-", "_"), FAULT_KINDS, 1, 0.6) \
                if isinstance(self.kind, str) else []
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ValueError(f"kind: must be one of {', '.join(repr(k) for k in FAULT_KINDS)}, "
                             f"got {self.kind!r}{hint}")
        for name in ("start_s", "end_s", "ramp_s", "magnitude", "period_s", "duty"):
            v = getattr(self, name)
            if v is not None and not math.isfinite(v):
                raise ValueError(f"{name}: must be finite, got {v!r}")
        if self.start_s < 0:
            raise ValueError(f"start_s: must be >= 0, got {self.start_s}")
        if self.end_s is not None and not self.end_s > self.start_s:
            raise ValueError(f"end_s: {self.end_s} s is not after start_s ({self.start_s} s)")
        if self.ramp_s < 0:
            raise ValueError(f"ramp_s: must be >= 0, got {self.ramp_s}")
        if self.ramp_s > 0 and not info.ramps:
            ramping = sorted(k for k, v in FAULT_KINDS.items() if v.ramps)
            raise ValueError(f"ramp_s: a {self.kind} fault cannot ramp (only "
                             f"{', '.join(ramping)} do)")
        if self.end_s is not None and self.ramp_s > self.end_s - self.start_s:
            raise ValueError(f"ramp_s: {self.ramp_s} s is longer than the event "
                             f"({self.end_s - self.start_s:g} s)")
        family = target_family(self.target)
        if family is None:
            raise ValueError(f"target: must be one of elevator, throttle, aileron, "
                             f"aileron_left, aileron_right, rudder, engine[i] (i = 0, 1, ...), "
                             f"got {self.target!r}")
        if family not in info.targets:
            names = sorted(t if t != "engine" else "engine[i]" for t in info.targets)
            raise ValueError(f"kind: {self.kind} is an {'/'.join(names)} fault")
        if info.magnitude is not None and self.magnitude is None:
            raise ValueError(f"magnitude: required for kind {self.kind!r}")
        if info.magnitude is None and self.magnitude is not None:
            raise ValueError(f"magnitude: kind {self.kind!r} takes none")
        if info.check is not None and self.magnitude is not None:
            info.check(self)
        if self.kind == "intermittent":
            if self.period_s is None or not self.period_s > 0:
                raise ValueError("period_s: intermittent needs period_s > 0")
            duty = 0.5 if self.duty is None else self.duty
            object.__setattr__(self, "duty", duty)
            if not 0.0 < duty < 1.0:
                raise ValueError(f"duty: must be in (0, 1), got {duty:g}")
        else:
            if self.period_s is not None:
                raise ValueError(f"period_s: only for intermittent, not {self.kind}")
            if self.duty is not None:
                raise ValueError(f"duty: only for intermittent, not {self.kind}")

    @property
    def info(self) -> FaultKind:
        return FAULT_KINDS[self.kind]

    @property
    def end(self) -> float:
        return math.inf if self.end_s is None else self.end_s

    def active(self, t_s: float) -> bool:
        return self.start_s <= t_s < self.end

    def to_dict(self) -> dict:
        """Every field (for the run record's meta: nothing of the event is dropped)."""
        return {"target": self.target, "kind": self.kind, "start_s": self.start_s,
                "end_s": self.end_s, "ramp_s": self.ramp_s, "magnitude": self.magnitude,
                "period_s": self.period_s, "duty": self.duty}


def check_conflicts(events: tuple[FaultEvent, ...], path: str = "faults") -> None:
    """Reject overlapping events that cannot both hold on one actuator (ValueError
    'faults.J: ...' naming the later event J): two of the same kind, a positional fault
    (stuck, hardover, zero) overlapping any other event on that actuator, or two events
    setting the effectiveness at once (effectiveness, intermittent, reversal)."""
    for j, b in enumerate(events):
        for i in range(j):
            a = events[i]
            if a.target != b.target or not (a.start_s < b.end and b.start_s < a.end):
                continue
            when = (f"[{max(a.start_s, b.start_s):g}, "
                    f"{'end' if min(a.end, b.end) == math.inf else format(min(a.end, b.end), 'g')}) s")
            if a.kind == b.kind:
                raise ValueError(f"{path}.{j}: a second {b.kind} fault on the {b.target} overlaps "
                                 f"{path}.{i} during {when}: one actuator takes one at a time")
            if a.info.positional or b.info.positional:
                pos = a.kind if a.info.positional else b.kind
                raise ValueError(f"{path}.{j}: {b.kind} overlaps {path}.{i} ({a.kind}) on the "
                                 f"{b.target} during {when}: a {pos} actuator takes no other fault")
            if a.kind in EFFECTIVENESS_KINDS and b.kind in EFFECTIVENESS_KINDS:
                raise ValueError(f"{path}.{j}: {b.kind} and {path}.{i} ({a.kind}) both set the "
                                 f"{b.target} effectiveness during {when}")


class FaultSchedule:
    """Evaluates the fault state at a time. Pure: no clock of its own."""

    def __init__(self, events: tuple[FaultEvent, ...] = ()):
        check_conflicts(events)
        self.events = tuple(events)
        # what state_at reads of each event, its kind looked up once
        self._plan = tuple((e.start_s, e.end, e.ramp_s, e, e.info.set_values, e.info)
                           for e in self.events)

    def __reduce__(self):
        return FaultSchedule, (self.events,)   # rebuilt from the events (kinds by name)

    def state_at(self, t_s: float) -> FaultState:
        """The FaultState in force at t_s: every event in force (start_s <= t_s < end_s)
        folded in, in the schedule's order, by its kind's `apply` (the same values through
        `set_values` where the kind has it: one FaultState built at the end, not one per
        event). NOMINAL itself when no event is in force."""
        st, values = NOMINAL, None    # the state so far: st, or `values` once they are written
        for start, end, ramp_s, e, set_values, kind in self._plan:
            if not start <= t_s < end:
                continue
            ramp = 1.0 if ramp_s <= 0 else min(1.0, (t_s - start) / ramp_s)
            if set_values is not None:
                if values is None:
                    values = list(_NOMINAL_VALUES if st is NOMINAL else _state_values(st))
                set_values(values, e, t_s, ramp)
            else:                               # a kind with `apply` only (a plug-in's)
                if values is not None:
                    st, values = new_fault_state(*values), None
                st = kind.apply(st, e, t_s, ramp)
        return st if values is None else new_fault_state(*values)

    def constant_until(self, t_s: float) -> float:
        """A time u such that state_at(t') has the values of state_at(t_s), bit for bit,
        for every t_s <= t' < u (u <= t_s: it may change right after t_s; inf: constant
        from t_s on); the flight loop evaluates the state again only from there. Per
        event: before it starts, its start; after its end, inf; in force, its end, and no
        claim while it ramps (until its ramp fraction (t - start_s) / ramp_s reaches 1,
        which it then keeps: t - start_s and the division never decrease with t) or for a
        varying kind without `constant_until` (else the earlier of its claim and the end).
        A kind that does not vary is taken at its word: `apply` does not depend on t_s."""
        u = math.inf
        for start, end, ramp_s, e, _, kind in self._plan:
            if t_s < start:
                u = min(u, start)
            elif t_s < end:
                if ramp_s > 0 and (t_s - start) / ramp_s < 1.0:
                    return t_s
                if kind.varies:
                    if kind.constant_until is None:
                        return t_s
                    u = min(u, kind.constant_until(e, t_s))
                u = min(u, end)
        return u

    def change_times(self) -> list[float]:
        """Times at which the state changes by a step (ramps change continuously)."""
        ts = set()
        for e in self.events:
            ts.add(e.start_s)
            if e.end_s is not None:
                ts.add(e.end_s)
            if e.ramp_s > 0:
                ts.add(e.start_s + e.ramp_s)  # the ramp's last value, held from here on
        return sorted(ts)

    def varying_intervals(self) -> list[tuple[float, float]]:
        """[start, end) intervals in which the state changes continuously (a ramp, an
        intermittent event): the loop re-evaluates the state every step only there."""
        out = []
        for e in self.events:
            if e.info.varies:
                out.append((e.start_s, e.end))
            elif e.ramp_s > 0:
                out.append((e.start_s, min(e.end, e.start_s + e.ramp_s)))
        return sorted(out)

    def varies_continuously(self, t_s: float) -> bool:
        """True while a ramp or an intermittent event is in force (re-evaluate every step)."""
        return any(a <= t_s < b for a, b in self.varying_intervals())
