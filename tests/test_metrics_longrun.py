"""The pieces that keep the metrics of long runs fast and small give what the plain
numpy expressions they replace give, bit for bit:

- `_power_spectrum(y, nf)` is `np.abs(np.fft.rfft(y, nf)) ** 2` (magnitudes written over
  the FFT's own output a block at a time, squared in place);
- `_first_bin_at(df, f)` is the first bin i >= 1 of `np.fft.rfftfreq(nf, dt)` at or above f;
- `_rows_in(t, lo, hi, ordered=True)` selects the rows of the mask `(t >= lo) & (t < hi)`.
(Planted: the block loop stopping one block short -> the last bins stay complex parts:
fails; `>` for `>=` in _first_bin_at -> fails on the frequencies that are exactly a bin;
side="right" in _rows_in -> fails on bounds equal to a sample time.)"""
from __future__ import annotations

import numpy as np
import pytest

from ftcbed import metrics as M


@pytest.mark.parametrize("n, nf", [(9, 128), (1000, 8192), (40001, 1 << 19), (3, 4)])
def test_power_spectrum_is_the_squared_magnitude_of_the_rfft(n, nf):
    rng = np.random.default_rng(n)
    y = rng.standard_normal(n) * 10.0 ** rng.uniform(-3, 3, n)
    want = np.abs(np.fft.rfft(y, nf)) ** 2
    got = M._power_spectrum(y, nf)
    assert got.shape == want.shape == (nf // 2 + 1,)
    assert np.array_equal(got.view(np.int64) if got.flags.c_contiguous else
                          np.ascontiguousarray(got).view(np.int64), want.view(np.int64))


def test_first_bin_at_is_rfftfreqs_first_bin_at_or_above():
    rng = np.random.default_rng(5)
    for _ in range(400):
        nf = int(2 ** rng.integers(3, 16))
        dt = float(rng.choice([0.01, 1 / 120, 0.001, rng.uniform(1e-4, 0.1)]))
        f = np.fft.rfftfreq(nf, dt)
        df = 1.0 / (nf * dt)
        k = int(rng.integers(1, f.size))
        for f_hz in (float(f[k]), float(np.nextafter(f[k], 0)), float(np.nextafter(f[k], 1e9)),
                     float(rng.uniform(0, f[-1])), 0.0, -1.0, 1e-12):
            want = 1 + int(np.argmax(f[1:] >= f_hz)) if (f[1:] >= f_hz).any() else f.size
            assert M._first_bin_at(df, f_hz) == want, (nf, dt, f_hz)


def test_rows_in_selects_the_masks_rows():
    rng = np.random.default_rng(9)
    for _ in range(300):
        t = np.sort(np.round(rng.uniform(0, 10, int(rng.integers(0, 60))), 1))  # with ties
        pts = list(t[:5]) + [float(rng.uniform(-1, 11)) for _ in range(3)]
        lo, hi = float(rng.choice(pts)) if pts else 0.0, float(rng.choice(pts)) if pts else 1.0
        for a, b in ((lo, hi), (lo - 1e-9, hi - 1e-9), (hi, lo)):
            mask = (t >= a) & (t < b)
            rows = M._rows_in(t, a, b, True)
            assert np.array_equal(t[rows], t[mask])
            assert np.array_equal(np.arange(t.size)[rows], np.flatnonzero(mask))
            assert np.array_equal(M._rows_in(t, a, b, False), mask)
