"""The proposed controller on the ideal plant: continuous-time reference vs the digital law.

Paper scenario (57) in calm air: y_d = 3 deg, 5 deg from 20 s (first-order prefilter 5/(s+5)
unless stated), elevator effectiveness 0.7 and bias 0.07 rad from 20 s, Aerosonde at 25 m/s,
1000 m, 40 s. Continuous reference: validation.continuous_reference.simulate_continuous (Radau,
rtol = atol = 1e-10). Digital: the 100 Hz controller on the 1 kHz ideal plant, through
validation.continuous_reference.simulate_digital_ideal (ftcbed.flight.simulate.simulate; a test below checks it is
bit-identical to ftcbed.fly on scenarios/paper-calm.yaml with plant 'ideal').
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ftcbed.controller.proposed import ProposedConfig
from scripts import load_script

ROOT = Path(__file__).resolve().parent.parent
T_END, T_F = 40.0, 20.0
SPIKE = ((T_F, T_F + 0.1),)  # the window that holds the first-order prefilter's spike

_ref = load_script("validation/continuous_reference.py")
arguments_from_scenario = _ref.arguments_from_scenario
elevator_tv_deg = _ref.elevator_tv_deg
simulate_continuous = _ref.simulate_continuous
simulate_digital_ideal = _ref.simulate_digital_ideal


# the flights are the session fixtures of tests/conftest.py (shared with test_observer.py)
@pytest.fixture(scope="module")
def cont(paper_continuous):
    return paper_continuous  # trim start, first order, sampled at 100 Hz


@pytest.fixture(scope="module")
def cont_zero(paper_continuous_zero):
    return paper_continuous_zero


@pytest.fixture(scope="module")
def cont2(paper_continuous_second):
    return paper_continuous_second


@pytest.fixture(scope="module")
def dig(paper_digital):
    return paper_digital


@pytest.fixture(scope="module")
def dig2(paper_digital_second):
    return paper_digital_second


def post(r):
    return r["metrics"]["post_fault"]


def e1_deg_at(r, t):
    i = int(np.argmin(np.abs(r["t_s"] - t)))
    return math.degrees(r["gamma_rad"][i] - r["gamma_ref_rad"][i])


@pytest.mark.slow
def test_continuous_reference_near_independent_reconstruction(cont, cont_zero):
    """An independent reconstruction (jsbsim-facts.md, continuous time, from x(0) = 0) got
    post-fault max|e1| = 3.04 deg and RMS e1 = 0.67 deg; here 2.715 and 0.6235 (-11 %,
    -7 %), asserted within 30 %. Differences: this airframe's trim at 1000 m uses JSBSim's
    density there (1.112 kg/m^3) where a book model may use sea level (1.225: a 10 % larger
    qbar changes g1 and g3); the trim alpha here (6.75 deg) includes the thrust term T sin a
    with this model's drag polar; thrust enters g1 = (qbar S CLa + T)/(m V) as in (6); and
    the reconstruction's exact f2 choice and sampling are not known. The post-fault numbers
    do not depend on the start: from trim and from x(0) = 0 they agree to 1e-3 deg (the
    loop has settled to 1e-11 deg by 20 s)."""
    for r in (cont, cont_zero):
        assert post(r)["e1_max_abs_deg"] == pytest.approx(3.04, rel=0.30)
        assert post(r)["e1_rms_deg"] == pytest.approx(0.67, rel=0.30)
    assert abs(post(cont)["e1_max_abs_deg"] - post(cont_zero)["e1_max_abs_deg"]) < 1e-3
    assert abs(post(cont)["e1_rms_deg"] - post(cont_zero)["e1_rms_deg"]) < 1e-3
    # (the solver's speed target, 40 s of flight in < 20 s, is measured in bench/run_bench.py)


@pytest.mark.slow
def test_gamma_tracks_reference(cont, cont_zero, dig, cont2, dig2):
    """e1 at 19.9 s and 39.9 s (just before the step/fault and at the end), and gamma
    against the raw command y_d there too (the prefilter has settled). Measured |e1|
    <= 7.1e-12 deg (continuous: Radau at atol 1e-10 rad = 5.7e-9 deg) and <= 3.1e-13 deg
    (digital): asserted < 1e-8 deg and < 1e-10 deg. Post-fault settling into the
    0.1 deg band (ftcbed.flight.metrics): measured 2.64-2.72 s over the five runs, asserted
    2.68 +- 0.15 s."""
    for r, tol_deg in ((cont, 1e-8), (cont_zero, 1e-8), (dig, 1e-10), (cont2, 1e-8),
                       (dig2, 1e-10)):
        for t in (19.9, 39.9):
            assert abs(e1_deg_at(r, t)) < tol_deg
            i = int(np.argmin(np.abs(r["t_s"] - t)))
            assert abs(math.degrees(r["gamma_rad"][i] - r["gamma_cmd_rad"][i])) < tol_deg
        assert post(r)["settling_time_s"] == pytest.approx(2.68, abs=0.15)


@pytest.mark.slow
def test_digital_100hz_within_10pct_of_continuous(cont, dig, cont2, dig2):
    """The 100 Hz digital law's post-fault max|e1| and RMS e1 within 10 % of the continuous
    reference. Measured +7.0 % / +6.8 % (first order), +6.3 % / +6.6 % (second order): the
    discretisation error of implicit Euler (first order in dt), see the convergence test."""
    for c, d in ((cont, dig), (cont2, dig2)):
        assert post(d)["e1_max_abs_deg"] == pytest.approx(post(c)["e1_max_abs_deg"], rel=0.10)
        assert post(d)["e1_rms_deg"] == pytest.approx(post(c)["e1_rms_deg"], rel=0.10)


@pytest.mark.slow
def test_digital_converges_to_continuous_first_order_in_dt(cont):
    """At 1 kHz (plant 1 kHz) the digital numbers are within 1.5 % of the continuous ones
    (measured +0.6 %), and the error is ~10x smaller than at 100 Hz (first order in dt:
    asserted ratio > 5 for max|e1|). The continuous reference is what the digital law
    converges to, i.e. they implement the same law."""
    d100 = simulate_digital_ideal(T_END, control_rate_hz=100.0, sim_rate_hz=1000.0)
    d1k = simulate_digital_ideal(T_END, control_rate_hz=1000.0, sim_rate_hz=1000.0)
    c = post(cont)
    for key in ("e1_max_abs_deg", "e1_rms_deg"):
        assert post(d1k)[key] == pytest.approx(c[key], rel=0.015)
    err100 = abs(post(d100)["e1_max_abs_deg"] - c["e1_max_abs_deg"])
    err1k = abs(post(d1k)["e1_max_abs_deg"] - c["e1_max_abs_deg"])
    assert err100 / err1k > 5.0


@pytest.mark.slow
def test_no_chatter_first_order_tv_outside_the_spike(cont, dig):
    """Elevator total variation, both at 100 Hz sampling (the continuous run is sampled on
    the digital ticks). The first-order prefilter's derivative jumps at 20 s and filter (37)
    turns that into a spike: |de| > 60 deg only at the 20.00 s sample in both runs
    (continuous -403.5 deg, digital -266.2 deg). With the window [20, 20.1] s left out
    the TVs agree within 10 % (measured 1.494 vs 1.553 deg/s, -3.8 %): no chatter; a
    limit-cycling law would add O(100) deg/s."""
    for r in (cont, dig):
        big = r["t_s"][np.abs(np.degrees(r["elevator_cmd_rad"])) > 60.0]
        assert big.size >= 1 and np.all((big >= T_F - 1e-9) & (big <= T_F + 0.02))
    tv_c = elevator_tv_deg(cont["t_s"], cont["elevator_cmd_rad"], SPIKE)
    tv_d = elevator_tv_deg(dig["t_s"], dig["elevator_cmd_rad"], SPIKE)
    assert tv_d == pytest.approx(tv_c, rel=0.10)


def test_first_order_spike_lasts_about_10ms():
    """Finely sampled (10 kHz) continuous elevator around the step: |de| exceeds 60 deg
    from 20 s for 8-9 ms (measured: -403.5 deg at 20.0000 s, -90 deg at 20.0090 s) and
    never before the step."""
    t_eval = np.round(np.arange(19.99, 20.05 + 1e-9, 1e-4), 6)
    r = simulate_continuous(20.05, t_eval=t_eval)
    de = np.abs(np.degrees(r["elevator_cmd_rad"]))
    big = t_eval[de > 60.0]
    assert big[0] == pytest.approx(T_F) and 0.005 < big[-1] - T_F < 0.015
    assert np.all(np.diff(big) < 1.5e-4)  # one contiguous interval
    assert de[t_eval < T_F].max() < 10.0


@pytest.mark.slow
def test_no_chatter_second_order_whole_run_tv(cont2, dig2):
    """With the second-order prefilter there is no spike (max|de| ~31 deg, at the t = 0
    transient from trim towards the 3 deg reference, in both runs) and the whole-run TV
    of the 100 Hz law agrees with the continuous one sampled at 100 Hz within 10 %
    (measured 2.310 vs 2.433 deg/s, -5.1 %; at 50 Hz +1.3 %, at 1 kHz -1.8 %)."""
    for r in (cont2, dig2):
        assert r["metrics"]["elevator_max_abs_deg"] < 40.0
    tv_c = elevator_tv_deg(cont2["t_s"], cont2["elevator_cmd_rad"])
    tv_d = elevator_tv_deg(dig2["t_s"], dig2["elevator_cmd_rad"])
    assert tv_d == pytest.approx(tv_c, rel=0.10)


@pytest.mark.slow
def test_continuous_outputs_consistent(cont):
    """Sampling conventions: t = 20 s holds the new reference (right limit) and the
    pre-fault plant side (left limit: d3 = 0 there); the throttle is the trim throttle;
    arrays have one row per 10 ms."""
    t = cont["t_s"]
    assert t.size == 4001 and t[-1] == pytest.approx(T_END)
    i20 = int(np.argmin(np.abs(t - T_F)))
    assert cont["gamma_cmd_rad"][i20] == pytest.approx(math.radians(5.0))
    assert abs(cont["d_true"][i20, 2]) < 1e-9
    assert np.all(cont["throttle"] == cont["trim"]["throttle"])
    assert np.all(np.abs(cont["d_true"][:, 1]) < 1e-12)  # calm air: d2 = theta' - q = 0


def test_same_scenario_twice_bit_identical():
    """Determinism: the digital run twice gives bit-identical arrays; so does the
    continuous reference (deterministic solver, no randomness)."""
    a = simulate_digital_ideal(10.0)
    b = simulate_digital_ideal(10.0)
    for k in ("gamma_rad", "elevator_cmd_rad", "d_hat", "p_hat", "d_true", "z", "y"):
        assert np.array_equal(a[k], b[k]), k
    c1 = simulate_continuous(2.0, gamma_cmd=((0.0, math.radians(3.0)), (1.0, math.radians(5.0))),
                             fault_time_s=1.0)
    c2 = simulate_continuous(2.0, gamma_cmd=((0.0, math.radians(3.0)), (1.0, math.radians(5.0))),
                             fault_time_s=1.0)
    assert np.array_equal(c1["state"], c2["state"])


def _calm():
    from ftcbed.scenario.schema import load_scenario
    return load_scenario(ROOT / "scenarios" / "paper-calm.yaml")


def test_fly_twice_bit_identical_and_equal_to_direct_loop():
    """ftcbed.fly(paper-calm, plant='ideal') twice: bit-identical arrays; and equal to the
    direct loop simulate_digital_ideal (the numbers above are ftcbed.fly's)."""
    from ftcbed import fly
    sc = _calm()
    r1, r2 = fly(sc, plant="ideal"), fly(sc, plant="ideal")
    assert r1.exit_status.ok and r2.exit_status.ok
    for k in r1.arrays:
        assert np.array_equal(r1.arrays[k], r2.arrays[k], equal_nan=True), k
    d = simulate_digital_ideal(**{k: v for k, v in arguments_from_scenario(sc).items()
                                  if k != "t_end_s"}, t_end_s=sc.duration_s,
                               control_rate_hz=sc.control_rate_hz, sim_rate_hz=sc.sim_rate_hz)
    for k in ("t_s", "gamma_rad", "gamma_ref_rad", "elevator_cmd_rad", "d_true", "d_hat",
              "p_hat", "z", "y"):
        assert np.array_equal(r1.arrays[k], d[k]), k


def test_arguments_from_scenario_paper_calm():
    sc = _calm()
    kw = arguments_from_scenario(sc)
    assert kw["gamma_cmd"] == ((0.0, math.radians(3.0)), (20.0, math.radians(5.0)))
    assert (kw["fault_time_s"], kw["fault_effectiveness"], kw["fault_bias_rad"]) == (20.0, 0.7, 0.07)
    assert kw["start"] == "trim" and kw["config"].prefilter == "first_order"
    assert kw["t_end_s"] == 40.0


def test_forward_euler_filters_chatter_in_the_loop():
    """Stiffness in the loop: the same 100 Hz controller with filters (37), (44) advanced by
    forward Euler instead of implicit Euler (dt h'(0) = 10.1 and 100.1, outside forward
    Euler's stability interval (0, 2]). Over 5-10 s (settled, pre-fault) the elevator
    command bangs between about +-400 deg, reversing at every tick, while gamma stays
    within 0.07 deg of the reference (the plant averages the bang-bang): TV 78900 deg/s
    against 0.001 deg/s for the implicit law, which holds de at its trim -7.8 deg.
    Asserted: TV ratio > 100, |de| > 100 deg vs < 10 deg, > 90 % reversals, |e1| < 0.5 deg."""
    from ftcbed.controller.base import Reference
    from ftcbed.controller.model import ModelParams
    from ftcbed.controller.proposed import ProposedController
    from ftcbed.fdm.ideal import IdealPlant
    from ftcbed.fdm.plant import CALM, InitialCondition

    def fly(forward_euler):
        plant = IdealPlant(sim_rate_hz=1000.0)
        obs = plant.reset(InitialCondition(), 0)
        cfg = ProposedConfig(filter_method="forward_euler" if forward_euler else "implicit_euler")
        ctrl = ProposedController(ModelParams.from_airframe(plant.af), cfg, 0.01)
        de, e1 = [], []
        for k in range(1001):
            cmd = ctrl.update(k / 100.0, obs, Reference(math.radians(3.0), 25.0))
            de.append(cmd.elevator_cmd_rad)
            e1.append(obs.gamma_rad - ctrl.diagnostics.gamma_ref_rad)
            for j in range(10):
                obs = plant.step(cmd, CALM) if j == 9 else (plant.advance(cmd, CALM) or obs)
        return np.degrees(de), np.degrees(e1)

    de_ie, e_ie = fly(False)
    de_fe, e_fe = fly(True)
    late = slice(500, None)
    tv_ie = np.abs(np.diff(de_ie[late])).sum() / 5.0
    tv_fe = np.abs(np.diff(de_fe[late])).sum() / 5.0
    assert tv_fe > 100.0 * max(tv_ie, 1.0)
    assert np.max(np.abs(de_fe[late])) > 100.0 and np.max(np.abs(de_ie[late])) < 10.0
    reversals = np.mean(np.diff(np.sign(np.diff(de_fe[late]))) != 0)
    assert reversals > 0.9
    assert np.max(np.abs(e_fe[late])) < 0.5  # it "works" on gamma only by bang-bang
