"""Metrics of a run, as written to metrics.json (every formula in docs/metrics.md).

`compute_metrics(arrays, meta)` -> a JSON-ready dict; `flat_metrics(metrics)` -> one flat
mapping `window.metric_unit` -> value for tables (compare, campaign).

Windows (half-open [start, end) on the record's time grid; the last one of a run also
takes the final sample): pre_fault = [0, t_f) and post_fault = [t_f, end] with t_f the
first fault onset (no fault: post_fault is null), run = the whole record, event_<k> per
distinct fault onset, and the scenario's `metrics.windows`. An empty window is null.

Per window: e1 = gamma - x1c (deg), x1c the scenario's reference through the scenario's
prefilter as ftcbed computes it (`common_reference`, the same for every law; the law's own
reported gamma_ref_rad gives the extra e1_law_max_abs_deg / e1_law_rms_deg): max |e1|, RMS, IAE, ISE, ITAE, settling time;
observer RMSE of d_hat - d_true; the elevator command (held from its tick to the next, so
its integrals are left-rectangle sums): max, effort, total variation per second, time
beyond the limits, runaway; dominant frequency and amplitude of the command and of q, a
limit-cycle flag; event windows and post_fault add the recovery and fault detection
times. Whole run: elevator extremes and total variation, fixed_time_bound_s (Theorem 12).
"""
from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from ftcbed.flight.record import engine_count
from ftcbed.scenario.reference import common_reference_rad

SETTLING_BAND_DEG = 0.1

_WINDOW_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
_RESERVED = re.compile(r"^(pre_fault|post_fault|run|event_[0-9]+)$")


@dataclass(frozen=True, slots=True)
class MetricsWindow:
    """A user window [start_s, end_s) (end_s null: to the end of the run)."""

    name: str
    start_s: float
    end_s: float | None = None

    def __post_init__(self):
        if not _WINDOW_NAME.match(self.name) or len(self.name) > 40:
            raise ValueError(f"name: {self.name!r} must be a short word (a letter, then letters, "
                             "digits, '_'): it names table columns")
        if _RESERVED.match(self.name):
            raise ValueError(f"name: {self.name!r} is a built-in window (pre_fault, post_fault, "
                             "run, event_<k>)")
        if not self.start_s >= 0.0:
            raise ValueError(f"start_s: must be >= 0, got {self.start_s}")
        if self.end_s is not None and not self.end_s > self.start_s:
            raise ValueError(f"end_s: must be after start_s ({self.start_s:g} s), got {self.end_s}")


@dataclass(frozen=True, slots=True)
class MetricsSpec:
    """The scenario's `metrics:` section (docs/metrics.md, docs/scenarios.md)."""

    windows: tuple[MetricsWindow, ...] = ()
    settling_band_deg: float = SETTLING_BAND_DEG
    detection_sigma: float = 5.0
    detection_floor_rad_s2: float = 0.05
    detection_reference_s: float = 5.0
    oscillation_min_hz: float = 1.0
    limit_cycle_amplitude_deg: float = 0.5
    limit_cycle_min_s: float = 4.0
    runaway_travel_factor: float = 2.0
    runaway_min_s: float = 0.5

    def __post_init__(self):
        if not 0.005 <= self.settling_band_deg <= 10.0:
            # below 0.005 deg is a band no flight model resolves: a value in radians
            hint = " (is it in radians?)" if 0.0 < self.settling_band_deg < 0.005 else ""
            raise ValueError(f"settling_band_deg: must be in [0.005, 10] deg, got "
                             f"{self.settling_band_deg}{hint}")
        for name, lo, hi in (("detection_sigma", 0.0, 100.0),
                             ("detection_reference_s", 0.0, 3600.0),
                             ("oscillation_min_hz", 0.0, 1000.0),
                             ("limit_cycle_amplitude_deg", 0.0, 90.0),
                             ("limit_cycle_min_s", 0.0, 3600.0),
                             ("runaway_min_s", 0.0, 3600.0)):
            v = getattr(self, name)
            if not lo < v <= hi:
                raise ValueError(f"{name}: must be in ({lo:g}, {hi:g}], got {v}")
        if not 0.0 <= self.detection_floor_rad_s2 <= 1000.0:
            raise ValueError(f"detection_floor_rad_s2: must be in [0, 1000] rad/s^2, got "
                             f"{self.detection_floor_rad_s2}")
        if not 1.0 <= self.runaway_travel_factor <= 1000.0:
            raise ValueError(f"runaway_travel_factor: must be in [1, 1000] (a multiple of the "
                             f"surface travel), got {self.runaway_travel_factor}")
        seen: dict[str, int] = {}
        for i, w in enumerate(self.windows):
            if w.name in seen:
                raise ValueError(f"windows.{i}.name: {w.name!r} is already windows.{seen[w.name]}")
            seen[w.name] = i

    @classmethod
    def from_meta(cls, meta: Mapping) -> "MetricsSpec":
        """The spec a record was flown with (meta['scenario']['metrics']; the defaults for
        a record written before the section existed)."""
        d = ((meta or {}).get("scenario") or {}).get("metrics")
        if not isinstance(d, Mapping):
            return cls()
        kw = {k: v for k, v in d.items() if k in cls.__dataclass_fields__}   # newer keys: ignored
        kw["windows"] = tuple(MetricsWindow(**w) if isinstance(w, Mapping) else w
                              for w in kw.get("windows") or ())
        return cls(**kw)


# ---------------------------------------------------------------- helpers

def _nan_to_none(x):
    if isinstance(x, dict):
        return {k: _nan_to_none(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_nan_to_none(v) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return None if not math.isfinite(x) else x
    return x


def _max_abs_deg(x: np.ndarray) -> float:
    """max |x| in degrees over the finite samples (NaN when there are none)."""
    x = x[np.isfinite(x)]
    return float(np.degrees(np.max(np.abs(x)))) if x.size else math.nan


def _tv_deg_s(t: np.ndarray, u_rad: np.ndarray) -> float:
    """Total variation of a command per second, sum |u_k+1 - u_k| (deg) / (t_last - t_first)."""
    dur = float(t[-1] - t[0]) if t.size > 1 else 0.0
    return float(np.sum(np.abs(np.diff(np.degrees(u_rad))))) / dur if dur > 0 else math.nan


def _select(t: np.ndarray, t_start: float, t_end: float) -> np.ndarray:
    """The window's samples: t_start <= t < t_end (to the last sample if t_end is inf)."""
    if math.isfinite(t_end):
        return (t >= t_start - 1e-9) & (t < t_end - 1e-9)
    return t >= t_start - 1e-9


def _rows_in(t: np.ndarray, t_lo: float, t_hi: float, ordered: bool):
    """The rows with t_lo <= t < t_hi: a slice found by bisection when t is non-decreasing
    (`ordered`), else a boolean mask (the same rows)."""
    if ordered:
        i0, i1 = np.searchsorted(t, (t_lo, t_hi), side="left")
        return slice(int(i0), max(int(i0), int(i1)))
    return (t >= t_lo) & (t < t_hi)


def trapezoid(t: np.ndarray, y: np.ndarray) -> float:
    """Trapezoid integral of y over t, leaving out non-finite samples (0 for < 2 samples)."""
    ok = np.isfinite(y)
    t, y = t[ok], y[ok]
    if t.size < 2:
        return 0.0
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def held_integral(t: np.ndarray, u: np.ndarray) -> float:
    """Integral of a signal held from each sample to the next (zero-order hold) over
    [t_first, t_last]: sum u_k (t_k+1 - t_k), k = 0..n-2, over the finite samples."""
    ok = np.isfinite(u)
    t, u = t[ok], u[ok]
    if t.size < 2:
        return 0.0
    return float(np.sum(u[:-1] * np.diff(t)))


def settling_time(t: np.ndarray, e_deg: np.ndarray, band_deg: float) -> float:
    """From t[0] until |e| is back inside the band for good: t of the first sample after
    the last one outside (0 if never outside; NaN if the last sample is outside)."""
    out_of_band = np.nonzero(np.abs(e_deg) > band_deg)[0]
    if out_of_band.size == 0:
        return 0.0
    if out_of_band[-1] == e_deg.size - 1:
        return math.nan
    return float(t[out_of_band[-1] + 1] - t[0])


def _longest_run(t: np.ndarray, flag: np.ndarray) -> float:
    """Longest stretch of consecutive held samples with flag set: sum of their hold
    intervals (t_k+1 - t_k; the last sample holds 0): the largest partial sum, over the
    stretches, of their intervals added one by one in order (np.cumsum of the stretch:
    a sequential sum), NaN partial sums left out. 0 without a flagged sample."""
    if t.size == 0:
        return 0.0
    dt = np.append(np.diff(t), 0.0)
    f = np.concatenate(([False], np.asarray(flag, dtype=bool), [False]))
    edges = np.flatnonzero(f[1:] != f[:-1])           # starts and ends of the stretches
    best = 0.0
    for s, e in zip(edges[::2], edges[1::2]):
        c = np.cumsum(dt[s:e])
        c = c[~np.isnan(c)]
        if c.size:
            best = max(best, float(c.max()))
    return float(best)


DETREND_DEGREE = 3     # the polynomial removed before the spectral peak search


def _lsq(m: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Least-squares coefficients of x on the columns of m (normal equations: the columns
    here are O(1) on [0, 1] and well conditioned; SVD when they are not)."""
    g = m.T @ m
    if np.linalg.cond(g) < 1e10:
        return np.linalg.solve(g, m.T @ x)
    return np.linalg.lstsq(m, x, rcond=None)[0]


LONG_WINDOW = 1 << 17   # samples: longer windows are fitted a block of ROW_BLOCK rows at a time
ROW_BLOCK = 1 << 16


def _row_blocks(n: int) -> list[tuple[int, int]]:
    """The row blocks [lo, hi) a window of n samples is fitted in: one block up to
    LONG_WINDOW samples (every window of the 40 s scenarios), else ROW_BLOCK rows each."""
    if n <= LONG_WINDOW:
        return [(0, n)]
    return [(lo, min(n, lo + ROW_BLOCK)) for lo in range(0, n, ROW_BLOCK)]


def _lsq_rows(part, blocks: list[tuple[int, int]]) -> tuple[np.ndarray, np.ndarray | None]:
    """Least-squares coefficients of y on the columns of m, given a block of rows at a time
    by part(lo, hi) -> (m, y). One block: `_lsq(m, y)`, and that m (for reuse). More: the
    normal equations summed over the blocks (memory: one block's m, not the window's; the
    sums in another order than one product, so equal to round-off), solved as `_lsq`
    solves them (least-norm on the normal equations when ill-conditioned), and None."""
    if len(blocks) == 1:
        m, y = part(*blocks[0])
        return _lsq(m, y), m
    g = b = None
    for lo, hi in blocks:
        m, y = part(lo, hi)
        gb, bb = m.T @ m, m.T @ y
        g, b = (gb, bb) if g is None else (g + gb, b + bb)
    if np.linalg.cond(g) < 1e10:
        return np.linalg.solve(g, b), None
    return np.linalg.lstsq(g, b, rcond=None)[0], None


def dominant_component(t: np.ndarray, x: np.ndarray, min_hz: float) -> tuple[float, float]:
    """(frequency Hz, amplitude) of the dominant component above min_hz (_dominant)."""
    return _dominant(t, x, min_hz)[:2]


def _dominant(t: np.ndarray, x: np.ndarray, min_hz: float) -> tuple[float, float, float]:
    """Dominant frequency (Hz) and amplitude (units of x) of a uniformly sampled signal
    above `min_hz`: the largest local maximum, at f >= min_hz, of the Hann-windowed,
    zero-padded (>= 8x) periodogram of x minus its least-squares cubic (a trend, a ramp or
    a runaway's curvature is not an oscillation), its position refined by a parabola
    through the log-power of the three bins around it; the amplitude is that of the
    sinusoid at that frequency in a joint least-squares fit (sine, cosine, cubic),
    weighted by the same Hann window (so that content at other frequencies, e.g. a large
    slow transient, hardly leaks into it; exact for a pure sine). (NaN,
    NaN) if there are fewer than 8 samples, they cover (n dt) less than one period at
    min_hz, min_hz is at or above the Nyquist frequency, the signal is a cubic to
    round-off (1e-9 of its RMS), or the spectrum has no peak above min_hz (no
    oscillation). A non-finite sample ends the signal (its leading finite part is
    analysed). Memory on long windows (> LONG_WINDOW samples): both fits in row blocks
    (`_lsq_rows`), the periodogram in sub-spectra (`_spectral_peak`): the residual, the
    Hann window and the folded signal, ~60 bytes a sample at the peak with the transients
    (tracemalloc, 3600 s at 100 Hz), instead of ~113."""
    ok = np.isfinite(x)
    if not ok.all():                    # a terminated run: the leading finite part
        stop = int(np.argmin(ok))
        t, x = t[:stop], x[:stop]
    n = x.size
    if n < 8:
        return math.nan, math.nan, math.nan
    dt = float(np.median(np.diff(t)))
    span = float(t[-1] - t[0])
    if not (dt > 0 and (span + dt) * min_hz >= 1.0 - 1e-9 and 0.5 / dt > min_hz):
        return math.nan, math.nan, math.nan
    blocks = _row_blocks(n)

    def cubic(lo, hi):                  # the detrending cubic's columns, rows lo..hi-1
        return np.vander((t[lo:hi] - t[0]) / span, DETREND_DEGREE + 1), x[lo:hi]

    c, poly = _lsq_rows(cubic, blocks)
    r = np.empty(n)
    for lo, hi in blocks:
        r[lo:hi] = x[lo:hi] - (poly if poly is not None else cubic(lo, hi)[0]) @ c
    del poly
    r_ms = np.mean(r ** 2)
    if not np.sqrt(r_ms) > 1e-9 * np.sqrt(np.mean(x ** 2)):
        return math.nan, math.nan, math.nan     # a cubic (or zero) to round-off
    nf = 1 << int(math.ceil(math.log2(8 * n)))
    hann = np.hanning(n)
    r *= hann
    # the bins f_i = i df of np.fft.rfftfreq(nf, dt) at or above min_hz: i >= i_min
    df = 1.0 / (nf * dt)
    i_min = _first_bin_at(df, min_hz)
    peak = _spectral_peak(r, nf, i_min)
    del r
    if peak is None:
        return math.nan, math.nan, math.nan
    k, p3 = peak
    la, lb, lc = np.log(p3 + 1e-300)
    den = la - 2 * lb + lc
    shift = 0.5 * (la - lc) / den if den < 0 else 0.0
    fk = float(np.float64(k) * df + shift * df)   # f[k] + shift (f[1] - f[0])

    def fit(lo, hi):                    # the joint fit's columns cos, sin, the cubic's
        tb = t[lo:hi] - t[0]
        w = 2 * math.pi * fk * tb
        sw = np.sqrt(hann[lo:hi])[:, None]   # Hann-weighted: far content barely leaks in
        m = np.empty((hi - lo, 2 + DETREND_DEGREE + 1))
        m[:, 0] = np.cos(w)
        m[:, 1] = np.sin(w)
        del w
        m[:, 2:] = np.vander(tb / span, DETREND_DEGREE + 1)
        m *= sw
        return m, x[lo:hi] * sw[:, 0]

    c, _ = _lsq_rows(fit, blocks)
    amp = float(math.hypot(c[0], c[1]))
    return fk, amp, float(amp ** 2 / 2.0 / r_ms)


_SPECTRUM_BLOCK = 1 << 16   # bins per block: a multiple of every SIMD width


def _power_spectrum(y: np.ndarray, nf: int) -> np.ndarray:
    """|rfft(y, nf)|^2, nf // 2 + 1 bins, as a view into the FFT's output (memory: that
    output alone, 16 bytes per bin): the magnitudes overwrite the real parts a block of
    _SPECTRUM_BLOCK bins at a time (each block contiguous, so every bin goes through
    np.abs as in one call on the whole array), then are squared in place."""
    x = np.fft.rfft(y, nf)
    p = x.real
    for i in range(0, x.size, _SPECTRUM_BLOCK):
        p[i:i + _SPECTRUM_BLOCK] = np.abs(x[i:i + _SPECTRUM_BLOCK])
    np.square(p, out=p)
    return p


SPECTRUM_EXACT_BINS = 1 << 20   # nf up to this: one rfft; beyond, in sub-spectra
SUB_SPECTRUM_BINS = 1 << 17     # bins per sub-spectrum (memory: ~100 bytes per bin)


def _spectral_peak(y: np.ndarray, nf: int, i_min: int,
                   sub_bins: int = SUB_SPECTRUM_BINS) -> tuple[int, np.ndarray] | None:
    """The highest local maximum of the periodogram p = |rfft(y, nf)|^2 among the bins
    i_min..nf/2-1 (p[i] > p[i-1] and p[i] >= p[i+1]; the lowest such bin among equal
    ones): (k, p[k-1:k+2]), None if there is none. nf <= SPECTRUM_EXACT_BINS: from one
    rfft (_power_spectrum). Longer (windows of > 2^17 samples, ~22 min at 100 Hz): the
    same spectrum in nf / sub_bins interleaved sub-spectra p[P j + s] (`_sub_spectrum`),
    searched one at a time with their neighbours, so memory is bounded by sub_bins and
    not by nf (the same bins to round-off, ~1e-16 of the peak: not bit for bit)."""
    size = nf // 2 + 1
    if nf <= SPECTRUM_EXACT_BINS:
        p = _power_spectrum(y, nf)
        mid = p[i_min:-1]               # candidates i_min..size-2 (a peak has two neighbours)
        idx = np.nonzero((mid > p[i_min - 1:-2]) & (mid >= p[i_min + 1:]))[0] + i_min
        if idx.size == 0:
            return None
        k = int(idx[np.argmax(p[idx])])
        return k, p[k - 1:k + 2].copy()
    q = sub_bins
    n_sub = nf // q                     # P sub-spectra of q bins: bin i = P j + s
    rows = -(-y.size // q)
    folded = np.zeros((rows, q))
    folded.reshape(-1)[:y.size] = y
    nan = np.array([np.nan])
    first = _sub_spectrum(folded, 0, n_sub, nf)
    last = _sub_spectrum(folded, n_sub - 1, n_sub, nf)
    best = None                          # (p[k], k, p[k-1:k+2])
    left, cur = np.concatenate((nan, last[:-1])), first   # p[P j - 1] = last[j - 1]
    for s in range(n_sub):
        if s + 1 < n_sub - 1:
            nxt = _sub_spectrum(folded, s + 1, n_sub, nf)
        elif s + 1 == n_sub - 1:
            nxt = last
        else:                            # p[P j + P] = first[j + 1]
            nxt = np.concatenate((first[1:], nan))
        j_lo = max(0, -(-(i_min - s) // n_sub))
        j_hi = (size - 2 - s) // n_sub + 1        # bins up to size - 2
        if j_hi > j_lo:
            c, lft, rgt = cur[j_lo:j_hi], left[j_lo:j_hi], nxt[j_lo:j_hi]
            cand = np.nonzero((c > lft) & (c >= rgt))[0]
            if cand.size:
                j = int(cand[np.argmax(c[cand])])
                v, i = float(c[j]), n_sub * (j + j_lo) + s
                if best is None or v > best[0] or (v == best[0] and i < best[1]):
                    best = (v, i, np.array([lft[j], c[j], rgt[j]]))
        left, cur = cur, nxt
    return None if best is None else (best[1], best[2])


def _sub_spectrum(folded: np.ndarray, s: int, n_sub: int, nf: int) -> np.ndarray:
    """p[n_sub j + s], j = 0..q-1, of p = |rfft(y, nf)|^2 (nf = n_sub q, q a power of two)
    from y folded into rows of q samples (folded[k, m] = y[k q + m], zero past the end):
    the q-point DFT of W^(s m) sum_k W_P^(s k) folded[k, m] (W = exp(-2 pi i / nf), W_P =
    W^q). W^(s m) is W^(s m_hi h) W^(s m_lo) for m = m_hi h + m_lo, h = 2^(log2(q) // 2):
    two tables of ~sqrt(q) values each, one product per bin."""
    q = folded.shape[1]
    h = 1 << (q.bit_length() - 1) // 2
    k = np.arange(folded.shape[0], dtype=np.int64)
    ang_k = ((s * k) % n_sub) * (-2.0 * math.pi / n_sub)
    z = (np.cos(ang_k) @ folded) + 1j * (np.sin(ang_k) @ folded)
    w = -2.0 * math.pi / nf
    hi = ((s * h * np.arange(q // h, dtype=np.int64)) % nf) * w
    lo = ((s * np.arange(h, dtype=np.int64)) % nf) * w
    tw = np.multiply.outer(np.cos(hi) + 1j * np.sin(hi), np.cos(lo) + 1j * np.sin(lo))
    z *= tw.reshape(-1)
    x = np.fft.fft(z)
    p = x.real * x.real
    p += x.imag * x.imag
    return p


def _first_bin_at(df: float, f_hz: float) -> int:
    """The first bin i >= 1 whose frequency i * df (as np.fft.rfftfreq computes it) is at
    or above f_hz."""
    i = max(1, int(math.ceil(f_hz / df)) if math.isfinite(f_hz / df) else 1)
    while i > 1 and (i - 1) * df >= f_hz:
        i -= 1
    while not i * df >= f_hz:
        i += 1
    return i


LC_SEGMENTS = 4         # a limit cycle spans this many consecutive segments
LC_MIN_SHARE = 0.5      # ... each a spectral line: its component holds >= half the variance


def limit_cycle(t: np.ndarray, u_deg: np.ndarray, spec: MetricsSpec,
                memo: dict | None = None) -> dict:
    """Sustained oscillation of the command. The window is cut into consecutive segments
    of L = limit_cycle_min_s / 4 from its first sample (a last piece shorter than 0.9 L is
    dropped); a segment oscillates when its dominant component (_dominant, f >=
    oscillation_min_hz) has an amplitude >= limit_cycle_amplitude_deg and holds at least
    LC_MIN_SHARE = 0.5 of the segment's detrended variance (a spectral line, not a
    broadband command chasing turbulence). The longest
    run of consecutive oscillating segments whose frequencies agree within 20 % lasts
    limit_cycle_s = (segments) x L; limit_cycle = limit_cycle_s >= limit_cycle_min_s
    (4 segments). An oscillation lasting >= limit_cycle_min_s + L is always flagged, one
    shorter than limit_cycle_min_s - 2 L never is (segment alignment). Frequency and
    amplitude: medians over that run when it is a limit cycle (else null). A window of
    fewer than 4 segments: all null (too short to tell). memo: _dominant's results by a
    digest of the segment's samples, shared by the windows of one run (post_fault's
    segments are the run window's: each is analysed once; the same numbers)."""
    seg = spec.limit_cycle_min_s / LC_SEGMENTS
    none = {"limit_cycle": None, "limit_cycle_s": math.nan, "limit_cycle_freq_hz": math.nan,
            "limit_cycle_amplitude_deg": math.nan}
    if t.size < 2:
        return none
    held = float(t[-1] - t[0]) + float(np.median(np.diff(t)))     # the last sample holds dt
    n_seg = int(math.floor(held / seg + 0.1 + 1e-9))
    if n_seg < LC_SEGMENTS:
        return none
    best: list = []
    cur: list = []
    # on a sorted time grid a segment's samples are one slice, found by bisection (not a
    # mask over the whole window per segment: O(segments x samples) on a long run)
    ordered = bool(np.all(t[1:] >= t[:-1]))
    for j in range(n_seg):
        lo = t[0] + j * seg
        rows = _rows_in(t, lo - 1e-9, lo + seg - 1e-9, ordered)
        tj, uj = t[rows], u_deg[rows]
        if isinstance(rows, slice):              # copies, as a mask selection gives
            tj, uj = tj.copy(), uj.copy()
        if memo is None:
            fj, aj, share = _dominant(tj, uj, spec.oscillation_min_hz)
        else:
            h = hashlib.blake2b(tj.tobytes(), digest_size=16)
            h.update(uj.tobytes())
            key = (h.digest(), tj.size, spec.oscillation_min_hz)
            if key not in memo:
                memo[key] = _dominant(tj, uj, spec.oscillation_min_hz)
            fj, aj, share = memo[key]
        osc = math.isfinite(aj) and aj >= spec.limit_cycle_amplitude_deg and share >= LC_MIN_SHARE
        if osc and cur and abs(fj - cur[-1][0]) > 0.2 * max(fj, cur[-1][0]):
            cur = []
        cur = cur + [(fj, aj)] if osc else []
        if len(cur) > len(best):
            best = cur
    lc = len(best) >= LC_SEGMENTS
    return {"limit_cycle": bool(lc), "limit_cycle_s": len(best) * seg,
            "limit_cycle_freq_hz": float(np.median([c[0] for c in best])) if lc else math.nan,
            "limit_cycle_amplitude_deg": float(np.median([c[1] for c in best])) if lc else math.nan}


# ---------------------------------------------------------------- windows

def window_metrics(a: Mapping[str, np.ndarray], t_start: float, t_end: float,
                   spec: MetricsSpec | None = None,
                   limits_rad: tuple[float, float] | None = None,
                   memo: dict | None = None,
                   reference_rad: np.ndarray | None = None,
                   lateral_limits_rad: Mapping | None = None) -> dict | None:
    """The metrics of one window [t_start, t_end) (module docstring; docs/metrics.md).
    limits_rad: the surface limits (min, max) for the saturation and runaway metrics
    (null without them). None if the window holds no sample. memo: shared by the windows
    of one run (limit_cycle). reference_rad: x1c of every row (rad, shape (N,)) e1 is
    measured against (compute_metrics passes `common_reference`; None: the law's reported
    gamma_ref_rad, for callers without a scenario). lateral_limits_rad: the aileron and
    rudder travel for their saturation (lateral_metrics)."""
    spec = spec or MetricsSpec()
    band = spec.settling_band_deg
    t = a["t_s"]
    sel = _select(t, t_start, t_end)
    if not sel.any():
        return None
    g = a["gamma_rad"][sel]
    law_ref = a["gamma_ref_rad"][sel]
    e1 = np.degrees(g - (law_ref if reference_rad is None else reference_rad[sel]))
    e1_law = np.degrees(g - law_ref)
    law_ok = bool(np.isfinite(e1_law).all())      # the law reports x1c (else: null)
    tw = t[sel]
    err = a["d_hat"][sel] - a["d_true"][sel]
    rmse = np.sqrt(np.nanmean(err ** 2, axis=0)) if np.isfinite(err).any() else np.full(3, np.nan)
    del err                             # (memory: the window's largest temporary)
    out = {
        "t_start_s": float(tw[0]), "t_end_s": float(tw[-1]),
        "e1_max_abs_deg": float(np.max(np.abs(e1))),
        "e1_rms_deg": float(np.sqrt(np.mean(e1 ** 2))),
        "e1_law_max_abs_deg": float(np.max(np.abs(e1_law))) if law_ok else math.nan,
        "e1_law_rms_deg": float(np.sqrt(np.mean(e1_law ** 2))) if law_ok else math.nan,
        "settling_time_s": settling_time(tw, e1, band),
        "settling_band_deg": band,
        "observer_rmse": [float(v) for v in rmse],
    }
    out["iae_deg_s"] = trapezoid(tw, np.abs(e1))
    out["ise_deg2_s"] = trapezoid(tw, e1 ** 2)
    out["itae_deg_s2"] = trapezoid(tw, (tw - tw[0]) * np.abs(e1))
    if not np.isfinite(e1).any():
        # no reference x1c (an old record without its scenario and a law that reports
        # none): no e1 metric is defined, and none may look like perfect tracking
        for k in ("e1_max_abs_deg", "e1_rms_deg", "settling_time_s", "iae_deg_s", "ise_deg2_s",
                  "itae_deg_s2"):
            out[k] = math.nan
    del g, law_ref, e1, e1_law          # (memory: the columns below are read one by one)
    out.update(_command_metrics(a, sel, tw, spec, limits_rad, memo))
    if "q_rad_s" in a:
        fq, aq = dominant_component(tw, np.degrees(a["q_rad_s"][sel]), spec.oscillation_min_hz)
    else:
        fq = aq = math.nan
    out["q_peak_hz"], out["q_peak_amplitude_deg_s"] = fq, aq
    out.update(lateral_metrics(a, sel, tw, lateral_limits_rad))
    out.update(engine_metrics(a, sel))
    return out


LATERAL_KEYS = ("bank_max_abs_deg", "bank_error_max_abs_deg", "heading_error_max_abs_deg",
                "heading_error_rms_deg", "sideslip_max_abs_deg", "sideslip_error_max_abs_deg",
                "roll_rate_peak_deg_s",
                "aileron_max_abs_deg", "rudder_max_abs_deg", "aileron_effort_deg2_s",
                "rudder_effort_deg2_s", "aileron_at_limit_s", "aileron_at_limit_fraction",
                "rudder_at_limit_s", "rudder_at_limit_fraction")
ENGINE_KEYS = ("engine_thrust_asymmetry_max_n", "engine_throttle_cmd_asymmetry_max")
#: a surface within this fraction of its travel (max - min) of a limit is at the limit (a
#: hard-over's servo lag approaches the stop asymptotically: docs/metrics.md)
AT_LIMIT_FRACTION = 1e-3


def lateral_metrics(a: Mapping[str, np.ndarray], sel: np.ndarray, tw: np.ndarray,
                    limits_rad: Mapping | None = None) -> dict:
    """The lateral axis in one window (docs/metrics.md): bank |phi| max; bank error
    |bank_cmd - phi| max where the reference commands a bank (NaN elsewhere); heading error
    wrap(heading_cmd - psi) max |.| and rms; sideslip excursion |beta| max and error
    |sideslip_cmd - beta| max (records with the sideslip command); roll-rate peak
    |p| max; aileron / rudder surface max |.| and effort (integral of the surface^2, held
    per tick, deg^2 s); saturation: the time the surface is at a travel limit of
    `limits_rad` ({"aileron" | "rudder": (min, max) rad}, the record's meta
    lateral_limits_rad; within AT_LIMIT_FRACTION of the travel), held per tick (s), and that time over the
    window's. NaN for a column the record lacks (older records, a plant without the
    surface) and for saturation without the surface's limits."""
    out: dict = {k: math.nan for k in LATERAL_KEYS}

    def col(name):
        return a[name][sel] if name in a else None

    # each column is read where it is used and let go after (memory: a long window's
    # columns are the metrics step's peak)
    phi = col("phi_rad")
    if phi is not None:
        out["bank_max_abs_deg"] = _max_abs_deg(phi)
        bank = col("bank_cmd_rad")
        if bank is not None and np.isfinite(bank).any():
            out["bank_error_max_abs_deg"] = _max_abs_deg((bank - phi)[np.isfinite(bank)])
        del bank
    del phi
    psi, head = col("psi_rad"), col("heading_cmd_rad")
    if psi is not None and head is not None and np.isfinite(head).any():
        ok = np.isfinite(head)
        d = head[ok] - psi[ok]
        del psi, head
        e = np.degrees(np.arctan2(np.sin(d), np.cos(d)))
        del d
        out["heading_error_max_abs_deg"] = float(np.max(np.abs(e)))
        out["heading_error_rms_deg"] = float(np.sqrt(np.mean(e ** 2)))
        del e
    else:
        del psi, head
    beta = col("beta_rad")
    if beta is not None:
        out["sideslip_max_abs_deg"] = _max_abs_deg(beta)
        cmd = col("sideslip_cmd_rad")
        if cmd is not None and np.isfinite(cmd).any():
            out["sideslip_error_max_abs_deg"] = _max_abs_deg((cmd - beta)[np.isfinite(cmd)])
        del cmd
    del beta
    p = col("p_rad_s")
    if p is not None:
        out["roll_rate_peak_deg_s"] = _max_abs_deg(p)
    del p
    for s in ("aileron", "rudder"):
        u = col(f"{s}_rad")
        if u is not None and np.isfinite(u).any():
            out[f"{s}_max_abs_deg"] = _max_abs_deg(u)
            out[f"{s}_effort_deg2_s"] = held_integral(tw, np.degrees(u) ** 2)
            lim = (limits_rad or {}).get(s)
            if lim is not None and all(v is not None and math.isfinite(v) for v in lim):
                tol = AT_LIMIT_FRACTION * (lim[1] - lim[0])
                with np.errstate(invalid="ignore"):
                    at = ((u >= lim[1] - tol) | (u <= lim[0] + tol))
                at = np.where(np.isfinite(u), at.astype(float), np.nan)
                sat, span = held_integral(tw, at), held_integral(tw, np.isfinite(u) * 1.0)
                out[f"{s}_at_limit_s"] = sat
                out[f"{s}_at_limit_fraction"] = sat / span if span > 0 else math.nan
    return out


def uses_lateral_axis(arrays: Mapping, meta: Mapping | None) -> bool:
    """True for a record whose flight used the lateral axis: a law's aileron or rudder
    command, or a fault on an aileron, rudder or engine target (fig_lateral is drawn, the
    summary prints the lateral line)."""
    for key in ("aileron_cmd_rad", "rudder_cmd_rad"):
        y = arrays.get(key) if key in arrays else None
        if y is not None and np.isfinite(np.asarray(y, dtype=float)).any():
            return True
    return any(str(f.get("target")) not in ("elevator", "throttle")
               for f in (meta or {}).get("fault_events") or () if isinstance(f, dict))


def engine_metrics(a: Mapping[str, np.ndarray], sel: np.ndarray) -> dict:
    """A record with per-engine columns (ftcbed.flight.record.engine_columns: a plant with
    several engines) in one window: the largest thrust spread between the engines
    max_i T_i - min_i T_i over the window (N), and the same of the engines' throttle
    commands (1). NaN without those columns."""
    n = engine_count(a)
    out: dict = {k: math.nan for k in ENGINE_KEYS}
    if n < 2:
        return out
    for key, col in (("engine_thrust_asymmetry_max_n", "thrust_n"),
                     ("engine_throttle_cmd_asymmetry_max", "throttle_cmd")):
        x = np.stack([a[f"engine{i}_{col}"][sel] for i in range(n)], axis=1)
        ok = np.isfinite(x).all(axis=1)
        if ok.any():
            out[key] = float(np.max(np.ptp(x[ok], axis=1)))
    return out


def _command_metrics(a, sel, tw, spec: MetricsSpec, limits_rad, memo=None) -> dict:
    keys = ("elevator_cmd_max_abs_deg", "elevator_cmd_travel_ratio", "elevator_effort_deg2_s",
            "elevator_tv_deg_s", "elevator_saturated_s", "runaway_s", "runaway",
            "elevator_cmd_peak_hz", "elevator_cmd_peak_amplitude_deg")
    out: dict = {k: math.nan for k in keys}
    out["runaway"] = None
    out.update(limit_cycle(np.array([]), np.array([]), spec))
    if "elevator_cmd_rad" not in a:
        return out
    u = a["elevator_cmd_rad"][sel]
    ud = np.degrees(u)
    out["elevator_cmd_max_abs_deg"] = _max_abs_deg(u)
    out["elevator_effort_deg2_s"] = held_integral(tw, ud ** 2)
    ok = np.isfinite(u)
    out["elevator_tv_deg_s"] = _tv_deg_s(tw[ok], u[ok])
    if limits_rad is not None and limits_rad[0] < 0.0 < limits_rad[1]:
        lo, hi = float(limits_rad[0]), float(limits_rad[1])
        with np.errstate(invalid="ignore"):
            ratio = np.where(u >= 0.0, u / hi, u / lo)      # the command in travels, per side
        out["elevator_cmd_travel_ratio"] = float(np.max(ratio[ok])) if ok.any() else math.nan
        out["elevator_saturated_s"] = held_integral(tw, ((u > hi) | (u < lo)).astype(float))
        out["runaway_s"] = _longest_run(tw, ok & (ratio > spec.runaway_travel_factor))
        out["runaway"] = bool(out["runaway_s"] >= spec.runaway_min_s - 1e-9)
        del ratio
    out["elevator_cmd_peak_hz"], out["elevator_cmd_peak_amplitude_deg"] = \
        dominant_component(tw, ud, spec.oscillation_min_hz)
    out.update(limit_cycle(tw, ud, spec, memo))
    return out


def detection_time(a: Mapping[str, np.ndarray], onset_s: float, t_end: float, ref_start_s: float,
                   spec: MetricsSpec) -> float:
    """Fault detection from the observer: the reference band of d_hat_3 is mean +- (k sigma +
    floor) over [max(ref_start_s, onset - detection_reference_s), onset) (k =
    detection_sigma, floor = detection_floor_rad_s2, sigma the population standard
    deviation); the detection time is t - onset of the first sample in [onset, t_end)
    outside it. NaN if it never leaves it, if the reference holds fewer than two finite
    samples, or if the law has no observer (NaN d_hat)."""
    if "d_hat" not in a:
        return math.nan
    t = a["t_s"]
    d3 = a["d_hat"][:, 2]
    ref = _select(t, max(ref_start_s, onset_s - spec.detection_reference_s), onset_s)
    r = d3[ref]
    r = r[np.isfinite(r)]
    if r.size < 2:
        return math.nan
    mu, half = float(np.mean(r)), spec.detection_sigma * float(np.std(r)) + spec.detection_floor_rad_s2
    after = _select(t, onset_s, t_end)
    with np.errstate(invalid="ignore"):
        outside = np.nonzero(after & (np.abs(d3 - mu) > half))[0]
    return float(t[outside[0]] - onset_s) if outside.size else math.nan


def fault_onsets(meta: Mapping) -> list[tuple[float, list[dict]]]:
    """Distinct fault onsets in time order, each with its events (meta['fault_events'],
    with their index in the scenario; then meta['sensor_fault_events'], fdm/sensors.py,
    indexed 'sensors.faults.<i>' and labelled 'sensor <signal>')."""
    groups: dict[float, list[dict]] = {}
    for i, e in enumerate(meta.get("fault_events") or []):
        groups.setdefault(float(e["start_s"]), []).append({"index": i, **e})
    for i, e in enumerate(meta.get("sensor_fault_events") or []):
        groups.setdefault(float(e["start_s"]), []).append(
            {"index": f"sensors.faults.{i}", "target": f"sensor {e['sensor']}", **e})
    return sorted(groups.items())


def _event_label(events: list[dict]) -> str:
    parts = []
    for e in events:
        mag = e.get("magnitude")
        parts.append(f"{e.get('target')} {e.get('kind')}" + ("" if mag is None else f" {mag:g}"))
    return " + ".join(parts)


def _settings(spec: MetricsSpec) -> dict:
    """The metrics section the numbers were computed with (in metrics.json)."""
    return {f: ([{"name": w.name, "start_s": w.start_s, "end_s": w.end_s} for w in spec.windows]
                if f == "windows" else getattr(spec, f)) for f in MetricsSpec.__dataclass_fields__}


def common_reference(a: Mapping[str, np.ndarray], meta: Mapping) -> np.ndarray | None:
    """x1c of every row (rad, shape (N,)): the record's raw command gamma_cmd_rad through
    the prefilter of its scenario (meta['scenario']['reference']) at the control period,
    started at the flight-path angle the controller measured at t = 0 (meas_gamma_rad
    when gamma was sensed, else gamma_rad); ftcbed.scenario.reference.common_reference_rad.
    None for a record without its scenario (then e1 uses the law's gamma_ref_rad)."""
    ref = ((meta or {}).get("scenario") or {}).get("reference")
    rate = (meta or {}).get("control_rate_hz")
    t = a["t_s"]
    if not isinstance(ref, Mapping) or not rate or t.size == 0 or "gamma_cmd_rad" not in a:
        return None
    g0 = a["meas_gamma_rad"] if "meas_gamma_rad" in a else a["gamma_rad"]
    return common_reference_rad(a["gamma_cmd_rad"], float(g0[0]),
                                ref.get("prefilter", "first_order"),
                                float(ref.get("prefilter_bandwidth_rad_s", 5.0)),
                                1.0 / float(rate))


def compute_metrics(a: Mapping[str, np.ndarray], meta: Mapping, wall_time_s: float | None = None,
                    fixed_time_bound_s: float | None = None,
                    spec: MetricsSpec | None = None) -> dict:
    """metrics.json of a run: arrays (column -> ndarray) and meta of its record. spec: the
    metrics section (default: the one in meta['scenario'], else the defaults)."""
    spec = spec or MetricsSpec.from_meta(meta)
    t = a["t_s"]
    onsets = fault_onsets(meta)
    t_f = onsets[0][0] if onsets else math.inf
    lim = meta.get("elevator_limits_rad")
    lim = (float(lim[0]), float(lim[1])) if lim and all(
        v is not None and math.isfinite(float(v)) for v in lim) else None
    de = a["elevator_cmd_rad"]
    sim_time = float(t[-1]) if t.size else 0.0
    lat_lim = {k: (float(v[0]), float(v[1])) for k, v in
               (meta.get("lateral_limits_rad") or {}).items() if v is not None and len(v) == 2}

    cache: dict = {}
    memo: dict = {}             # limit-cycle segments the windows share
    x1c = common_reference(a, meta)

    def win(t0, t1):            # post_fault and the last event window often coincide
        if (t0, t1) not in cache:
            cache[(t0, t1)] = window_metrics(a, t0, t1, spec, lim, memo, x1c, lat_lim)
        w = cache[(t0, t1)]
        return None if w is None else dict(w, observer_rmse=list(w["observer_rmse"]))

    windows = {"pre_fault": win(0.0, t_f),
               "post_fault": win(t_f, math.inf) if math.isfinite(t_f) else None}
    if windows["post_fault"] is not None:
        w = windows["post_fault"]
        w["recovery_time_s"] = w["settling_time_s"]
        w["detection_time_s"] = detection_time(a, t_f, math.inf, 0.0, spec)
    windows["run"] = win(-math.inf, math.inf)
    for k, (onset, events) in enumerate(onsets):
        end = onsets[k + 1][0] if k + 1 < len(onsets) else math.inf
        w = win(onset, end)
        if w is not None:
            w["recovery_time_s"] = w["settling_time_s"]
            w["detection_time_s"] = detection_time(
                a, onset, end, onsets[k - 1][0] if k else 0.0, spec)
            w["onset_s"] = onset
            w["label"] = _event_label(events)
            w["fault_indices"] = [e["index"] for e in events]
        windows[f"event_{k}"] = w
    for uw in spec.windows:
        windows[uw.name] = win(uw.start_s, math.inf if uw.end_s is None else uw.end_s)
    out = {
        "exit_status": meta.get("exit_status"),
        "exit_time_s": meta.get("exit_time_s"),
        "plant": meta.get("plant"), "controller": meta.get("controller"),
        "scenario": meta.get("scenario_name"), "seed": meta.get("seed"),
        "windows": windows,
        "elevator_max_abs_deg": _max_abs_deg(de),
        "elevator_surface_max_abs_deg": _max_abs_deg(a["elevator_rad"]),
        "elevator_tv_deg_s": _tv_deg_s(t, de),
        "elevator_limits_deg": [math.degrees(v) for v in lim] if lim else None,
        "lateral_axis": uses_lateral_axis(a, meta),
        "settings": _settings(spec),
        "fixed_time_bound_s": fixed_time_bound_s,
        "simulated_time_s": sim_time,
        "wall_time_s": wall_time_s,
        "realtime_factor": (sim_time / wall_time_s) if wall_time_s else None,
    }
    return _nan_to_none(out)


# ---------------------------------------------------------------- flat view

TOP_KEYS = ("exit_status", "exit_time_s", "elevator_max_abs_deg", "elevator_surface_max_abs_deg",
            "elevator_tv_deg_s", "fixed_time_bound_s", "simulated_time_s", "wall_time_s",
            "realtime_factor")
# per window, in this order; observer_rmse is split into its three channels
WINDOW_KEYS = ("t_start_s", "t_end_s", "e1_max_abs_deg", "e1_rms_deg", "iae_deg_s", "ise_deg2_s",
               "itae_deg_s2", "settling_time_s", "observer_rmse_d1_rad_s", "observer_rmse_d2_rad_s",
               "observer_rmse_d3_rad_s2", "elevator_cmd_max_abs_deg", "elevator_cmd_travel_ratio",
               "elevator_effort_deg2_s", "elevator_tv_deg_s", "elevator_saturated_s", "runaway_s",
               "runaway", "elevator_cmd_peak_hz", "elevator_cmd_peak_amplitude_deg", "limit_cycle",
               "limit_cycle_s", "limit_cycle_freq_hz", "limit_cycle_amplitude_deg", "q_peak_hz",
               "q_peak_amplitude_deg_s", "e1_law_max_abs_deg", "e1_law_rms_deg") + LATERAL_KEYS \
    + ENGINE_KEYS
EVENT_KEYS = ("onset_s", "label", "recovery_time_s", "detection_time_s")
_RMSE = ("observer_rmse_d1_rad_s", "observer_rmse_d2_rad_s", "observer_rmse_d3_rad_s2")


def flat_metrics(metrics: dict) -> dict[str, float | bool | str | None]:
    """metrics.json as one flat mapping for tables: the top-level numbers (TOP_KEYS) and
    `<window>.<key>` for every window and WINDOW_KEYS (plus EVENT_KEYS for event_<k> and
    recovery/detection for post_fault), units in the names. A window that is null (no
    fault, empty) still has its columns, all None, so runs of one scenario share columns."""
    out: dict = {k: metrics.get(k) for k in TOP_KEYS}
    for name, w in (metrics.get("windows") or {}).items():
        keys: tuple[str, ...] = WINDOW_KEYS
        if name.startswith("event_"):
            keys = keys + EVENT_KEYS
        elif name == "post_fault":
            keys = keys + ("recovery_time_s", "detection_time_s")
        w = w or {}
        rmse = w.get("observer_rmse") or [None, None, None]
        for k in keys:
            out[f"{name}.{k}"] = rmse[_RMSE.index(k)] if k in _RMSE else w.get(k)
    return out
