"""Property-based checks (hypothesis): invariants that must hold for every input drawn, not
only for the reference scenarios. Each property names what a planted bug would break."""
from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
import yaml

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from ftcbed.campaign.store import run_hash  # noqa: E402
from ftcbed.campaign.sweep import RunSpec  # noqa: E402
from ftcbed.fdm.faults import FAULT_KINDS, NOMINAL, FaultEvent, FaultSchedule  # noqa: E402
from ftcbed.flight import metrics as M  # noqa: E402
from ftcbed.flight.record import load_record, save_record  # noqa: E402
from ftcbed.resources import scenarios_dir  # noqa: E402
from ftcbed.scenario.schema import load_scenario  # noqa: E402

PAPER_CALM = scenarios_dir() / "paper-calm.yaml"
FAST = settings(max_examples=60, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


# ------------------------------------------------------------------ fault schedules
_MAG = {  # a valid magnitude per kind that takes one (target elevator)
    "effectiveness": st.floats(0.05, 1.0), "bias": st.floats(-0.2, 0.2),
    "hardover": st.sampled_from([-1.0, 1.0]), "runaway": st.floats(-0.5, 0.5),
    "rate_limit": st.floats(0.05, 1.0), "position_limit": st.floats(0.05, 1.0),
    "intermittent": st.floats(0.05, 1.0), "reversal": st.floats(0.05, 1.0),
}


@st.composite
def _event(draw):
    kind = draw(st.sampled_from(sorted(k for k in ("effectiveness", "bias", "runaway",
                                                    "rate_limit", "intermittent", "reversal",
                                                    "zero") if k in FAULT_KINDS)))
    start = draw(st.floats(0.0, 30.0))
    end = draw(st.one_of(st.none(), st.floats(start + 0.01, 40.0)))
    info = FAULT_KINDS[kind]
    kw = {}
    if kind in _MAG and info.magnitude is not None:
        kw["magnitude"] = draw(_MAG[kind])
        if kind == "runaway" and abs(kw["magnitude"]) < 1e-3:
            kw["magnitude"] = 0.1
    if kind == "intermittent":
        kw["period_s"] = draw(st.floats(0.1, 5.0))
        kw["duty"] = draw(st.floats(0.05, 0.95))
    if info.ramps and draw(st.booleans()):
        longest = 5.0 if end is None else min(5.0, end - start)
        kw["ramp_s"] = draw(st.floats(0.0, 1.0)) * longest
    return FaultEvent(target="elevator", kind=kind, start_s=start, end_s=end, **kw)


def _direct_state(events, t_s):
    """The state folded through each kind's `apply`, one FaultState per event: the
    definition the schedule's set_values fast path must equal."""
    s = NOMINAL
    for e in events:
        end = math.inf if e.end_s is None else e.end_s
        if e.start_s <= t_s < end:
            ramp = 1.0 if e.ramp_s <= 0 else min(1.0, (t_s - e.start_s) / e.ramp_s)
            s = e.info.apply(s, e, t_s, ramp)
    return s


def _schedule(events):
    try:
        return FaultSchedule(tuple(events))
    except ValueError:            # conflicting events (positional overlap): not a schedule
        return None


@FAST
@given(st.lists(_event(), min_size=0, max_size=4), st.lists(st.floats(0.0, 45.0), min_size=1,
                                                            max_size=8))
def test_schedule_fold_equals_direct_evaluation(events, times):
    sched = _schedule(events)
    if sched is None:
        return
    inside = [e.start_s + f * max(e.ramp_s, 0.5) for e in sched.events for f in (0.0, 0.3, 0.999)]
    for t in list(times) + inside:
        got, want = sched.state_at(t), _direct_state(sched.events, t)
        assert dataclasses.astuple(got) == dataclasses.astuple(want), (t, events)


@FAST
@given(st.lists(_event(), min_size=1, max_size=4), st.floats(0.0, 45.0), st.floats(0.0, 1.0))
def test_schedule_constant_until_holds_its_claim(events, t, frac):
    sched = _schedule(events)
    if sched is None:
        return
    u = sched.constant_until(t)
    if not u > t:
        return
    t2 = t + frac * (min(u, t + 50.0) - t)
    if t2 >= u:
        return
    assert dataclasses.astuple(sched.state_at(t2)) == dataclasses.astuple(sched.state_at(t))


# ------------------------------------------------------------------ metrics
_series = st.lists(st.floats(-20.0, 20.0, allow_nan=False), min_size=3, max_size=60)


def _grid(n, dt=0.01, t0=0.0):
    return t0 + dt * np.arange(n)


@FAST
@given(_series)
def test_iae_and_ise_are_nonnegative(e):
    t = _grid(len(e))
    e = np.asarray(e)
    assert M.trapezoid(t, np.abs(e)) >= 0.0
    assert M.trapezoid(t, e ** 2) >= 0.0


@FAST
@given(_series, st.floats(0.01, 5.0), st.floats(0.01, 5.0))
def test_settling_time_is_monotone_in_the_band(e, b1, b2):
    lo, hi = sorted((b1, b2))
    t = _grid(len(e))
    s_lo, s_hi = M.settling_time(t, np.asarray(e), lo), M.settling_time(t, np.asarray(e), hi)
    if math.isnan(s_hi):
        assert math.isnan(s_lo)          # outside the wide band at the end: the narrow too
    elif not math.isnan(s_lo):
        assert s_hi <= s_lo


@pytest.fixture(scope="module")
def flight():
    import ftcbed
    rec = ftcbed.fly(PAPER_CALM, plant="ideal", set={"duration_s": 24, "sim_rate_hz": 100})
    return {k: np.asarray(rec[k]) for k in rec}


# every metric of a window that is a duration, an integral or an amplitude: the same when
# the whole record and the window are shifted in time (relative round-off of t + c)
_SHIFT_INVARIANT = ("e1_max_abs_deg", "e1_rms_deg", "settling_time_s", "iae_deg_s",
                    "ise_deg2_s", "itae_deg_s2")


@settings(max_examples=15, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.floats(-500.0, 5000.0).filter(lambda c: abs(c) > 1e-3))
def test_window_metrics_are_invariant_to_shifting_the_origin(flight, c):
    a = flight
    b = dict(a, t_s=a["t_s"] + c)
    m0 = M.window_metrics(a, 18.0, 24.0)
    m1 = M.window_metrics(b, 18.0 + c, 24.0 + c)
    for k in _SHIFT_INVARIANT:
        x, y = m0[k], m1[k]
        if k == "settling_time_s":    # a sample index difference: one sample at most
            assert abs(x - y) <= 0.0100001, (k, x, y)
        else:
            assert y == pytest.approx(x, rel=1e-6, abs=1e-9), (k, x, y)


# ------------------------------------------------------------------ record save / load
_names = st.sampled_from(["t_s", "gamma_rad", "alpha_rad", "q_rad_s", "d_hat", "wind_ned_mps"])


@FAST
@given(st.integers(0, 50), st.data())
def test_record_save_load_round_trip_is_bitwise(tmp_path_factory, n, data):
    rng = np.random.default_rng(data.draw(st.integers(0, 2 ** 32 - 1)))
    arrays = {"t_s": np.arange(n) * 0.01, "gamma_rad": rng.standard_normal(n),
              "d_hat": rng.standard_normal((n, 3)),
              "q_rad_s": np.where(rng.random(n) < 0.1, np.nan, rng.standard_normal(n))}
    meta = {"scenario": "prop", "plant": "ideal", "controller": "proposed", "seed": 1,
            "exit_status": "completed"}
    p = save_record(tmp_path_factory.mktemp("rec") / "record.npz", arrays, meta)
    got, got_meta = load_record(p)
    for k, v in arrays.items():
        assert got[k].shape == v.shape
        assert got[k].tobytes() == v.astype(np.float64).tobytes(), k
    assert got_meta["scenario"] == "prop"


# ------------------------------------------------------------------ scenarios
@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2 ** 31 - 1), periods=st.integers(2100, 4000),
       mag=st.floats(0.05, 1.0), bias=st.floats(-0.2, 0.2))
def test_scenario_dump_and_reload_is_the_same_scenario(tmp_path_factory, seed, periods, mag,
                                                       bias):
    """What `run` writes as OUT/scenario.yaml loads back to the scenario that was flown."""
    sc = load_scenario(PAPER_CALM, (f"duration_s={periods / 100}", f"faults.0.magnitude={mag:.12f}",
                                    f"faults.1.magnitude={bias:.12f}"), seed=seed)
    text = yaml.safe_dump(json.loads(json.dumps(sc.to_dict(), default=str)), sort_keys=False)
    p = tmp_path_factory.mktemp("sc") / "scenario.yaml"
    p.write_text(text)
    back = load_scenario(p)
    assert back.to_dict() == sc.to_dict()
    assert back.sha256() == sc.sha256()


def _shuffled(d, rnd):
    if isinstance(d, dict):
        items = list(d.items())
        rnd.shuffle(items)
        return {k: _shuffled(v, rnd) for k, v in items}
    if isinstance(d, list):
        return [_shuffled(v, rnd) for v in d]
    return d


@FAST
@given(st.randoms(use_true_random=False))
def test_store_key_is_stable_under_reordering_of_equivalent_yaml(tmp_path_factory, rnd):
    """The same scenario written with its mappings in another order is the same run."""
    raw = yaml.safe_load(PAPER_CALM.read_text())
    p = tmp_path_factory.mktemp("re") / "paper-calm.yaml"
    p.write_text(yaml.safe_dump(_shuffled(raw, rnd), sort_keys=False))
    a, b = load_scenario(PAPER_CALM), load_scenario(p)

    def spec(sc):
        return RunSpec(index=0, point=(), seed=sc.seed, plant="jsbsim", controller="proposed",
                       scenario=json.loads(json.dumps(sc.to_dict(), default=str)))
    assert run_hash(spec(a)) == run_hash(spec(b))
