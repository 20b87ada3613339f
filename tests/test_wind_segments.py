"""The Dryden grids of a SyntheticWind are realised a segment at a time (fdm/wind.py `_Grid`,
fdm/dryden.py `CascadeStream`; issue 23: memory bounded for long flights): the values are
those of the whole grid realised at once, bit for bit, whatever the segment size and the
order segments are asked for in, and building the field holds no grid."""
from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from ftcbed.fdm import dryden, wind
from ftcbed.fdm.wind import (Paper56Config, Paper56Signal, SineTerm, TurbulenceConfig,
                             WindConfig, build_wind_field)

V, ALT, B = 25.0, 300.0, 2.8956
DURATION = 30.0           # 200 Hz: n_grid = 6201 points


def _config(fade: bool) -> WindConfig:
    f = {"start_s": 2.0, "fade_in_s": 3.0} if fade else {}
    tb = TurbulenceConfig(intensity="moderate", pitch_rate_gust=True, wingspan_m=B, **f)
    sig = TurbulenceConfig(w20_mps=7.62, severity=1, **f)
    return WindConfig(model="paper56", turbulence=tb, paper56=Paper56Config(
        horizontal=Paper56Signal(sines=(SineTerm(0.8, 0.25),), turbulence=sig, smoothing_s=0.5),
        vertical=Paper56Signal(sines=(SineTerm(0.12, 0.1),), turbulence=sig,
                               smoothing_s=100.0)))


def _field(fade=False, seed=3, duration_s=DURATION):
    return build_wind_field(_config(fade), seed=seed, duration_s=duration_s, airspeed_mps=V,
                            altitude_m=ALT, heading_rad=0.4, wingspan_m=B)


def _whole_grid(fade: bool, seed=3):
    """Independently of the segments: each cascade run once over all its normals, drawn
    at once (dryden.realise), then the same output formulas as build_wind_field's."""
    cfg = _config(fade)
    f = _field(fade, seed)
    n, rate = f._n_grid, f._rate
    h = 1.0 / rate
    streams = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(8)]
    par = dryden.dryden_parameters(ALT, *cfg.turbulence.resolved)
    Lu, Lv, Lw = par.spectral_lengths_m
    A, Bm, Cu = dryden.u_system(par.sigma_u_mps, Lu, V)
    u = dryden.realise(A, Bm, h, [streams[0].standard_normal((n, 1))]) @ Cu
    A, Bm, Cw = dryden.vw_system(par.sigma_w_mps, Lw, V)
    A3, B3 = dryden.append_lag_of_derivative(A, Bm, Cw, -1.0 / V, dryden.q_time_constant_s(B, V))
    z = dryden.realise(A3, B3, h, [streams[2].standard_normal((n, 2)),
                                   streams[3].standard_normal((n, 1))])
    w, q = z[:, :2] @ Cw, z[:, 2]
    sig = cfg.paper56.vertical
    par = dryden.dryden_parameters(ALT, *sig.turbulence.resolved)
    A, Bm, C = dryden.vw_system(par.sigma_w_mps, par.spectral_lengths_m[2], V)
    A2, B2 = dryden.append_lag(A, Bm, C, -1.0, sig.smoothing_s)
    zh = dryden.realise(A2, B2, h, [streams[5].standard_normal((n, 3))])
    smooth_h = zh[:, 2]
    if fade:
        env = wind._fade(np.arange(n), rate, 2.0, 3.0)
        u, w, q = u * env, w * env, q * env
        smooth_h = env * smooth_h
    return {"turbulence_uvw_u_mps": u, "turbulence_uvw_w_mps": w, "q_g_rad_s": q,
            "paper_h_dryden_mps": smooth_h}


@pytest.mark.parametrize("fade", [False, True])
@pytest.mark.parametrize("segment", [7, 6200, 4096])   # 6200: a last segment of one point
def test_segments_give_the_whole_grid_bit_for_bit(monkeypatch, fade, segment):
    default = _field(fade)
    monkeypatch.setattr(wind._Grid, "SEGMENT", segment)
    f = _field(fade)
    assert f._n_grid == 6201
    for name, want in _whole_grid(fade).items():
        got = f.grid_values(name)
        assert got.shape == want.shape and got.tobytes() == want.tobytes(), name
    t = np.sort(np.random.default_rng(1).uniform(0.0, DURATION, 300))
    assert all(f.sample(float(x)) == default.sample(float(x)) for x in t)


def test_segments_asked_for_in_any_order_are_the_same():
    f, g = _field(), _field()
    order = [1, 0, 1, 1, 0]                                # back, forth, cached and not
    seq = [g._grid.segment(s) for s in (0, 1)]
    for s in order:
        got = f._grid.segment(s)
        assert all(got[k].tobytes() == seq[s][k].tobytes() for k in seq[s])
    t = np.random.default_rng(0).uniform(0.0, DURATION, 500)
    a = f.series(t)
    b = g.series(np.sort(t))
    idx = np.argsort(t)
    for k in ("wind_ned_mps", "gust_pqr_rad_s", "paper_delta", "paper_wind_x_mps"):
        assert a[k][idx].tobytes() == b[k].tobytes(), k
    assert all(f.sample(float(x)) == _field().sample(float(x)) for x in t[:100])


@pytest.mark.slow
def test_a_long_field_holds_a_few_segments_not_its_grid(monkeypatch):
    # a quarter of the default segment over a quarter of an hour: as many segments (176)
    # as the default's 4096 points over 3600 s and the same ratio of whole grid to the
    # bounds below (each a quarter of the default's), at a quarter of the cost (the
    # cascades' Python loop under tracemalloc)
    monkeypatch.setattr(wind._Grid, "SEGMENT", 1024)
    _field(duration_s=10.0).sample(1.0)    # first-call allocations (caches), not a grid's
    tracemalloc.start()
    f = _field(duration_s=900.0)                           # 180 201 points, 4 cascades
    built = tracemalloc.get_traced_memory()[1]
    for k in range(0, 900 * 200, 97):                      # the whole flight, forward
        f.sample(k / 200.0)
    flown = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    # the whole grid: 180 201 points x 14 channels x 8 B = 19 MiB (as Python lists, 4x);
    # one channel of it 1.4 MiB
    assert len(f._grid._saved) == 176
    assert built < 2**19, built
    assert flown < 3 * 2**20, flown                        # 3 segments + the window's lists
    assert len(f._grid._cache) <= wind._Grid.CACHE
