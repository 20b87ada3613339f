"""JSBSim's own Milspec turbulence through ftcbed's wrapper (wind.turbulence.source:
jsbsim_milspec), in each regime of MIL-F-8785C 3.7.2.1, against the standard's numbers:
below 1000 ft AGL sigma_w = 0.1 W20 and sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4
(h in ft); above 2000 ft the exceedance table's sigma for the severity, whatever W20;
between, linear in h. This is where the wrapper's unit conversions act: W20 in m/s written to
JSBSim's ft/s property would shrink the low-altitude gusts 3.28 times and leave the high ones.

Statistics: 600 s at 25 m/s; the vertical gust's correlation time L_w / V is ~4 s at 100 m
(~75 independent samples a minute), so the standard error of sigma_w is ~6 %; tolerance 25 %
(4 SE). The ratio sigma_u / sigma_w is checked to 35 % (u correlates over ~10 s).
"""
from __future__ import annotations


import numpy as np
import pytest

import ftcbed
from ftcbed.fdm import dryden
from ftcbed.resources import scenarios_dir

FT = 0.3048
W20_MPS, SEVERITY = 12.0, 2


def _gusts(altitude_m: float, seed: int = 4) -> np.ndarray:
    rec = ftcbed.fly(scenarios_dir() / "jsbsim-turbulence.yaml", plant="jsbsim", seed=seed, set={
        "duration_s": 600.0, "sim_rate_hz": 200.0, "faults": [],
        "initial": {"altitude_m": altitude_m, "airspeed_mps": 25.0},
        "wind": {"model": "physical", "turbulence": {
            "source": "jsbsim_milspec", "w20_mps": W20_MPS, "severity": SEVERITY}}})
    assert rec.meta.exit_status == "completed"
    t = np.asarray(rec["t_s"])
    return np.asarray(rec["wind_ned_mps"])[t > 20.0]


@pytest.mark.slow
def test_low_altitude_band_follows_w20():
    h_m = 100.0
    g = _gusts(h_m)
    h_ft = h_m / FT
    sigma_w = 0.1 * W20_MPS
    sigma_u = sigma_w / (0.177 + 0.000823 * h_ft) ** 0.4
    sw = float(np.std(g[:, 2]))
    su = float(np.sqrt(0.5 * (np.var(g[:, 0]) + np.var(g[:, 1]))))
    assert sw == pytest.approx(sigma_w, rel=0.25), (sw, sigma_w)
    assert su / sw == pytest.approx(sigma_u / sigma_w, rel=0.35), (su, sw)


@pytest.mark.slow
def test_above_the_band_the_severity_sets_it_not_w20():
    h_m = 1000.0                  # 3281 ft: medium/high altitude
    g = _gusts(h_m)
    want = dryden.exceedance_sigma_mps(h_m, SEVERITY)
    sig = float(np.sqrt(np.mean(np.var(g, axis=0))))
    assert sig == pytest.approx(want, rel=0.25), (sig, want)


@pytest.mark.slow
def test_transition_band_lies_between_its_two_ends():
    h_m = 1500.0 * FT             # halfway between 1000 and 2000 ft
    g = _gusts(h_m)
    p = dryden.dryden_parameters(h_m, W20_MPS, SEVERITY)
    assert p.regime == "transition"
    lo = 0.1 * W20_MPS                              # sigma_w at 1000 ft
    hi = dryden.exceedance_sigma_mps(2000.0 * FT, SEVERITY)
    sw = float(np.std(g[:, 2]))
    assert sw == pytest.approx(0.5 * (lo + hi), rel=0.25), (sw, lo, hi)
    assert min(lo, hi) * 0.75 < sw < max(lo, hi) * 1.25
