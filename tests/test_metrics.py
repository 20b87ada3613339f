"""ftcbed.flight.metrics against hand-computed signals (docs/metrics.md has every formula).

Synthetic records on the runner's grid (t_k = k / 100 s): a step, a ramp, a decaying
sine and pure sines with known frequency and amplitude, each metric checked against its
closed form (integrals: the trapezoid / held sums in closed form, to 1e-12 relative, and
the continuous integral to the stated O(dt^2) tolerance). Then every window rule and edge
case, and one multi-fault flight on the ideal plant (per-event windows).
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from ftcbed.scenario.config import ConfigError
from ftcbed.flight.metrics import (MetricsSpec, MetricsWindow, WINDOW_KEYS, compute_metrics,
                            detection_time, dominant_component, flat_metrics, window_metrics)
from ftcbed.scenario.schema import scenario_from_text
from ftcbed.outputs.summary import format_summary, warnings

RATE = 100.0
DT = 1.0 / RATE
LIM = math.radians(25.0)


def _t(T):
    return np.arange(int(round(T * RATE)) + 1) / RATE        # as the runner: t = k / rate


def _rec(t, e1_deg=None, cmd_deg=None, q_deg_s=None, d3_hat=None, d3_true=None):
    n = t.size
    z = np.zeros(n)
    e1 = z if e1_deg is None else np.asarray(e1_deg, float)
    cmd = z if cmd_deg is None else np.asarray(cmd_deg, float)
    d_hat = np.zeros((n, 3))
    d_true = np.zeros((n, 3))
    if d3_hat is not None:
        d_hat[:, 2] = d3_hat
    if d3_true is not None:
        d_true[:, 2] = d3_true
    return {"t_s": t, "gamma_rad": np.radians(e1), "gamma_ref_rad": z.copy(),
            "elevator_cmd_rad": np.radians(cmd), "elevator_rad": np.clip(np.radians(cmd), -LIM, LIM),
            "q_rad_s": np.radians(z if q_deg_s is None else np.asarray(q_deg_s, float)),
            "d_hat": d_hat, "d_true": d_true}


def _meta(onsets=(), limits=(-LIM, LIM), **kw):
    ev = [{"target": "elevator", "kind": "effectiveness", "start_s": s, "end_s": None,
           "magnitude": 0.7} for s in onsets]
    return {"fault_events": ev, "elevator_limits_rad": list(limits) if limits else None,
            "exit_status": "completed", "exit_time_s": None, **kw}


def close(a, b, rel=1e-12, abs_=1e-12):
    return a == pytest.approx(b, rel=rel, abs=abs_)


# ------------------------------------------------------------- integral criteria of e1

def test_step_iae_ise_itae_and_never_settles():
    """e1 = 0 before t_s = 3 s, S = 0.5 deg from the sample at t_s on, window [0, 10] s:
    trapezoid IAE = S (T - t_s + dt/2), ISE = S^2 (T - t_s + dt/2),
    ITAE = S ((T^2 - t_s^2)/2 + t_s dt/2); outside the band at the last sample: never
    settles (None)."""
    T, ts, S = 10.0, 3.0, 0.5
    t = _t(T)
    m = compute_metrics(_rec(t, e1_deg=np.where(t >= ts - 1e-9, S, 0.0)), _meta())
    w = m["windows"]["pre_fault"]          # no fault: pre_fault is the whole run
    assert close(w["iae_deg_s"], S * (T - ts + DT / 2))
    assert close(w["ise_deg2_s"], S ** 2 * (T - ts + DT / 2))
    assert close(w["itae_deg_s2"], S * ((T ** 2 - ts ** 2) / 2 + ts * DT / 2))
    assert w["e1_max_abs_deg"] == S and close(w["e1_rms_deg"], S * math.sqrt(701 / 1001))
    assert w["settling_time_s"] is None
    assert m["windows"]["post_fault"] is None


def test_step_down_settles_at_the_first_sample_back_in_band():
    """e1 = 1 deg until 2.5 s, then 0: settling time = 2.5 s (the first sample after the
    last one outside the band), with any band below 1 deg; 0 when never outside."""
    t = _t(6.0)
    a = _rec(t, e1_deg=np.where(t < 2.5 - 1e-9, 1.0, 0.0))
    assert close(window_metrics(a, 0.0, math.inf)["settling_time_s"], 2.5)
    assert close(window_metrics(a, 1.0, math.inf)["settling_time_s"], 1.5)   # from the window start
    assert window_metrics(a, 2.5, math.inf)["settling_time_s"] == 0.0
    wide = MetricsSpec(settling_band_deg=2.0)
    assert window_metrics(a, 0.0, math.inf, wide)["settling_time_s"] == 0.0


def test_ramp_integrals():
    """e1 = c t (c = 0.2 deg/s) over [0, T = 5 s]: IAE = c T^2/2 exactly (trapezoid is
    exact on a line); ISE = c^2 T^3/3 + c^2 T dt^2/6 and ITAE = c T^3/3 + c T dt^2/6 (the
    trapezoid rule's error on a parabola, closed form). Continuous integrals within
    3e-6 relative."""
    c, T = 0.2, 5.0
    t = _t(T)
    w = window_metrics(_rec(t, e1_deg=c * t), 0.0, math.inf)
    assert close(w["iae_deg_s"], c * T ** 2 / 2)
    assert close(w["ise_deg2_s"], c ** 2 * T ** 3 / 3 + c ** 2 * T * DT ** 2 / 6)
    assert close(w["itae_deg_s2"], c * T ** 3 / 3 + c * T * DT ** 2 / 6)
    assert w["ise_deg2_s"] == pytest.approx(c ** 2 * T ** 3 / 3, rel=3e-6)


def test_itae_time_origin_is_the_window_start():
    """The same ramp window shifted: ITAE of e1 = c (t - 5) on [5, 10) equals ITAE of
    c t on [0, 5) (origin = the window's first sample, not t = 0)."""
    c = 0.2
    t = _t(10.0)
    a = _rec(t, e1_deg=np.where(t >= 5.0, c * (t - 5.0), c * t))
    w0 = window_metrics(a, 0.0, 5.0)
    w1 = window_metrics(a, 5.0, math.inf)
    assert w1["t_start_s"] == 5.0
    assert close(window_metrics(a, 5.0, 10.0)["itae_deg_s2"], w0["itae_deg_s2"], rel=1e-9)
    assert w1["itae_deg_s2"] > w0["itae_deg_s2"]         # it holds one more sample (t = 10)


def test_decaying_sine_ise_and_settling():
    """e1 = A exp(-t/tau) sin(w t), A = 2 deg, tau = 1.5 s, w = 2 pi 0.8 rad/s, 20 s:
    ISE against the closed form A^2/2 (1/a - a/(a^2 + 4 w^2)), a = 2/tau (the tail beyond
    20 s is e^-26.7), within 1e-4 relative (trapezoid, measured 1.4e-6); settling time in
    (t_c, t_c + dt], t_c the last root of |e1| = band found by brentq on the analytic
    signal."""
    A, tau, w = 2.0, 1.5, 2 * math.pi * 0.8
    band = 0.1
    t = _t(20.0)

    def e(x):
        return A * math.exp(-x / tau) * math.sin(w * x)
    m = window_metrics(_rec(t, e1_deg=[e(x) for x in t]), 0.0, math.inf)
    a = 2.0 / tau
    assert m["ise_deg2_s"] == pytest.approx(A ** 2 / 2 * (1 / a - a / (a ** 2 + 4 * w ** 2)), rel=1e-4)
    # the last extremum above the band, then the crossing after it
    peaks = [(math.atan(w * tau) + k * math.pi) / w for k in range(40)]
    last = max(p for p in peaks if abs(e(p)) > band)
    tc = brentq(lambda x: abs(e(x)) - band, last, last + math.pi / (2 * w))
    assert tc < m["settling_time_s"] <= tc + DT + 1e-12


# ------------------------------------------------------------- the elevator command

def test_effort_and_total_variation_of_a_triangle():
    """cmd rises 0 -> H = 10 deg over [0, 1] s and falls back over [1, 2] s: the total
    variation per second is H deg/s in the run and in each half window (an increment
    across a window boundary belongs to neither half); the held effort of a ramp
    u_k = s k dt over n samples is s^2 dt^3 sum k^2 (k = 0..n-2)."""
    H = 10.0
    t = _t(2.0)
    cmd = np.where(t <= 1.0, H * t, H * (2.0 - t))
    m = compute_metrics(_rec(t, cmd_deg=cmd), _meta())
    assert close(m["elevator_tv_deg_s"], H)
    assert close(m["windows"]["run"]["elevator_tv_deg_s"], H)
    a = _rec(t, cmd_deg=cmd)
    assert close(window_metrics(a, 0.0, 1.0)["elevator_tv_deg_s"], H)       # [0, 0.99]
    assert close(window_metrics(a, 1.0, math.inf)["elevator_tv_deg_s"], H)  # [1, 2]
    n = 101
    s = H
    assert close(window_metrics(a, 0.0, 1.0 + DT / 2)["elevator_effort_deg2_s"],
                 s ** 2 * DT ** 3 * (n - 2) * (n - 1) * (2 * n - 3) / 6)


def test_constant_command_effort_is_exact():
    """A held constant c = 3 deg over [0, 4] s: effort c^2 T (the command is held from
    tick to tick: the left-rectangle sum is the exact integral)."""
    t = _t(4.0)
    w = window_metrics(_rec(t, cmd_deg=np.full(t.size, 3.0)), 0.0, math.inf)
    assert close(w["elevator_effort_deg2_s"], 9.0 * 4.0)
    assert w["elevator_tv_deg_s"] == 0.0


def test_time_saturated_travel_ratio_and_asymmetric_limits():
    """Limits (-0.35, +0.30) rad: +0.32 rad held on [2, 3) s counts 1.00 s saturated,
    -0.32 rad on [5, 6) s does not (inside the negative travel); -0.70 rad for one tick is
    2.0 travels on its side and 0.01 s saturated."""
    lo, hi = -0.35, 0.30
    t = _t(8.0)
    u = np.zeros(t.size)
    u[(t >= 2.0 - 1e-9) & (t < 3.0 - 1e-9)] = 0.32
    u[(t >= 5.0 - 1e-9) & (t < 6.0 - 1e-9)] = -0.32
    u[np.searchsorted(t, 7.0)] = -0.70
    m = compute_metrics(_rec(t, cmd_deg=np.degrees(u)), _meta(limits=(lo, hi)))
    w = m["windows"]["run"]
    assert close(w["elevator_saturated_s"], 1.01, rel=1e-9)
    assert close(w["elevator_cmd_travel_ratio"], 2.0)
    assert w["runaway"] is False and close(w["runaway_s"], 0.0)
    assert close(w["elevator_cmd_max_abs_deg"], math.degrees(0.70))
    assert m["elevator_limits_deg"] == pytest.approx([math.degrees(lo), math.degrees(hi)])


def test_runaway_needs_the_command_beyond_twice_the_travel_for_half_a_second():
    """Beyond 2 x 25 deg: a one-tick spike of 10 travels (the paper-calm prefilter step)
    and 0.40 s at 3 travels are not a runaway; 0.60 s is (runaway_s = 0.60 s). Without
    surface limits in meta the flag is None."""
    t = _t(10.0)
    for held, flag in ((0.40, False), (0.60, True)):
        u = np.zeros(t.size)
        u[np.searchsorted(t, 2.0)] = 250.0
        u[(t >= 5.0 - 1e-9) & (t < 5.0 + held - 1e-9)] = 75.0
        w = compute_metrics(_rec(t, cmd_deg=u), _meta())["windows"]["run"]
        assert w["runaway"] is flag
        assert close(w["runaway_s"], held, rel=1e-9)
        assert close(w["elevator_cmd_travel_ratio"], 10.0)
    w = compute_metrics(_rec(t, cmd_deg=u), _meta(limits=None))["windows"]["run"]
    assert w["runaway"] is None and w["elevator_saturated_s"] is None


# ------------------------------------------------------------- oscillation detector

@pytest.mark.parametrize("f0,amp", [(25.0, 2.0), (7.3, 0.8), (1.37, 3.0), (43.0, 1.1)])
def test_dominant_frequency_and_amplitude_of_a_pure_sine(f0, amp):
    """A sin(2 pi f0 t + 0.4) + a ramp + an offset over 20 s: frequency within 1e-5 Hz
    (measured <= 1.1e-6) and amplitude within 1e-5 relative (measured <= 2.2e-7)."""
    t = _t(20.0)
    x = amp * np.sin(2 * np.pi * f0 * t + 0.4) + 0.3 * t + 2.0
    f, a = dominant_component(t, x, 1.0)
    assert abs(f - f0) < 1e-5
    assert a == pytest.approx(amp, rel=1e-5)


def test_dominant_component_ignores_content_below_the_cutoff_and_trends():
    """A 0.5 Hz sine of 10 deg plus 0.2 deg at 12 Hz: the dominant component above 1 Hz is
    the 12 Hz one; a cubic trend alone has no peak (NaN), nor has a 0.5-s signal at a
    1 Hz cutoff (shorter than one period)."""
    t = _t(20.0)
    f, a = dominant_component(t, 10 * np.sin(2 * np.pi * 0.5 * t) + 0.2 * np.sin(2 * np.pi * 12 * t), 1.0)
    assert abs(f - 12.0) < 1e-3 and a == pytest.approx(0.2, rel=1e-3)
    f, a = dominant_component(t, 0.1 * t ** 3 - t, 1.0)
    assert math.isnan(f) and math.isnan(a)
    assert math.isnan(dominant_component(t[:50], np.sin(40 * t[:50]), 1.0)[0])


def test_limit_cycle_of_a_sustained_sine_and_not_of_a_transient():
    """cmd = 2 deg at 25 Hz for the whole 10 s window: a limit cycle lasting 10 s (ten
    1-s segments) at 25 Hz, amplitude 2 deg; q's dominant component is reported too.
    0.3 deg (below 0.5 deg), a burst of 1.9 s (below limit_cycle_min_s - 2 L = 2 s,
    wherever it starts), a decaying sine (tau 0.3 s) and a runaway ramp are not limit
    cycles; a burst of 5.1 s (>= limit_cycle_min_s + L) always is, at any offset."""
    t = _t(10.0)
    sine = 2.0 * np.sin(2 * np.pi * 25.0 * t)
    w = window_metrics(_rec(t, cmd_deg=sine, q_deg_s=0.5 * np.sin(2 * np.pi * 25.0 * t)),
                       0.0, math.inf, limits_rad=(-LIM, LIM))
    assert w["limit_cycle"] is True and close(w["limit_cycle_s"], 10.0)
    assert abs(w["limit_cycle_freq_hz"] - 25.0) < 1e-4
    assert w["limit_cycle_amplitude_deg"] == pytest.approx(2.0, rel=1e-4)
    assert abs(w["elevator_cmd_peak_hz"] - 25.0) < 1e-5
    assert w["elevator_cmd_peak_amplitude_deg"] == pytest.approx(2.0, rel=1e-5)
    assert abs(w["q_peak_hz"] - 25.0) < 1e-5
    assert w["q_peak_amplitude_deg_s"] == pytest.approx(0.5, rel=1e-5)
    for sig, why in ((0.15 * sine, "small"),
                     (sine * 5 * np.exp(-t / 0.3), "decaying"),
                     (40.0 * t ** 2, "runaway ramp")):
        w = window_metrics(_rec(t, cmd_deg=sig), 0.0, math.inf)
        assert w["limit_cycle"] is False, why
        assert w["limit_cycle_freq_hz"] is None or math.isnan(w["limit_cycle_freq_hz"]), why
    for t0 in (0.0, 0.3, 0.5, 1.7, 2.55):
        for dur, flag in ((1.9, False), (5.1, True)):
            burst = np.where((t >= t0) & (t < t0 + dur), sine, 0.0)
            w = window_metrics(_rec(t, cmd_deg=burst), 0.0, math.inf)
            assert w["limit_cycle"] is flag, (t0, dur, w["limit_cycle_s"])
    short = window_metrics(_rec(t, cmd_deg=sine), 0.0, 3.0)      # fewer than four segments
    assert short["limit_cycle"] is None


def test_limit_cycle_needs_one_frequency():
    """2 deg switching between 5 and 20 Hz every second (each 1-s segment oscillates, but
    at a frequency 4x its neighbour's): not a limit cycle, longest run 1 s; a drift from
    25 to 27 Hz (within 20 %) still is."""
    t = _t(10.0)
    f = np.where(np.floor(t + 1e-9) % 2 == 0, 5.0, 20.0)
    w = window_metrics(_rec(t, cmd_deg=2.0 * np.sin(2 * np.pi * f * t)), 0.0, math.inf)
    assert w["limit_cycle"] is False and close(w["limit_cycle_s"], 1.0)
    phase = 2 * np.pi * (25.0 * t + 0.1 * t ** 2)              # 25 -> 27 Hz over 10 s
    w = window_metrics(_rec(t, cmd_deg=2.0 * np.sin(phase)), 0.0, math.inf)
    assert w["limit_cycle"] is True and 25.0 < w["limit_cycle_freq_hz"] < 27.0


def test_broadband_command_is_not_a_limit_cycle():
    """What a command chasing turbulence looks like (light-turbulence.yaml on JSBSim:
    segment peaks of 2.5-5 deg holding only 8-39 % of the variance): white noise of
    3 deg RMS (seed 1) is no limit cycle (its peaks exceed 0.5 deg but wander in
    frequency); neither is a 2.5-deg 16-Hz line under it (the line holds 18-46 % of each
    segment's variance, below the 50 % a spectral line needs: the documented limit). A
    2-deg 25-Hz sine under 0.5 deg of the same noise is one (its line holds ~94 %)."""
    t = _t(10.0)
    noise = np.random.default_rng(1).standard_normal(t.size)
    w = window_metrics(_rec(t, cmd_deg=3.0 * noise), 0.0, math.inf)
    assert w["limit_cycle"] is False and w["elevator_cmd_peak_amplitude_deg"] > 0.5
    w = window_metrics(_rec(t, cmd_deg=3.0 * noise + 2.5 * np.sin(2 * np.pi * 16 * t)), 0.0, math.inf)
    assert w["limit_cycle"] is False and abs(w["elevator_cmd_peak_hz"] - 16.0) < 0.1
    w = window_metrics(_rec(t, cmd_deg=2.0 * np.sin(2 * np.pi * 25 * t) + 0.5 * noise), 0.0, math.inf)
    assert w["limit_cycle"] is True and abs(w["limit_cycle_freq_hz"] - 25.0) < 0.05


def test_summary_warns_of_a_limit_cycle_and_a_runaway():
    t = _t(10.0)
    ok = compute_metrics(_rec(t, cmd_deg=0.2 * np.sin(2 * np.pi * 3 * t)), _meta())
    assert warnings(ok) == [] and "WARNING" not in format_summary(ok, "s", "ideal")
    osc = compute_metrics(_rec(t, cmd_deg=3.0 * np.sin(2 * np.pi * 25.0 * t)), _meta())
    text = format_summary(osc, "s", "ideal", 10.0)
    line = [ln for ln in text.splitlines() if ln.startswith("WARNING")]
    assert len(line) == 1 and "limit cycle" in line[0] and "25.0 Hz" in line[0] \
        and "3.00 deg" in line[0] and "threshold: 0.5 deg above 1 Hz for 4 s" in line[0]
    run = compute_metrics(_rec(t, cmd_deg=np.where(t > 5, 100.0, 0.0)), _meta())
    assert any("runs away" in ln for ln in warnings(run))


# ------------------------------------------------------------- fault detection

def test_detection_time_from_d_hat_3():
    """Pre-fault d_hat_3 = 0.2 + N(0, 0.01^2) (seed 0), fault at 6 s. A step of +1 is
    detected at the first sample after the onset (0.01 s). A ramp 0.5 (t - 6) crosses
    mean + (5 sigma + 0.05) of the last 5 s before the onset (sigma from those samples)
    at the first sample past that level. A change of 0.04 on a noise-free d_hat_3 stays
    inside the 0.05 floor (None); 0.06 leaves it."""
    rng = np.random.default_rng(0)
    t = _t(12.0)
    tf = 6.0
    base = 0.2 + 0.01 * rng.standard_normal(t.size)
    after = t > tf + 1e-9
    spec = MetricsSpec()
    a = _rec(t, d3_hat=np.where(after, base + 1.0, base))
    assert close(detection_time(a, tf, math.inf, 0.0, spec), DT, rel=1e-9)
    ramp = np.where(after, base + 0.5 * (t - tf), base)
    ref = base[(t >= tf - 5.0 - 1e-9) & (t < tf - 1e-9)]
    level = 5.0 * ref.std() + 0.05
    k = np.nonzero(after & (np.abs(ramp - ref.mean()) > level))[0][0]
    got = detection_time(_rec(t, d3_hat=ramp), tf, math.inf, 0.0, spec)
    assert close(got, t[k] - tf, rel=1e-9)
    assert 0.9 * level / 0.5 < got < 1.1 * level / 0.5 + DT       # about level / slope
    for jump, detected in ((0.04, False), (0.06, True)):
        d3 = np.where(after, jump, 0.0)
        got = detection_time(_rec(t, d3_hat=d3), tf, math.inf, 0.0, spec)
        assert (not math.isnan(got)) is detected
    nan = _rec(t)
    nan["d_hat"][:] = np.nan                                  # a law without an observer
    m = compute_metrics(nan, _meta(onsets=(tf,)))
    assert m["windows"]["post_fault"]["detection_time_s"] is None
    assert m["windows"]["post_fault"]["observer_rmse"] == [None, None, None]


def test_detection_reference_is_the_last_seconds_before_the_onset():
    """d_hat_3 rings (1 rad/s^2 at 3 Hz) during the first 2 s, then is quiet; at 10 s it
    steps by 0.3 rad/s^2. The reference band is taken over [5, 10) s (the last
    detection_reference_s = 5 s), so the step is detected at once (0.01 s); over the whole
    pre-fault window the start transient would have hidden it (5 sigma = 1.6)."""
    t = _t(15.0)
    d3 = np.where(t < 2.0, np.sin(2 * np.pi * 3 * t), 0.0) + np.where(t > 10.0 + 1e-9, 0.3, 0.0)
    a = _rec(t, d3_hat=d3)
    assert close(detection_time(a, 10.0, math.inf, 0.0, MetricsSpec()), DT, rel=1e-9)
    assert math.isnan(detection_time(a, 10.0, math.inf, 0.0, MetricsSpec(detection_reference_s=10.0)))


def test_observer_rmse_over_the_finite_samples():
    """d_hat_3 - d_true_3 = 0.3 rad/s^2 where both are finite, NaN d_hat on every other
    sample (a partially recorded estimate): the RMSE is 0.3 over the finite ones; channels
    1-2 at 0 give 0."""
    t = _t(4.0)
    d3 = np.full(t.size, 0.5)
    d3[::2] = np.nan
    w = window_metrics(_rec(t, d3_hat=d3, d3_true=np.full(t.size, 0.2)), 0.0, math.inf)
    assert w["observer_rmse"][2] == pytest.approx(0.3, rel=1e-12)
    assert w["observer_rmse"][:2] == [0.0, 0.0]


# ------------------------------------------------------------- windows

def test_windows_split_at_each_onset_and_user_windows():
    """Onsets 3, 7, 7 s in a 10-s run: pre_fault [0, 3), event_0 [3, 7), event_1 [7, 10]
    (both 7-s events, label joined), post_fault [3, 10] with its legacy keys; a user
    window [1, 4) and one to the end; one after the end of the run is None."""
    t = _t(10.0)
    e1 = np.sin(t)
    meta = _meta()
    meta["fault_events"] = [
        {"target": "elevator", "kind": "bias", "start_s": 7.0, "end_s": None, "magnitude": 0.05},
        {"target": "throttle", "kind": "zero", "start_s": 3.0, "end_s": None, "magnitude": None},
        {"target": "elevator", "kind": "effectiveness", "start_s": 7.0, "end_s": None, "magnitude": 0.5}]
    spec = MetricsSpec(windows=(MetricsWindow("climb", 1.0, 4.0), MetricsWindow("tail", 8.5),
                                MetricsWindow("late", 12.0, 13.0)))
    m = compute_metrics(_rec(t, e1_deg=e1), meta, spec=spec)
    W = m["windows"]
    assert list(W) == ["pre_fault", "post_fault", "run", "event_0", "event_1", "climb", "tail", "late"]
    assert (W["pre_fault"]["t_start_s"], W["pre_fault"]["t_end_s"]) == (0.0, 2.99)
    assert (W["event_0"]["t_start_s"], W["event_0"]["t_end_s"]) == (3.0, 6.99)
    assert (W["event_1"]["t_start_s"], W["event_1"]["t_end_s"]) == (7.0, 10.0)
    assert (W["post_fault"]["t_start_s"], W["post_fault"]["t_end_s"]) == (3.0, 10.0)
    assert (W["climb"]["t_start_s"], W["climb"]["t_end_s"]) == (1.0, 3.99)
    assert (W["tail"]["t_start_s"], W["tail"]["t_end_s"]) == (8.5, 10.0)
    assert W["late"] is None
    assert W["event_0"]["label"] == "throttle zero" and W["event_0"]["fault_indices"] == [1]
    assert W["event_1"]["label"] == "elevator bias 0.05 + elevator effectiveness 0.5"
    assert W["event_1"]["fault_indices"] == [0, 2] and W["event_1"]["onset_s"] == 7.0
    sel = (t >= 3.0) & (t < 7.0 - 1e-9)
    assert close(W["event_0"]["iae_deg_s"], float(np.trapezoid(np.abs(e1[sel]), t[sel])))
    assert close(W["event_0"]["e1_max_abs_deg"], float(np.max(np.abs(e1[sel]))))
    assert close(W["run"]["e1_rms_deg"], float(np.sqrt(np.mean(e1 ** 2))))
    rows = [ln.split()[0] for ln in format_summary(m, "s", "ideal", 10.0).splitlines()[2:-2]]
    assert rows == ["pre_fault", "post_fault", "event_0", "event_1", "climb", "tail", "run"]


def test_empty_and_zero_row_records_and_flat_view():
    """A zero-row record (a plant that failed at t = 0): every window None, no exception,
    flat_metrics still has every column (None), the summary prints; metrics.json is
    valid JSON without NaN."""
    t = np.zeros(0)
    m = compute_metrics(_rec(t), _meta(onsets=(5.0,), exit_status="diverged"))
    assert all(v is None for v in m["windows"].values())
    flat = flat_metrics(m)
    for w in ("pre_fault", "post_fault", "run", "event_0"):
        for k in WINDOW_KEYS:
            assert f"{w}.{k}" in flat and flat[f"{w}.{k}"] is None
    assert "post_fault.detection_time_s" in flat and "event_0.label" in flat
    json.dumps(m, allow_nan=False)
    assert "TERMINATED" in format_summary(m, "s", "ideal", 10.0)


def test_summary_says_interrupted_for_a_signal_and_terminated_for_an_exit_status():
    """The README's exit codes: 1 "terminated" (diverged, ground impact, ...), 130 / 143
    "interrupted" (SIGINT / SIGTERM); the summary's first line uses the same words."""
    m = compute_metrics(_rec(np.zeros(0)), _meta(onsets=(5.0,), exit_status="diverged"))
    head = format_summary(dict(m, exit_status="interrupted", exit_time_s=2.5), "s", "ideal",
                          10.0).splitlines()[0]
    assert head == "s on ideal: INTERRUPTED at t = 2.50 of 10 s (outputs partial)", head
    head = format_summary(dict(m, exit_time_s=2.5), "s", "ideal", 10.0).splitlines()[0]
    assert head == "s on ideal: TERMINATED (diverged) at t = 2.50 of 10 s", head


def test_terminated_run_uses_its_finite_part():
    """A diverged run's last row holds NaN: integrals and the spectrum use the finite
    samples (IAE of e1 = 1 deg over [0, 4.99] = 4.99 deg s), max |e1| is NaN -> None as
    before."""
    t = _t(5.0)
    e1 = np.ones(t.size)
    e1[-1] = np.nan
    cmd = 2.0 * np.sin(2 * np.pi * 20 * t)
    cmd[-1] = np.nan
    w = compute_metrics(_rec(t, e1_deg=e1, cmd_deg=cmd), _meta())["windows"]["run"]
    assert close(w["iae_deg_s"], 4.99, rel=1e-9)
    assert w["e1_max_abs_deg"] is None
    assert abs(w["elevator_cmd_peak_hz"] - 20.0) < 1e-4
    assert w["limit_cycle"] is True


def test_flat_metrics_keys_and_values():
    t = _t(10.0)
    m = compute_metrics(_rec(t, e1_deg=0.1 * t, d3_hat=np.full(t.size, 0.3)), _meta(onsets=(4.0,)),
                        wall_time_s=2.0)
    f = flat_metrics(m)
    assert f["post_fault.e1_max_abs_deg"] == m["windows"]["post_fault"]["e1_max_abs_deg"]
    assert f["event_0.iae_deg_s"] == m["windows"]["event_0"]["iae_deg_s"]
    assert f["pre_fault.observer_rmse_d3_rad_s2"] == pytest.approx(0.3)
    assert f["run.runaway"] is False and f["realtime_factor"] == 5.0
    assert all(isinstance(v, (float, int, str, bool)) or v is None for v in f.values())
    assert all("." in k for k in f if k not in ("exit_status", "exit_time_s", "elevator_max_abs_deg",
                                              "elevator_surface_max_abs_deg", "elevator_tv_deg_s",
                                              "fixed_time_bound_s", "simulated_time_s",
                                              "wall_time_s", "realtime_factor"))


def test_compare_table_shows_the_flags():
    from ftcbed.flight.compare import CompareRun, _side_by_side, format_comparison
    t = _t(10.0)
    calm = compute_metrics(_rec(t), _meta())
    bad = compute_metrics(_rec(t, cmd_deg=np.where(t > 2, 80.0, 0.0) + 3 * np.sin(2 * np.pi * 25 * t)),
                          _meta())
    runs = [CompareRun("a", "ideal", "p", None, None, "", metrics=calm),
            CompareRun("b", "ideal", "p", None, None, "", metrics=bad)]
    sb = _side_by_side(runs)
    assert sb["run.runaway"] == {"a": False, "b": True}
    doc = {"labels": ["a", "b"], "scenario": "s", "wind_model": "none", "side_by_side": sb,
           "differences": []}
    rows = {ln.split()[0] + " " + ln.split()[1]: ln.split()[2:] for ln in
            format_comparison(doc).splitlines()[2:]}
    assert rows["runaway no"] == ["YES"]
    assert rows["limit cycle"] == ["no", "YES"]
    # a multi-fault scenario adds a row block per event, user windows their own rows
    t = _t(10.0)
    meta = _meta(onsets=(3.0, 6.0))
    spec = MetricsSpec(windows=(MetricsWindow("climb", 1.0, 4.0),))
    m = compute_metrics(_rec(t, e1_deg=np.where(t > 6.0, 0.5, 0.0)), meta, spec=spec)
    doc["side_by_side"] = _side_by_side([CompareRun("a", "ideal", "p", None, None, "", metrics=m),
                                         CompareRun("b", "ideal", "p", None, None, "", metrics=m)])
    text = format_comparison(doc)
    assert "event_1 max|e1| deg" in text and "event_0 detect s" in text and "climb IAE deg s" in text
    line = [ln for ln in text.splitlines() if "event_1 max|e1| deg" in ln][0]
    assert line.split()[-2:] == ["0.500", "0.500"]


# ------------------------------------------------------------- the metrics: section

def test_metrics_section_is_strict():
    base = "name: x\nduration_s: 10.0\n"
    sc = scenario_from_text(base + "metrics:\n  settling_band_deg: 0.2\n  windows:\n"
                            "    - {name: climb, start_s: 2.0, end_s: 5.0}\n")
    assert sc.metrics.settling_band_deg == 0.2 and sc.metrics.windows[0].end_s == 5.0
    assert MetricsSpec.from_meta({"scenario": sc.to_dict()}) == sc.metrics
    assert MetricsSpec.from_meta({}) == MetricsSpec()
    for text, where, msg in (
            ("metrics: {windwos: []}", "t:3: metrics.windwos", "did you mean 'windows'"),
            ("metrics: {windows: [{name: run, start_s: 1.0}]}", "t:3: metrics.windows.0.name",
             "built-in window"),
            ("metrics:\n  windows:\n  - {name: a, start_s: 1.0}\n  - {name: a, start_s: 2.0}",
             "t:6: metrics.windows.1.name", "already windows.0"),
            ("metrics: {windows: [{name: a, start_s: 3.0, end_s: 1.0}]}",
             "t:3: metrics.windows.0.end_s", "after start_s"),
            ("metrics: {settling_band_deg: 0.0}", "t:3: metrics.settling_band_deg", "[0.005, 10]")):
        with pytest.raises(ConfigError) as e:
            scenario_from_text(base + text, "t")
        assert str(e.value).startswith(where) and msg in str(e.value), str(e.value)


def test_settling_band_from_the_scenario_reaches_the_metrics():
    """meta['scenario']['metrics'] (what the runner records) sets the band."""
    t = _t(6.0)
    a = _rec(t, e1_deg=np.where(t < 2.5 - 1e-9, 0.5, 0.05))
    sc = scenario_from_text("name: x\nduration_s: 6.0\nmetrics: {settling_band_deg: 0.6}\n")
    wide = compute_metrics(a, {**_meta(), "scenario": sc.to_dict()})["windows"]["run"]
    narrow = compute_metrics(a, _meta())["windows"]["run"]
    assert wide["settling_time_s"] == 0.0 and wide["settling_band_deg"] == 0.6
    assert close(narrow["settling_time_s"], 2.5)


# ------------------------------------------------------------- a multi-fault flight

def test_multi_fault_flight_metrics_per_event():
    """Ideal plant with the dynamic speed equation, 20 s: a 0 -> 2 deg climb at 2 s, the
    throttle at 30 % effectiveness from 8 s, the elevator stuck from 15 s. Measured:
    event_0 (throttle) max |e1| 0.027 deg, recovery 0 s, not seen by d_hat_3 (None);
    event_1 (stuck, the law needs more elevator as the speed decays) max |e1| 4.97 deg,
    never recovers (None), detected after 0.31 s, the command runs away (beyond 2 travels
    for 1.24 s); post_fault's detection is event_1's seen from 8 s (7.31 s)."""
    from ftcbed import fly
    sc = scenario_from_text(
        "name: two-faults\nduration_s: 20.0\n"
        "reference: {initial_deg: 0.0, prefilter: second_order, segments: "
        "[{kind: step, start_s: 2.0, value_deg: 2.0}]}\n"
        "plant: {name: ideal, speed_model: dynamic}\n"
        "faults:\n  - {target: throttle, kind: effectiveness, start_s: 8.0, magnitude: 0.3}\n"
        "  - {target: elevator, kind: stuck, start_s: 15.0}\n")
    r = fly(sc)
    m = compute_metrics(r.arrays, r.meta)
    W = m["windows"]
    e0, e1, post = W["event_0"], W["event_1"], W["post_fault"]
    assert (e0["t_start_s"], e0["t_end_s"], e1["t_start_s"], e1["t_end_s"]) == (8.0, 14.99, 15.0, 20.0)
    assert e0["label"] == "throttle effectiveness 0.3" and e1["label"] == "elevator stuck"
    assert e0["e1_max_abs_deg"] < 0.1 and e0["recovery_time_s"] == 0.0     # measured 0.027
    assert e0["detection_time_s"] is None
    assert e1["e1_max_abs_deg"] > 3.0                                        # measured 4.97
    assert e1["recovery_time_s"] is None and e1["runaway"] is True
    assert 0.1 < e1["detection_time_s"] < 1.0                                # measured 0.31
    assert close(post["detection_time_s"], 15.0 + e1["detection_time_s"] - 8.0, rel=1e-9)
    # the event windows are the same computation as a window over that span
    a = r.arrays
    ref = window_metrics(a, 15.0, math.inf, MetricsSpec(), tuple(r.meta["elevator_limits_rad"]))
    for k in ("iae_deg_s", "itae_deg_s2", "elevator_effort_deg2_s", "elevator_saturated_s"):
        assert e1[k] == ref[k], k
    t = a["t_s"]
    sel = (t >= 8.0) & (t < 15.0 - 1e-9)
    err = np.degrees(np.abs(a["gamma_rad"][sel] - a["gamma_ref_rad"][sel]))
    assert close(e0["iae_deg_s"], float(np.trapezoid(err, t[sel])))
    # the record itself (a Mapping with a RunMeta) gives the same numbers as its arrays
    assert compute_metrics(r, r.meta)["windows"]["event_1"] == e1
    # the legacy windows keep their definitions
    assert post["t_start_s"] == 8.0 and W["pre_fault"]["t_end_s"] == 7.99


# ------------------------------------------------------------- defaults, bounds, edge cases
# (each of these kills a mutant that survived tests/mutation/run_mutation.py metrics;
# docs/testing.md lists them)

def test_default_detection_band_is_5_sigma_plus_the_floor():
    """Pre-fault d_hat_3 alternates +-0.1 (500 samples over the reference's 5 s: mean 0,
    population sigma 0.1 exactly), so the default band is 0 +- (5 x 0.1 + 0.05) = +-0.55.
    A step to 0.56 after the onset (1.8 % outside) is detected at the first sample; a
    step to 0.54 (1.8 % inside) never is. (detection_sigma 6 would put the band at 0.65.)"""
    t = _t(12.0)
    tf = 6.0
    before = np.where(np.arange(t.size) % 2 == 0, 0.1, -0.1)
    after = t > tf + 1e-9
    ref = before[(t >= tf - 5.0 - 1e-9) & (t < tf - 1e-9)]
    assert ref.size == 500 and abs(ref.mean()) < 1e-15 and close(ref.std(), 0.1)
    for level, detected in ((0.56, True), (0.54, False)):
        got = detection_time(_rec(t, d3_hat=np.where(after, level, before)), tf, math.inf, 0.0,
                             MetricsSpec())
        if detected:
            assert close(got, DT, rel=1e-9)
        else:
            assert math.isnan(got)


def test_settings_in_metrics_json_are_the_documented_defaults_and_round_trip():
    """metrics.json `settings` holds the section used (docs/scenarios.md's defaults) with
    the user windows as {name, start_s, end_s}; reading it back gives the same spec."""
    t = _t(5.0)
    spec = MetricsSpec(windows=(MetricsWindow("climb", 1.0, 4.0), MetricsWindow("tail", 3.0)))
    s = compute_metrics(_rec(t), _meta(), spec=spec)["settings"]
    assert s == {"windows": [{"name": "climb", "start_s": 1.0, "end_s": 4.0},
                             {"name": "tail", "start_s": 3.0, "end_s": None}],
                 "settling_band_deg": 0.1, "detection_sigma": 5.0, "detection_floor_rad_s2": 0.05,
                 "detection_reference_s": 5.0, "oscillation_min_hz": 1.0,
                 "limit_cycle_amplitude_deg": 0.5, "limit_cycle_min_s": 4.0,
                 "runaway_travel_factor": 2.0, "runaway_min_s": 0.5}
    assert MetricsSpec.from_meta({"scenario": {"metrics": s}}) == spec


def test_a_settling_band_in_radians_gets_a_hint():
    with pytest.raises(ValueError, match=r"radians\?"):
        MetricsSpec(settling_band_deg=0.0017)      # 0.1 deg given in rad


@pytest.mark.parametrize("name,low,top,above,bottom", [
    ("settling_band_deg", 0.005, 10.0, 10.0001, 0.0049),
    ("detection_sigma", 1e-3, 100.0, 100.0001, 0.0),
    ("detection_reference_s", 1e-3, 3600.0, 3600.0001, 0.0),
    ("oscillation_min_hz", 1e-3, 1000.0, 1000.0001, 0.0),
    ("limit_cycle_amplitude_deg", 1e-3, 90.0, 90.0001, 0.0),
    ("limit_cycle_min_s", 1e-3, 3600.0, 3600.0001, 0.0),
    ("runaway_min_s", 1e-3, 3600.0, 3600.0001, 0.0),
    ("detection_floor_rad_s2", 0.0, 1000.0, 1000.0001, -1e-9),
    ("runaway_travel_factor", 1.0, 1000.0, 1000.0001, 1.0 - 1e-9)])
def test_metrics_settings_bounds_as_documented(name, low, top, above, bottom):
    """docs/scenarios.md's ranges: a value at (or just inside) the lower bound and the
    upper bound are accepted, just above the upper one and the lower one when it is
    excluded (or just below it when included) are refused."""
    for ok in (low, top):
        assert getattr(MetricsSpec(**{name: ok}), name) == ok
    for bad in (above, bottom):
        with pytest.raises(ValueError, match=name):
            MetricsSpec(**{name: bad})


def test_one_sample_record_has_no_total_variation():
    """A record of one sample (a run that ended at its first tick) has no duration: the
    total variation per second is undefined (None), not 0; the spectra are None too."""
    t = np.zeros(1)
    m = compute_metrics(_rec(t, cmd_deg=[3.0]), _meta())
    assert m["elevator_tv_deg_s"] is None
    w = m["windows"]["run"]
    assert w["elevator_tv_deg_s"] is None and w["elevator_cmd_max_abs_deg"] == pytest.approx(3.0)
    assert w["elevator_effort_deg2_s"] == 0.0 and m["simulated_time_s"] == 0.0


def test_record_without_q_has_nan_q_spectrum():
    """A record without q_rad_s: window_metrics gives NaN (float) for the q peak, as for
    every other undefined metric (None only in metrics.json)."""
    t = _t(4.0)
    a = _rec(t, cmd_deg=2.0 * np.sin(2 * np.pi * 5 * t))
    del a["q_rad_s"]
    w = window_metrics(a, 0.0, math.inf)
    assert isinstance(w["q_peak_hz"], float) and math.isnan(w["q_peak_hz"])
    assert math.isnan(w["q_peak_amplitude_deg_s"])
    assert abs(w["elevator_cmd_peak_hz"] - 5.0) < 1e-4     # measured 1.4e-6 (parabolic refinement)


def test_recovery_time_is_the_settling_time_from_the_onset():
    """e1 = 0.5 deg over [3, 4.5) s, 0 elsewhere, fault at 3 s: post_fault and event_0
    recover 1.5 s after the onset (first sample back in the 0.1-deg band: 4.5 s)."""
    t = _t(8.0)
    e1 = np.where((t >= 3.0 - 1e-9) & (t < 4.5 - 1e-9), 0.5, 0.0)
    W = compute_metrics(_rec(t, e1_deg=e1), _meta(onsets=(3.0,)))["windows"]
    for name in ("post_fault", "event_0"):
        assert close(W[name]["recovery_time_s"], 1.5, rel=1e-9), name
        assert W[name]["recovery_time_s"] == W[name]["settling_time_s"]


def test_no_reference_gives_no_e1_metric():
    """A law that reports no reference (gamma_ref NaN on every sample): every e1 metric is
    None, none of them 0 (which would read as perfect tracking); the command's are kept."""
    t = _t(4.0)
    a = _rec(t, e1_deg=np.full(t.size, 1.0), cmd_deg=np.full(t.size, 2.0))
    a["gamma_ref_rad"] = np.full(t.size, np.nan)
    w = compute_metrics(a, _meta())["windows"]["run"]
    for k in ("e1_max_abs_deg", "e1_rms_deg", "settling_time_s", "iae_deg_s", "ise_deg2_s",
              "itae_deg_s2"):
        assert w[k] is None, k
    assert close(w["elevator_effort_deg2_s"], 4.0 * 4.0)     # 2^2 deg^2 held over 4 s


def test_window_without_a_command_column_has_every_command_metric_undefined():
    """window_metrics of a record without elevator_cmd_rad (a plant-only record): every
    command metric is NaN (runaway and limit_cycle None), the e1 metrics are computed."""
    t = _t(5.0)
    a = _rec(t, e1_deg=np.full(t.size, 0.5))
    del a["elevator_cmd_rad"]
    w = window_metrics(a, 0.0, math.inf, limits_rad=(-LIM, LIM))
    for k in ("elevator_cmd_max_abs_deg", "elevator_cmd_travel_ratio", "elevator_effort_deg2_s",
              "elevator_tv_deg_s", "elevator_saturated_s", "runaway_s", "elevator_cmd_peak_hz",
              "elevator_cmd_peak_amplitude_deg", "limit_cycle_s", "limit_cycle_freq_hz",
              "limit_cycle_amplitude_deg"):
        assert isinstance(w[k], float) and math.isnan(w[k]), k
    assert w["runaway"] is None and w["limit_cycle"] is None
    assert close(w["iae_deg_s"], 2.5)                          # 0.5 deg over 5 s


def test_sensor_faults_open_event_windows_with_their_scenario_index():
    """meta['sensor_fault_events'] (fdm/sensors.py) count as onsets after the actuator
    faults: an elevator fault and a q bias at 3 s share event_0 (indices [0,
    'sensors.faults.0']); a gamma loss at 6 s opens event_1 ('sensors.faults.1')."""
    t = _t(9.0)
    meta = _meta(onsets=(3.0,))
    meta["sensor_fault_events"] = [
        {"sensor": "q_rad_s", "kind": "bias", "start_s": 3.0, "end_s": None, "magnitude": 0.01,
         "mode": None},
        {"sensor": "gamma_rad", "kind": "loss", "start_s": 6.0, "end_s": None, "magnitude": None,
         "mode": "nan"}]
    W = compute_metrics(_rec(t), meta)["windows"]
    assert W["event_0"]["fault_indices"] == [0, "sensors.faults.0"]
    assert W["event_0"]["label"] == "elevator effectiveness 0.7 + sensor q_rad_s bias 0.01"
    assert W["event_1"]["fault_indices"] == ["sensors.faults.1"]
    assert W["event_1"]["label"] == "sensor gamma_rad loss"
    assert (W["event_1"]["t_start_s"], W["event_1"]["t_end_s"]) == (6.0, 9.0)


# ------------------------------------------------------------- issue 28: mutation survivors

def test_e1_law_is_against_the_laws_own_reference():
    """e1 against the common reference x1c (0 here), e1_law against the law's own reported
    gamma_ref_rad (2 deg): gamma = 2.5 deg throughout gives e1 = 2.5 deg and e1_law =
    0.5 deg, max and rms alike (to 1e-12)."""
    t = _t(3.0)
    a = _rec(t, e1_deg=np.full(t.size, 2.5))
    a["gamma_ref_rad"] = np.full(t.size, math.radians(2.0))
    w = window_metrics(a, 0.0, 10.0, reference_rad=np.zeros(t.size))
    assert close(w["e1_max_abs_deg"], 2.5) and close(w["e1_rms_deg"], 2.5)
    assert close(w["e1_law_max_abs_deg"], 0.5) and close(w["e1_law_rms_deg"], 0.5)


def test_saturation_is_mirror_symmetric_at_the_limits():
    """Mirroring the command and the travel (u -> -u, (lo, hi) -> (-hi, -lo)) leaves the
    saturated time unchanged: a command exactly at a limit is not beyond it on either side
    (1 s at hi, then 1 s at lo, then 0.5 s beyond lo: 0.50 s saturated both ways)."""
    lo, hi = -0.35, 0.30
    t = _t(5.0)
    u = np.zeros(t.size)
    u[(t >= 1.0 - 1e-9) & (t < 2.0 - 1e-9)] = hi
    u[(t >= 2.0 - 1e-9) & (t < 3.0 - 1e-9)] = lo
    u[(t >= 3.0 - 1e-9) & (t < 3.5 - 1e-9)] = 1.1 * lo
    for cmd, lim in ((u, (lo, hi)), (-u, (-hi, -lo))):
        w = compute_metrics(_rec(t, cmd_deg=np.degrees(cmd)), _meta(limits=lim))["windows"]["run"]
        assert close(w["elevator_saturated_s"], 0.50, rel=1e-9), lim


def test_a_runaway_of_exactly_the_minimum_duration_is_one():
    """runaway = runaway_s >= runaway_min_s (docs/metrics.md): 50 samples at 100 Hz beyond
    2 travels hold for 0.50 s (to round-off), which is a runaway; 49 samples (0.49 s) are
    not."""
    t = _t(3.0)
    for n, flag in ((50, True), (49, False)):
        u = np.zeros(t.size)
        i0 = np.searchsorted(t, 1.0)
        u[i0:i0 + n] = 75.0
        w = compute_metrics(_rec(t, cmd_deg=u), _meta())["windows"]["run"]
        assert close(w["runaway_s"], n / RATE, rel=1e-9)
        assert w["runaway"] is flag, n


def test_travel_ratio_needs_travel_on_both_sides_of_zero():
    """The travel ratio divides by the travel on the command's side: limits (-25, 0) deg
    leave none above zero, so the ratio, the saturated time and the runaway are null (as
    without limits), not infinite."""
    t = _t(2.0)
    w = compute_metrics(_rec(t, cmd_deg=np.full(t.size, 2.0)),
                        _meta(limits=(-LIM, 0.0)))["windows"]["run"]
    assert w["elevator_cmd_travel_ratio"] is None and w["runaway"] is None
    assert w["elevator_saturated_s"] is None and w["runaway_s"] is None


def test_lateral_metrics_of_a_long_window_hold_few_columns_at_once():
    """Issue 23 (memory of a 3600 s run's metrics step): lateral_metrics reads each column
    where it uses it, so a long window with every lateral column costs at most 6 float64
    arrays of the window at once (tracemalloc peak; measured 42 bytes a sample, 106 when
    all four state columns were read first), and its values are the direct formulas'."""
    import tracemalloc

    from ftcbed.flight.metrics import lateral_metrics
    n = 100_000
    rng = np.random.default_rng(7)
    names = ("phi_rad", "psi_rad", "beta_rad", "p_rad_s", "bank_cmd_rad", "heading_cmd_rad",
             "sideslip_cmd_rad", "aileron_rad", "rudder_rad")
    a = {k: rng.standard_normal(n) * 0.1 for k in names}
    t, sel = np.arange(n) * 0.01, np.ones(n, bool)
    lim = {"aileron": (-0.3, 0.3), "rudder": (-0.4, 0.4)}
    lateral_metrics(a, sel, t, lim)                 # once-per-process allocations
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    out = lateral_metrics(a, sel, t, lim)
    peak = tracemalloc.get_traced_memory()[1] - base
    tracemalloc.stop()
    assert peak < 6 * 8 * n, f"{peak / n:.0f} bytes a sample"
    d = a["heading_cmd_rad"] - a["psi_rad"]
    e = np.degrees(np.arctan2(np.sin(d), np.cos(d)))
    assert out["heading_error_rms_deg"] == float(np.sqrt(np.mean(e ** 2)))
    assert out["bank_error_max_abs_deg"] == float(
        np.max(np.abs(np.degrees(a["bank_cmd_rad"] - a["phi_rad"]))))
    assert out["roll_rate_peak_deg_s"] == float(np.max(np.abs(np.degrees(a["p_rad_s"]))))
