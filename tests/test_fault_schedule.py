"""FaultSchedule.state_at folds the built-in kinds through their `set_values` (one FaultState
built at the end, not a dataclasses.replace per event): the same FaultState values, bit for
bit and of the same types, as the fold the schedule had before, written here with
dataclasses.replace (`_reference_state_at`, the reference copy: only in this test), at the
plant steps of 100 Hz-1 kHz grids and at the events' own times (starts, ends, ramp ends,
intermittent switches, and the floats next to them) of random schedules of every built-in
kind, overlaps as check_conflicts allows them. `constant_until(t)` never claims a hold that
state_at breaks (probed at grid points, at its claim minus a few ulp, and just after t),
and does claim holds (an intermittent event is not re-evaluated at every step). A plug-in
kind with `apply` only (dataclasses.replace, as docs/extending.md shows) folds in order
with the built-in ones; the built-in kinds' `apply` (made from set_values) gives what the
replace-based one gave; a schedule pickles.
(Planted: the ramp fraction as (t - start) * (1 / ramp_s) -> the bitwise comparison fails;
the intermittent hold to the end of the period in the on phase -> constant_until's probes
fail; its margin 0 -> the ulp probes below the claim fail; the ramp clause of
constant_until dropped -> fails.)"""
from __future__ import annotations

import math
import pickle
import random
import struct
from dataclasses import replace

import pytest

from ftcbed.fdm.faults import (FAULT_FIELDS, FAULT_KINDS, FaultEvent, FaultKind, FaultSchedule,
                        check_conflicts, register_fault_kind)
from ftcbed.fdm.plant import NOMINAL, FaultState


# ----------------------------------------------------------------- the reference (old) fold
def _f(e, elevator_field, throttle_field):
    return elevator_field if e.target == "elevator" else throttle_field


def _ref_intermittent(st, e, t, ramp):
    phase = ((t - e.start_s) % e.period_s) / e.period_s
    if phase < e.duty:
        return replace(st, **{_f(e, "elevator_effectiveness", "throttle_effectiveness"):
                              e.magnitude})
    return st


_REFERENCE_APPLY = {
    "effectiveness": lambda st, e, t, r: replace(st, **{
        _f(e, "elevator_effectiveness", "throttle_effectiveness"): 1.0 + (e.magnitude - 1.0) * r}),
    "bias": lambda st, e, t, r: replace(st, **{
        _f(e, "elevator_bias_rad", "throttle_bias"): e.magnitude * r}),
    "rate_limit": lambda st, e, t, r: replace(
        st, elevator_rate_limit_scale=1.0 + (e.magnitude - 1.0) * r),
    "stuck": lambda st, e, t, r: replace(st, **{_f(e, "elevator_stuck", "throttle_stuck"): True}),
    "hardover": lambda st, e, t, r: replace(st, elevator_hardover=int(e.magnitude))
    if e.target == "elevator" else replace(st, throttle_effectiveness=0.0,
                                           throttle_bias=1.0 if e.magnitude > 0 else 0.0),
    "zero": lambda st, e, t, r: replace(st, elevator_zero=True) if e.target == "elevator"
    else replace(st, throttle_effectiveness=0.0, throttle_bias=0.0),
    "intermittent": _ref_intermittent,
    "reversal": lambda st, e, t, r: replace(st, elevator_effectiveness=-e.magnitude),
    "runaway": lambda st, e, t, r: replace(st, elevator_runaway_rate_rad_s=float(e.magnitude)),
    "position_limit": lambda st, e, t, r: replace(st, elevator_limit_scale=float(e.magnitude)),
}


def _reference_state_at(events, t_s):
    """The schedule's fold before set_values: each event in force, in order, by a
    replace-based apply (a plug-in kind by its own apply)."""
    st = NOMINAL
    for e in events:
        if not e.active(t_s):
            continue
        ramp = 1.0 if e.ramp_s <= 0 else min(1.0, (t_s - e.start_s) / e.ramp_s)
        st = _REFERENCE_APPLY.get(e.kind, FAULT_KINDS[e.kind].apply)(st, e, t_s, ramp)
    return st


def _bits(st: FaultState) -> tuple:
    """The state's values as (type, bytes): equal only when bit for bit the same (-0.0 is
    not 0.0, True is not 1)."""
    return tuple((type(v), struct.pack("<d", v) if isinstance(v, float) else v)
                 for v in (getattr(st, n) for n in FAULT_FIELDS))


# ----------------------------------------------------------------- random schedules
_MAGNITUDE = {
    "effectiveness": lambda r, tgt: r.uniform(0.05, 1.0),
    "bias": lambda r, tgt: r.choice([-1, 1]) * r.uniform(0.0, 0.5 if tgt == "elevator" else 1.0),
    "stuck": None, "zero": None,
    "hardover": lambda r, tgt: r.choice([1.0, -1.0]),
    "rate_limit": lambda r, tgt: r.uniform(0.05, 1.0),
    "intermittent": lambda r, tgt: r.uniform(0.05, 1.0),
    "reversal": lambda r, tgt: r.uniform(0.05, 1.0),
    "runaway": lambda r, tgt: r.choice([-1, 1]) * r.uniform(0.01, 3.0),
    "position_limit": lambda r, tgt: r.uniform(0.05, 1.0),
}


def _time(r: random.Random, lo: float, hi: float) -> float:
    """On a 1 kHz / 100 Hz grid point, between grid points, or anywhere."""
    t = r.uniform(lo, hi)
    return r.choice([round(t, 1), round(t, 3), round(t, 5), t])


def _random_events(r: random.Random, duration_s: float) -> tuple[FaultEvent, ...]:
    """Events of the built-in kinds added one by one, each kept if check_conflicts accepts
    it next to the ones before (so the overlaps it allows occur)."""
    events: list[FaultEvent] = []
    for _ in range(r.randint(1, 7)):
        kind = r.choice(sorted(_MAGNITUDE))
        # the longitudinal targets (FaultState's own fields, which the reference fold
        # replaces); the other targets' fold: tests/test_surface_faults.py
        target = r.choice(sorted(FAULT_KINDS[kind].targets & {"elevator", "throttle"}))
        start = r.choice([0.0, _time(r, 0.0, duration_s * 0.8)])
        end = None if r.random() < 0.3 else start + r.choice(
            [1e-3, 0.01, 0.3, _time(r, 0.0, duration_s)]) + 1e-3
        kw = {}
        mag = _MAGNITUDE[kind]
        if mag is not None:
            kw["magnitude"] = mag(r, target)
            if kind == "bias" and r.random() < 0.2:
                kw["magnitude"] = r.choice([0.0, -0.0])
        if FAULT_KINDS[kind].ramps and r.random() < 0.6:
            longest = (end - start) if end is not None else duration_s
            kw["ramp_s"] = r.choice([longest, r.uniform(0.0, longest), 0.05, 1.0])
            kw["ramp_s"] = min(kw["ramp_s"], longest)
        if kind == "intermittent":
            kw["period_s"] = r.choice([0.01, 0.1, 0.3, 0.77, 1.0, 2.0, r.uniform(0.003, 3.0)])
            kw["duty"] = r.choice([None, 0.5, 0.1, 0.9, r.uniform(0.01, 0.99)])
        try:
            e = FaultEvent(target, kind, start, end_s=end, **kw)
            check_conflicts(tuple(events) + (e,))
        except ValueError:
            continue
        events.append(e)
    return tuple(events)


def _special_times(events) -> list[float]:
    """Every event's start, end and ramp end, its intermittent switches (a few periods),
    and the floats on either side of each."""
    ts = []
    for e in events:
        ts += [e.start_s, e.end, e.start_s + e.ramp_s]
        if e.kind == "intermittent":
            for k in range(4):
                base = e.start_s + k * e.period_s
                ts += [base, base + e.duty * e.period_s]
    out = []
    for t in ts:
        if math.isfinite(t):
            out += [t, math.nextafter(t, -math.inf), math.nextafter(t, math.inf),
                    t - 1e-12, t + 1e-12]
    return [t for t in out if t >= 0.0]


RATES_HZ = (100.0, 120.0, 250.0, 300.0, 500.0, 1000.0)


def _cases(n: int, seed: int):
    r = random.Random(seed)
    for i in range(n):
        duration = r.choice([2.0, 5.0, 10.0])
        events = _random_events(r, duration)
        rate = RATES_HZ[i % len(RATES_HZ)]
        grid = [k / rate for k in range(int(round(duration * rate)) + 1)]
        yield events, grid + _special_times(events)


def test_random_schedules_cover_every_kind_ramps_overlaps_and_ends():
    """The generator below the tests does make what they claim to cover."""
    seen, ramps, overlaps, ends = set(), 0, 0, 0
    for events, _ in _cases(40, 1):
        seen |= {e.kind for e in events}
        ramps += sum(e.ramp_s > 0 for e in events)
        ends += sum(e.end_s is not None for e in events)
        overlaps += sum(a.target == b.target and a.start_s < b.end and b.start_s < a.end
                        for i, a in enumerate(events) for b in events[i + 1:])
    assert seen == set(_MAGNITUDE) and ramps > 10 and overlaps > 10 and ends > 20


def test_state_at_is_the_replace_fold_bit_for_bit():
    n = 0
    for events, times in _cases(40, 1):
        sched = FaultSchedule(events)
        for t in times:
            got, want = sched.state_at(t), _reference_state_at(events, t)
            assert type(got) is FaultState
            assert _bits(got) == _bits(want), (events, t)
            n += 1
    assert n > 50_000


def test_builtin_apply_is_the_replace_apply():
    """Each built-in kind's `apply` (made from its set_values) on a non-nominal state."""
    r = random.Random(3)
    base = FaultState(*(0.25 * (i + 1) for i in range(len(FAULT_FIELDS))))
    for events, times in _cases(30, 2):
        for e in events:
            for t in r.sample(times, 5):
                ramp = r.choice([0.0, 0.37, 1.0])
                got = e.info.apply(base, e, t, ramp)
                assert _bits(got) == _bits(_REFERENCE_APPLY[e.kind](base, e, t, ramp)), (e, t)


def _probes(t: float, u: float, grid_dt: float) -> list[float]:
    """Times in [t, u) to hold a claim against: right after t, grid steps from t, and the
    last few floats below u."""
    out = [t, math.nextafter(t, math.inf), t + 1e-9]
    if math.isfinite(u):
        x = u
        for _ in range(6):
            x = math.nextafter(x, -math.inf)
            out.append(x)
        out += [u - 1e-10, u - grid_dt]
        out += [t + k * (u - t) / 17.0 for k in range(17)]
    else:
        out += [t + k * grid_dt for k in range(1, 50)] + [t + 1e3, t + 1e6]
    return [p for p in out if t <= p < u]


def test_constant_until_never_claims_a_hold_state_at_breaks():
    claims = 0
    for events, times in _cases(40, 4):
        sched = FaultSchedule(events)
        dt = times[1] - times[0]          # the grid's step (the grid comes first)
        for t in times[::7] + _special_times(events):
            u = sched.constant_until(t)
            if not u > t:
                continue
            claims += 1
            want = _bits(sched.state_at(t))
            for p in _probes(t, u, dt):
                assert _bits(sched.state_at(p)) == want, (events, t, u, p)
    assert claims > 1000


def test_constant_until_claims_the_phases_of_an_intermittent_event_and_a_finished_ramp():
    e = FaultEvent("elevator", "intermittent", 1.0017, end_s=9.0, magnitude=0.5, period_s=0.3,
                   duty=0.4)
    ramp = FaultEvent("throttle", "effectiveness", 2.0, ramp_s=1.5, magnitude=0.5)
    sched = FaultSchedule((e, ramp))
    assert sched.constant_until(0.5) == 1.0017                   # before any start
    assert sched.constant_until(1.05) == pytest.approx(1.0017 + 0.12, abs=1e-8)   # on phase
    assert sched.constant_until(1.2) == pytest.approx(1.0017 + 0.3, abs=1e-8)     # off phase
    assert sched.constant_until(2.5) == 2.5                       # ramping: no claim
    assert sched.constant_until(3.6) == pytest.approx(1.0017 + 9 * 0.3, abs=1e-8)  # ramp done
    assert sched.constant_until(9.5) == math.inf                  # the ramp done, e over
    # stepping on a 1 kHz grid from each claim, once the ramp is done: the state is
    # evaluated at most twice per switch (at the claim, within the margin of the switch,
    # and one step later), not at every step (it is, during the ramp)
    t, evaluations = 3.6, 0
    while t < 9.0:
        evaluations += 1
        t = max(sched.constant_until(t), t + 1e-3)
    assert evaluations <= 4 * math.ceil(5.4 / 0.3) + 2


def test_a_plugin_kind_with_apply_only_folds_in_order_with_the_builtin_ones():
    """A kind written as docs/extending.md shows (dataclasses.replace, no set_values) reads
    the state the events before it made and is overridden by the ones after it."""
    kind = FaultKind("test_scaled_bias", frozenset({"elevator"}), "scale",
                     lambda st, e, t, r: replace(st, elevator_bias_rad=st.elevator_bias_rad
                                                 * e.magnitude - t * 1e-3))
    register_fault_kind(kind)
    try:
        events = (FaultEvent("elevator", "bias", 1.0, ramp_s=2.0, magnitude=0.1),
                  FaultEvent("elevator", "test_scaled_bias", 1.5, magnitude=0.5),
                  FaultEvent("elevator", "intermittent", 0.7, magnitude=0.6, period_s=0.33),
                  FaultEvent("throttle", "bias", 2.0, end_s=4.0, magnitude=-0.2))
        sched = FaultSchedule(events)
        for k in range(5001):
            t = k * 1e-3
            assert _bits(sched.state_at(t)) == _bits(_reference_state_at(events, t)), t
        # no claim beyond the plug-in's start; after it, only its kind's word (it does not vary)
        assert sched.constant_until(1.2) <= 1.5
    finally:
        del FAULT_KINDS["test_scaled_bias"]


def test_a_schedule_pickles():
    events = (FaultEvent("elevator", "intermittent", 0.5, magnitude=0.6, period_s=0.4),
              FaultEvent("throttle", "effectiveness", 1.0, ramp_s=0.5, magnitude=0.3))
    sched = FaultSchedule(events)
    back = pickle.loads(pickle.dumps(sched))
    assert back.events == sched.events
    for k in range(300):
        assert _bits(back.state_at(k / 100)) == _bits(sched.state_at(k / 100))


def test_every_documented_target_has_its_family_and_nothing_else_does():
    """target_family as its docstring and docs/scenarios.md list the targets: each side of
    the aileron is an aileron, engine[i] an engine with index i; any other name is none."""
    from ftcbed.fdm.faults import engine_index, target_family
    want = {"elevator": "elevator", "throttle": "throttle", "aileron": "aileron",
            "aileron_left": "aileron", "aileron_right": "aileron", "rudder": "rudder",
            "engine[0]": "engine", "engine[12]": "engine"}
    assert {t: target_family(t) for t in want} == want
    for t in ("aileron_centre", "Elevator", "engine[x]", "engine[-1]", "engine[0] ", "", None, 3):
        assert target_family(t) is None
    assert (engine_index("engine[0]"), engine_index("engine[12]"), engine_index("rudder")) == (
        0, 12, None)


@pytest.mark.parametrize("target", ["aileron", "aileron_left", "rudder", "engine[1]"])
def test_each_kind_sets_its_field_of_a_surface_or_engine(target):
    """On a target beyond the elevator and the throttle every kind of FaultKind.targets
    writes the SurfaceFault field of its meaning (docs/scenarios.md): effectiveness p1,
    bias b, stuck, zero (an engine: effectiveness 0 and bias 0, flame-out), hardover +-1 (an
    engine: effectiveness 0, bias 1 full or 0 idle); the elevator-only kinds are refused on
    an engine."""
    engine = target.startswith("engine")

    def at(kind, magnitude=None):
        ev = FaultEvent(target, kind, 1.0, magnitude=magnitude)
        return FaultSchedule((ev,)).state_at(2.0).surface(target)

    assert at("effectiveness", 0.4).effectiveness == 0.4
    assert at("bias", 0.05).bias == 0.05
    assert at("stuck").stuck is True
    z = at("zero")
    assert (z.effectiveness, z.bias) == (0.0, 0.0) if engine else z.zero is True
    for d in (1.0, -1.0):
        h = at("hardover", d)
        assert ((h.effectiveness, h.bias) == (0.0, 1.0 if d > 0 else 0.0)) if engine \
            else h.hardover == int(d)
    for kind, m in (("runaway", 0.2), ("position_limit", 0.5), ("reversal", 0.5)):
        if engine:
            with pytest.raises(ValueError):
                at(kind, m)
        else:
            at(kind, m)


def test_a_runaway_rate_is_checked_and_a_degree_slip_hinted():
    with pytest.raises(ValueError, match=r"got 0$"):
        FaultEvent("elevator", "runaway", 1.0, magnitude=0.0)
    with pytest.raises(ValueError, match=r"got 5 \(in deg/s\?\)$"):
        FaultEvent("elevator", "runaway", 1.0, magnitude=5.0)
    assert FaultEvent("elevator", "runaway", 1.0, magnitude=-3.0).magnitude == -3.0


def test_back_to_back_events_do_not_conflict_in_either_order():
    """Events are half-open [start, end): one ending when the other starts does not overlap,
    whichever is listed first; overlapping by 1 ms does."""
    first = FaultEvent("elevator", "stuck", 1.0, end_s=2.0)
    second = FaultEvent("elevator", "hardover", 2.0, end_s=3.0, magnitude=-1.0)
    check_conflicts((first, second))
    check_conflicts((second, first))
    late = FaultEvent("elevator", "hardover", 1.999, end_s=3.0, magnitude=-1.0)
    for evs in ((first, late), (late, first)):
        with pytest.raises(ValueError, match="overlaps"):
            check_conflicts(evs)


def test_change_times_and_varying_intervals_bound_where_the_state_changes():
    """What the loop relies on to re-evaluate the state only where it changes: the step
    times (starts, ends, the end of each ramp, sub-second ramps included) and the
    intervals of continuous change (ramps); between two change
    times and outside those intervals the folded state is constant (checked every 5 ms)."""
    evs = (FaultEvent("elevator", "effectiveness", 1.0, ramp_s=0.5, magnitude=0.5),
           FaultEvent("throttle", "bias", 2.0, end_s=3.25, magnitude=0.1),
           FaultEvent("rudder", "bias", 4.0, ramp_s=0.25, end_s=6.0, magnitude=0.02),
           FaultEvent("aileron", "bias", 6.5, ramp_s=0.4, end_s=7.0, magnitude=0.02))
    s = FaultSchedule(evs)
    assert s.change_times() == [1.0, 1.5, 2.0, 3.25, 4.0, 4.25, 6.0, 6.5, 6.9, 7.0]
    assert s.varying_intervals() == [(1.0, 1.5), (4.0, 4.25), (6.5, 6.9)]
    ct = [0.0, *s.change_times(), 10.0]
    for a, b in zip(ct[:-1], ct[1:]):
        for k in range(1, int((b - a) / 0.005)):
            t = a + k * 0.005
            if not s.varies_continuously(t):
                assert s.state_at(t) == s.state_at(a), (a, t)
    assert s.state_at(1.25) != s.state_at(1.0) and s.varies_continuously(1.25)
