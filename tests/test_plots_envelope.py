"""ftcbed.outputs.figures display decimation and title placement: a long record is drawn as its
per-bin envelope (line_envelope) with every extreme, its ends and its gaps kept, the
panels' limits and off-scale labels from every sample; a short record is drawn from every
sample; panel titles (placed without matplotlib's automatic pass) never meet an offset
text."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ftcbed.outputs import figures as plots
from ftcbed.outputs.figures import line_envelope
from test_plots import synthetic_record  # noqa: E402


def _reference_envelope(x, y, n_bins):
    """The M4 rule written as a plain loop: runs of ceil(n / n_bins) samples, each keeping
    its first, last, (first) minimum and (first) maximum finite sample in index order, a run
    without a finite sample its first and last sample."""
    n = len(y)
    k = -(-n // n_bins)
    xs, ys = [], []
    for s in range(0, n, k):
        run = list(range(s, min(s + k, n)))
        fin = [i for i in run if math.isfinite(y[i])]
        if fin:
            lo = min(fin, key=lambda i: (y[i], i))
            hi = max(fin, key=lambda i: (y[i], -i))
            pick = {fin[0], fin[-1], lo, hi}
        else:
            pick = {run[0], run[-1]}
        for i in sorted(pick):
            xs.append(x[i])
            ys.append(y[i])
    return np.array(xs), np.array(ys)


def test_line_envelope_equals_a_plain_loop_reference():
    """Random series (NaN holes, ties, a ragged last run) against the loop: exactly equal."""
    rng = np.random.default_rng(7)
    checked = 0
    for trial in range(400):
        n = int(rng.integers(10, 4000))
        n_bins = int(rng.integers(1, n // 5 + 1))
        x = np.arange(n) * 0.01
        y = rng.normal(size=n)
        if trial % 2:
            y[rng.integers(0, n, size=int(rng.integers(1, n)))] = np.nan
        if trial % 5 == 0:
            y = np.round(y)                      # many ties
        if trial % 7 == 0:
            y[n // 3: n // 3 + n // 4] = np.nan  # a long gap
        if n <= 4 * n_bins:
            continue
        xe, ye = line_envelope(x, y, n_bins)
        xr, yr = _reference_envelope(x, y, n_bins)
        assert np.array_equal(xe, xr) and np.array_equal(ye, yr, equal_nan=True), (trial, n, n_bins)
        checked += 1
    assert checked > 300


def test_line_envelope_keeps_extremes_ends_and_gaps():
    """Invariants of the display envelope: at most 4 points per bin, x in order, the first
    and last sample, every run's extremes (so any window of whole runs has the data's
    min and max: a one-sample spike stays), and a gap of many runs stays a gap."""
    n, n_bins = 360_001, 1506
    t = np.arange(n) / 100.0
    y = np.sin(0.01 * t) + 0.1 * np.random.default_rng(3).normal(size=n)
    y[123_457] = 40.0                                     # a 10 ms spike
    y[200_000:230_000] = np.nan                           # a 300 s outage
    xe, ye = line_envelope(t, y, n_bins)
    assert xe.size <= 4 * n_bins and np.all(np.diff(xe) >= 0.0)
    assert (xe[0], ye[0]) == (t[0], y[0]) and (xe[-1], ye[-1]) == (t[-1], y[-1])
    assert 40.0 in ye
    k = -(-n // n_bins)
    for start in range(0, n, 37 * k):                    # windows of 37 whole runs
        sl = slice(start, min(start + 37 * k, n))
        w = (xe >= t[sl][0]) & (xe <= t[sl][-1])
        if np.isfinite(y[sl]).any():
            assert np.nanmax(ye[w]) == np.nanmax(y[sl]) and np.nanmin(ye[w]) == np.nanmin(y[sl])
    inside = (xe > t[200_000 + k]) & (xe < t[230_000 - k])
    assert inside.any() and np.isnan(ye[inside]).all()   # the line breaks there
    # short input: returned as is
    xs, ys = line_envelope(t[:100], y[:100], 50)
    assert np.array_equal(xs, t[:100]) and np.array_equal(ys, y[:100])


def _line_points(fig):
    return [len(ln.get_xdata()) for ax in fig.axes for ln in ax.lines]


@pytest.mark.slow
def test_a_40_s_record_is_drawn_from_every_sample(monkeypatch):
    """4001 samples (5 a pixel column): every line holds what it holds without envelopes."""
    a, meta = synthetic_record()
    stems = plots.RUN_STEMS
    default = {s: _line_points(plots.run_figure(s, a, meta)) for s in stems}
    paper = {s: _line_points(plots.run_figure(s, a, meta, plots.make_look(style="paper")))
             for s in stems}
    assert max(max(v) for v in default.values()) == a["t_s"].size
    monkeypatch.setattr(plots, "ENVELOPE_MIN_SAMPLES_PER_PX", math.inf)
    assert default == {s: _line_points(plots.run_figure(s, a, meta)) for s in stems}
    assert paper == {s: _line_points(plots.run_figure(s, a, meta, plots.make_look(style="paper")))
                     for s in stems}


def _texts(fig):
    return sorted(t.get_text() for ax in fig.axes for t in ax.texts)


@pytest.mark.slow
def test_a_long_record_is_drawn_as_envelopes_with_the_full_records_limits(monkeypatch):
    """A 1200 s record (120 001 samples, 160 a pixel column): every long line is an
    envelope of at most 4 points per bin with the full line's ends and extremes; limits,
    off-scale labels and texts are those of the figure drawn from every sample, and the
    two renderings agree but for antialiasing."""
    a, meta = synthetic_record(duration_s=1200.0)
    n = a["t_s"].size
    stems = ("fig_gamma", "fig_elevator", "fig_disturbances", "fig_trajectory")
    env = {s: plots.run_figure(s, a, meta) for s in stems}
    monkeypatch.setattr(plots, "ENVELOPE_MIN_SAMPLES_PER_PX", math.inf)
    full = {s: plots.run_figure(s, a, meta) for s in stems}
    for s in stems:
        fe, ff = env[s], full[s]
        assert [ax.get_ylim() for ax in fe.axes] == [ax.get_ylim() for ax in ff.axes], s
        assert [ax.get_xlim() for ax in fe.axes] == [ax.get_xlim() for ax in ff.axes], s
        assert _texts(fe) == _texts(ff), s
        long_lines = 0
        for ax_e, ax_f in zip(fe.axes, ff.axes):
            assert len(ax_e.lines) == len(ax_f.lines)
            cols = ax_e.get_position().width * fe.get_figwidth() * fe.dpi
            for le, lf in zip(ax_e.lines, ax_f.lines):
                ye, yf = np.asarray(le.get_ydata(), float), np.asarray(lf.get_ydata(), float)
                if yf.size < n // 2:
                    assert np.array_equal(ye, yf, equal_nan=True)
                    continue
                long_lines += 1
                assert ye.size <= 4 * math.ceil(plots.ENVELOPE_BINS_PER_PX * cols)
                assert (ye[0], ye[-1]) == (yf[0], yf[-1])
                assert np.nanmax(ye) == np.nanmax(yf) and np.nanmin(ye) == np.nanmin(yf)
        assert long_lines >= 1, s
        fe.canvas.draw()
        ff.canvas.draw()
        pe = np.asarray(fe.canvas.buffer_rgba()).astype(int)
        pf = np.asarray(ff.canvas.buffer_rgba()).astype(int)
        assert pe.shape == pf.shape
        d = np.abs(pe - pf).max(axis=-1)
        # antialiasing inside dense bands differs by a few levels (measured: at most 8 %
        # of the pixels, mean 0.5 of 255); a curve drawn elsewhere would differ by more
        # than 64 levels along its whole length
        assert float(np.mean(d > 64)) < 1e-3 and float(d.mean()) < 1.0, (s, float(d.mean()))


@pytest.mark.slow
def test_titles_never_meet_an_offset_text():
    """The titled top panel of fig_disturbances and compare_disturbances with d1 of order
    1e-4 (an offset text "1e-4" above the panel's corner): the title keeps clear of it,
    as matplotlib's automatic title placement would have ensured."""
    a, meta = synthetic_record()
    a = dict(a, d_true=a["d_true"] * np.array([1e-2, 1.0, 1.0]),
             d_hat=a["d_hat"] * np.array([1e-2, 1.0, 1.0]))
    figs = [plots.run_figure(s, a, meta) for s in plots.RUN_STEMS]
    figs += [plots.compare_figure(k, [("a", a, meta), ("b", a, meta)]) for k in plots.COMPARE_FIGURES]
    with_offset = 0
    for fig in figs:
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        for ax in fig.axes:
            if not ax.get_title():
                continue
            tb = ax.title.get_window_extent(renderer)
            for other in fig.axes:
                if other.get_position().bounds != ax.get_position().bounds:
                    continue                      # the panel itself and its twins
                off = other.yaxis.offsetText
                if off.get_visible() and off.get_text():
                    with_offset += 1
                    ob = off.get_window_extent(renderer)
                    assert not (tb.x0 < ob.x1 and ob.x0 < tb.x1 and tb.y0 < ob.y1 and ob.y0 < tb.y1), \
                        (ax.get_title(), off.get_text())
    assert with_offset >= 2


@pytest.mark.parametrize("dpi", [110.0, 57.0])
def test_png_files_are_matplotlibs_own_and_reproducible(tmp_path, dpi):
    """save_figure writes matplotlib's own PNG (its own writer went: it saved 3.2 % of the
    figure step on an idle machine, under the 5 % bar; bench/results/png-figure-ab-idle.json):
    the file savefig writes, the same bytes when written again, with the figure's size, dpi
    and text chunks (a non-Latin-1 value too)."""
    from PIL import Image
    a, meta = synthetic_record()
    meta = {**meta, "seed": 7, "scenario_name": "synthétique ✈"}
    fig = plots.run_figure("fig_elevator", a, meta)
    md = plots.file_metadata("png", "fig_elevator", [meta])
    plots.save_figure(fig, tmp_path / "ours.png", "png", dpi, md)
    plots.save_figure(fig, tmp_path / "again.png", "png", dpi, md)
    fig.savefig(tmp_path / "pillow.png", dpi=dpi, format="png", metadata=md)
    ours = (tmp_path / "ours.png").read_bytes()
    assert ours == (tmp_path / "pillow.png").read_bytes() == (tmp_path / "again.png").read_bytes()
    im = Image.open(tmp_path / "ours.png")
    assert im.size == (int(10.0 * dpi), int(6.4 * dpi))   # FIGSIZE_IN["fig_elevator"]
    assert im.text["ftcbed:scenario_name"] == "synthétique ✈"
    # several formats at once: the PNG from the same drawing as the vector files
    paths = plots.plot_run(a, meta, tmp_path / "all", formats="png,svg", figures=("fig_gamma",))
    assert [p.name for p in paths] == ["fig_gamma.png", "fig_gamma.svg"]


