"""WindField.sample (the runner's per-step hot path, scalar) and WindField.series (records
and plots, vectorised) are two implementations of one field: they must agree everywhere.

Checked on fields with every component at once (steady wind, Dryden turbulence with the
pitch-rate gust, a discrete gust, the paper's (56) sines and Dryden parts), at random
times between grid points and at grid points, at headings 0 and 120 deg, and against the
hand-computed parts: the steady wind in NED from its meteorological direction, the (56)
sines' analytic derivatives. Tolerance 1e-12 (the same arithmetic, scalar and vectorised;
measured identical), against signals of order 0.1-10.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from ftcbed.fdm.wind import (DiscreteGust, Paper56Config, Paper56Signal, ShearConfig, SineTerm,
                             SteadyWind, TurbulenceConfig, WindConfig, build_wind_field)

V = 25.0


def _full(model: str, heading_rad: float):
    tb = TurbulenceConfig(intensity="moderate", pitch_rate_gust=True, rate_hz=100.0)
    gust = DiscreteGust(start_s=1.0, amplitude_mps=-3.0, axis="w", duration_s=1.5)
    paper = None
    if model == "paper56":
        sig_x = Paper56Signal(offset_mps=0.4, sines=(SineTerm(0.8, 0.3, 20.0),),
                              turbulence=TurbulenceConfig(w20_mps=7.62, severity=2,
                                                          rate_hz=100.0))
        sig_h = Paper56Signal(sines=(SineTerm(0.5, 0.7),), turbulence=TurbulenceConfig(
            w20_mps=7.62, severity=2, rate_hz=100.0))
        paper = Paper56Config(horizontal=sig_x, vertical=sig_h)
    cfg = WindConfig(model=model, steady=SteadyWind(4.0, 250.0, 0.5), turbulence=tb,
                     gusts=(gust,), paper56=paper)
    return build_wind_field(cfg, seed=5, duration_s=6.0, airspeed_mps=V, altitude_m=300.0,
                            heading_rad=heading_rad, wingspan_m=2.9)


@pytest.mark.parametrize("heading_deg", [0.0, 120.0])
@pytest.mark.parametrize("model", ["physical", "paper56"])
def test_sample_equals_series_everywhere(model, heading_deg):
    f = _full(model, math.radians(heading_deg))
    rng = np.random.default_rng(0)
    t = np.concatenate([np.sort(rng.uniform(0.0, 6.0, 300)), np.arange(0.0, 6.0, 0.01)])
    s = f.series(t)
    rows = [f.sample(float(x)) for x in t]
    for key, attr in (("wind_ned_mps", "wind_ned_mps"), ("gust_pqr_rad_s", "gust_pqr_rad_s"),
                      ("paper_delta", "paper_delta")):
        got = np.array([getattr(r, attr) for r in rows])
        np.testing.assert_allclose(got, s[key], atol=1e-12, rtol=0, err_msg=key)
    # every channel is really there (no check passes on zeros)
    assert np.std(s["wind_ned_mps"], axis=0).min() > 0.05
    assert np.std(s["gust_pqr_rad_s"][:, 1]) > 1e-4
    if model == "paper56":
        assert np.std(s["paper_delta"], axis=0).min() > 0.01
    else:
        assert not np.any(s["paper_delta"])


def test_sample_parts_against_hand_values():
    """Before the gust and with turbulence off (t = 0 of a field without turbulence): the
    steady wind from 250 deg at 4 m/s with 0.5 m/s updraft is (-4 cos 250, -4 sin 250,
    -0.5) in NED; the (56) terms of the sines alone are dgamma = w_h', dalpha = (w_h' -
    w_x')/V, dq = w_x' with w' = A w cos(w t + phase)."""
    sig_x = Paper56Signal(offset_mps=0.4, sines=(SineTerm(0.8, 0.3, 20.0),))
    sig_h = Paper56Signal(sines=(SineTerm(0.5, 0.7),))
    cfg = WindConfig(model="paper56", steady=SteadyWind(4.0, 250.0, 0.5),
                     paper56=Paper56Config(horizontal=sig_x, vertical=sig_h))
    f = build_wind_field(cfg, seed=5, duration_s=6.0, airspeed_mps=V, altitude_m=300.0)
    d = math.radians(250.0)
    for t in (0.0, 0.37, 2.5, 5.99):
        w = f.sample(t)
        assert w.wind_ned_mps == pytest.approx((-4 * math.cos(d), -4 * math.sin(d), -0.5),
                                               abs=1e-12)
        wx_dot = 0.8 * 2 * math.pi * 0.3 * math.cos(2 * math.pi * 0.3 * t + math.radians(20.0))
        wh_dot = 0.5 * 2 * math.pi * 0.7 * math.cos(2 * math.pi * 0.7 * t)
        assert w.paper_delta == pytest.approx((wh_dot, (wh_dot - wx_dot) / V, wx_dot),
                                              abs=1e-12)


def test_sample_at_the_end_of_the_grid():
    """At the last grid point (duration + margin, t_max) sample() clamps to the last grid
    interval instead of reading past it, and still equals series()."""
    f = _full("paper56", 0.0)
    t_end = f._t_max
    w = f.sample(t_end)
    s = f.series(np.array([t_end]))
    np.testing.assert_allclose(w.wind_ned_mps, s["wind_ned_mps"][0], atol=1e-12, rtol=0)
    np.testing.assert_allclose(w.paper_delta, s["paper_delta"][0], atol=1e-12, rtol=0)
    with pytest.raises(ValueError, match="t_s"):
        f.sample(t_end + 1e-3)


@pytest.mark.parametrize("heading_deg", [0.0, 120.0])
def test_paper56_as_physical_adds_the_fields_own_wind(heading_deg):
    """The (56) winds are ADDED to the field's own physical wind (here a steady 4 m/s
    from 250 deg with a 0.5 m/s updraft): NED = steady + omega_x (cos psi, sin psi) +
    (0, 0, -omega_h), 1e-12, with omega_x = 0.4 + 0.8 sin(...) and omega_h = 0.5 sin(...)
    (no Dryden part here, so both are analytic)."""
    from ftcbed.fdm.wind import paper56_as_physical
    psi = math.radians(heading_deg)
    sig_x = Paper56Signal(offset_mps=0.4, sines=(SineTerm(0.8, 0.3, 20.0),))
    sig_h = Paper56Signal(sines=(SineTerm(0.5, 0.7),))
    cfg = WindConfig(model="paper56", steady=SteadyWind(4.0, 250.0, 0.5),
                     paper56=Paper56Config(horizontal=sig_x, vertical=sig_h))
    f = build_wind_field(cfg, seed=5, duration_s=3.0, airspeed_mps=V, altitude_m=300.0,
                         heading_rad=psi)
    phys = paper56_as_physical(f, duration_s=3.0, heading_rad=psi)
    d = math.radians(250.0)
    for t in (0.0, 0.5, 1.25, 2.0):
        wx = 0.4 + 0.8 * math.sin(2 * math.pi * 0.3 * t + math.radians(20.0))
        wh = 0.5 * math.sin(2 * math.pi * 0.7 * t)
        want = (-4 * math.cos(d) + wx * math.cos(psi), -4 * math.sin(d) + wx * math.sin(psi),
                -0.5 - wh)
        assert phys.sample(t).wind_ned_mps == pytest.approx(want, abs=1e-12)
        assert phys.sample(t).paper_delta == (0.0, 0.0, 0.0)


# ---- series is sample to the last bit, signed zeros included, for every wind model

def _bits(a) -> np.ndarray:
    """The float64 values of a as their 64-bit patterns (-0.0 and +0.0 differ)."""
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64)).view(np.int64)


_PAPER = Paper56Config(
    horizontal=Paper56Signal(sines=(SineTerm(0.8, 0.25),),
                             turbulence=TurbulenceConfig(w20_mps=7.62, severity=1),
                             smoothing_s=0.5),
    vertical=Paper56Signal(sines=(SineTerm(0.12, 0.1),),
                           turbulence=TurbulenceConfig(w20_mps=7.62, severity=1),
                           smoothing_s=100.0))
_STEADY_N = SteadyWind(4.0, 0.0, 0.0)       # from the north, no updraft: e = d = -0.0
#: a WindConfig holding each registered wind component (ftcbed.fdm.wind.WIND_COMPONENTS),
#: the calm model and paper56 on a calm air mass (its steady part -0.0 in NED)
_CONFIGS = {
    "none": WindConfig(),
    "steady": WindConfig(model="physical", steady=_STEADY_N),
    "shear": WindConfig(model="physical", steady=_STEADY_N, shear=ShearConfig()),
    "turbulence.dryden": WindConfig(model="physical", turbulence=TurbulenceConfig(
        intensity="moderate", pitch_rate_gust=True)),
    "turbulence.jsbsim_milspec": WindConfig(model="physical", turbulence=TurbulenceConfig(
        intensity="light", source="jsbsim_milspec")),
    "turbulence.jsbsim_tustin": WindConfig(model="physical", turbulence=TurbulenceConfig(
        intensity="light", source="jsbsim_tustin")),
    "gusts": WindConfig(model="physical", gusts=(DiscreteGust(
        start_s=0.5, amplitude_mps=-3.0, axis="w", duration_s=1.0),)),
    "paper56": WindConfig(model="paper56", paper56=_PAPER),
    "paper56+steady+dryden": WindConfig(model="paper56", steady=_STEADY_N, paper56=_PAPER,
                                        turbulence=TurbulenceConfig(intensity="light")),
}


def _field(name: str, heading_deg: float):
    return build_wind_field(_CONFIGS[name], seed=3, duration_s=3.0, airspeed_mps=V,
                            altitude_m=300.0, heading_rad=math.radians(heading_deg),
                            wingspan_m=2.9)


def _assert_series_is_sample(f, t) -> None:
    s = f.series(t)
    rows = [f.sample(float(x)) for x in t]
    for key in ("wind_ned_mps", "gust_pqr_rad_s", "paper_delta"):
        got = np.array([getattr(r, key) for r in rows]).reshape(-1, 3)
        want = np.asarray(s[key], dtype=float).reshape(-1, 3)
        bad = np.flatnonzero((_bits(got) != _bits(want)).any(axis=1))
        assert not bad.size, (key, f"{bad.size} of {len(t)} rows differ, first at "
                              f"t = {t[bad[0]]}: sample {got[bad[0]]!r}, series {want[bad[0]]!r}")


def test_every_wind_component_has_a_bit_for_bit_case():
    """A component registered without a case here fails (add one to _CONFIGS)."""
    from ftcbed.fdm.wind import WIND_COMPONENTS, components_of
    held = {c.name for cfg in _CONFIGS.values() for c in components_of(cfg)}
    assert set(WIND_COMPONENTS) <= held, set(WIND_COMPONENTS) - held
    import typing
    models = set(typing.get_args(typing.get_type_hints(WindConfig)["model"]))
    assert models <= {cfg.model for cfg in _CONFIGS.values()}


@pytest.mark.parametrize("heading_deg", [0.0, 90.0])
@pytest.mark.parametrize("name", list(_CONFIGS))
def test_series_is_sample_bit_for_bit(name, heading_deg):
    """WindField.series(t)[k] has sample(t[k])'s 64-bit patterns, -0.0 included (a
    record rebuilt from the series, ftcbed.flight.batch, must be the flown one), at the
    plant steps of a 1 kHz flight and at random times; also through SumWind,
    paper56_as_physical and a ReplayWind of the field's own series."""
    from ftcbed.fdm.wind import ReplayWind, SumWind, paper56_as_physical
    f = _field(name, heading_deg)
    rng = np.random.default_rng(1)
    t = np.concatenate([np.arange(0, 3001) / 1000.0, np.sort(rng.uniform(0.0, 3.0, 200))])
    _assert_series_is_sample(f, t)
    _assert_series_is_sample(SumWind(f, _field("steady", heading_deg)), t)
    s = f.series(t[:3001:10])
    _assert_series_is_sample(ReplayWind(s["t_s"], s["wind_ned_mps"], s["gust_pqr_rad_s"],
                                        s["paper_delta"]), t[:2000])
    if _CONFIGS[name].model == "paper56":
        _assert_series_is_sample(paper56_as_physical(f, duration_s=3.0,
                                                     heading_rad=math.radians(heading_deg)), t)
