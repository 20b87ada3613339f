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

from ftcbed.flight import metrics as M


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


# ------------------------------------------------------- long windows: the spectrum in parts

@pytest.mark.parametrize("n, nf, q", [(1000, 8192, 512), (700, 8192, 2048), (5000, 1 << 16, 1 << 12),
                                     (3000, 1 << 15, 1 << 11), (40, 512, 16)])
def test_sub_spectra_interleave_to_the_rfft_power(n, nf, q):
    """p[P j + s] from `_sub_spectrum` for every s is |rfft(y, nf)|^2 to round-off
    (1e-12 of the largest bin), folded signals (n > q) included. (Planted: the fold's
    twiddle W_P^(s k) dropped -> fails.)"""
    rng = np.random.default_rng(n)
    y = rng.standard_normal(n)
    want = np.abs(np.fft.rfft(y, nf)) ** 2
    n_sub = nf // q
    folded = np.zeros((-(-n // q), q))
    folded.reshape(-1)[:n] = y
    got = np.empty(nf)
    for s in range(n_sub):
        got[s::n_sub] = M._sub_spectrum(folded, s, n_sub, nf)
    assert np.max(np.abs(got[:nf // 2 + 1] - want)) <= 1e-12 * want.max()


def test_the_peak_of_a_long_window_is_the_one_rfft_finds(monkeypatch):
    """_spectral_peak in sub-spectra (the path of windows longer than SPECTRUM_EXACT_BINS /
    8 samples) picks the bin the one-rfft search picks and its three powers to 1e-12, on
    200 signals (tones, noise, peaks at every sub-spectrum phase s, minimum bins from 1 to
    high). (Planted: the left neighbour of the s = 0 bins taken from the first sub-spectrum
    instead of the last -> fails; the last bin before the sub-spectra's wrap (s = P - 1)
    compared with the next sub-spectrum instead of the first one shifted -> fails.)"""
    rng = np.random.default_rng(7)
    exact = {}
    cases = []
    for i in range(200):
        n = int(rng.integers(50, 3000))
        nf = 1 << int(np.ceil(np.log2(8 * n)))
        t = np.arange(n) * 0.01
        y = rng.standard_normal(n) * rng.uniform(0, 1)
        for _ in range(int(rng.integers(0, 3))):
            y += rng.uniform(0.1, 3) * np.sin(2 * np.pi * rng.uniform(0.5, 40) * t + rng.uniform(0, 6))
        i_min = int(rng.integers(1, max(2, nf // 8)))
        q = int(2 ** rng.integers(4, int(np.log2(nf)) - 1))
        cases.append((y, nf, i_min, q))
        exact[i] = M._spectral_peak(y, nf, i_min)
    monkeypatch.setattr(M, "SPECTRUM_EXACT_BINS", 1)
    for i, (y, nf, i_min, q) in enumerate(cases):
        got = M._spectral_peak(y, nf, i_min, sub_bins=q)
        if exact[i] is None:
            assert got is None, i
            continue
        assert got[0] == exact[i][0], i
        np.testing.assert_allclose(got[1], exact[i][1], rtol=1e-12, atol=1e-12 * exact[i][1][1])


def _longest_run_loop(t, flag):
    """The reference: the stretch's hold intervals added one at a time (the code before)."""
    if t.size == 0:
        return 0.0
    dt = np.append(np.diff(t), 0.0)
    best = cur = 0.0
    for f, d in zip(flag, dt):
        cur = cur + d if f else 0.0
        best = max(best, cur)
    return float(best)


def test_longest_run_is_the_sample_by_sample_sum():
    """Bit for bit the running sum of a loop over the samples, on uniform, jittered and
    unsorted grids, flags at the edges, none and all set. (Planted: np.sum (pairwise) for
    the stretch instead of np.cumsum -> fails on the long stretches; the last stretch
    dropped -> fails.)"""
    rng = np.random.default_rng(5)
    for i in range(300):
        n = int(rng.integers(0, 3000))
        kind = i % 3
        t = np.arange(n) * 0.01 if kind == 0 else np.cumsum(rng.uniform(0, 0.02, n))
        if kind == 2:
            t = rng.permutation(t)
        p = rng.choice([0.0, 0.05, 0.5, 0.98, 1.0])
        flag = rng.random(n) < p
        got, want = M._longest_run(t, flag), _longest_run_loop(t, flag)
        assert np.float64(got).tobytes() == np.float64(want).tobytes(), (i, got, want)


def test_a_long_window_in_row_blocks_finds_the_sine_and_the_one_pass_numbers(monkeypatch):
    """A window of 200 000 samples (over LONG_WINDOW: both fits in row blocks, the
    periodogram in sub-spectra): a 3.7 Hz sine of amplitude 0.8 on a cubic trend and noise
    is found to 1e-6 Hz and 1e-3 in amplitude (the noise's share), and the numbers are
    those of one pass over the whole window (LONG_WINDOW and SPECTRUM_EXACT_BINS raised) to
    1e-9. (Planted: the blocks' normal equations summed without the last block -> the
    one-pass comparison fails; the residual written for the first block only -> fails.)"""
    n = 200_000
    assert n > M.LONG_WINDOW and len(M._row_blocks(n)) > 1
    rng = np.random.default_rng(11)
    t = np.arange(n) * 0.01
    s = t / t[-1]
    x = 0.8 * np.sin(2 * np.pi * 3.7 * t + 0.4) + 2.0 * s ** 3 - s + 0.05 * rng.standard_normal(n)
    f, a, share = M._dominant(t, x, 1.0)
    assert abs(f - 3.7) < 1e-6 and abs(a - 0.8) < 1e-3 and 0.5 < share <= 1.0
    monkeypatch.setattr(M, "LONG_WINDOW", 1 << 30)
    monkeypatch.setattr(M, "SPECTRUM_EXACT_BINS", 1 << 30)
    f1, a1, share1 = M._dominant(t, x, 1.0)
    np.testing.assert_allclose([f, a, share], [f1, a1, share1], rtol=1e-9)
