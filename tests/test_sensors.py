"""The sensor layer (fdm/sensors.py) against its specification, and the observer-input
option (controller/backstepping.py, controller/actuator_model.py).

Statistics are checked against independent estimators written here (sample sigma, Welch
PSD from scipy, overlapping Allan deviation), with the tolerance stated next to the
measured value; the deterministic parts (delay, quantisation, sample and hold, lag, fault
schedule) exactly or to rounding.
"""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy import signal as sps

from ftcbed.controller.actuator_model import ActuatorParams
from ftcbed.fdm.plant import Observation
from ftcbed.fdm.sensors import SIGNALS, SensorsConfig, SensorSpec, SensorSuite, SensorFaultEvent
from ftcbed.cli.main import main
from ftcbed import fly
from ftcbed.scenario.schema import load_scenario, scenario_from_text
from law_parts import Actuator

ROOT = Path(__file__).resolve().parent.parent
DT = 0.01          # 100 Hz control
TRUTH = Observation(t_s=0.0, gamma_rad=0.0, alpha_rad=0.0, q_rad_s=0.0, theta_rad=0.0,
                    airspeed_mps=25.0, altitude_m=1000.0, north_m=0.0, rho_kgm3=1.1,
                    elevator_rad=0.0, throttle=0.5, groundspeed_mps=25.0, climb_rate_mps=0.0)


def series(cfg: SensorsConfig, signal: str, truth, seed: int = 1, dt: float = DT) -> np.ndarray:
    """Measure `signal` for each value of `truth` (one per control tick)."""
    suite = SensorSuite(cfg, seed, dt)
    out = np.empty(len(truth))
    for k, x in enumerate(truth):
        o = replace(TRUTH, t_s=k * dt, **{signal: float(x)})
        out[k] = getattr(suite.measure(k * dt, o), signal)
    return out


def q_only(**kw) -> SensorsConfig:
    return SensorsConfig(q_rad_s=SensorSpec(**kw))


def adev(x: np.ndarray, m: int) -> float:
    """Overlapping Allan deviation of rate samples x at tau = m samples."""
    c = np.concatenate([[0.0], np.cumsum(x)])
    avg = (c[m:] - c[:-m]) / m
    d = avg[m:] - avg[:-m]
    return float(np.sqrt(0.5 * np.mean(d * d)))


# ------------------------------------------------------------------ noise statistics

def test_white_noise_sigma_and_psd_match_the_density():
    """noise_density ND (one-sided, unit/sqrt(Hz)) at 100 Hz: per-sample sigma ND sqrt(50 Hz)
    and a flat one-sided PSD of ND^2. N = 2^16 samples: the sigma estimate's relative
    standard error is 1/sqrt(2N) = 0.4 %, tolerance 1.5 %; Welch with 256-point segments
    averages ~250 segments (6 % per bin), the mean over the 127 bins is within ~1 %,
    tolerance 3 %."""
    nd = math.radians(0.008)
    x = series(q_only(noise_density=nd), "q_rad_s", np.zeros(2 ** 15))
    sigma = nd * math.sqrt(50.0)
    assert np.std(x) == pytest.approx(sigma, rel=0.015), (np.std(x), sigma)
    assert abs(np.mean(x)) < 4 * sigma / math.sqrt(x.size)
    f, pxx = sps.welch(x, fs=100.0, nperseg=256)
    level = np.mean(pxx[1:-1])
    assert level == pytest.approx(nd ** 2, rel=0.03), (level, nd ** 2)
    # white: no trend across the band (low half vs high half within 10 %)
    n = len(pxx) // 2
    assert np.mean(pxx[1:n]) == pytest.approx(np.mean(pxx[n:-1]), rel=0.10)
    # and Allan slope -1/2 for white noise: adev(10 tau)/adev(tau) = 10^-0.5 within 10 %
    assert adev(x, 100) / adev(x, 10) == pytest.approx(10 ** -0.5, rel=0.10)


def test_noise_sigma_at_a_lower_rate_follows_the_sample_rate():
    """A 10 Hz sensor with a density: sigma = ND sqrt(5 Hz) per sample (held 10 ticks)."""
    nd = 0.01
    x = series(q_only(noise_density=nd, rate_hz=10.0), "q_rad_s", np.zeros(10 * 4000))
    samples = x[::10]                   # 4000 samples: sigma's standard error 1.1 %
    assert np.std(samples) == pytest.approx(nd * math.sqrt(5.0), rel=0.05)
    assert np.all(x.reshape(-1, 10) == samples[:, None])      # held in between


def test_random_walk_allan_slope_and_level():
    """A bias random walk K (unit/sqrt(s)): Allan deviation K sqrt(tau/3), slope +1/2.
    One realisation of 2^15 ticks (328 s) at 100 Hz, tau = 0.2 s and 2 s. Tolerance:
    level 20 %, slope 0.5 +- 0.1 (measured: see the assertion messages)."""
    k = 1e-3
    x = series(q_only(random_walk=k), "q_rad_s", np.zeros(2 ** 15), seed=3)
    a1, a10 = adev(x, 20), adev(x, 200)
    assert a1 == pytest.approx(k * math.sqrt(0.2 / 3.0), rel=0.20), a1
    slope = math.log10(a10 / a1)
    assert slope == pytest.approx(0.5, abs=0.1), slope


def test_random_walk_variance_grows_linearly_over_seeds():
    """Var w(t) = K^2 t across independent seeds: 300 seeds, t = 1 s; the variance
    estimate's relative standard error is sqrt(2/300) = 8 %, tolerance 25 %."""
    k = 2e-3
    ends = [series(q_only(random_walk=k), "q_rad_s", np.zeros(101), seed=s)[-1]
            for s in range(300)]
    assert np.var(ends) == pytest.approx(k * k * 1.0, rel=0.25), np.var(ends)


def test_turn_on_bias_is_constant_within_a_run_and_spread_over_seeds():
    b = [series(q_only(bias_sigma=0.01, bias=0.002), "q_rad_s", np.zeros(50), seed=s)
         for s in range(400)]
    assert all(np.ptp(r) == 0.0 for r in b)
    first = np.array([r[0] for r in b])
    assert np.mean(first) == pytest.approx(0.002, abs=4 * 0.01 / 20)
    assert np.std(first) == pytest.approx(0.01, rel=0.15)


# ------------------------------------------------------------------ exact parts

def test_delay_is_exact_in_ticks():
    truth = np.arange(50, dtype=float)
    for d in (0, 1, 3, 17):
        y = series(q_only(delay_ticks=d), "q_rad_s", truth)
        want = np.concatenate([np.zeros(min(d, 50)), truth[:50 - d]])
        np.testing.assert_array_equal(y, want)


def test_quantisation_is_exact():
    r = 0.0017
    truth = np.linspace(-0.3, 0.3, 5001)
    y = series(q_only(resolution=r), "q_rad_s", truth)
    np.testing.assert_array_equal(y, r * np.round(truth / r))
    assert np.max(np.abs(y - truth)) <= r / 2 + 1e-15
    steps = np.unique(np.round(np.diff(y) / r, 9))
    assert set(steps) <= {0.0, 1.0}


def test_sample_and_hold_at_the_stated_rate():
    truth = np.arange(100, dtype=float) * 0.1
    y = series(q_only(rate_hz=20.0), "q_rad_s", truth)       # every 5 ticks
    np.testing.assert_array_equal(y, truth[(np.arange(100) // 5) * 5])
    changes = np.nonzero(np.diff(y))[0] + 1
    assert set(changes % 5) == {0}


def test_first_order_lag_step_response_is_exact():
    tau = 0.05
    y = series(q_only(lag_s=tau), "q_rad_s", np.r_[0.0, np.ones(60)])
    k = np.arange(61)
    np.testing.assert_allclose(y, 1.0 - np.exp(-k * DT / tau), rtol=0, atol=1e-12)


def test_dropouts_hold_the_previous_sample_at_the_stated_rate():
    """dropout_prob 0.3: measured fraction of held samples over 20000 ticks of a ramp
    (every sample new unless dropped): 0.3 +- 0.015 (5 sigma = 0.016)."""
    truth = np.arange(20000, dtype=float)
    y = series(q_only(dropout_prob=0.3), "q_rad_s", truth)
    held = np.mean(np.diff(y) == 0.0)
    assert held == pytest.approx(0.3, abs=0.015), held
    assert np.all(y <= truth) and np.all(np.isin(y, truth))


def test_gnss_gamma_noise_is_velocity_noise_over_speed():
    """gamma from GNSS velocity (sigma_v per axis at V = 25 m/s in level flight): the
    gamma error has sigma ~ sigma_v / V (small-angle), within 3 % over 20000 samples."""
    cfg = SensorsConfig(gamma_rad=SensorSpec(source="gnss_velocity", velocity_sigma_mps=0.05))
    y = series(cfg, "gamma_rad", np.zeros(20000))
    assert np.std(y) == pytest.approx(0.05 / 25.0, rel=0.03)


# ------------------------------------------------------------------ sensor faults

def test_sensor_faults_follow_their_schedule():
    truth = np.sin(np.arange(1000) * 0.01)
    t = np.arange(1000) * DT
    f = lambda **kw: SensorsConfig(q_rad_s=SensorSpec(enabled=True),  # noqa: E731
                                   faults=(SensorFaultEvent(sensor="q_rad_s", **kw),))
    y = series(f(kind="bias", start_s=2.0, end_s=5.0, magnitude=0.01), "q_rad_s", truth)
    on = (t >= 2.0 - 1e-9) & (t < 5.0 - 1e-9)
    np.testing.assert_allclose(y - truth, np.where(on, 0.01, 0.0), atol=1e-15)
    y = series(f(kind="drift", start_s=3.0, magnitude=0.002), "q_rad_s", truth)
    np.testing.assert_allclose(y - truth, np.where(t >= 3.0 - 1e-9, 0.002 * (t - 3.0), 0.0),
                               atol=1e-12)
    y = series(f(kind="stuck", start_s=4.0, end_s=6.0), "q_rad_s", truth)
    k4 = 400
    np.testing.assert_array_equal(y[k4:600], truth[k4 - 1])          # the last sample before
    np.testing.assert_array_equal(y[600:], truth[600:])
    y = series(f(kind="loss", start_s=4.0, mode="nan"), "q_rad_s", truth)
    assert np.all(np.isnan(y[k4:])) and np.all(np.isfinite(y[:k4]))
    y = series(f(kind="loss", start_s=4.0, end_s=5.0), "q_rad_s", truth)   # stale (default)
    np.testing.assert_array_equal(y[k4:500], truth[k4 - 1])
    y = series(f(kind="noise", start_s=2.0, end_s=8.0, magnitude=0.02), "q_rad_s", np.zeros(1000))
    assert np.std(y[200:800]) == pytest.approx(0.02, rel=0.1) and not np.any(y[:200]) \
        and not np.any(y[800:])


# ------------------------------------------------------------------ streams and neutrality

def test_each_source_and_sensor_has_its_own_stream():
    """Turning dropouts, another sensor or a fault on does not change the noise drawn."""
    z = np.zeros(400)
    base = series(q_only(noise_sigma=0.01), "q_rad_s", z)
    with_alpha = SensorsConfig(q_rad_s=SensorSpec(noise_sigma=0.01),
                               alpha_rad=SensorSpec(noise_sigma=0.02, random_walk=0.01))
    np.testing.assert_array_equal(series(with_alpha, "q_rad_s", z), base)
    walk = series(q_only(noise_sigma=0.01, random_walk=1e-3), "q_rad_s", z)
    assert np.std(walk - base) > 0 and np.corrcoef(walk, base)[0, 1] > 0.9
    assert not np.array_equal(series(q_only(noise_sigma=0.01), "q_rad_s", z, seed=2), base)


def test_sensors_and_sources_are_independent():
    """Two sensors with the same spec, and one sensor's white noise against its turn-on
    and random-walk draws, are uncorrelated: |r| < 0.08 over 4000 samples (5 sigma)."""
    spec = SensorSpec(noise_sigma=0.01)
    suite = SensorSuite(SensorsConfig(q_rad_s=spec, alpha_rad=spec,
                                      theta_rad=SensorSpec(random_walk=0.01)), 11, DT)
    rows = np.array([[getattr(suite.measure(k * DT, TRUTH), s) for s in
                      ("q_rad_s", "alpha_rad", "theta_rad")] for k in range(4001)])
    assert abs(np.corrcoef(rows[:, 0], rows[:, 1])[0, 1]) < 0.08
    walk_steps = np.diff(rows[:, 2])
    assert abs(np.corrcoef(rows[1:, 0], walk_steps)[0, 1]) < 0.08


def test_a_registered_preset_is_selectable_and_checked():
    from ftcbed.fdm.sensors import PRESETS, register_preset
    register_preset("test-gyro-only", {"q_rad_s": {"noise_sigma": 0.01}})
    try:
        sc = scenario_from_text("name: s\nduration_s: 10.0\nsensors: {preset: test-gyro-only}")
        assert sc.sensors.sensed() == ("q_rad_s",)
        with pytest.raises(ValueError, match="already registered"):
            register_preset("test-gyro-only", {})
        with pytest.raises(ValueError, match="q_rad_s.noise_sigma"):
            register_preset("test-bad", {"q_rad_s": {"noise_sigma": -1.0}})
        with pytest.raises(ValueError, match="not a sensed signal"):
            register_preset("test-bad", {"pitch": {}})
    finally:
        PRESETS.pop("test-gyro-only", None)


def test_reset_replays_the_same_realisation():
    suite = SensorSuite(SensorsConfig(preset="adis16470_m8"), 7, DT)
    a = [suite.measure(k * DT, TRUTH).q_rad_s for k in range(200)]
    suite.reset()
    b = [suite.measure(k * DT, TRUTH).q_rad_s for k in range(200)]
    assert a == b


def short(name: str, *sets: str, seed: int | None = None):
    return load_scenario(ROOT / "scenarios" / f"{name}.yaml", ("duration_s=24",) + sets, seed=seed)


def test_perfect_sensors_are_neutral_and_add_only_measured_columns():
    """The 'perfect' preset (every sensor on, no error) flies bit for bit like no sensors;
    its measured columns equal the truth."""
    a = fly(short("paper-case14"), plant="ideal").arrays
    b = fly(short("paper-case14", "sensors.preset=perfect"), plant="ideal").arrays
    assert set(b) - set(a) == {f"meas_{s}" for s in SIGNALS}
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    for s in SIGNALS:
        np.testing.assert_array_equal(b[f"meas_{s}"], b[s])


def test_sensors_never_change_the_wind_and_metrics_stay_on_the_truth():
    a = fly(short("paper-case14"), plant="ideal").arrays
    b = fly(short("paper-case14", "sensors.preset=adis16470_m8"), plant="ideal").arrays
    for k in ("wind_ned_mps", "gust_pqr_rad_s", "paper_delta", "paper_wind_mps"):
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    assert not np.array_equal(a["gamma_rad"], b["gamma_rad"])       # the flight differs
    assert not np.array_equal(b["meas_gamma_rad"], b["gamma_rad"])   # truth kept apart
    err = b["meas_q_rad_s"] - b["q_rad_s"]
    assert 0.0 < np.std(err) < math.radians(0.2)


def test_a_nan_measurement_ends_the_flight_diverged_at_that_tick():
    """loss with mode nan: what the controller then gets is NaN; the laws have no validity
    logic, so the command is NaN and the loop ends 'diverged' at the loss onset (6 s)."""
    sc = short("paper-case14", "sensors.q_rad_s.enabled=true",
               "sensors.faults=[{sensor: q_rad_s, kind: loss, start_s: 6.0, mode: nan}]")
    r = fly(sc, plant="ideal")
    assert r.exit_status.value == "diverged"
    assert r.meta["exit_time_s"] == pytest.approx(6.0)
    assert np.isnan(r["meas_q_rad_s"][-1]) and np.all(np.isfinite(r["q_rad_s"]))


def test_a_sensor_fault_opens_the_post_fault_window():
    from ftcbed.flight.metrics import compute_metrics
    sc = short("paper-case14", "faults=[]", "sensors.preset=perfect",
               "sensors.faults=[{sensor: q_rad_s, kind: bias, start_s: 8.0, magnitude: 0.01}]")
    r = fly(sc, plant="ideal")
    m = compute_metrics(r.arrays, r.meta)
    assert m["windows"]["post_fault"]["t_start_s"] == pytest.approx(8.0)
    assert m["windows"]["event_0"]["label"] == "sensor q_rad_s bias 0.01"
    assert m["windows"]["event_0"]["fault_indices"] == ["sensors.faults.0"]


# ------------------------------------------------------------------ configuration

SENSOR_SCENARIOS = sorted(p for p in (ROOT / "scenarios").glob("sensor-*.yaml"))


def test_sensor_scenarios_exist():
    assert len(SENSOR_SCENARIOS) >= 3


@pytest.mark.parametrize("path", SENSOR_SCENARIOS, ids=lambda p: p.name)
def test_sensor_scenarios_validate_and_fly(path, tmp_path, capsys):
    assert main(["validate", str(path)]) == 0
    rc = main(["run", str(path), "--out", str(tmp_path / "o"),
               "--no-figures"])
    assert rc == 0, capsys.readouterr().err
    from ftcbed.flight.record import load_record
    arrays, meta = load_record(tmp_path / "o" / "record.npz")
    assert meta["sensed_signals"] and all(f"meas_{s}" in arrays for s in meta["sensed_signals"])


@pytest.mark.parametrize("text, line, words", [
    ("sensors:\n  q_rad_s:\n    noise_sigmaa: 0.1\n", 5, ["sensors.q_rad_s.noise_sigmaa",
                                                          "unknown key", "noise_sigma"]),
    ("sensors:\n  preset: adis16470_ims\n", 4, ["sensors.preset", "did you mean 'adis16470_ins'"]),
    ("sensors:\n  alpha_rad: {bias: 2.0}\n", 4, ["sensors.alpha_rad.bias", "degrees"]),
    ("sensors:\n  gamma_rad: {rate_hz: 30.0}\n", 4, ["sensors.gamma_rad.rate_hz", "divide"]),
    ("sensors:\n  q_rad_s: {source: gnss_velocity}\n", 4, ["q_rad_s.source", "only for gamma_rad"]),
    ("sensors:\n  faults:\n    - {sensor: q_rad_s, kind: stuck, start_s: 2.0}\n", 5,
     ["sensors.faults.0.sensor", "not sensed"]),
    ("sensors:\n  preset: perfect\n  faults:\n    - {sensor: q_rad_s, kind: bias, start_s: 2.0}\n",
     6, ["sensors.faults.0.magnitude", "required"]),
    ("sensors:\n  preset: perfect\n  faults:\n    - {sensor: q_rad_s, kind: stuck, start_s: 2.0}\n"
     "    - {sensor: q_rad_s, kind: bias, start_s: 3.0, magnitude: 0.1}\n", 7,
     ["sensors.faults.1", "frozen"]),
    ("sensors:\n  preset: perfect\n  faults:\n    - {sensor: q_rad_s, kind: loss, start_s: 20.0}\n",
     6, ["sensors.faults.0.start_s", "run ends"]),
    ("sensors:\n  gamma_rad: {markov_sigma: 0.001}\n", 4, ["gamma_rad.markov_tau_s", "required"]),
    ("controller: {name: pid, observer_input: surface_sensor}\n", 3, ["observer_input", "pid"]),
])
def test_bad_sensor_keys_exit_2_with_file_and_line(text, line, words, tmp_path, capsys):
    f = tmp_path / "s.yaml"
    f.write_text("name: s\nduration_s: 10.0\n" + text)
    rc = main(["validate", str(f)])
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err, err
    last = err.strip().splitlines()[-1]
    assert f"{f}:{line}: " in last and all(w in last for w in words), last


# ------------------------------------------------------------------ observer input

def test_actuator_model_rate_limit_and_lag():
    """Rate-limited step: the position moves at exactly the rate limit (lag tau -> 0);
    a small step with a slow lag follows 1 - exp(-t/tau) to the sub-step discretisation
    (exact exponential per sub-step: agreement to 1e-12)."""
    m = Actuator(ActuatorParams(0.0, 2.0, -0.5, 0.5, substeps=10))
    m.start(0.0)
    p = [m.step(0.4, 0.01) for _ in range(30)]
    np.testing.assert_allclose(p[:19], 0.02 * np.arange(1, 20), atol=1e-12)
    assert p[-1] == pytest.approx(0.4, abs=1e-12)
    m = Actuator(ActuatorParams(0.05, 100.0, -0.5, 0.5, substeps=10))
    m.start(0.0)
    p = np.array([m.step(0.01, 0.01) for _ in range(20)])
    np.testing.assert_allclose(p, 0.01 * (1 - np.exp(-np.arange(1, 21) * 0.01 / 0.05)), atol=1e-12)
    m.start(0.0)
    assert max(m.step(2.0, 0.01) for _ in range(100)) == 0.5         # travel


@pytest.mark.parametrize("substeps", [1, 3, 10])
def test_actuator_model_lag_is_exact_whatever_the_substeps(substeps):
    """Each sub-step applies the lag's exact factor exp(-h/tau), so where the rate limit does
    not bind the position at the end of each period is 1 - exp(-t/tau) of the step for any
    number of sub-steps (tau 0.05 s, dt 10 ms, a 0.01 rad step: to 1e-12)."""
    m = Actuator(ActuatorParams(0.05, 100.0, -0.5, 0.5, substeps=substeps))
    m.start(0.0)
    p = np.array([m.step(0.01, 0.01) for _ in range(20)])
    np.testing.assert_allclose(p, 0.01 * (1 - np.exp(-np.arange(1, 21) * 0.01 / 0.05)), atol=1e-12)


@pytest.mark.parametrize("tau, rate, lo, hi, n, bad", [
    (-1e-9, 1.0, -0.4, 0.4, 10, "tau_s"), (0.05, 0.0, -0.4, 0.4, 10, "rate_max_rad_s"),
    (0.05, 1.0, 0.4, 0.4, 10, "max_rad"), (0.05, 1.0, 0.4, -0.4, 10, "max_rad"),
    (0.05, 1.0, -0.4, 0.4, 0, "substeps"), (math.nan, 1.0, -0.4, 0.4, 10, "tau_s"),
    (0.05, math.inf, -0.4, 0.4, 10, "rate_max_rad_s"), (0.05, 1.0, -0.4, math.nan, 10, "max_rad")])
def test_actuator_model_numbers_are_checked_at_their_bounds(tau, rate, lo, hi, n, bad):
    """ActuatorParams: tau >= 0 (0 = no lag), rate > 0, min < max (an empty travel is
    refused), substeps >= 1, all finite; an error names the field. The bounds themselves:
    tau 0, one sub-step and any rate above 0 are accepted."""
    with pytest.raises(ValueError, match=bad):
        ActuatorParams(tau, rate, lo, hi, substeps=n)
    ActuatorParams(0.0, 1e-9, -1e-9, 1e-9, substeps=1)


@pytest.mark.parametrize("law", ["proposed", "fractional"])
def test_applied_surface_input_stops_the_stuck_elevator_wind_up(law):
    """stuck-elevator.yaml on JSBSim (stuck from 10 s, 30 s): with the commanded elevator
    in the observer the command winds up (measured: proposed 196 deg, fractional 3130
    deg); fed the applied surface it stays at the travel's scale (29.8 and 11.8 deg;
    bound 45 deg, the wind-up bound 90 deg)."""
    res = {}
    for oi in ("command", "surface_sensor"):
        sc = load_scenario(ROOT / "scenarios" / "stuck-elevator.yaml",
                           (f"controller.name={law}", f"controller.observer_input={oi}"))
        a = fly(sc, plant="jsbsim").arrays
        res[oi] = float(np.degrees(np.max(np.abs(a["elevator_cmd_rad"]))))
    assert res["command"] > 90.0, res
    assert res["surface_sensor"] < 45.0, res


def test_command_input_is_the_default_and_unchanged():
    sets = ("duration_s=21", "faults=[]")
    sc = load_scenario(ROOT / "scenarios" / "paper-calm.yaml", sets)
    assert sc.controller.observer_input == "command"
    a = fly(sc, plant="ideal").arrays
    b = fly(load_scenario(ROOT / "scenarios" / "paper-calm.yaml",
                          sets + ("controller.observer_input=command",)), plant="ideal").arrays
    np.testing.assert_array_equal(a["elevator_cmd_rad"], b["elevator_cmd_rad"])


@pytest.mark.parametrize("signal", ["gamma_rad", "alpha_rad", "theta_rad", "elevator_rad"])
def test_an_angle_in_degrees_is_caught_on_every_angle_signal(signal):
    """Every angle signal (gamma, alpha, theta, the elevator) refuses a noise, bias or bias
    sigma over 0.5 rad (29 deg) and a sensor fault's bias or noise over it, with the degree
    hint; the same numbers on a non-angle signal (q, m/s) are accepted."""
    for key in ("noise_sigma", "bias", "bias_sigma"):
        with pytest.raises(ValueError, match=f"{signal}.{key}: 2 rad .*degrees"):
            SensorsConfig(**{signal: SensorSpec(**{key: 2.0})})
        SensorsConfig(**{signal: SensorSpec(**{key: 0.4})})
    for kind in ("bias", "noise"):
        with pytest.raises(ValueError, match="is it in degrees"):
            SensorFaultEvent(sensor=signal, kind=kind, start_s=1.0, magnitude=2.0)
        SensorFaultEvent(sensor="q_rad_s", kind=kind, start_s=1.0, magnitude=2.0)
    SensorsConfig(airspeed_mps=SensorSpec(bias=2.0))


def test_a_gnss_gamma_without_a_velocity_sigma_is_the_truth():
    """source gnss_velocity with no velocity_sigma_mps: the velocity is perfect (sigma 0, the
    model's default), so the measured gamma is the true one, sample for sample."""
    cfg = SensorsConfig(gamma_rad=SensorSpec(source="gnss_velocity"))
    assert cfg.models()["gamma_rad"].velocity_sigma_mps == 0.0
    truth = np.linspace(-0.1, 0.1, 200)
    assert np.array_equal(series(cfg, "gamma_rad", truth), truth)


def test_overlapping_sensor_faults_of_different_kinds_add():
    """A drift, a bias and a noise fault in force together on one sensor add (listed in
    that order: a fault later in the list never replaces an earlier one's error)."""
    t = np.arange(600) * DT
    faults = (SensorFaultEvent(sensor="q_rad_s", kind="drift", start_s=1.0, magnitude=0.002),
              SensorFaultEvent(sensor="q_rad_s", kind="bias", start_s=2.0, magnitude=0.01),
              SensorFaultEvent(sensor="q_rad_s", kind="noise", start_s=4.0, magnitude=1e-3))
    y = series(SensorsConfig(q_rad_s=SensorSpec(enabled=True), faults=faults), "q_rad_s",
               np.zeros(600))
    want = np.where(t >= 1.0 - 1e-9, 0.002 * (t - 1.0), 0.0) + np.where(t >= 2.0 - 1e-9, 0.01, 0.0)
    np.testing.assert_allclose(y[:400], want[:400], atol=1e-12)
    resid = y[400:] - want[400:]
    assert np.std(resid) == pytest.approx(1e-3, rel=0.25)
    assert abs(np.mean(resid)) < 4 * 1e-3 / math.sqrt(200)


def test_gauss_markov_error_has_its_sigma_and_correlation_time():
    """First-order Gauss-Markov error (sigma 0.01, tau 0.5 s, sampled every 10 ms), started
    stationary: over 64 seeds x 2000 ticks its std is sigma (within 3 %) from the first
    tick, and its lag-k autocorrelation exp(-k dt / tau) (k = 10, 50: 0.819, 0.368,
    within 0.03)."""
    sigma, tau = 0.01, 0.5
    cfg = SensorsConfig(q_rad_s=SensorSpec(markov_sigma=sigma, markov_tau_s=tau))
    runs = np.array([series(cfg, "q_rad_s", np.zeros(2000), seed=s) for s in range(64)])
    assert np.std(runs[:, 0]) == pytest.approx(sigma, rel=0.25)      # 64 draws at t = 0
    assert np.std(runs) == pytest.approx(sigma, rel=0.03)
    for k in (10, 50):
        r = np.mean(runs[:, :-k] * runs[:, k:]) / np.mean(runs * runs)
        assert r == pytest.approx(math.exp(-k * DT / tau), abs=0.03)

