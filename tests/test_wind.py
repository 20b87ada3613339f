"""Wind fields (fdm/wind.py) and the Dryden model (fdm/dryden.py).

Every tolerance states its reason. Statistical tolerances are >= 3.5 standard errors
of the estimator (formula given), with fixed seeds, so the tests are deterministic and
would still pass for almost any seed.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, signal

from ftcbed.fdm import dryden
from ftcbed.fdm.plant import WindSample
from ftcbed.fdm.wind import (PRESETS, DiscreteGust, Paper56Config, Paper56Signal, ReplayWind,
                      ShearConfig, SineTerm, SteadyWind, TurbulenceConfig, WindConfig,
                      build_wind_field)

FT = 0.3048
V = 25.0          # the project's nominal airspeed
B = 2.8956        # Aerosonde wingspan (aircraft/aerosonde/aerosonde.xml)


def turb_field(*, altitude_m, rate_hz=200.0, duration_s=60.0, seed=1, q=False,
               intensity="moderate", form="mil-f-8785c", airspeed_mps=V, **kw):
    cfg = WindConfig(model="physical", turbulence=TurbulenceConfig(
        intensity=intensity, rate_hz=rate_hz, pitch_rate_gust=q, form=form,
        wingspan_m=B if q else None), **kw)
    return build_wind_field(cfg, seed=seed, duration_s=duration_s, airspeed_mps=airspeed_mps,
                            altitude_m=altitude_m)


def grid_uvwq(wf):
    """The generator's grid values (the realisation itself)."""
    u, v, w = (wf.grid_values(f"turbulence_uvw_{c}_mps") for c in "uvw")
    q = wf.grid_values("q_g_rad_s") if "q" in wf._grid.segment(0) else None
    return u, v, w, q


# ------------------------------------------------------------------ configuration

def test_config_defaults_and_validation_messages_start_with_field_name():
    assert WindConfig().model == "none"
    cases = [
        (lambda: SteadyWind(speed_mps=-1.0), "speed_mps:"),
        (lambda: TurbulenceConfig(), "w20_mps:"),
        (lambda: TurbulenceConfig(intensity="light", severity=3), "intensity:"),
        (lambda: TurbulenceConfig(w20_mps=5.0, severity=9), "severity:"),
        (lambda: TurbulenceConfig(intensity="light", rate_hz=0.0), "rate_hz:"),
        (lambda: DiscreteGust(start_s=1.0, amplitude_mps=2.0), "length_m:"),
        (lambda: DiscreteGust(start_s=1.0, amplitude_mps=2.0, length_m=5.0, duration_s=1.0),
         "length_m:"),
        (lambda: WindConfig(model="none", steady=SteadyWind(3.0)), "model:"),
        (lambda: WindConfig(model="paper56"), "paper56:"),
        (lambda: Paper56Signal(turbulence=TurbulenceConfig(intensity="light",
                                                           source="jsbsim_milspec")),
         "turbulence:"),
        (lambda: ShearConfig(reference_height_m=0.0), "reference_height_m:"),
    ]
    for make, head in cases:
        with pytest.raises(ValueError) as e:
            make()
        assert str(e.value).startswith(head), (head, str(e.value))


def test_yaml_loader_maps_config_one_to_one():
    from ftcbed.scenario.config import from_data, parse_yaml
    text = """
model: physical
steady: {speed_mps: 5.0, from_deg: 270.0, vertical_mps: 0.0}
shear: {kind: power_law, exponent: 0.14}
turbulence: {source: dryden, intensity: severe, rate_hz: 200.0, pitch_rate_gust: true,
             wingspan_m: 2.8956}
gusts:
  - {start_s: 10.0, length_m: 50.0, amplitude_mps: -3.0, axis: w}
  - {start_s: 20.0, duration_s: 1.5, amplitude_mps: 2.0, axis: north, shape: ramp}
"""
    data, tree = parse_yaml(text, "wind.yaml")
    cfg = from_data(WindConfig, data, tree)
    assert cfg.turbulence.resolved == PRESETS["severe"]
    assert cfg.gusts[1].shape == "ramp" and cfg.shear.exponent == 0.14
    data, tree = parse_yaml("model: paper56\npaper56:\n  horizontal:\n    sines:\n"
                            "      - {amplitude_mps: 0.5, frequency_hz: 0.2}\n", "p.yaml")
    cfg = from_data(WindConfig, data, tree)
    assert cfg.paper56.horizontal.sines[0].frequency_hz == 0.2


# ------------------------------------------------------------------ spec parameters

def test_parameters_follow_mil_f_8785c_formulas():
    w20, sev = PRESETS["moderate"]
    assert (w20, sev) == (50 * FT, 4) and PRESETS["light"] == (25 * FT, 3) \
        and PRESETS["severe"] == (75 * FT, 6)
    # low altitude, h = 100 m = 328.08 ft (hand evaluation of the spec formulas, in ft)
    h = 100.0 / FT
    k = 0.177 + 0.000823 * h
    p = dryden.dryden_parameters(100.0, w20, sev)
    assert p.regime == "low"
    assert math.isclose(p.sigma_w_mps, 0.1 * 50 * FT, rel_tol=1e-12)   # float rounding only
    assert math.isclose(p.sigma_u_mps, 0.1 * 50 / k ** 0.4 * FT, rel_tol=1e-12)
    assert p.sigma_v_mps == p.sigma_u_mps
    assert math.isclose(p.length_w_m, 100.0, rel_tol=1e-12)
    assert math.isclose(p.length_u_m, h / k ** 1.2 * FT, rel_tol=1e-12)
    # medium/high altitude, 1000 m = 3280.8 ft: L = 1750 ft, sigma from fig. 7 (row 4)
    p = dryden.dryden_parameters(1000.0, w20, sev)
    s_tab = 9.6 + (1000.0 / FT - 1750.0) / (3750.0 - 1750.0) * (10.6 - 9.6)
    assert p.regime == "medium_high"
    assert math.isclose(p.sigma_u_mps, s_tab * FT, rel_tol=1e-12)
    assert p.sigma_u_mps == p.sigma_v_mps == p.sigma_w_mps
    assert math.isclose(p.length_w_m, 1750 * FT, rel_tol=1e-12)
    # transition 1000-2000 ft: linear between the 1000 ft and 2000 ft values
    lo = dryden.dryden_parameters(1000 * FT, w20, sev)
    hi = dryden.dryden_parameters(2000 * FT, w20, sev)
    mid = dryden.dryden_parameters(1500 * FT, w20, sev)
    assert mid.regime == "transition"
    assert math.isclose(mid.sigma_w_mps, 0.5 * (lo.sigma_w_mps + hi.sigma_w_mps), rel_tol=1e-9)
    assert math.isclose(mid.length_u_m, 0.5 * (lo.length_u_m + hi.length_u_m), rel_tol=1e-9)
    # continuity at both ends (relative 1e-9: the interpolation fraction's rounding)
    for a, b in ((lo, dryden.dryden_parameters(1000 * FT * (1 + 1e-12), w20, sev)),
                 (hi, dryden.dryden_parameters(2000 * FT * (1 - 1e-12), w20, sev))):
        assert math.isclose(a.sigma_u_mps, b.sigma_u_mps, rel_tol=1e-9)
        assert math.isclose(a.length_w_m, b.length_w_m, rel_tol=1e-9)
    # MIL-HDBK-1797 nomenclature: L_u = 2 L_v = 2 L_w, the same spectral lengths
    p100 = dryden.dryden_parameters(100.0, w20, sev)
    q = dryden.dryden_parameters(100.0, w20, sev, "mil-hdbk-1797")
    assert q.length_w_m == p100.length_w_m / 2 and q.length_v_m == q.length_u_m / 2
    assert q.spectral_lengths_m == p100.spectral_lengths_m     # exact: halving is exact
    assert (q.sigma_u_mps, q.sigma_w_mps) == (p100.sigma_u_mps, p100.sigma_w_mps)


def test_sigma_q_closed_form_matches_quadrature():
    for sw, L, v, b in ((1.5, 533.4, 25.0, B), (1.0, 30.0, 60.0, 11.0), (2.0, 100.0, 25.0, 2.0)):
        num = math.sqrt(integrate.quad(lambda w: dryden.psd_q(w, sw, L, v, b), 0, np.inf,  # noqa: B023 (quad calls it at once)
                                       limit=2000)[0])
        # quad's own accuracy (~1e-10) dominates
        assert math.isclose(dryden.sigma_q_rad_s(sw, L, v, b), num, rel_tol=1e-8)
    # the spectra integrate to sigma^2 (normalisation check of psd_u / psd_vw)
    for f in (dryden.psd_u, dryden.psd_vw):
        assert math.isclose(integrate.quad(lambda w: f(w, 2.0, 300.0, 25.0), 0, np.inf,  # noqa: B023 (quad calls it at once)
                                           limit=500)[0], 4.0, rel_tol=1e-7)


# ------------------------------------------------------------------ discretisation

def test_exact_discretisation_matches_continuous_moments():
    """Phi = expm(A h) and Qd = integral e^{As} B B^T e^{A^T s} ds (closed forms for the
    first-order u filter; stationarity P = Phi P Phi^T + Qd for the cascades)."""
    a, h = 0.37, 0.005
    A, Bm, C = dryden.u_system(1.0, 1.0 / a, 1.0)
    Phi, Qd = dryden.discretise(A, Bm, h)
    assert math.isclose(Phi[0, 0], math.exp(-a * h), rel_tol=1e-14)
    assert math.isclose(Qd[0, 0], 1.0 - math.exp(-2 * a * h), rel_tol=1e-10)
    A, Bm, C = dryden.vw_system(1.3, 40.0, V)
    A3, B3 = dryden.append_lag_of_derivative(A, Bm, C, -1.0 / V,
                                             dryden.q_time_constant_s(B, V))
    for AA, BB in ((A, Bm), (A3, B3)):
        Phi, Qd = dryden.discretise(AA, BB, h)
        P = dryden.stationary_covariance(AA, BB)
        # float rounding of expm / Lyapunov solvers (entries are O(1))
        np.testing.assert_allclose(Phi @ P @ Phi.T + Qd, P, rtol=1e-9, atol=1e-12)
    assert math.isclose(C @ dryden.stationary_covariance(A, Bm) @ C, 1.3 ** 2, rel_tol=1e-12)


def test_psd_matches_dryden_spectra():
    """Welch PSD of u, v, w, q_g from one 20000 s realisation (50 Hz grid, h = 100 m,
    moderate) against the analytic Dryden spectra, aliasing of the 50 Hz sampling
    included (P(f) = sum_k 2 pi Phi(2 pi |f + k fs|)).

    Band: 0.2 V/L .. 20 V/L for u, v, w (from the plateau to well into the roll-off),
    0.2 V/L_w .. 5/tau_q for q_g. Tolerances: a Welch estimate averaging K ~ 60
    Hann segments has a per-bin scatter of 4.34/sqrt(K) ~ 0.56 dB and a log bias of
    -4.34/K ~ -0.07 dB; the band mean (>= 190 bins) must be within 0.25 dB (> 5 SE)
    and each of 4 log-spaced sub-bands (>= 4 bins) within 1.0 dB (> 3.5 SE).
    """
    rate, dur, h = 50.0, 20000.0, 100.0
    wf = turb_field(altitude_m=h, rate_hz=rate, duration_s=dur, seed=7, q=True)
    u, v, w, q = grid_uvwq(wf)
    p = dryden.dryden_parameters(h, *PRESETS["moderate"])
    Lu, Lv, Lw = p.spectral_lengths_m
    tq = dryden.q_time_constant_s(B, V)
    cases = {
        "u": (u, lambda om: dryden.psd_u(om, p.sigma_u_mps, Lu, V), 0.2 * V / Lu, 20 * V / Lu),
        "v": (v, lambda om: dryden.psd_vw(om, p.sigma_v_mps, Lv, V), 0.2 * V / Lv, 20 * V / Lv),
        "w": (w, lambda om: dryden.psd_vw(om, p.sigma_w_mps, Lw, V), 0.2 * V / Lw, 20 * V / Lw),
        "q": (q, lambda om: dryden.psd_q(om, p.sigma_w_mps, Lw, V, B), 0.2 * V / Lw, 5 / tq),
    }
    report = {}
    for name, (x, phi, lo, hi) in cases.items():
        f, P = signal.welch(x, fs=rate, nperseg=2 ** 15)
        expected = sum(2 * np.pi * phi(np.abs(2 * np.pi * (f + k * rate))) for k in range(-30, 31))
        om = 2 * np.pi * f
        m = (om >= lo) & (om <= hi)
        r = 10 * np.log10(P[m] / expected[m])
        edges = np.geomspace(lo, hi, 5)
        sub = [r[(om[m] >= edges[i]) & (om[m] <= edges[i + 1])] for i in range(4)]
        assert min(len(s) for s in sub) >= 4
        report[name] = (round(float(r.mean()), 3), [round(float(s.mean()), 2) for s in sub])
        assert abs(r.mean()) < 0.25, (name, report[name])
        assert max(abs(s.mean()) for s in sub) < 1.0, (name, report[name])
    print("PSD log-ratio mean dB, sub-bands:", report)


@pytest.mark.parametrize("altitude_m", [100.0, 1000.0])
def test_sigma_within_5_percent_of_spec(altitude_m):
    """Realised rms of u, v, w (and q_g) against the spec at a low (100 m) and a
    medium/high (1000 m) altitude. The discretisation is exact at any step, so a 5 Hz
    grid over 100000 s is a valid sample. Standard error of sigma_hat for the slowest
    component (u, T = L_u/V <= 21.3 s): SE ~ sqrt(T / (2 T_total)) <= 1.03 %, so 5 %
    is > 4.8 SE."""
    wf = turb_field(altitude_m=altitude_m, rate_hz=5.0, duration_s=100000.0, seed=11, q=True)
    u, v, w, q = grid_uvwq(wf)
    p = dryden.dryden_parameters(altitude_m, *PRESETS["moderate"])
    sq = dryden.sigma_q_rad_s(p.sigma_w_mps, p.spectral_lengths_m[2], V, B)
    errs = {n: x.std() / s - 1.0 for n, x, s in (("u", u, p.sigma_u_mps), ("v", v, p.sigma_v_mps),
                                              ("w", w, p.sigma_w_mps))}
    print(f"h={altitude_m} m sigma errors:", {k: f"{100 * e:+.2f}%" for k, e in errs.items()})
    assert all(abs(e) < 0.05 for e in errs.values()), errs
    # q_g on a 5 Hz grid: its spectrum reaches 1/tau_q = 6.8 rad/s ~ 1.1 Hz; the
    # samples are exact, so their variance is still sigma_q^2 (SE ~ 1 %)
    assert abs(q.std() / sq - 1.0) < 0.05


def test_stationary_from_t0():
    """The filters start from a draw of their stationary distribution, not from 0:
    across 300 seeds, var(u(0))/sigma_u^2 ~ chi2_300/300 (SE 8.2 %): within 35 %."""
    vals = np.array([turb_field(altitude_m=100.0, duration_s=1.0, seed=s).sample(0.0).wind_ned_mps
                     for s in range(300)])
    p = dryden.dryden_parameters(100.0, *PRESETS["moderate"])
    for c, s in ((0, p.sigma_u_mps), (1, p.sigma_v_mps), (2, p.sigma_w_mps)):
        assert 0.65 < vals[:, c].var() / s ** 2 < 1.35


# ------------------------------------------------------------------ determinism

def test_same_seed_identical_different_seed_different():
    t = np.arange(0.0, 30.0, 0.001)
    a = turb_field(altitude_m=300.0, duration_s=30.0, seed=5, q=True).series(t)
    b = turb_field(altitude_m=300.0, duration_s=30.0, seed=5, q=True).series(t)
    c = turb_field(altitude_m=300.0, duration_s=30.0, seed=6, q=True).series(t)
    for k in ("wind_ned_mps", "gust_pqr_rad_s"):
        assert np.array_equal(a[k], b[k])
        assert not np.any(a[k][:, 2 if k == "wind_ned_mps" else 1] ==
                          c[k][:, 2 if k == "wind_ned_mps" else 1])


def test_realisation_independent_of_plant_step():
    """A plant at 120 Hz and one at 1000 Hz see bit-identical wind at their common
    times (t = n/40 s), when t is formed as step_index / sim_rate_hz; with
    t = index * (1/rate) the times differ by ulps and the wind by < 1e-12 m/s."""
    wf = turb_field(altitude_m=300.0, duration_s=20.0, seed=3, q=True,
                    gusts=(DiscreteGust(start_s=2.0, amplitude_mps=3.0, length_m=30.0),))
    wf2 = turb_field(altitude_m=300.0, duration_s=40.0, seed=3, q=True,
                     gusts=(DiscreteGust(start_s=2.0, amplitude_mps=3.0, length_m=30.0),))
    for n in range(0, 800):
        s120 = wf.sample((3 * n) / 120.0)
        s1000 = wf.sample((25 * n) / 1000.0)
        assert s120 == s1000
        # a longer duration extends the realisation, it does not change it
        assert wf2.sample((3 * n) / 120.0) == s120
        m = wf.sample((3 * n) * (1.0 / 120.0))
        assert max(abs(x - y) for x, y in zip(m.wind_ned_mps, s1000.wind_ned_mps)) < 1e-12
    # sample() is the series() (same arithmetic) and hits the grid values at grid times
    t = np.arange(0, 20.0, 1 / 1000.0)
    s = wf.series(t)
    for k in range(0, t.size, 37):
        x = wf.sample(float(t[k]))
        assert x.wind_ned_mps == tuple(s["wind_ned_mps"][k])
        assert x.gust_pqr_rad_s == tuple(s["gust_pqr_rad_s"][k])
    u, v, w, q = grid_uvwq(wf)
    assert wf.sample(7.0).wind_ned_mps[2] == w[1400] and wf.sample(7.0).gust_pqr_rad_s[1] == q[1400]


def test_adding_components_changes_no_other_bit():
    """q_g, the paper's Dryden terms and discrete gusts use their own sub-streams."""
    u0, v0, w0, _ = grid_uvwq(turb_field(altitude_m=300.0, seed=9))
    u1, v1, w1, q1 = grid_uvwq(turb_field(altitude_m=300.0, seed=9, q=True))
    assert np.array_equal(u0, u1) and np.array_equal(v0, v1) and np.array_equal(w0, w1)
    cfg = WindConfig(model="paper56", turbulence=TurbulenceConfig(intensity="moderate"),
                     paper56=Paper56Config(vertical=Paper56Signal(
                         turbulence=TurbulenceConfig(intensity="light"))))
    wp = build_wind_field(cfg, seed=9, duration_s=60.0, airspeed_mps=V, altitude_m=300.0)
    u2, v2, w2, _ = grid_uvwq(wp)
    assert np.array_equal(u0, u2) and np.array_equal(w0, w2)
    # MIL-HDBK-1797 nomenclature realises the very same field
    u3, v3, w3, _ = grid_uvwq(turb_field(altitude_m=300.0, seed=9, form="mil-hdbk-1797"))
    assert np.array_equal(v0, v3) and np.array_equal(w0, w3)


def test_turbulence_start_and_fade_in():
    """start_s/fade_in_s scale the same realisation: 0 before, 1-cos ramp, then equal."""
    full = turb_field(altitude_m=300.0, seed=8, q=True)
    cfg = WindConfig(model="physical", turbulence=TurbulenceConfig(
        intensity="moderate", pitch_rate_gust=True, wingspan_m=B, start_s=2.0, fade_in_s=4.0))
    faded = build_wind_field(cfg, seed=8, duration_s=60.0, airspeed_mps=V, altitude_m=300.0)
    assert faded.sample(1.0) == WindSample()
    a, b = full.sample(4.0), faded.sample(4.0)            # grid point, envelope 1/2
    assert b.wind_ned_mps == pytest.approx(tuple(0.5 * x for x in a.wind_ned_mps), rel=1e-14)
    assert faded.sample(6.0) == full.sample(6.0) and faded.sample(30.0) == full.sample(30.0)


# ------------------------------------------------------------------ conventions

def test_steady_wind_direction_convention():
    def ned(from_deg, vertical=0.0):
        cfg = WindConfig(model="physical", steady=SteadyWind(10.0, from_deg, vertical))
        return build_wind_field(cfg, seed=0, duration_s=1.0, airspeed_mps=V,
                                altitude_m=100.0).sample(0.5).wind_ned_mps
    n, e, d = ned(0.0)
    assert n == -10.0 and abs(e) < 1e-15 and d == 0.0     # from the north: blows south
    n, e, d = ned(90.0)
    assert abs(n) < 1e-15 and e == -10.0                    # from the east: blows west
    assert ned(0.0, vertical=2.0)[2] == -2.0                # updraft: down component < 0


def test_turbulence_rotated_with_heading():
    """Flight-path axes -> NED: heading 90 deg (east) puts u on east and v on -north."""
    cfg = WindConfig(model="physical", turbulence=TurbulenceConfig(intensity="moderate"))
    a = build_wind_field(cfg, seed=4, duration_s=5.0, airspeed_mps=V, altitude_m=200.0)
    b = build_wind_field(cfg, seed=4, duration_s=5.0, airspeed_mps=V, altitude_m=200.0,
                         heading_rad=math.pi / 2)
    for t in (0.0, 1.234, 4.0):
        na, ea, da = a.sample(t).wind_ned_mps
        nb, eb, db = b.sample(t).wind_ned_mps
        # cos(pi/2) = 6e-17: rounding only
        assert math.isclose(eb, na, abs_tol=1e-12) and math.isclose(nb, -ea, abs_tol=1e-12)
        assert db == da


def test_shear_power_law_and_linear():
    st = SteadyWind(5.0, 0.0)
    cfg = WindConfig(model="physical", steady=st, shear=ShearConfig(exponent=1 / 7))
    wf = build_wind_field(cfg, seed=0, duration_s=1.0, airspeed_mps=V, altitude_m=100.0)
    assert math.isclose(wf.sample(0.0).wind_ned_mps[0], -5.0 * (100.0 / 6.096) ** (1 / 7),
                        rel_tol=1e-14)
    assert math.isclose(wf.sample(0.0, altitude_m=6.096).wind_ned_mps[0], -5.0, rel_tol=1e-14)
    cfg = WindConfig(model="physical", steady=st,
                     shear=ShearConfig(kind="linear", gradient_mps_per_m=0.01))
    wf = build_wind_field(cfg, seed=0, duration_s=1.0, airspeed_mps=V, altitude_m=106.096)
    assert math.isclose(wf.sample(0.0).wind_ned_mps[0], -6.0, rel_tol=1e-12)


def test_one_minus_cosine_gust_shape_and_peak_exact():
    L, A, t0 = 50.0, -4.0, 3.0       # 50 m at 25 m/s: T = 2 s
    cfg = WindConfig(model="physical", gusts=(
        DiscreteGust(start_s=t0, amplitude_mps=A, axis="w", length_m=L),
        DiscreteGust(start_s=10.0, amplitude_mps=2.0, axis="u", duration_s=1.0, shape="ramp")))
    wf = build_wind_field(cfg, seed=0, duration_s=15.0, airspeed_mps=V, altitude_m=100.0)
    T = L / V
    assert wf.sample(t0 + T / 2).wind_ned_mps[2] == A              # peak exactly A
    assert wf.sample(t0 - 1e-9).wind_ned_mps[2] == 0.0
    assert wf.sample(t0 + T + 1e-9).wind_ned_mps[2] == 0.0
    for t in np.linspace(t0, t0 + T, 101):
        ref = A / 2 * (1 - math.cos(2 * math.pi * (t - t0) / T))
        assert math.isclose(wf.sample(float(t)).wind_ned_mps[2], ref, abs_tol=1e-14)
    # ramp (MIL-F-8785C half cycle) along u (north at heading 0), then held
    assert math.isclose(wf.sample(10.5).wind_ned_mps[0], 1.0, rel_tol=1e-14)
    assert wf.sample(11.0).wind_ned_mps[0] == 2.0 and wf.sample(14.0).wind_ned_mps[0] == 2.0


# ------------------------------------------------------------------ paper (56)

def test_paper56_deltas_are_analytic_derivatives_of_sine_wind():
    ax, fx, ah, fh, ph = 0.6, 0.2, 0.08, 0.1, 30.0
    cfg = WindConfig(model="paper56", paper56=Paper56Config(
        horizontal=Paper56Signal(sines=(SineTerm(ax, fx),)),
        vertical=Paper56Signal(sines=(SineTerm(ah, fh, ph),)), airspeed_mps=30.0))
    wf = build_wind_field(cfg, seed=0, duration_s=40.0, airspeed_mps=V, altitude_m=100.0)
    for t in np.linspace(0.0, 40.0, 401):
        wxd = ax * 2 * math.pi * fx * math.cos(2 * math.pi * fx * t)
        whd = ah * 2 * math.pi * fh * math.cos(2 * math.pi * fh * t + math.radians(ph))
        s = wf.sample(float(t))
        # the same closed form evaluated in another order: rounding only
        assert s.paper_delta == pytest.approx((whd, whd / 30.0 - wxd / 30.0, wxd),
                                              rel=1e-12, abs=1e-15)
        assert s.wind_ned_mps == (0.0, 0.0, 0.0) and s.gust_pqr_rad_s == (0.0, 0.0, 0.0)
    s = wf.series(np.array([1.0]))
    assert math.isclose(s["paper_wind_x_mps"][0], ax * math.sin(2 * math.pi * fx), rel_tol=1e-12)


def test_paper56_dryden_rate_is_derivative_of_smoothed_wind():
    """With Dryden-driven components the reported w' is the smoother's exact state
    derivative (raw - smoothed)/tau: integrating it by trapezoids on the grid gives back
    the smoothed wind up to the quadrature error. That error is a random walk: the raw
    Dryden velocity is continuous but rough (local diffusion D = 2 a sigma_u^2 for u,
    3 a sigma_w^2 for w, a = V/L), each step errs by (1/tau) sqrt(D h^3/12), so after t
    the SD is (h/tau) sqrt(D t/12); the path maximum must stay within 5 SD (2 kHz grid:
    SD ~ 1e-3 m/s, while a 1 % error in the rate would drift ~1e-2 m/s)."""
    rate, dur, h_m = 2000.0, 30.0, 100.0
    tau_x, tau_h = 0.5, 0.3
    light = TurbulenceConfig(intensity="light", rate_hz=rate)
    cfg = WindConfig(model="paper56", paper56=Paper56Config(
        horizontal=Paper56Signal(turbulence=light, smoothing_s=tau_x),
        vertical=Paper56Signal(turbulence=light, smoothing_s=tau_h)))
    wf = build_wind_field(cfg, seed=2, duration_s=dur, airspeed_mps=V, altitude_m=h_m)
    t = np.arange(0.0, dur * rate + 1) / rate
    s = wf.series(t)
    p = dryden.dryden_parameters(h_m, *PRESETS["light"])
    Lu, _, Lw = p.spectral_lengths_m
    D = {"x": 2 * V / Lu * p.sigma_u_mps ** 2, "h": 3 * V / Lw * p.sigma_w_mps ** 2}
    for c, tau in (("x", tau_x), ("h", tau_h)):
        w, wd = s[f"paper_wind_{c}_mps"], s[f"paper_wind_{c}_rate_mps2"]
        err = w[0] + integrate.cumulative_trapezoid(wd, t, initial=0.0) - w
        sd = (1 / rate) / tau * math.sqrt(D[c] * dur / 12)
        print(f"paper56 {c}: max |integral(rate) - wind| = {np.abs(err).max():.2e} m/s, "
              f"SD bound {sd:.2e}")
        assert np.abs(err).max() < 5 * sd
    pd = s["paper_delta"]
    np.testing.assert_array_equal(pd[:, 0], s["paper_wind_h_rate_mps2"])
    np.testing.assert_array_equal(pd[:, 2], s["paper_wind_x_rate_mps2"])
    np.testing.assert_allclose(pd[:, 1], (s["paper_wind_h_rate_mps2"] - s["paper_wind_x_rate_mps2"]) / V,
                               rtol=1e-12, atol=1e-15)   # (a-b)/V vs a/V - b/V rounding


# ------------------------------------------------------------------ native, replay, speed

def test_native_jsbsim_source_returns_steady_part_only():
    cfg = WindConfig(model="physical", steady=SteadyWind(4.0, 180.0),
                     turbulence=TurbulenceConfig(source="jsbsim_milspec", intensity="severe"))
    wf = build_wind_field(cfg, seed=0, duration_s=10.0, airspeed_mps=V, altitude_m=300.0)
    assert wf.native_turbulence == {"type": "milspec", "severity": 6, "w20_mps": 75 * FT}
    n, e, d = wf.sample(5.0).wind_ned_mps
    assert math.isclose(n, 4.0, rel_tol=1e-15) and abs(e) < 1e-15 and d == 0.0
    assert build_wind_field(WindConfig(), seed=0, duration_s=1.0, airspeed_mps=V,
                            altitude_m=1.0).sample(0.3) == WindSample()


def test_replay_wind():
    t = np.array([0.0, 0.01, 0.02, 0.03])
    w = np.array([[0, 0, 0], [1, 2, 3], [2, 4, 6], [0, 0, 0]], dtype=float)
    q = np.column_stack([np.zeros(4), [0.0, 0.1, 0.2, 0.3], np.zeros(4)])
    r = ReplayWind(t, w, q)
    s = r.sample(0.015)
    assert s.wind_ned_mps == pytest.approx((1.5, 3.0, 4.5), rel=1e-14)
    assert s.gust_pqr_rad_s[1] == pytest.approx(0.15, rel=1e-14)
    assert r.sample(0.02).wind_ned_mps == (2.0, 4.0, 6.0)
    assert ReplayWind(t, w, q, interpolation="previous").sample(0.019).wind_ned_mps == (1.0, 2.0, 3.0)
    assert r.sample(0.035).wind_ned_mps == (0.0, 0.0, 0.0)      # held one interval
    with pytest.raises(ValueError):
        r.sample(0.05)
    assert np.array_equal(r.series(t)["wind_ned_mps"], w)


# ------------------------------------------------------------------ JSBSim Milspec

def _jsbsim_milspec_run(h_ft: float, severity: int, w20_fps: float, duration_s: float,
                        seed: int = 1) -> dict:
    """c172x (shipped with the jsbsim wheel) on its own altitude/heading hold, trimmed at
    h_ft and 100 kt, JSBSim Milspec turbulence on after the trim; 120 Hz."""
    import jsbsim
    fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
    fdm.set_debug_level(0)
    fdm.set_dt(1.0 / 120.0)
    assert fdm.load_model("c172x")
    fdm.disable_output()        # c172x's own <output>: JSBout172B.csv in the working folder
    fdm["ic/h-sl-ft"] = h_ft
    fdm["ic/vt-fps"] = 169.0
    fdm["ic/psi-true-deg"] = 0.0
    fdm["simulation/randomseed"] = seed
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    fdm["fcs/mixture-cmd-norm"] = 1.0
    fdm.do_trim(1)
    for k, v in (("ap/altitude_setpoint", fdm["position/h-sl-ft"]), ("ap/altitude_hold", 1),
                 ("ap/attitude_hold", 1), ("ap/heading_setpoint", 0.0), ("ap/heading_hold", 1)):
        fdm[k] = v
    fdm["atmosphere/turb-type"] = 3
    fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = w20_fps
    fdm["atmosphere/turbulence/milspec/severity"] = severity
    pm = fdm.get_property_manager()
    names = ("atmosphere/turb-north-fps", "atmosphere/turb-east-fps", "atmosphere/turb-down-fps",
             "atmosphere/q-turb-rad_sec", "position/h-sl-ft", "velocities/vt-fps")
    nodes = [pm.get_node(n, False) for n in names]
    n = int(duration_s * 120)
    out = np.empty((n, len(nodes)))
    for k in range(n):
        fdm.run()
        out[k] = [nd.get_double_value() for nd in nodes]
    return {"u": out[:, 0] * FT, "v": out[:, 1] * FT, "w": out[:, 2] * FT, "q": out[:, 3],
            "h_m": out[:, 4] * FT, "V_mps": out[:, 5] * FT, "b_m": fdm["metrics/bw-ft"] * FT}


@pytest.mark.slow
def test_native_milspec_sigma_vs_ours():
    """JSBSim Milspec (turb-type 3) against our spec values at the same severity and
    W20 at 5000 ft ASL (medium/high altitude: sigma depends on severity only and
    barely on altitude: fig. 7 changes 0.13 ft/s per 1000 ft there, L = 1750 ft).

    Why they can differ: (1) JSBSim evaluates the model at altitude ASL (here terrain
    is at 0 ft, so ASL = AGL) and at its instantaneous airspeed; (2) its 'Milspec'
    recursions are forward-Euler first-order filters (Yeager 1998 eq. 30-32): v and w
    get a first-order spectrum with corner 2V/L instead of the second-order Dryden
    form, with the same variance, so sigma agrees while the spectrum shape does not;
    (3) its q_g is the forward difference of that w through a first-order lag. Its
    internal w is up-positive, so in NED terms (w down) it is q_g ~ -dw/dx like ours
    (docs/wind.md): asserted as a negative correlation of q_g with dw_down/dt, measured
    -0.23 (600 s) for JSBSim; with ~7000 independent samples in 3600 s (correlation
    time ~0.5 s) its standard error is ~0.012, so < -0.1 cannot fail by chance.
    Tolerance: 3600 s at V ~ 50 m/s; SE of sigma_hat ~ sqrt(tau/(2 T)) = 4.0 % (u,
    tau = L/V ~ 11 s), 2.9 % (v, w: tau/2); the pooled rms of u, v, w ~ 2 %: within
    8 % (4 SE) of the spec; each component within 16 % (4 SE of u).
    """
    h_ft, sev, w20 = 5000.0, 4, 50.0
    r = _jsbsim_milspec_run(h_ft, sev, w20, duration_s=3600.0)
    assert r["h_m"].min() > 4000 * FT and r["h_m"].max() < 6000 * FT
    spec = dryden.dryden_parameters(float(r["h_m"].mean()), w20 * FT, sev)
    sig = {c: float(r[c].std()) for c in "uvw"}
    pooled = math.sqrt(sum(s * s for s in sig.values()) / 3.0)
    print("JSBSim Milspec sigma (m/s):", {k: round(v, 3) for k, v in sig.items()},
          "pooled", round(pooled, 3), "spec", round(spec.sigma_u_mps, 3),
          "ratio", {k: round(v / spec.sigma_u_mps, 3) for k, v in sig.items()})
    b = r["b_m"]
    vm = float(r["V_mps"].mean())
    sq = dryden.sigma_q_rad_s(spec.sigma_w_mps, spec.spectral_lengths_m[2], vm, b)
    print(f"q_g rms: JSBSim {r['q'].std():.4f} rad/s, Dryden spectrum at V={vm:.1f} m/s, "
          f"b={b:.2f} m: {sq:.4f} rad/s")
    assert abs(pooled / spec.sigma_u_mps - 1.0) < 0.08
    for c, s in sig.items():
        assert abs(s / spec.sigma_u_mps - 1.0) < 0.16, (c, s)
    corr = np.corrcoef(r["q"][1:], np.diff(r["w"]))[0, 1]
    assert corr < -0.1, corr


def test_our_pitch_rate_gust_sign():
    """Ours: q_g = -dw_g/dx (docs/wind.md; the aerodynamics see q - q_g), realised as a
    lag of -w'/V: over 600 s its correlation with dw_down/dt is negative, measured -0.26
    (seed 3, moderate, 25 m/s, 100 m; ~1200 independent samples, standard error ~0.03):
    asserted < -0.15."""
    cfg = WindConfig(model="physical", turbulence=TurbulenceConfig(
        intensity="moderate", pitch_rate_gust=True, rate_hz=200.0))
    f = build_wind_field(cfg, seed=3, duration_s=600.0, airspeed_mps=25.0, altitude_m=100.0,
                         wingspan_m=2.9)
    t = np.arange(0.0, 600.0, 0.005)
    s = f.series(t)
    w, q = s["wind_ned_mps"][:, 2], s["gust_pqr_rad_s"][:, 1]
    assert np.std(q) > 0.0
    assert np.corrcoef(q[1:], np.diff(w))[0, 1] < -0.15


def test_paper56_dryden_component_fades_in():
    """start_s / fade_in_s of a (56) Dryden component are applied: the component is
    exactly 0 at t = 0, ramps in over the fade, and its rate stays the exact derivative
    of the faded signal: over the fade and 1 s beyond, the trapezoid integral of the rate
    on the generator grid reproduces the signal to 5e-4 m/s (trapezoid error on a rough
    Dryden-driven rate; without the fade term e'(t) s(t) it is off by 0.53 and 0.027 m/s
    for seed 1)."""
    tb = TurbulenceConfig(w20_mps=7.62, severity=1, fade_in_s=5.0)
    sig = Paper56Signal(turbulence=tb, smoothing_s=1.0)
    cfg = WindConfig(model="paper56", paper56=Paper56Config(horizontal=sig, vertical=sig))
    wf = build_wind_field(cfg, seed=1, duration_s=20.0, airspeed_mps=V, altitude_m=1000.0)
    t = np.arange(0.0, 20.0, 1.0 / tb.rate_hz)
    s = wf.series(t)
    for key in ("x", "h"):
        w, r = s[f"paper_wind_{key}_mps"], s[f"paper_wind_{key}_rate_mps2"]
        assert w[0] == 0.0 and r[0] == 0.0
        integ = np.concatenate([[0.0], np.cumsum(0.5 * (r[1:] + r[:-1]) * np.diff(t))])
        assert np.abs(integ - w)[t <= 6.0].max() < 5e-4, key
    unfaded = build_wind_field(WindConfig(model="paper56", paper56=Paper56Config(
        horizontal=Paper56Signal(turbulence=TurbulenceConfig(w20_mps=7.62, severity=1),
                                 smoothing_s=1.0))), seed=1, duration_s=20.0, airspeed_mps=V,
        altitude_m=1000.0).series(t)["paper_wind_x_mps"]
    late = t >= 5.0
    np.testing.assert_array_equal(s["paper_wind_x_mps"][late], unfaded[late])


# MIL-F-8785C figure 7 (medium/high altitude rms intensity, ft/s, by probability of
# exceedance 2e-1 .. 1e-6) as other implementations tabulate it (MathWorks Aerospace
# Blockset's Dryden block, sigma_vec; the RotorS Gazebo wind plugin's POE table), at
# 500, 1750, 3750, 7500, 15000, 25000, 35000, 45000, 55000, 65000, 75000, 80000 ft
FIG7_FPS = {
    1: (3.2, 2.2, 1.5, 0, 0, 0, 0, 0, 0, 0, 0, 0),
    2: (4.2, 3.6, 3.3, 1.6, 0, 0, 0, 0, 0, 0, 0, 0),
    3: (6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0, 0, 0, 0, 0),
    4: (8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0, 0, 0),
    5: (11.8, 13.0, 16.0, 15.1, 11.6, 9.7, 8.1, 8.2, 7.9, 4.9, 3.2, 2.1),
    6: (15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1),
    7: (18.7, 21.5, 28.4, 30.2, 30.7, 31.0, 25.2, 23.1, 17.5, 10.7, 8.4, 7.2),
}
FIG7_FT = (500, 1750, 3750, 7500, 15000, 25000, 35000, 45000, 55000, 65000, 75000, 80000)


def test_high_altitude_intensity_is_the_standards_figure_7():
    """exceedance_sigma_mps at every tabulated altitude and severity equals the figure's
    value (ft/s -> m/s, 1e-12), halfway between two points the mean of the two, and
    beyond the ends the end values."""
    ft = 0.3048
    for sev, row in FIG7_FPS.items():
        for h, s in zip(FIG7_FT, row):
            assert dryden.exceedance_sigma_mps(h * ft, sev) == pytest.approx(s * ft, abs=1e-12)
        for (h0, s0), (h1, s1) in zip(zip(FIG7_FT, row), zip(FIG7_FT[1:], row[1:])):
            mid = dryden.exceedance_sigma_mps(0.5 * (h0 + h1) * ft, sev)
            assert mid == pytest.approx(0.5 * (s0 + s1) * ft, abs=1e-12)
        assert dryden.exceedance_sigma_mps(10.0, sev) == pytest.approx(row[0] * ft, abs=1e-12)
        assert dryden.exceedance_sigma_mps(40000.0, sev) == pytest.approx(row[-1] * ft,
                                                                           abs=1e-12)


@pytest.mark.parametrize("ratio", [1.0, 1.0 + 1e-9, 0.999])
def test_sigma_q_integral_at_the_removable_singularity(ratio):
    """The closed form I(a, c) of sigma_q at and next to c = a (its partial fractions are
    singular there: the code nudges c by 1e-6) against quadrature of the integrand: within
    2e-4 (measured 6.5e-5 at c = a: the partial fractions cancel to that at d = c^2 - a^2 =
    2e-6 a^2; 4e-11 at c = 0.999 a)."""
    a = 2.0
    c = a * ratio
    f = lambda w: w * w * (a * a + 3 * w * w) / ((a * a + w * w) ** 2 * (c * c + w * w))  # noqa: E731
    ref = integrate.quad(f, 0.0, np.inf, epsabs=0.0, epsrel=1e-12, limit=400)[0]
    assert dryden._integral_q(a, c) == pytest.approx(ref, rel=2e-4)
