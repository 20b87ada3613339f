"""The paper's cases 14 and 15 as reproduced in docs/paper-reproduction.md.

- Their (56) wind has a seeded Dryden component: the wind differs between seeds and is
  bit-identical for the same seed (as a wind field, as the physical wind JSBSim flies,
  and as recorded in a run).
- Both plants fly 40 s to completion for seeds 1 and 2 of each case (the doc's campaigns
  fly seeds 1-10 with six configurations; all 240 runs complete).
- One claim of the paper that the doc reports as reproduced: on the ideal model, case 14,
  the proposed (adaptive) observer's post-fault RMSE is below the sign-function
  observer's in every channel. Measured over seeds 1-10 (docs/paper-reproduction.md):
  sign - proposed = +0.0035 .. +0.0039 rad/s^2 on d3 (+0.7 %), +5.0 % on d1 and d2, for
  every seed. Asserted: d3 margin > 0.002 rad/s^2 (about half the smallest measured),
  d1 and d2 > 3 %.
- The flights are the session fixture paper_case_run (tests/conftest.py), shared with
  tests/test_input_checks.py; the two flights per case and plant are marked slow.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ftcbed.fdm.jsbsim.airframe import load_airframe
from ftcbed.fdm.wind import build_wind_field, paper56_as_physical
from ftcbed.flight.metrics import compute_metrics
from ftcbed import fly
from ftcbed.flight.simulate import ExitStatus
from ftcbed.scenario.schema import load_scenario

ROOT = Path(__file__).resolve().parent.parent
SC = ROOT / "scenarios"
CASES = ("paper-case14.yaml", "paper-case15.yaml")
NO_FILES = ("outputs.figures=false", "outputs.telemetry.enabled=false")

# Post-fault RMS e1 (deg) of the proposed law over seeds 1-10, mean and standard
# deviation between seeds (docs/paper-reproduction.md, "Tracking and elevator"); the
# surface peak max|de| (deg) likewise. Seeds 1 and 2 measured here: RMS e1 0.771 / 0.770
# (14 ideal), 0.709 / 0.727 (14 JSBSim), 2.448 / 2.434 (15 ideal), 0.700 / 0.719 (15
# JSBSim); JSBSim max|de| 17.10 / 16.84 (14), 17.19 / 16.90 (15). Asserted: within 4
# standard deviations of the 10-seed mean.
POST_RMS_E1_DEG = {("paper-case14.yaml", "ideal"): (0.834, 0.063),
                   ("paper-case14.yaml", "jsbsim"): (0.717, 0.0084),
                   ("paper-case15.yaml", "ideal"): (2.49, 0.10),
                   ("paper-case15.yaml", "jsbsim"): (0.707, 0.0084)}
JSBSIM_SURFACE_MAX_DEG = {"paper-case14.yaml": (17.0, 0.14), "paper-case15.yaml": (17.1, 0.15)}


def _scenario(case: str, seed: int, *extra: str):
    return load_scenario(SC / case, NO_FILES + tuple(extra), seed=seed)


@pytest.fixture
def _run(paper_case_run):
    """One flight, cached for the session (tests/conftest.py)."""
    return paper_case_run


def _field(case: str, seed: int):
    sc = _scenario(case, seed)
    ic = sc.initial.initial_condition()
    return build_wind_field(sc.wind, seed=sc.seed, duration_s=sc.duration_s,
                            airspeed_mps=ic.airspeed_mps, altitude_m=ic.altitude_m,
                            heading_rad=ic.heading_rad,
                            wingspan_m=load_airframe(sc.plant.aircraft).span_m), sc


KEYS = ("paper_delta", "paper_wind_x_mps", "paper_wind_h_mps",
        "paper_wind_x_rate_mps2", "paper_wind_h_rate_mps2")


@pytest.mark.parametrize("case", CASES)
def test_seeded_paper56_wind_differs_between_seeds_and_repeats_per_seed(case):
    """Both (56) components carry a Dryden part; seed 1 twice gives bit-identical
    signals (the (56) terms the ideal model adds and the physical wind JSBSim flies),
    seed 2 differs in every component over the whole run."""
    t = np.arange(0.0, 40.0 + 1e-9, 0.01)
    f1, sc = _field(case, 1)
    f1b, _ = _field(case, 1)
    f2, _ = _field(case, 2)
    assert "paper56_x_dryden" in f1.info and "paper56_h_dryden" in f1.info
    s1, s1b, s2 = f1.series(t), f1b.series(t), f2.series(t)
    for k in KEYS:
        assert np.array_equal(s1[k], s1b[k]), k
    for k in ("paper_wind_x_mps", "paper_wind_h_mps"):
        assert np.max(np.abs(s1[k] - s2[k])) > 0.05, k          # m/s
    for c in range(3):                                           # dgamma, dalpha, dq
        d = np.abs(s1["paper_delta"][:, c] - s2["paper_delta"][:, c])
        assert np.mean(d > 0.0) > 0.99, c
    # the physical wind JSBSim gets from the same field
    kw = dict(duration_s=sc.duration_s, heading_rad=sc.initial.initial_condition().heading_rad)
    w1 = paper56_as_physical(f1, **kw).series(t)["wind_ned_mps"]
    w1b = paper56_as_physical(f1b, **kw).series(t)["wind_ned_mps"]
    w2 = paper56_as_physical(f2, **kw).series(t)["wind_ned_mps"]
    assert np.array_equal(w1, w1b)
    assert np.max(np.abs(w1[:, 0] - w2[:, 0])) > 0.05
    assert np.max(np.abs(w1[:, 2] - w2[:, 2])) > 0.05


@pytest.mark.parametrize("case", CASES)
def test_paper56_peaks_stay_near_the_sines(case):
    """The (56) peaks of docs/paper-reproduction.md, seeds 1-10: with the Dryden part the
    peak of each channel (dgamma, dalpha, dq) stays between 0.98x and 1.6x that of the
    sines alone. Measured: case 14 1.02-1.23x, 1.18-1.52x, 1.19-1.53x; case 15
    0.99-1.08x, 1.04-1.15x, 1.05-1.16x."""
    t = np.arange(0.0, 40.0 + 1e-9, 0.001)
    sines = {"paper-case14.yaml": (0.0514, 0.0271, 0.644),
             "paper-case15.yaml": (0.154, 0.107, 2.576)}[case]
    for seed in range(1, 11):
        f, _ = _field(case, seed)
        peak = np.abs(f.series(t)["paper_delta"]).max(axis=0)
        for c in range(3):
            assert 0.98 * sines[c] <= peak[c] <= 1.6 * sines[c], (seed, c, peak)


@pytest.mark.slow
@pytest.mark.parametrize("plant", ["ideal", "jsbsim"])
@pytest.mark.parametrize("case", CASES)
def test_cases_complete_on_both_plants_for_two_seeds(case, plant, _run):
    """Seeds 1 and 2, proposed law (paper gains): both plants complete 40 s, the
    post-fault RMS e1 is the 10-seed value within its spread (POST_RMS_E1_DEG), the
    JSBSim surface stays within its +-25 deg limits at its measured peak, and the
    recorded disturbance differs between the seeds (ideal: the recovered d_true, which
    holds the (56) terms; JSBSim: the physical wind it flew)."""
    a = {}
    mean, sd = POST_RMS_E1_DEG[(case, plant)]
    for seed in (1, 2):
        r = _run(case, plant, seed)
        assert r.exit_status is ExitStatus.COMPLETED, (plant, seed, r.meta["exit_time_s"])
        assert r.arrays["t_s"][-1] == pytest.approx(40.0)
        m = compute_metrics(r.arrays, r.meta)
        rms = m["windows"]["post_fault"]["e1_rms_deg"]
        assert abs(rms - mean) <= 4.0 * sd, (plant, seed, rms, mean, sd)
        if plant == "jsbsim":
            peak = m["elevator_surface_max_abs_deg"]
            assert peak <= 25.0 + 1e-9
            mean_s, sd_s = JSBSIM_SURFACE_MAX_DEG[case]
            assert abs(peak - mean_s) <= 4.0 * sd_s, (seed, peak)
        a[seed] = r.arrays
    if plant == "ideal":
        assert np.max(np.abs(a[1]["d_true"][:, 2] - a[2]["d_true"][:, 2])) > 0.05
        assert not np.any(a[1]["wind_ned_mps"])              # (56) is not physical there
    else:
        assert np.max(np.abs(a[1]["wind_ned_mps"] - a[2]["wind_ned_mps"])) > 0.05


def test_same_seed_flies_bit_identically_on_jsbsim(_run):
    """Case 15, seed 1, twice on JSBSim: every recorded array identical, the wind included."""
    a = _run("paper-case15.yaml", "jsbsim", 1).arrays
    b = fly(_scenario("paper-case15.yaml", 1), plant="jsbsim").arrays
    assert a.keys() == b.keys()
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=True), k


@pytest.mark.slow
def test_proposed_observer_beats_sign_observer_ideal_case14(_run):
    """The paper's observer claim, ideal model, case 14, seeds 1 and 2: post-fault
    (20-40 s) observer RMSE of the proposed DO below the sign DO's (default boundary
    layer phi = k/10.5) in every channel. Measured over seeds 1-10: d3 margin
    +0.0035..+0.0039 rad/s^2, d1 and d2 +5.0 %; asserted: d3 margin > 0.002 rad/s^2,
    d1 and d2 > 3 %."""
    for seed in (1, 2):
        rp = _run("paper-case14.yaml", "ideal", seed)
        rs = _run("paper-case14.yaml", "ideal", seed, "controller.observer_kind=sign")
        for r in (rp, rs):
            assert r.exit_status is ExitStatus.COMPLETED
        p = compute_metrics(rp.arrays, rp.meta)["windows"]["post_fault"]["observer_rmse"]
        s = compute_metrics(rs.arrays, rs.meta)["windows"]["post_fault"]["observer_rmse"]
        assert s[2] - p[2] > 0.002, (seed, p, s)
        for c in (0, 1):
            assert s[c] > 1.03 * p[c], (seed, c, p, s)
