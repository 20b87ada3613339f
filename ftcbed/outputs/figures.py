"""Figures of one run (`plot_run`) and overlays of several runs (`plot_compare`).

Input: a record's columns and meta (docs/record.md). File stems are fixed, one file per
stem and format:

    plot_run      fig_gamma  fig_errors  fig_elevator  fig_throttle_airspeed
                  fig_disturbances  fig_wind  fig_trajectory
    plot_compare  <prefix>_gamma  <prefix>_errors  <prefix>_elevator
                  <prefix>_disturbances  <prefix>_airspeed      (prefix default "compare")

Options of both: `formats` (png, pdf, svg; several at once), `dpi` (default 110 screen,
300 paper) and `style` ("screen": 10 in wide, header, legends at the right; "paper": 3.5 in
single column, 8 pt, one legend below). The header's facts also go into the file's own
metadata; no time stamps, so a record gives the same PDF/SVG bytes. Panels with nothing to
show are left out (decided from the data and meta["capabilities"], never from names).
Long records are drawn as envelopes (every peak kept); `robust_limits` cuts long tails and
labels what was cut. matplotlib's object API only (Figure + Agg, style in an rc_context: no
rcParams leak, no pyplot figures). What each figure shows and how: docs/figures.md.
"""
from __future__ import annotations

import math
import sys
from importlib.metadata import version
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence
import json

import matplotlib

if "matplotlib.pyplot" not in sys.modules:
    matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch, Rectangle  # noqa: E402
from matplotlib.transforms import blended_transform_factory  # noqa: E402

from ftcbed.flight.metrics import common_reference, uses_lateral_axis  # noqa: E402
from ftcbed.flight.record import RecordError, engine_count, load_record  # noqa: E402

DPI = 110                                      # screen style default
PAPER_DPI = 300                                # paper style default (raster formats)
PAPER_WIDTH_IN = 3.5                           # single journal column
STYLES = ("screen", "paper")
FORMATS = ("png", "pdf", "svg")
DEFAULT_ELEVATOR_LIMITS_DEG = (-25.0, 25.0)   # the Aerosonde's surface limits (ftcbed_fcs.xml)
CALM_MPS = 1e-6                                # below this the wind panel says "calm"

RUN_FIGURES = ("fig_gamma.png", "fig_errors.png", "fig_elevator.png",
               "fig_throttle_airspeed.png", "fig_disturbances.png", "fig_wind.png",
               "fig_trajectory.png")
RUN_STEMS = tuple(Path(n).stem for n in RUN_FIGURES)
# the eighth run figure, written only for records with measured attitude signals
# (meas_alpha_rad, meas_q_rad_s, meas_theta_rad: a run with `sensors:`)
SENSOR_FIGURE = "fig_sensors.png"
SENSOR_STEM = Path(SENSOR_FIGURE).stem
# the lateral figure, written only for records of flights that use the lateral axis (a law's
# aileron or rudder command, or a fault on an aileron, rudder or engine)
LATERAL_FIGURE = "fig_lateral.png"
LATERAL_STEM = Path(LATERAL_FIGURE).stem
COMPARE_FIGURES = ("gamma", "errors", "elevator", "disturbances", "airspeed")

FIGSIZE_IN = {
    "fig_gamma": (10.0, 4.6),
    "fig_errors": (10.0, 7.2),
    "fig_elevator": (10.0, 6.4),
    "fig_throttle_airspeed": (10.0, 6.0),
    "fig_disturbances": (10.0, 7.2),
    "fig_wind": (10.0, 6.0),
    "fig_trajectory": (10.0, 4.6),
    "fig_sensors": (10.0, 7.2),
    "fig_lateral": (10.0, 8.4),
    "gamma": (10.0, 4.6),
    "errors": (10.0, 7.2),
    "elevator": (10.0, 6.4),
    "disturbances": (10.0, 7.2),
    "airspeed": (10.0, 4.6),
}
FIGSIZE_IN.update({f"{k}.png": v for k, v in list(FIGSIZE_IN.items()) if k.startswith("fig_")})


def figure_pixels(name: str, dpi: float = DPI) -> tuple[int, int]:
    """(width, height) in pixels of a screen-style figure `name` (a fig_* stem or file
    name, or a compare key) at `dpi`."""
    w, h = FIGSIZE_IN[name]
    return int(round(w * dpi)), int(round(h * dpi))


_COMMON_RC = {
    "axes.grid": True,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "legend.framealpha": 0.85,
    "legend.borderaxespad": 0.3,
    "agg.path.chunksize": 10000,
    "path.simplify": True,
    "axes.formatter.useoffset": False,
    "axes.formatter.limits": (-3, 4),
    "pdf.fonttype": 42,          # TrueType in PDF: text stays text (journals ask for it)
    "svg.hashsalt": "ftcbed",    # deterministic SVG ids
}

STYLE = {                        # screen
    **_COMMON_RC,
    "font.size": 9.0,
    "axes.titlesize": 10.0,
    "axes.titleweight": "bold",
    "axes.labelsize": 9.0,
    "grid.alpha": 0.35,
    "grid.linewidth": 0.6,
    "legend.fontsize": 8.0,
    "lines.linewidth": 1.3,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
}

PAPER_STYLE = {                  # every text 8 pt
    **_COMMON_RC,
    "font.size": 8.0,
    "axes.titlesize": 8.0,
    "axes.labelsize": 8.0,
    "legend.fontsize": 8.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "axes.linewidth": 0.6,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.4,
    "lines.linewidth": 1.0,
    "xtick.major.width": 0.6,
    "ytick.major.width": 0.6,
    "xtick.major.size": 2.5,
    "ytick.major.size": 2.5,
    "legend.handlelength": 1.8,
    "legend.columnspacing": 1.0,
    "legend.handletextpad": 0.4,
    "legend.borderpad": 0.3,
    "legend.labelspacing": 0.25,
    "legend.framealpha": 1.0,
    "axes.formatter.limits": (-5, 6),   # no "1e-3" offset text above a panel: it would meet the one above
}
PAPER_MIN_FONT_PT = 8.0

FAULT_COLOR = "#d62728"
RUN_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf",
              "#bcbd22", "#7f7f7f", "#d62728")


@dataclass(frozen=True)
class Look:
    """How figures are drawn: style, raster dpi, the formats written."""

    style: str = "screen"
    dpi: float = DPI
    formats: tuple[str, ...] = ("png",)

    @property
    def paper(self) -> bool:
        return self.style == "paper"

    @property
    def rc(self) -> dict:
        return PAPER_STYLE if self.paper else STYLE

    @property
    def annot_pt(self) -> float:
        return PAPER_MIN_FONT_PT if self.paper else 7.5

    def pick(self, screen, paper):
        return paper if self.paper else screen


def parse_formats(text_or_seq) -> tuple[str, ...]:
    """'png,pdf' or ('png', 'pdf') -> ('png', 'pdf'); ValueError on an unknown or repeated
    format or an empty list."""
    items = (tuple(s.strip().lower().lstrip(".") for s in text_or_seq.split(","))
             if isinstance(text_or_seq, str) else tuple(str(s).lower() for s in text_or_seq))
    if not items or any(not s for s in items):
        raise ValueError(f"expected a comma-separated list of {', '.join(FORMATS)}")
    for s in items:
        if s not in FORMATS:
            raise ValueError(f"unknown format {s!r} (choose from {', '.join(FORMATS)})")
    if len(set(items)) != len(items):
        raise ValueError("a format is given twice")
    return items


def make_look(formats=("png",), dpi: float | None = None, style: str = "screen") -> Look:
    """Validated options (ValueError with a one-line reason)."""
    if style not in STYLES:
        raise ValueError(f"unknown style {style!r} (choose from {', '.join(STYLES)})")
    fm = parse_formats(formats)
    if dpi is None:
        dpi = PAPER_DPI if style == "paper" else DPI
    try:
        dpi = float(dpi)
    except (TypeError, ValueError):
        raise ValueError(f"dpi must be a number, got {dpi!r}") from None
    if not 20.0 <= dpi <= 2400.0:
        raise ValueError(f"dpi must be in [20, 2400], got {dpi:g}")
    return Look(style=style, dpi=dpi, formats=fm)


# --------------------------------------------------------------------------- helpers


def robust_limits(values, *, pct: float = 0.5, tail: float = 1.0, margin: float = 0.06,
                  min_span: float = 0.0, include: Iterable[float] = (),
                  include_within: float = 1.0) -> tuple[float, float] | None:
    """Y-axis limits that a short spike cannot blow up.

    values: an array or a sequence of arrays (NaN/inf ignored). Let [p_lo, p_hi] be the
    `pct` and `100 - pct` percentiles and s = p_hi - p_lo (at least `min_span`). A side
    keeps the data's true extreme if it lies within `tail * s` of the percentile, otherwise
    that side is cut at the percentile (the caller annotates what is cut). Values in
    `include` (e.g. position limits, zero) are added when they lie within
    `include_within * s` of the range. The result is padded by `margin` of its span.

    Bound: the limits never exceed [p_lo - (tail + include_within) s, p_hi + (tail +
    include_within) s] plus the margin, whatever the extremes. None if no finite data.
    """
    arrs = [values] if isinstance(values, np.ndarray) else list(values)
    parts = [np.asarray(a, dtype=float).ravel() for a in arrs if a is not None]
    x = np.concatenate(parts) if parts else np.empty(0)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return None
    full_lo, full_hi = float(x.min()), float(x.max())
    p_lo, p_hi = (float(v) for v in np.percentile(x, [pct, 100.0 - pct]))
    span = max(p_hi - p_lo, min_span)
    lo = full_lo if full_lo >= p_lo - tail * span else p_lo
    hi = full_hi if full_hi <= p_hi + tail * span else p_hi
    for v in include:
        if v is not None and math.isfinite(v) and lo - include_within * span <= v <= hi + include_within * span:
            lo, hi = min(lo, v), max(hi, v)
    if hi - lo < min_span:
        mid = 0.5 * (hi + lo)
        lo, hi = mid - 0.5 * min_span, mid + 0.5 * min_span
    if hi - lo <= 0.0:   # constant data and no min_span
        d = max(abs(hi) * 0.05, 1e-6)
        lo, hi = lo - d, hi + d
    pad = margin * (hi - lo)
    return lo - pad, hi + pad


def _finite(y) -> bool:
    return y is not None and np.size(y) > 0 and bool(np.isfinite(y).any())


def _nonzero(y, tol: float = 0.0) -> bool:
    """Finite somewhere and not identically zero (|y| > tol somewhere)."""
    if not _finite(y):
        return False
    with np.errstate(invalid="ignore"):
        return bool(np.nanmax(np.abs(y)) > tol)


def _capable(meta, name: str, kind: str = "plant") -> bool:
    """False only when the record declares the plant's (controller's) capabilities
    (meta["plant_capabilities"] / meta["controller_capabilities"], or a generic
    meta["capabilities"]: a list of names or a {name: bool} mapping) and `name` is not
    among them. Undeclared (an older record, an empty list): the data decide."""
    caps = meta.get(f"{kind}_capabilities") or meta.get("capabilities")
    if not caps:
        return True
    if isinstance(caps, dict):
        return bool(caps.get(name, False))
    return name in caps


def _get(a: dict, key: str, col: int | None = None, scale: float = 1.0):
    """arrays[key] (column col) times scale, or None if absent / wrong shape."""
    v = a.get(key)
    if v is None:
        return None
    v = np.asarray(v, dtype=float)
    if col is not None:
        if v.ndim != 2 or v.shape[1] <= col:
            return None
        v = v[:, col]
    elif v.ndim != 1:
        return None
    return v * scale


def _t(a: dict) -> np.ndarray:
    return np.asarray(a.get("t_s", np.empty(0)), dtype=float)


def _fmt_num(v: float) -> str:
    return f"{v:.3g}" if abs(v) < 1e4 else f"{v:.3e}"


@dataclass
class _OffScale:
    """The data band of one axes and the extremes cut off it (laid out at save time)."""

    lo: float
    hi: float
    items: list          # (side 'hi'|'lo', t, value, color, unit)


def _set_ylim(ax, series: Sequence[tuple], *, unit: str = "", **kw) -> tuple[float, float] | None:
    """Robust y-limits from series [(t, y, color), ...]. Values outside the view are
    collected and annotated at save time in a reserved strip (`_layout_offscale`)."""
    lims = robust_limits([y for _, y, _ in series if y is not None], **kw)
    if lims is None:
        return None
    lo, hi = lims
    ax.set_ylim(lo, hi)
    # ticks fixed now, inside the band: the strips added later get none, and the paper
    # margins are measured on the final tick labels
    ax.set_yticks([v for v in ax.yaxis.get_major_locator().tick_values(lo, hi) if lo <= v <= hi])
    ax.set_ylim(lo, hi)
    items = []
    for t, y, color in series:
        if not _finite(y):
            continue
        n = min(t.size, y.size)
        tt, yy = t[:n], y[:n]
        with np.errstate(invalid="ignore"):
            above, below = yy > hi, yy < lo
        if above.any():
            i = int(np.nanargmax(np.where(above, yy, -np.inf)))
            items.append(("hi", float(tt[i]), float(yy[i]), color, unit))
        if below.any():
            i = int(np.nanargmin(np.where(below, yy, np.inf)))
            items.append(("lo", float(tt[i]), float(yy[i]), color, unit))
    ax._ftc_off = _OffScale(lo, hi, items)
    return lims


def _groups(items, x_tol: float):
    """Off-scale items of one side grouped by time (within x_tol, same unit): one label
    per group, its numbers coloured by series."""
    out: list = []
    for it in sorted(items, key=lambda i: i[1]):
        g = out[-1] if out else None
        if g is not None and it[1] - g[0][1] <= x_tol and it[4] == g[0][4] and len(g) < 3:
            if not any(abs(o[2] - it[2]) <= 5e-4 * max(abs(it[2]), 1e-12) and o[3] == it[3] for o in g):
                g.append(it)
        else:
            out.append([it])
    return out


def _fmt_time(t_s: float) -> str:
    return f"{t_s:.2f}".rstrip("0").rstrip(".")


def _unit_text(unit: str) -> str:
    return unit.replace("^2", "²")


def _layout_offscale(fig, L: Look) -> None:
    """For every panel with off-scale extremes: reserve a strip above (below) the data
    band, clip the panel's curves to the band, put a triangle at each cut extreme and write
    the labels into the strip, in rows, each label placed by its measured width so that no
    two overlap. Twin axes (same box) share one layout."""
    renderer = fig.canvas.get_renderer()
    boxes: dict[tuple, list] = {}
    for ax in fig.axes:
        bb = ax.get_position()
        boxes.setdefault(tuple(round(v, 6) for v in bb.bounds), []).append(ax)
    for key, group in list(boxes.items()):
        if not any(getattr(ax, "_ftc_off", None) is not None and ax._ftc_off.items for ax in group):
            del boxes[key]
            continue
        for ax in group:   # a twin with a fixed range keeps it, moved out of the strips
            if getattr(ax, "_ftc_off", None) is None:
                lo, hi = ax.get_ylim()
                ax.set_yticks([v for v in ax.get_yticks() if lo <= v <= hi])
                ax.set_ylim(lo, hi)
                ax._ftc_off = _OffScale(lo, hi, [])
    pt_px = fig.dpi / 72.0
    row_px = L.annot_pt * 1.3 * pt_px
    gap_px = 4.0 * pt_px
    plans = []
    for group in boxes.values():
        base = group[0]
        bbox = base.get_window_extent(renderer)
        x0, x1 = base.get_xlim()
        x_tol = 0.015 * (x1 - x0)
        placed: dict[str, list] = {"hi": [], "lo": []}    # rows of [(px_left, px_right)]
        labels = []                      # (side, row, px_left, chunks)
        for side in ("hi", "lo"):
            items = [it + (ax,) for ax in group for it in ax._ftc_off.items if it[0] == side]
            for g in _groups(items, x_tol):
                nums = []
                for it in g:
                    nums.append((_fmt_num(it[2]), it[3]))
                    nums.append((", ", "0.3"))
                nums = nums[:-1]
                t_s = g[0][1]
                times = []
                for it in g:
                    if _fmt_time(it[1]) not in times:
                        times.append(_fmt_time(it[1]))
                when = f" {_unit_text(g[0][4])} at {', '.join(times)} s".replace("  ", " ")
                chunks = ([("▲ " if side == "hi" else "▼ ", "0.3")] + nums + [(when, "0.3")])
                widths = []
                for text, _color in chunks:
                    tx = base.text(0, 0, text, fontsize=L.annot_pt)
                    widths.append(tx.get_window_extent(renderer).width)
                    tx.remove()
                w = sum(widths)
                x_px = base.transData.transform((t_s, 0.0))[0] + 2.0 * pt_px
                x_px = max(min(x_px, bbox.x1 - w - 1.0), bbox.x0 + 1.0)
                rows = placed[side]
                for _r, row in enumerate(rows):
                    if all(x_px + w + gap_px <= a or x_px >= b + gap_px for a, b in row):
                        row.append((x_px, x_px + w))
                        break
                else:
                    r = len(rows)
                    rows.append([(x_px, x_px + w)])
                labels.append((side, r, x_px, list(zip(chunks, widths)), g))
        n_hi, n_lo = len(placed["hi"]), len(placed["lo"])
        if not L.paper:   # a screen figure has a fixed size: at most 60 % of a panel
            cap = max(int(0.6 * bbox.height / row_px), 2)
            if n_hi + n_lo > cap:
                n_hi = min(n_hi, max(cap - min(n_lo, cap // 2), cap // 2))
                n_lo = min(n_lo, cap - n_hi)
                labels = [lb for lb in labels if lb[1] < (n_hi if lb[0] == "hi" else n_lo)]
        s_hi = n_hi * row_px + (0.4 * row_px if n_hi else 0.0)
        s_lo = n_lo * row_px + (0.4 * row_px if n_lo else 0.0)
        plans.append((group, labels, s_hi, s_lo))
    if not plans:
        return
    if L.paper:   # the panel grows by its strips: the data band keeps its height
        lay = fig._ftc_layout
        for group, _, s_hi, s_lo in plans:
            row = group[0].get_subplotspec().rowspan.start
            lay["strip_in"][row] = (s_hi + s_lo) / fig.dpi
        _paper_apply(fig)
    for group, labels, s_hi, s_lo in plans:
        _apply_offscale(group, labels, s_hi, s_lo, L, renderer, row_px)


def _apply_offscale(group, labels, s_hi, s_lo, L: Look, renderer, row_px: float) -> None:
    base = group[0]
    bbox = base.get_window_extent(renderer)
    h_px = bbox.height
    band_px = max(h_px - s_hi - s_lo, 0.35 * h_px)
    for ax in group:
        off = ax._ftc_off
        lo, hi = off.lo, off.hi
        scale = (hi - lo) / band_px
        ax.set_ylim(lo - s_lo * scale, hi + s_hi * scale)
        clip = Rectangle((0.0, lo), 1.0, hi - lo,
                         transform=blended_transform_factory(ax.transAxes, ax.transData))
        for ln in ax.lines:
            ln.set_clip_path(clip)
        for side, v in (("hi", hi), ("lo", lo)):
            if any(it[0] == side for it in off.items):
                ax.axhline(v, color="0.55", lw=0.5, ls=(0, (1, 2)), zorder=1)
        for side, t_s, _, color, _ in off.items:
            ax.plot([t_s], [hi if side == "hi" else lo], marker="^" if side == "hi" else "v",
                    color=color, ms=4.5 if L.paper else 6, clip_on=False, zorder=9, ls="none")
    tr = blended_transform_factory(base.transData, base.transAxes)
    inv = base.transData.inverted()
    for side, r, x_px, chunks, _ in labels:
        if side == "hi":
            y_px = bbox.y1 - 0.2 * row_px - (r + 0.5) * row_px
        else:
            y_px = bbox.y0 + 0.2 * row_px + (r + 0.5) * row_px
        y_ax = (y_px - bbox.y0) / h_px
        x = x_px
        for (text, color), w in chunks:
            base.text(inv.transform((x, 0.0))[0], y_ax, text, transform=tr, fontsize=L.annot_pt,
                      color=color, ha="left", va="center", zorder=10, clip_on=False)
            x += w


def line_envelope(x: np.ndarray, y: np.ndarray, n_bins: int) -> tuple[np.ndarray, np.ndarray]:
    """The M4 envelope of the line (x, y) for display: the samples are cut into n_bins
    runs of ceil(n / n_bins) consecutive samples (equal time bins for a uniformly sampled
    record, x nondecreasing) and each run keeps its first, minimum, maximum and last finite
    sample, in their original order (each once). A run with no finite sample keeps its
    first and last sample (NaN), so a gap longer than two runs stays a gap.

    Drawn with bins narrower than a pixel column, the line covers the same vertical extent
    in every column as the full line (every peak stays), and its ends are the full line's.
    x, y: 1-D arrays of equal length n. Returns (x_env, y_env), at most 4 n_bins points
    (the inputs themselves when n <= 4 n_bins).
    """
    n = min(x.size, y.size)
    if n <= 4 * n_bins:
        return x[:n], y[:n]
    k = -(-n // n_bins)                       # samples per run
    m = -(-n // k)                            # runs
    # the last run is padded with copies of the last sample: argmin/argmax return a
    # first occurrence, so they never pick a copy, and a copy picked as "last" is moved
    # back to the last sample
    yy = np.empty(m * k)
    yy[:n] = y[:n]
    yy[n:] = y[n - 1]
    yy = yy.reshape(m, k)
    base = k * np.arange(m)
    if np.isfinite(y[:n]).all():
        cols = (np.zeros(m, dtype=np.intp), yy.argmin(axis=1), yy.argmax(axis=1),
                np.full(m, k - 1, dtype=np.intp))
    else:
        fin = np.isfinite(yy)
        cols = (fin.argmax(axis=1), np.where(fin, yy, np.inf).argmin(axis=1),
                np.where(fin, yy, -np.inf).argmax(axis=1), k - 1 - fin[:, ::-1].argmax(axis=1))
    idx = np.minimum(np.sort(np.stack(cols, axis=1), axis=1) + base[:, None], n - 1)
    keep = np.ones(idx.shape, dtype=bool)
    keep[:, 1:] = idx[:, 1:] != idx[:, :-1]
    idx = idx[keep]
    return x[idx], y[idx]


# a series with more samples than this per pixel column of its panel is drawn as its
# line_envelope with ENVELOPE_BINS_PER_PX runs per column (display only: limits,
# off-scale labels and metrics use every sample)
ENVELOPE_MIN_SAMPLES_PER_PX = 16
ENVELOPE_BINS_PER_PX = 2


def _line(ax, x, y, **kw):
    """ax.plot(x, y, **kw) of a line without markers; a long one (x nondecreasing) as its
    envelope (line_envelope) at the figure's dpi."""
    n = min(x.size, y.size)
    x, y = x[:n], y[:n]
    fig = ax.figure
    cols = ax.get_position().width * fig.get_figwidth() * fig._ftc_look.dpi
    if (n > ENVELOPE_MIN_SAMPLES_PER_PX * cols and kw.get("marker") is None
            and bool(np.all(np.diff(x) >= 0.0))):
        x, y = line_envelope(x, y, int(math.ceil(ENVELOPE_BINS_PER_PX * cols)))
    return ax.plot(x, y, **kw)


def _plot(ax, t, y, **kw) -> bool:
    if not _finite(y):
        return False
    if ax.figure._ftc_look.paper:   # thinner lines in a 3.5 in figure
        for k in ("lw", "linewidth"):
            if k in kw:
                kw[k] = 0.6 * kw[k]
    _line(ax, t, y, **kw)
    return True


MEASURED_STYLE = {"ls": ":", "lw": 0.9, "alpha": 0.95}   # a measurement over its truth


def _measured(a: dict, key: str, scale=None):
    """The record's measurement of `key` (column meas_<key>, records of runs with
    `sensors:`, ftcbed/flight/record.py), scaled like the truth; None without one."""
    y = _get(a, f"meas_{key}")
    return None if y is None or scale is None else scale(y)


def _plot_measured(ax, t, y, color: str, label: str) -> bool:
    """A measurement drawn thin and dotted in its truth's colour (legend: `label`)."""
    return _plot(ax, t, y, color=color, label=label, **MEASURED_STYLE)


def _note(ax, text: str, L: Look | None = None) -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center",
            fontsize=8 if (L is not None and L.paper) else 9, color="0.35", style="italic")


def _fault_label(e: dict) -> str:
    kind, target, m = e.get("kind", "?"), e.get("target", "?"), e.get("magnitude")
    if kind == "bias" and target == "elevator" and isinstance(m, (int, float)):
        mag = f" {m:g} rad ({math.degrees(m):.1f} deg)"
    elif isinstance(m, (int, float)):
        mag = f" {m:g}"
    elif m is not None:
        mag = f" {m}"
    else:
        mag = ""
    end = e.get("end_s")
    when = f"{e.get('start_s', 0):g}-{end:g} s" if end is not None else f"from {e.get('start_s', 0):g} s"
    return f"{target} {kind}{mag} {when}"


def _fault_intervals(metas: Iterable[dict]) -> list[tuple[float, float | None]]:
    """Distinct (start_s, end_s) intervals of the fault events of all metas."""
    seen: list[tuple[float, float | None]] = []
    for meta in metas:
        for e in meta.get("fault_events") or []:
            try:
                iv = (float(e["start_s"]), None if e.get("end_s") is None else float(e["end_s"]))
            except (KeyError, TypeError, ValueError):
                continue
            if iv not in seen:
                seen.append(iv)
    return seen


def _shade_faults(axes, intervals, t_stop: float) -> None:
    """Band from onset to end (or to t_stop, the end of the data); solid line at the onset,
    dashed line at a scheduled end. Events after t_stop never happened: not drawn."""
    for ax in axes:
        for start, end in intervals:
            if start > t_stop:
                continue
            stop = t_stop if end is None else min(end, t_stop)
            if stop > start:
                ax.axvspan(start, stop, color=FAULT_COLOR, alpha=0.07, lw=0, zorder=0)
            ax.axvline(start, color=FAULT_COLOR, lw=1.0, alpha=0.8, zorder=1)
            if end is not None and end <= t_stop:
                ax.axvline(end, color=FAULT_COLOR, lw=1.0, ls="--", alpha=0.8, zorder=1)


def _fault_handle(intervals) -> list:
    if not intervals:
        return []
    return [Patch(facecolor=FAULT_COLOR, alpha=0.15, edgecolor=FAULT_COLOR, label="fault active")]


def _status_text(meta: dict) -> str:
    st = meta.get("exit_status") or "?"
    if st != "completed" and meta.get("exit_time_s") is not None:
        return f"{st.upper()} at {float(meta['exit_time_s']):.2f} s"
    return str(st)


def _faults_line(metas) -> str:
    faults = []
    for m in metas:
        for e in m.get("fault_events") or []:
            s = _fault_label(e)
            if s not in faults:
                faults.append(s)
    return "faults: " + "; ".join(faults) if faults else "no faults"


def _run_title(meta: dict) -> str:
    line = (f"{meta.get('scenario_name', '?')}   |   plant: {meta.get('plant', '?')}   |   "
            f"controller: {meta.get('controller', '?')}   |   exit: {_status_text(meta)}")
    return line + "\n" + _faults_line([meta])


def _terminated(meta: dict, t: np.ndarray) -> bool:
    return (meta.get("exit_status") or "completed") != "completed" and t.size > 0


def _mark_exit(axes, meta: dict, t: np.ndarray, t_end: float) -> None:
    """A dotted line where a terminated run stopped, grey 'no data' after it."""
    if not _terminated(meta, t):
        return
    for ax in axes:
        ax.axvline(float(t[-1]), color="k", lw=1.2, ls=":", zorder=2)
        if t_end > t[-1]:
            ax.axvspan(float(t[-1]), t_end, color="0.5", alpha=0.15, lw=0, zorder=0)


def _extras(iv, meta: dict, t: np.ndarray) -> list:
    """Legend proxies: fault band, and for a terminated run its end."""
    h = _fault_handle(iv)
    if _terminated(meta, t):
        h.append(Line2D([], [], color="k", lw=1.2, ls=":",
                        label=f"run ended: {meta.get('exit_status')}\nat {t[-1]:.2f} s (grey: no data)"))
    return h


def _t_end(t: np.ndarray, meta: dict) -> float:
    ends = [float(t[-1])] if t.size else [1.0]
    if meta.get("duration_s") is not None:
        ends.append(float(meta["duration_s"]))
    return max(ends)


# Fixed margins in inches (no layout engine: constrained layout doubled the rendering
# time). Screen: legends in the right margin. Paper: one legend below the panels.
_LEFT_IN, _RIGHT_IN, _BOTTOM_IN, _GAP_IN = 0.95, 2.2, 0.5, 0.45
_TITLE_LINE_IN, _AXES_TITLE_IN = 0.15, 0.32
_P_LEFT_IN, _P_RIGHT_IN, _P_RIGHT_TWIN_IN = 0.66, 0.14, 0.55
_P_TOP_IN, _P_BOTTOM_IN, _P_GAP_IN, _P_PANEL_IN = 0.06, 0.36, 0.10, 1.02
_P_PANEL_IN_SINGLE = 1.5         # room for a full y label ("flight-path angle [deg]")


def _new_fig(L: Look, name: str, nrows: int, title: str, height_ratios=None,
             legend_right: bool = True, twin: bool = False):
    ratios = list(height_ratios or [1.0] * nrows)
    if L.paper:
        w = PAPER_WIDTH_IN
        mean_in = _P_PANEL_IN_SINGLE if nrows == 1 else _P_PANEL_IN
        lay = dict(w=w, top_in=_P_TOP_IN, bottom_in=_P_BOTTOM_IN, gap_in=_P_GAP_IN,
                   left_in=_P_LEFT_IN, right_in=_P_RIGHT_TWIN_IN if twin else _P_RIGHT_IN,
                   panel_in=[mean_in * nrows * r / sum(ratios) for r in ratios],
                   strip_in=[0.0] * nrows, legend_in=0.0)
        fig = Figure(figsize=(w, 3.0), dpi=L.dpi)
        FigureCanvasAgg(fig)
        fig._ftc_layout = lay
        gs = fig.add_gridspec(nrows, 1)
    else:
        w, h = FIGSIZE_IN[name]
        fig = Figure(figsize=(w, h), dpi=L.dpi)
        FigureCanvasAgg(fig)
        n_lines = title.count("\n") + 1
        top_in = 0.1 + _TITLE_LINE_IN * n_lines + _AXES_TITLE_IN
        fig.suptitle(title, y=1.0 - 0.1 / h, va="top", fontsize=8.5, color="0.2")
        plot_in = h - top_in - _BOTTOM_IN
        mean_ax_in = (plot_in - (nrows - 1) * _GAP_IN) / nrows
        gs = fig.add_gridspec(nrows, 1, left=_LEFT_IN / w,
                              right=1.0 - (_RIGHT_IN if legend_right else 0.3) / w,
                              top=1.0 - top_in / h, bottom=_BOTTOM_IN / h,
                              hspace=_GAP_IN / mean_ax_in, height_ratios=ratios)
    fig._ftc_look = L
    fig._ftc_handles = []
    axes: list = []
    for i in range(nrows):
        axes.append(fig.add_subplot(gs[i, 0], sharex=axes[0] if axes else None))
    for ax in axes[:-1]:
        ax.tick_params(labelbottom=False)
    if L.paper:
        _paper_apply(fig)
    return fig, axes


def _paper_apply(fig) -> None:
    """Paper layout in inches: width fixed; height = top + panels (data band + off-scale
    strips) + gaps + x labels + legend. Every axes (twins too) goes to its grid row."""
    lay = fig._ftc_layout
    w, n = lay["w"], len(lay["panel_in"])
    heights = [p + s for p, s in zip(lay["panel_in"], lay["strip_in"])]
    h = (lay["top_in"] + sum(heights) + (n - 1) * lay["gap_in"] + lay["bottom_in"]
         + lay["legend_in"])
    fig.set_size_inches(w, h)
    pos, y = [], h - lay["top_in"]
    for hi_in in heights:
        y0 = y - hi_in
        pos.append((lay["left_in"] / w, y0 / h, (w - lay["left_in"] - lay["right_in"]) / w, hi_in / h))
        y = y0 - lay["gap_in"]
    for ax in fig.axes:
        ss = ax.get_subplotspec()
        if ss is not None:
            ax.set_position(pos[ss.rowspan.start])


def _title(ax, text: str) -> None:
    """Panel title (screen style only: a paper figure is captioned by its paper)."""
    if not ax.figure._ftc_look.paper:
        # y given: matplotlib's automatic title placement (a tick-label pass over the
        # panel and its twins at every draw) is skipped; it would only move a title up
        # that meets an offset text ("1e-3"), which sits at a panel's corner, clear of
        # these centred titles (tested)
        ax.set_title(text, y=1.0)


def _legend(ax, extra=(), handles_from=(), x_anchor: float = 1.01) -> None:
    """Screen: legend outside the panel on the right. Paper: the entries join the one
    legend below the panels (duplicates by label dropped), made at save time."""
    h, l = ax.get_legend_handles_labels()
    for other in handles_from:
        h2, l2 = other.get_legend_handles_labels()
        h, l = h + h2, l + l2
    for e in extra:
        h.append(e)
        l.append(e.get_label())
    fig = ax.figure
    if fig._ftc_look.paper:
        fig._ftc_handles.extend(zip(h, l))
    elif h:
        ax.legend(h, l, loc="upper left", bbox_to_anchor=(x_anchor, 1.0), borderaxespad=0.0)


def _legend_note(ax) -> None:
    """Add ax._ftc_note (a handle without a line) to the panel's legend: a note there
    cannot meet the curves or the off-scale strips."""
    fig = ax.figure
    if fig._ftc_look.paper:
        fig._ftc_handles.append((ax._ftc_note, ax._ftc_note.get_label()))
        return
    leg = ax.get_legend()
    h = list(leg.legend_handles) if leg is not None else []
    l = [t.get_text() for t in leg.get_texts()] if leg is not None else []
    ax.legend(h + [ax._ftc_note], l + [ax._ftc_note.get_label()], loc="upper left",
              bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


def _paper_legend(fig, L: Look) -> None:
    """One legend below the panels, as many columns as fit the width; the figure grows
    downwards by the legend's measured height (its width stays PAPER_WIDTH_IN)."""
    seen, hs, ls = set(), [], []
    for h, l in fig._ftc_handles:
        key = " ".join(str(l).split())
        if key and not key.startswith("_") and key not in seen:
            seen.add(key)
            hs.append(h)
            ls.append(l)
    if not hs:
        return
    renderer = fig.canvas.get_renderer()
    w_in, h_in = fig.get_size_inches()
    leg = None
    for ncols in range(min(len(hs), 4), 0, -1):
        if leg is not None:
            leg.remove()
        leg = fig.legend(hs, ls, loc="lower center", ncols=ncols, frameon=False,
                         bbox_to_anchor=(0.5, 0.0), borderaxespad=0.2)
        if leg.get_window_extent(renderer).width <= (w_in - 0.1) * fig.dpi:
            break
    fig._ftc_layout["legend_in"] = leg.get_window_extent(renderer).height / fig.dpi + 0.04
    _paper_apply(fig)


def _paper_margins(fig) -> None:
    """Left (right) margin = the widest y tick labels + y label of the left (twin) axes, as
    measured: the panels take the rest of the fixed width, nothing is cut at the edge."""
    renderer = fig.canvas.get_renderer()
    lay = fig._ftc_layout
    left = right = 0.0
    for ax in fig.axes:
        box = ax.get_window_extent(renderer)
        yb = ax.yaxis.get_tightbbox(renderer)
        if yb is None:
            continue
        if ax.yaxis.get_label_position() == "left":
            left = max(left, (box.x0 - yb.x0) / fig.dpi)
        else:
            right = max(right, (yb.x1 - box.x1) / fig.dpi)
    lay["left_in"] = max(left + 0.04, 0.35)
    lay["right_in"] = max(right + 0.04, _P_RIGHT_IN)
    _paper_apply(fig)


def _break_line(label: str) -> str | None:
    """`label` with its longest line broken once at a space outside $...$ (mathtext):
    before its last parenthesis when it has one ("effectiveness $p_1$\\n(left axis)"),
    else the space nearest its middle; None if that line has no such space."""
    lines = label.split("\n")
    i = max(range(len(lines)), key=lambda k: len(lines[k]))
    line, spaces, in_math = lines[i], [], False
    for j, ch in enumerate(line):
        in_math ^= ch == "$"
        if ch == " " and not in_math and 0 < j < len(line) - 1:
            spaces.append(j)
    if not spaces:
        return None
    paren = [j for j in spaces if line[j + 1] == "("]
    j = paren[-1] if paren else min(spaces, key=lambda k: abs(2 * k - len(line)))
    lines[i] = line[:j] + "\n" + line[j + 1:]
    return "\n".join(lines)


def _fit_legends(fig) -> None:
    """Screen: a legend in the right margin that would run past the figure's right edge
    has its widest label broken onto more lines (`_break_line`) until it fits, as
    measured, or no label can be broken."""
    renderer = fig.canvas.get_renderer()
    edge = fig.bbox.x1 - 0.02 * fig.dpi
    for ax in fig.axes:
        leg = ax.get_legend()
        while leg is not None and leg.get_window_extent(renderer).x1 > edge:
            texts = sorted(leg.get_texts(), reverse=True,
                           key=lambda t: t.get_window_extent(renderer).width)
            for text in texts:
                broken = _break_line(text.get_text())
                if broken is not None:
                    text.set_text(broken)
                    break
            else:
                break


def _finalize(fig) -> None:
    L = fig._ftc_look
    fig._ftc_final = True
    main_axes = [ax for ax in fig.axes if ax.get_subplotspec() is not None
                 and ax.yaxis.get_label_position() == "left"]
    if L.paper:
        _paper_margins(fig)
    fig.align_ylabels(main_axes)
    if L.paper:
        _paper_legend(fig, L)
    _layout_offscale(fig, L)
    if not L.paper:
        _fit_legends(fig)


def _git_commit(meta: dict) -> str | None:
    v = meta.get("versions")
    if isinstance(v, dict) and v.get("git_commit"):
        return str(v["git_commit"])
    prov = meta.get("provenance")
    if isinstance(prov, dict) and prov.get("git_commit"):
        return str(prov["git_commit"])
    return None


def _run_facts(meta: dict) -> str:
    parts = [f"scenario={meta.get('scenario_name', '?')}", f"plant={meta.get('plant', '?')}",
             f"controller={meta.get('controller', '?')}", f"exit={_status_text(meta)}"]
    if meta.get("seed") is not None:
        parts.append(f"seed={meta['seed']}")
    if _git_commit(meta):
        parts.append(f"git_commit={_git_commit(meta)}")
    return "; ".join(parts)


def file_metadata(fmt: str, figure: str, metas: Sequence[dict], labels: Sequence[str] = ()) -> dict:
    """The `metadata=` of savefig for format fmt: what the screen header shows (and the
    seed and git commit), as the format allows (PNG text chunks, PDF Info, SVG Dublin Core)."""
    names = sorted({str(m.get("scenario_name", "?")) for m in metas})
    title = f"ftcbed {figure}: {', '.join(names)}"
    if len(metas) == 1 and not labels:
        desc = _run_facts(metas[0])
    else:
        desc = " | ".join(f"run {lab}: {_run_facts(m)}" for lab, m in zip(labels, metas))
    desc += " | " + _faults_line(metas)
    try:
        soft = f"ftcbed {version('ftcbed')}, matplotlib {matplotlib.__version__}"
    except Exception:
        soft = f"ftcbed, matplotlib {matplotlib.__version__}"
    if fmt == "png":
        md = {"Title": title, "Description": desc, "Software": soft}
        m0 = metas[0] if metas else {}
        for key in ("scenario_name", "plant", "controller", "exit_status", "seed"):
            if len(metas) == 1 and m0.get(key) is not None:
                md[f"ftcbed:{key}"] = str(m0[key])
        if len(metas) == 1 and _git_commit(m0):
            md["ftcbed:git_commit"] = _git_commit(m0)
        return md
    if fmt == "pdf":
        return {"Title": title, "Subject": desc, "Creator": soft, "Producer": soft,
                "Keywords": "ftcbed; " + "; ".join(names), "CreationDate": None}
    if fmt == "svg":
        return {"Title": title, "Description": desc, "Creator": soft, "Date": None,
                "Keywords": ["ftcbed", *names]}
    raise ValueError(f"unknown format {fmt!r}")


def save_figure(fig: Figure, path: Path, fmt: str, dpi: float, metadata: dict | None = None) -> Path:
    """fig.savefig(path, dpi=dpi, format=fmt, metadata=metadata): matplotlib's own writers."""
    fig.savefig(path, dpi=dpi, format=fmt, metadata=metadata)
    return Path(path)


def _save(fig: Figure, out_dir: Path, stem: str, figure: str, metas, labels=()) -> list[Path]:
    if not getattr(fig, "_ftc_final", False):
        _finalize(fig)
    L = fig._ftc_look
    paths = []
    for fmt in L.formats:
        paths.append(save_figure(fig, Path(out_dir) / f"{stem}.{fmt}", fmt, L.dpi,
                                 file_metadata(fmt, figure, metas, labels)))
    return paths


def _deg(x):
    return None if x is None else np.degrees(x)


def _limits_not_enforced(meta: dict) -> bool:
    """The record says the plant does not clip the surface."""
    if meta.get("elevator_limits_enforced") is not None:
        return not meta["elevator_limits_enforced"]
    plant_spec = (meta.get("scenario") or {}).get("plant")
    return (meta.get("plant") == "ideal" and isinstance(plant_spec, dict)
            and not plant_spec.get("elevator_limits", False))


def _limits_source(meta: dict) -> str:
    src = "" if meta.get("elevator_limits_rad") is not None else " (default)"
    if _limits_not_enforced(meta):
        src += "\nnot enforced by this plant"
    return src


def _limits_label(lo_lim, hi_lim, lims, src: str) -> str:
    text = f"surface limits {lo_lim:g} / {hi_lim:+g} deg{src}"
    if lims is not None:
        off = [f"{v:+g}" for v in (lo_lim, hi_lim) if not lims[0] <= v <= lims[1]]
        if off:
            text += f"\n({' and '.join(off)} off-scale)"
    return text


def _elevator_limits_deg(meta: dict) -> tuple[float, float]:
    lim = meta.get("elevator_limits_rad")
    try:
        if lim is None:
            return DEFAULT_ELEVATOR_LIMITS_DEG
        if np.ndim(lim) == 0:
            v = abs(float(lim))
            return -math.degrees(v), math.degrees(v)
        lo, hi = (float(v) for v in lim)
        return math.degrees(min(lo, hi)), math.degrees(max(lo, hi))
    except (TypeError, ValueError):
        return DEFAULT_ELEVATOR_LIMITS_DEG


def _elevator_note(meta) -> str:
    """ftcbed.fdm.jsbsim.aircraft.record_elevator_note: ' (normalised position, ...)' when
    the record's elevator values in deg are no angle, else ''."""
    from ftcbed.fdm.jsbsim.aircraft import record_elevator_note  # lazy: loads the aircraft only for an elevator figure
    return record_elevator_note(meta)


def _has_elevator_fault(a: dict, meta: dict) -> bool:
    """An elevator fault event in meta, or a recorded fault state off nominal."""
    if any(str(e.get("target")) == "elevator" for e in meta.get("fault_events") or []):
        return True
    eff, bias = _get(a, "fault_elevator_effectiveness"), _get(a, "fault_elevator_bias_rad")
    return (_finite(eff) and _nonzero(eff - 1.0)) or _nonzero(bias)


# --------------------------------------------------------------------------- one run


def _finish(fig, axes, a, meta, t, iv, t_end):
    _shade_faults(axes, iv, float(t[-1]) if t.size else t_end)
    _mark_exit(axes, meta, t, t_end)
    axes[-1].set_xlim(float(t[0]) if t.size else 0.0, t_end)
    axes[-1].set_xlabel("time [s]")


def _reference(a, meta):
    """x1c as the metrics measure e1 against it (ftcbed.flight.metrics.common_reference:
    the scenario's command through its prefilter); the law's gamma_ref_rad for a record
    without its scenario."""
    x = common_reference(a, meta) if meta and "t_s" in a else None
    return x if x is not None else _get(a, "gamma_ref_rad")


def _fig_gamma(L, a, meta, t, iv, t_end):
    fig, (ax,) = _new_fig(L, "fig_gamma", 1, _run_title(meta))
    g, gc = (_deg(_get(a, k)) for k in ("gamma_rad", "gamma_cmd_rad"))
    gr = _deg(_reference(a, meta))
    _plot(ax, t, gc, color="0.45", ls="--", lw=1.1, label=r"$\gamma_{cmd}$ (raw $y_d$)")
    _plot(ax, t, gr, color="#ff7f0e", lw=1.6, label=r"$\gamma_{ref}$ (prefiltered $x_{1c}$)")
    law = _deg(_get(a, "gamma_ref_rad"))
    if law is not None and gr is not None and _finite(law) and not np.array_equal(law, gr):
        _plot(ax, t, law, color="#d62728", ls=":", lw=1.1,
              label=r"$\gamma_{ref}$ the law reports (not scored)")
    _plot(ax, t, g, color="#1f77b4", lw=1.4, label=r"$\gamma$ (flight)")
    ser = [(t, g, "#1f77b4"), (t, gr, "#ff7f0e"), (t, gc, "0.45")]
    gm = _measured(a, "gamma_rad", _deg)
    if _plot_measured(ax, t, gm, "#1f77b4", r"$\gamma$ measured"):
        ser.append((t, gm, "#1f77b4"))
    _set_ylim(ax, ser, unit="deg", min_span=1.0, include=(0.0,))
    ax.set_ylabel(r"flight-path angle $\gamma$ [deg]")
    _title(ax, r"Flight-path angle $\gamma$ against the reference")
    _finish(fig, [ax], a, meta, t, iv, t_end)
    _legend(ax, _extras(iv, meta, t))
    return fig


def _fig_errors(L, a, meta, t, iv, t_end):
    g, gr = _get(a, "gamma_rad"), _reference(a, meta)
    e1 = None if g is None or gr is None else np.degrees(g - gr)
    e2, e3 = _deg(_get(a, "z", 1)), _deg(_get(a, "z", 2))
    spec = [(e1, "e1", r"$e_1 = \gamma - \gamma_{ref}$", "deg", 0.05, "#1f77b4"),
            (e2, "e2", L.pick(r"$e_2 = z_2 = \alpha - x_{2c}$", r"$e_2 = \alpha - x_{2c}$"), "deg",
             0.05, "#2ca02c"),
            (e3, "e3", L.pick(r"$e_3 = z_3 = q - x_{3c}$", r"$e_3 = q - x_{3c}$"), "deg/s", 0.1,
             "#9467bd")]
    # e2, e3 a controller does not log (all NaN) are left out; e1 always has its panel
    spec = [s for i, s in enumerate(spec) if i == 0 or _finite(s[0])]
    fig, axes = _new_fig(L, "fig_errors", len(spec), title=_run_title(meta))
    for j, (ax, (y, name, lab, unit, ms, c)) in enumerate(zip(axes, spec)):
        ax.axhline(0.0, color="k", lw=0.6, alpha=0.6)
        if _plot(ax, t, y, color=c):
            _set_ylim(ax, [(t, y, c)], unit=unit, min_span=ms, include=(0.0,))
        else:
            _note(ax, f"{name} not in record", L)
        if j == 0:
            _legend(ax, _extras(iv, meta, t))
        ax.set_ylabel(f"{lab} [{unit}]")
    if len(spec) < 3:
        axes[0]._ftc_note = Line2D([], [], ls="none", label="$e_2$, $e_3$: not logged by this controller")
        _legend_note(axes[0])
    _title(axes[0], "Tracking errors")
    _finish(fig, axes, a, meta, t, iv, t_end)
    return fig


def _fig_elevator(L, a, meta, t, iv, t_end):
    show_fault = _has_elevator_fault(a, meta)
    fig, axs = _new_fig(L, "fig_elevator", 2 if show_fault else 1,
                        height_ratios=(2.2, 1.0) if show_fault else None, title=_run_title(meta),
                        twin=show_fault)
    ax = axs[0]
    cmd, srf = _deg(_get(a, "elevator_cmd_rad")), _deg(_get(a, "elevator_rad"))
    lo_lim, hi_lim = _elevator_limits_deg(meta)
    lim_src = _limits_source(meta)
    _plot(ax, t, cmd, color="#1f77b4", lw=1.0, label=r"command $\delta_{e0}$")
    _plot(ax, t, srf, color="#d62728", lw=1.4, alpha=0.85, label=r"surface $\delta_e$ (applied)")
    ser = [(t, cmd, "#1f77b4"), (t, srf, "#d62728")]
    sm = _measured(a, "elevator_rad", _deg)
    if _plot_measured(ax, t, sm, "#d62728", r"surface $\delta_e$ measured"):
        ser.append((t, sm, "#d62728"))
    for v in (lo_lim, hi_lim):
        ax.axhline(v, color="0.3", ls="--", lw=1.0)
    lims = _set_ylim(ax, ser, unit="deg", min_span=1.0, include=(lo_lim, hi_lim))
    norm = _elevator_note(meta)
    lim_handle = Line2D([], [], color="0.3", ls="--", lw=1.0,
                        label=_limits_label(lo_lim, hi_lim, lims, lim_src) + norm)
    if lims is None:
        _note(ax, "no elevator data", L)
    ax.set_ylabel(r"elevator $\delta_{e0}$, $\delta_e$ [deg]" + ("\n" + norm.strip() if norm else ""))
    _title(ax, "Elevator deflection")
    _legend(ax, [lim_handle] + _extras(iv, meta, t))
    if show_fault:
        axf = axs[1]
        eff = _get(a, "fault_elevator_effectiveness")
        bias = _deg(_get(a, "fault_elevator_bias_rad"))
        if _plot(axf, t, eff, color="#2ca02c", lw=1.5, label=r"effectiveness $p_1$ (left axis)"):
            top = max(1.05, float(np.nanmax(eff)) + 0.05)
            axf.set_ylim(min(0.0, float(np.nanmin(eff)) - 0.05), top)
        axf.set_ylabel(L.pick(r"effectiveness $p_1$ [-]", r"$p_1$ [-]"), color="#2ca02c")
        axb = axf.twinx()
        axb.grid(False)
        axb.spines["right"].set_visible(True)
        if _plot(axb, t, bias, color="#8c564b", lw=1.5, ls="-.", label=r"bias $b_{f1}$ (right axis)"):
            _set_ylim(axb, [(t, bias, "#8c564b")], unit="deg", min_span=1.0, include=(0.0,))
        axb.set_ylabel(L.pick(r"bias $b_{f1}$ [deg]", r"$b_{f1}$ [deg]"), color="#8c564b")
        if axf.get_legend_handles_labels()[0] or axb.get_legend_handles_labels()[0]:
            _legend(axf, handles_from=(axb,), x_anchor=1.08)
        else:
            _note(axf, "no fault state in record", L)
        _title(axf, r"Elevator fault state ($\delta_e = p_1 \delta_{e0} + b_{f1}$)")
    _finish(fig, axs, a, meta, t, iv, t_end)
    return fig


def _fig_throttle_airspeed(L, a, meta, t, iv, t_end):
    fig, (ax, axv) = _new_fig(L, "fig_throttle_airspeed", 2, title=_run_title(meta))
    _plot(ax, t, _get(a, "throttle"), color="#d62728", lw=2.4, alpha=0.6, label="throttle applied")
    _plot(ax, t, _get(a, "throttle_cmd"), color="#1f77b4", lw=1.1, ls="--", label="throttle command")
    eff = _get(a, "fault_throttle_effectiveness")
    if _finite(eff) and np.nanmin(eff) < 1.0:
        _plot(ax, t, eff, color="#2ca02c", ls=":", lw=1.5, label="throttle effectiveness")
    ax.set_ylim(-0.04, 1.04)
    ax.set_ylabel("throttle [0-1]")
    _title(ax, "Throttle")
    _legend(ax, _extras(iv, meta, t))
    v, vc = _get(a, "airspeed_mps"), _get(a, "airspeed_cmd_mps")
    _plot(axv, t, vc, color="0.3", ls="--", lw=1.1, label="airspeed command")
    _plot(axv, t, v, color="#1f77b4", lw=1.4, label="airspeed")
    ser = [(t, v, "#1f77b4"), (t, vc, "0.3")]
    vm = _measured(a, "airspeed_mps", lambda y: y)
    if _plot_measured(axv, t, vm, "#1f77b4", "airspeed measured"):
        ser.append((t, vm, "#1f77b4"))
    _set_ylim(axv, ser, unit="m/s", min_span=1.0)
    axv.set_ylabel("airspeed $V$ [m/s]")
    _title(axv, "Airspeed")
    _legend(axv)
    _finish(fig, [ax, axv], a, meta, t, iv, t_end)
    return fig


_D_UNITS = ("rad/s", "rad/s", "rad/s$^2$")


def _fig_disturbances(L, a, meta, t, iv, t_end):
    chans = [i for i in range(3) if _finite(_get(a, "d_true", i)) or _finite(_get(a, "d_hat", i))]
    fig, axes = _new_fig(L, "fig_disturbances", max(len(chans), 1), title=_run_title(meta))
    if not chans:
        _note(axes[0], "no disturbances in record", L)
        axes[0].set_ylabel("disturbance")
    no_hat = False
    for ax, i in zip(axes, chans):
        unit = _D_UNITS[i]
        dt_, dh = _get(a, "d_true", i), _get(a, "d_hat", i)
        _plot(ax, t, dt_, color="0.55", lw=1.5, label="true $d_i$ (recovered from the states)")
        ok_h = _plot(ax, t, dh, color="#1f77b4", lw=1.1, label=r"observer estimate $\hat d_i$")
        no_hat |= not ok_h
        _set_ylim(ax, [(t, dt_, "0.4"), (t, dh, "#1f77b4")], unit=unit.replace("$^2$", "^2"),
                  min_span=1e-4, include=(0.0,))
        if ax is axes[0]:
            _legend(ax, _extras(iv, meta, t))
        ax.set_ylabel(L.pick(f"lumped disturbance $d_{i + 1}$ [{unit}]", f"$d_{i + 1}$ [{unit}]"))
    if no_hat and chans:
        axes[0]._ftc_note = Line2D([], [], ls="none", label="no estimate (controller without observer)")
        _legend_note(axes[0])
    _title(axes[0], "Lumped disturbances: true vs observer estimate")
    _finish(fig, axes, a, meta, t, iv, t_end)
    return fig


def _fig_wind(L, a, meta, t, iv, t_end):
    comps = (("north", "#1f77b4"), ("east", "#2ca02c"), ("down (+ = sinking air)", "#d62728"))
    winds = [(_get(a, "wind_ned_mps", i), name, c) for i, (name, c) in enumerate(comps)]
    # the paper's (56) wind signals (paper56 mode): on the ideal model they act only
    # through the additive terms, so wind_ned_mps is zero there
    pw = [(_get(a, "paper_wind_mps", j), name, c) for j, name, c in
          ((0, r"(56) $\omega_x$ along track", "#8c564b"), (1, r"(56) $\omega_h$ up", "#e377c2"))]
    paper56 = any(_nonzero(w) for w, _, _ in pw)
    pd = [_get(a, "paper_delta", j) for j in range(3)]
    show_terms = _capable(meta, "paper56_terms") and any(_nonzero(d) for d in pd)
    qg = _get(a, "gust_pqr_rad_s", 1)
    show_gust = not show_terms and _nonzero(qg)
    second = show_terms or show_gust
    fig, axs = _new_fig(L, "fig_wind", 2 if second else 1, title=_run_title(meta), twin=show_terms)
    ax = axs[0]
    ser = []
    # a (56) run on the ideal model has no physical wind: its zero NED lines are left out
    physical = any(_nonzero(w, CALM_MPS) for w, _, _ in winds) or not paper56
    for w, name, c in winds if physical else ():
        if _plot(ax, t, w, color=c, lw=1.1, label=f"wind {name}"):
            ser.append((t, w, c))
    if paper56:
        for w, name, c in pw:
            if _plot(ax, t, w, color=c, lw=1.1, ls="--", label=name):
                ser.append((t, w, c))
    if ser:
        _set_ylim(ax, ser, unit="m/s", min_span=0.5, include=(0.0,))
        if all(np.nanmax(np.abs(w)) < CALM_MPS for _, w, _ in ser):
            ax.text(0.99, 0.06, f"calm: |wind| < {CALM_MPS:g} m/s", transform=ax.transAxes,
                    ha="right", fontsize=8, color="0.35", style="italic")
    else:
        _note(ax, "no wind in record", L)
    ax.set_ylabel(L.pick("wind velocity [m/s]", "wind [m/s]"))
    _title(ax, "Wind velocity" + (" (NED) and the paper's (56) wind signals" if paper56 else " (NED)"))
    _legend(ax, _extras(iv, meta, t))
    if show_terms:
        axq = axs[1]
        # (56)'s additive terms: dgamma, dalpha in rad/s (left), dq in rad/s^2 (right)
        s2 = []
        for d, name, c in ((pd[0], r"$\Delta\gamma$", "#1f77b4"), (pd[1], r"$\Delta\alpha$", "#2ca02c")):
            if _plot(axq, t, d, color=c, lw=1.1, label=f"(56) {name} [rad/s]"):
                s2.append((t, d, c))
        if s2:
            _set_ylim(axq, s2, unit="rad/s", min_span=1e-3, include=(0.0,))
        axr = axq.twinx()
        axr.grid(False)
        axr.spines["right"].set_visible(True)
        _plot(axr, t, pd[2], color="#d62728", lw=1.0, alpha=0.8, label=r"(56) $\Delta q$ [rad/s$^2$]")
        _set_ylim(axr, [(t, pd[2], "#d62728")], unit="rad/s^2", min_span=1e-3, include=(0.0,))
        axr.set_ylabel(r"$\Delta q$ [rad/s$^2$]", color="#d62728")
        _legend(axq, handles_from=(axr,), x_anchor=1.08)
        axq.set_ylabel(L.pick(r"(56) terms $\Delta\gamma$, $\Delta\alpha$ [rad/s]",
                              r"$\Delta\gamma$, $\Delta\alpha$ [rad/s]"))
        _title(axq, "The paper's (56) additive wind terms (what the ideal model adds)")
    elif show_gust:
        axq = axs[1]
        _plot(axq, t, qg, color="#9467bd", lw=1.1, label="pitch-rate gust $q_{g}$")
        _set_ylim(axq, [(t, qg, "#9467bd")], unit="rad/s", min_span=1e-3, include=(0.0,))
        _legend(axq)
        axq.set_ylabel("pitch-rate gust $q_g$ [rad/s]")
        _title(axq, "Rotational gust (pitch rate)")
    _finish(fig, axs, a, meta, t, iv, t_end)
    return fig


def _fig_trajectory(L, a, meta, t, iv, t_end):
    fig, (ax,) = _new_fig(L, "fig_trajectory", 1, _run_title(meta), legend_right=False)
    n_, e_, h = _get(a, "north_m"), _get(a, "east_m"), _get(a, "altitude_m")
    xlabel = "north distance [m]"
    x = n_
    if _finite(n_) and _finite(e_):
        rn, re = np.nanmax(n_) - np.nanmin(n_), np.nanmax(e_) - np.nanmin(e_)
        if re > rn:   # not flying north: use the distance along the ground track
            step = np.hypot(np.diff(n_), np.diff(e_))
            x = np.concatenate([[0.0], np.nancumsum(step)])
            xlabel = L.pick("horizontal distance along the ground track [m] (flight not northbound)",
                            "distance along the ground track [m]")
    if _finite(x) and _finite(h):
        onset = min((s for s, _ in iv), default=None)
        pre = t < onset if onset is not None else np.ones(t.size, bool)
        _line(ax, x[pre], h[pre], color="#1f77b4", lw=1.6, label="before fault")
        if (~pre).any():
            k0 = max(int(np.argmax(~pre)) - 1, 0)
            _line(ax, x[k0:], h[k0:], color="#d62728", lw=1.6, label="after fault onset")
            ax.plot([x[k0 + 1 if k0 + 1 < x.size else k0]], [h[k0 + 1 if k0 + 1 < x.size else k0]],
                    marker="D", color=FAULT_COLOR, ms=6, ls="none",
                    label=f"fault onset ({onset:g} s)")
        hm = _measured(a, "altitude_m", lambda y: y)
        if _finite(hm):
            n_m = min(x.size, hm.size)
            _line(ax, x[:n_m], hm[:n_m], color="0.25", label="altitude measured", **MEASURED_STYLE)
        ax.plot([x[0]], [h[0]], marker="o", color="k", ms=6, ls="none", label="start")
        st = meta.get("exit_status") or "completed"
        ax.plot([x[-1]], [h[-1]], marker="s" if st == "completed" else "X",
                color="k" if st == "completed" else FAULT_COLOR, ms=7, ls="none",
                label="end" if st == "completed" else f"terminated: {st}")
        _set_ylim(ax, [(x, h, "#1f77b4")], unit="m", min_span=5.0, tail=10.0)
        if L.paper:
            _legend(ax)
        else:
            ax.legend(loc="best", ncols=1)
    else:
        _note(ax, "no position in record", L)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("altitude [m]")
    _title(ax, "Trajectory in the vertical plane (axes not to scale)")
    return fig


# (truth column, symbol, unit, scale to the unit, colour) of the fig_sensors panels
_SENSOR_PANELS = (("alpha_rad", r"angle of attack $\alpha$", "deg", np.degrees, "#2ca02c"),
                  ("q_rad_s", "pitch rate $q$", "deg/s", np.degrees, "#9467bd"),
                  ("theta_rad", r"pitch attitude $\theta$", "deg", np.degrees, "#8c564b"))


def _sensor_panels(a: dict) -> list:
    return [p for p in _SENSOR_PANELS if _finite(_get(a, f"meas_{p[0]}"))]


def _fig_sensors(L, a, meta, t, iv, t_end):
    spec = _sensor_panels(a)
    fig, axes = _new_fig(L, "fig_sensors", max(len(spec), 1), title=_run_title(meta))
    if not spec:
        _note(axes[0], "no measured attitude in record", L)
    for ax, (key, lab, unit, scale, c) in zip(axes, spec):
        y, ym = _get(a, key), _measured(a, key, scale)
        y = None if y is None else scale(y)
        _plot(ax, t, y, color=c, lw=1.4, label="true")
        _plot_measured(ax, t, ym, c, "measured")
        _set_ylim(ax, [(t, y, c), (t, ym, c)], unit=unit, min_span=0.5)
        ax.set_ylabel(L.pick(f"{lab} [{unit}]", f"{lab.split()[-1]} [{unit}]"))
        _legend(ax, _extras(iv, meta, t) if ax is axes[0] else ())
    _title(axes[0], "Sensed attitude signals: true (solid) and measured (dotted)")
    _finish(fig, axes, a, meta, t, iv, t_end)
    return fig


def _fig_lateral(L, a, meta, t, iv, t_end):
    n_eng = engine_count(a)          # a twin's record: a fifth panel, the engines
    fig, axes = _new_fig(L, "fig_lateral", 5 if n_eng > 1 else 4, title=_run_title(meta))
    deg = 180.0 / np.pi
    ax_phi, ax_psi, ax_beta, ax_u = axes[:4]
    phi, bank = _get(a, "phi_rad", scale=deg), _get(a, "bank_cmd_rad", scale=deg)
    _plot(ax_phi, t, bank, color="0.3", ls="--", lw=1.1, label="bank command")
    _plot(ax_phi, t, phi, color="#1f77b4", lw=1.4, label="bank $\\phi$")
    _set_ylim(ax_phi, [(t, phi, "#1f77b4"), (t, bank, "0.3")], unit="deg", min_span=2.0)
    ax_phi.set_ylabel("bank [deg]")
    _title(ax_phi, "Bank")
    _legend(ax_phi, _extras(iv, meta, t))
    psi, head = _get(a, "psi_rad"), _get(a, "heading_cmd_rad")
    psi_deg = None if psi is None else np.degrees(np.unwrap(np.where(np.isfinite(psi), psi, 0.0)))
    head_deg = None if head is None else np.degrees(head)
    if psi_deg is not None and head_deg is not None and np.isfinite(head_deg).any():
        # the command drawn on the heading's own turn count (both unwrapped together)
        k = np.round((psi_deg - head_deg) / 360.0)
        head_deg = head_deg + 360.0 * np.where(np.isfinite(k), k, 0.0)
    _plot(ax_psi, t, head_deg, color="0.3", ls="--", lw=1.1, label="heading command")
    _plot(ax_psi, t, psi_deg, color="#2ca02c", lw=1.4, label="heading $\\psi$")
    _set_ylim(ax_psi, [(t, psi_deg, "#2ca02c"), (t, head_deg, "0.3")], unit="deg", min_span=2.0)
    ax_psi.set_ylabel("heading [deg]")
    _title(ax_psi, "Heading")
    _legend(ax_psi)
    beta, p = _get(a, "beta_rad", scale=deg), _get(a, "p_rad_s", scale=deg)
    beta_c = _get(a, "sideslip_cmd_rad", scale=deg)
    if beta_c is not None and np.any(beta_c[np.isfinite(beta_c)] != 0.0):
        _plot(ax_beta, t, beta_c, color="0.3", ls="--", lw=1.1, label="sideslip command [deg]")
    _plot(ax_beta, t, beta, color="#9467bd", lw=1.4, label="sideslip $\\beta$ [deg]")
    _plot(ax_beta, t, p, color="#8c564b", lw=1.0, alpha=0.8, label="roll rate $p$ [deg/s]")
    _set_ylim(ax_beta, [(t, beta, "#9467bd"), (t, p, "#8c564b")], unit="deg", min_span=2.0)
    ax_beta.set_ylabel("deg, deg/s")
    _title(ax_beta, "Sideslip and roll rate")
    _legend(ax_beta)
    ser = []
    for name, c in (("aileron", "#d62728"), ("rudder", "#ff7f0e")):
        u, uc = _get(a, f"{name}_rad", scale=deg), _get(a, f"{name}_cmd_rad", scale=deg)
        _plot(ax_u, t, u, color=c, lw=1.4, label=f"{name} surface")
        _plot(ax_u, t, uc, color=c, lw=1.0, ls="--", label=f"{name} command")
        ser += [(t, u, c), (t, uc, c)]
    _set_ylim(ax_u, ser, unit="deg", min_span=2.0)
    ax_u.set_ylabel("deflection [deg]")
    _title(ax_u, "Aileron and rudder (command dashed: a law that flies them)")
    _legend(ax_u)
    if n_eng > 1:
        ax_e = axes[4]
        colors = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd")
        ser = []
        for i in range(n_eng):
            c = colors[i % len(colors)]
            thrust = _get(a, f"engine{i}_thrust_n", scale=1e-3)
            cmd = _get(a, f"engine{i}_throttle_cmd")
            _plot(ax_e, t, thrust, color=c, lw=1.4, label=f"engine {i} thrust [kN]")
            _plot(ax_e, t, cmd, color=c, lw=1.0, ls="--", label=f"engine {i} throttle command")
            ser += [(t, thrust, c), (t, cmd, c)]
        _set_ylim(ax_e, ser, unit="", min_span=0.2)
        ax_e.set_ylabel("kN, 1")
        _title(ax_e, "Engines (throttle command dashed)")
        _legend(ax_e)
    _finish(fig, list(axes), a, meta, t, iv, t_end)
    return fig


_RUN_BUILDERS = {
    "fig_gamma": _fig_gamma,
    "fig_errors": _fig_errors,
    "fig_elevator": _fig_elevator,
    "fig_throttle_airspeed": _fig_throttle_airspeed,
    "fig_disturbances": _fig_disturbances,
    "fig_wind": _fig_wind,
    "fig_trajectory": _fig_trajectory,
    "fig_sensors": _fig_sensors,
    "fig_lateral": _fig_lateral,
}


def run_figure(stem: str, arrays: dict, meta: dict, look: Look | None = None) -> Figure:
    """The Figure of one run figure (stem from RUN_STEMS), laid out as it is saved."""
    L = look or Look()
    meta = meta or {}
    t = _t(arrays)
    with matplotlib.rc_context(L.rc):
        fig = _RUN_BUILDERS[stem](L, arrays, meta, t, _fault_intervals([meta]), _t_end(t, meta))
        _finalize(fig)
    return fig


def compare_figure(key: str, runs, look: Look | None = None) -> Figure:
    """The Figure of one compare figure (key from COMPARE_FIGURES), laid out as saved."""
    L = look or Look()
    runs = [(str(label), a, m or {}) for label, a, m in runs]
    with matplotlib.rc_context(L.rc):
        fig = _CMP_BUILDERS[key](L, runs, _fault_intervals([m for _, _, m in runs]), key)
        _finalize(fig)
    return fig


def plot_run(arrays: dict[str, np.ndarray], meta: dict, out_dir: Path, *,
             formats=("png",), dpi: float | None = None, style: str = "screen",
             figures: Sequence[str] | None = None) -> list[Path]:
    """Write the seven fig_* figures of one run (RUN_STEMS; and fig_sensors when the
    record has measured alpha, q or theta) into out_dir, or the stems in `figures`,
    each in every format of `formats`; return their paths (figure by figure, formats in
    the order given).

    Missing or all-NaN arrays (e.g. no observer in a baseline controller) leave their
    panel out or a note in it instead of failing; every file is always written.
    ValueError for a bad format, dpi or style.
    """
    L = make_look(formats, dpi, style)
    if figures is None:
        figures = RUN_STEMS + ((SENSOR_STEM,) if _sensor_panels(arrays) else ()) + \
            ((LATERAL_STEM,) if uses_lateral_axis(arrays, meta) else ())
    figures = [Path(f).stem for f in figures]
    for f in figures:
        if f not in _RUN_BUILDERS:
            raise ValueError(f"plot_run: unknown figure {f!r} (choose from "
                             f"{', '.join(RUN_STEMS + (SENSOR_STEM, LATERAL_STEM))})")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    meta = meta or {}
    t = _t(arrays)
    iv = _fault_intervals([meta])
    t_end = _t_end(t, meta)
    paths = []
    with matplotlib.rc_context(L.rc):
        for stem in figures:
            fig = _RUN_BUILDERS[stem](L, arrays, meta, t, iv, t_end)
            paths.extend(_save(fig, out_dir, stem, stem, [meta]))
    return paths


# --------------------------------------------------------------------------- several runs


def _z(i: int, runs) -> float:
    """Draw order: the first run on top (it is usually the reference, and a chattering
    later run would otherwise hide it)."""
    return 3.0 + 0.1 * (len(runs) - i)


def _same(ys: list) -> bool:
    """True if all arrays agree on their common length (NaN == NaN)."""
    ys = [y for y in ys if y is not None]
    if len(ys) < 2:
        return True
    n = min(y.size for y in ys)
    return all(np.allclose(ys[0][:n], y[:n], equal_nan=True, atol=1e-9) for y in ys[1:])


def _cmp_title(runs) -> str:
    """Two lines: scenario, the plants and controllers flown, how many runs completed
    (each terminated run by name), then the faults. A run's label names it in the legends,
    so plant/controller are not repeated per run."""
    metas = [m for _, _, m in runs]
    names = sorted({str(m.get("scenario_name", "?")) for m in metas})

    def distinct(key):
        out = []
        for m in metas:
            v = str(m.get(key, "?"))
            if v not in out:
                out.append(v)
        return out

    plants, ctrls = distinct("plant"), distinct("controller")
    bad = [f"{label} {_status_text(m)}" for label, _, m in runs
           if (m.get("exit_status") or "completed") != "completed"]
    n = len(runs)
    if not bad:
        status = f"all {n} runs completed" if n > 1 else "completed"
    else:
        status = f"{n - len(bad)} of {n} completed; " + ", ".join(bad)
    line1 = "   |   ".join([
        "scenario " + ", ".join(names),
        ("plant " if len(plants) == 1 else "plants ") + ", ".join(plants),
        ("controller " if len(ctrls) == 1 else "controllers ") + ", ".join(ctrls),
        status])
    return f"{line1}\n{_faults_line(metas)}"


def _run_label(label: str, meta: dict, t: np.ndarray) -> str:
    st = meta.get("exit_status") or "completed"
    if st != "completed" and t.size:
        return f"{label} ({st} at {t[-1]:.1f} s)"
    return label


def _end_marker(ax, t, y, color, meta) -> None:
    """An X where a terminated run stops."""
    if (meta.get("exit_status") or "completed") == "completed" or not _finite(y):
        return
    n = min(t.size, y.size)
    idx = np.nonzero(np.isfinite(y[:n]))[0]
    if idx.size:
        k = idx[-1]
        ax.plot([t[k]], [y[k]], marker="X", color=color, ms=8, mec="k", mew=0.6, ls="none",
                zorder=6, clip_on=True)


def _cmp_finish(axes, runs, iv):
    ts = [_t(a) for _, a, _ in runs]
    t0 = min((float(t[0]) for t in ts if t.size), default=0.0)
    t_end = max(_t_end(t, m) for t, (_, _, m) in zip(ts, runs))
    _shade_faults(axes, iv, max((float(t[-1]) for t in ts if t.size), default=t_end))
    axes[-1].set_xlim(t0, t_end)
    axes[-1].set_xlabel("time [s]")


def _color(i: int) -> str:
    return RUN_COLORS[i % len(RUN_COLORS)]


def _cmp_gamma(L, runs, iv, key):
    fig, (ax,) = _new_fig(L, key, 1, _cmp_title(runs))
    refs = [_deg(_reference(a, m)) for _, a, m in runs]        # what e1 is scored against
    cmds = [_deg(_get(a, "gamma_cmd_rad")) for _, a, _ in runs]
    shared = _same(refs) and _same(cmds)
    ser = []
    if shared:
        # the longest run carries the common reference
        k = int(np.argmax([_t(a).size for _, a, _ in runs]))
        tk = _t(runs[k][1])
        _plot(ax, tk, cmds[k], color="0.45", ls=":", lw=1.2, zorder=5, label=r"$\gamma_{cmd}$ (raw)")
        _plot(ax, tk, refs[k], color="k", ls="--", lw=1.2, zorder=5, label=r"$\gamma_{ref}$ (prefiltered)")
        ser += [(tk, refs[k], "k"), (tk, cmds[k], "0.45")]
    for i, (label, a, m) in enumerate(runs):
        c = _color(i)
        t = _t(a)
        g = _deg(_get(a, "gamma_rad"))
        _plot(ax, t, g, color=c, zorder=_z(i, runs), lw=1.4, label=_run_label(label, m, t))
        if not shared:
            _plot(ax, t, refs[i], color=c, ls="--", lw=1.0, alpha=0.8, label=f"{label}: " + r"$\gamma_{ref}$")
            ser.append((t, refs[i], c))
        _end_marker(ax, t, g, c, m)
        ser.append((t, g, c))
    _set_ylim(ax, ser, unit="deg", min_span=1.0, include=(0.0,))
    ax.set_ylabel(r"flight-path angle $\gamma$ [deg]")
    _title(ax, r"Flight-path angle $\gamma$ against the reference")
    _cmp_finish([ax], runs, iv)
    _legend(ax, _fault_handle(iv))
    return fig


def _cmp_errors(L, runs, iv, key):
    labels = (r"$e_1 = \gamma - \gamma_{ref}$", r"$e_2 = z_2$", r"$e_3 = z_3$")
    units = ("deg", "deg", "deg/s")

    def err(a, j, m):
        if j == 0:
            g, gr = _get(a, "gamma_rad"), _reference(a, m)
            return None if g is None or gr is None else np.degrees(g - gr)
        return _deg(_get(a, "z", j))

    # e2, e3 no run logs are left out
    chans = [j for j in range(3) if j == 0 or any(_finite(err(a, j, m)) for _, a, m in runs)]
    fig, axes = _new_fig(L, key, len(chans), _cmp_title(runs))
    missing_any = []
    for ax, j in zip(axes, chans):
        ax.axhline(0.0, color="k", lw=0.6, alpha=0.6)
        ser = []
        for i, (label, a, m) in enumerate(runs):
            c = _color(i)
            t = _t(a)
            y = err(a, j, m)
            if _plot(ax, t, y, color=c, zorder=_z(i, runs), lw=1.2, label=_run_label(label, m, t)):
                ser.append((t, y, c))
                _end_marker(ax, t, y, c, m)
            elif label not in missing_any:
                missing_any.append(label)
        if ser:
            _set_ylim(ax, ser, unit=units[j], min_span=0.05, include=(0.0,))
        else:
            _note(ax, "not in any record", L)
        _legend(ax, _fault_handle(iv) if ax is axes[0] else ())
        ax.set_ylabel(f"{labels[j]} [{units[j]}]")
    if missing_any and len(chans) > 1:   # said in the legend: a note could meet the strips
        axes[0]._ftc_note = Line2D([], [], ls="none", label="$e_2$, $e_3$ not logged: " + ", ".join(missing_any))
        _legend_note(axes[0])
    _title(axes[0], "Tracking errors")
    _cmp_finish(axes, runs, iv)
    return fig


def _cmp_elevator(L, runs, iv, key):
    fig, axes = _new_fig(L, key, 2, _cmp_title(runs))
    lims_all = [_elevator_limits_deg(m) for _, _, m in runs]
    lo_lim, hi_lim = min(l[0] for l in lims_all), max(l[1] for l in lims_all)
    for ax, k, title, ylab in (
            (axes[0], "elevator_cmd_rad", r"Elevator command $\delta_{e0}$",
             L.pick(r"elevator command $\delta_{e0}$ [deg]", r"command $\delta_{e0}$ [deg]")),
            (axes[1], "elevator_rad", r"Elevator surface $\delta_e$ (applied)",
             L.pick(r"elevator surface $\delta_e$ [deg]", r"surface $\delta_e$ [deg]"))):
        ser = []
        for i, (label, a, m) in enumerate(runs):
            c = _color(i)
            t = _t(a)
            y = _deg(_get(a, k))
            if _plot(ax, t, y, color=c, zorder=_z(i, runs), lw=1.1, label=_run_label(label, m, t)):
                ser.append((t, y, c))
                _end_marker(ax, t, y, c, m)
        for v in (lo_lim, hi_lim):
            ax.axhline(v, color="0.3", ls="--", lw=1.0)
        lims = _set_ylim(ax, ser, unit="deg", min_span=1.0, include=(lo_lim, hi_lim))
        default = " (default)" if all(m.get("elevator_limits_rad") is None for _, _, m in runs) else ""
        lh = Line2D([], [], color="0.3", ls="--", lw=1.0,
                    label=(_limits_label(lo_lim, hi_lim, lims, default) if not L.paper
                           else f"surface limits {lo_lim:g} / {hi_lim:+g} deg{default}"))
        _legend(ax, [lh] + (_fault_handle(iv) if ax is axes[0] else []))
        ax.set_ylabel(ylab)
        _title(ax, title)
    _cmp_finish(axes, runs, iv)
    return fig


def _cmp_disturbances(L, runs, iv, key):
    chans = [j for j in range(3) if any(_finite(_get(a, "d_true", j)) or _finite(_get(a, "d_hat", j))
                                        for _, a, _ in runs)]
    fig, axes = _new_fig(L, key, max(len(chans), 1), _cmp_title(runs))
    if not chans:
        _note(axes[0], "no disturbances in any record", L)
    key_true = Line2D([], [], color="0.4", lw=1.0, ls="--", label="true $d_i$ (dashed, per run)")
    key_hat = Line2D([], [], color="0.4", lw=1.2, label=r"estimate $\hat d_i$ (solid)")
    for ax, j in zip(axes, chans):
        ser = []
        # all true values first (underneath), then all estimates on top
        for i, (_label, a, _m) in enumerate(runs):
            c = _color(i)
            t = _t(a)
            dt_ = _get(a, "d_true", j)
            if _plot(ax, t, dt_, color=c, lw=1.0, ls="--", alpha=0.6, zorder=2):
                ser.append((t, dt_, c))
        for i, (label, a, m) in enumerate(runs):
            c = _color(i)
            t = _t(a)
            dh = _get(a, "d_hat", j)
            if _plot(ax, t, dh, color=c, lw=1.2, zorder=_z(i, runs), label=_run_label(label, m, t)):
                ser.append((t, dh, c))
                _end_marker(ax, t, dh, c, m)
        _set_ylim(ax, ser, unit=_D_UNITS[j].replace("$^2$", "^2"), min_span=1e-4, include=(0.0,))
        _legend(ax, [key_hat, key_true] + (_fault_handle(iv) if ax is axes[0] else []))
        ax.set_ylabel(L.pick(f"lumped disturbance $d_{j + 1}$ [{_D_UNITS[j]}]",
                             f"$d_{j + 1}$ [{_D_UNITS[j]}]"))
    _title(axes[0], "Lumped disturbances: estimate (solid) and true (dashed) per run")
    _cmp_finish(axes, runs, iv)
    return fig


def _cmp_airspeed(L, runs, iv, key):
    fig, (ax,) = _new_fig(L, key, 1, _cmp_title(runs))
    cmds = [_get(a, "airspeed_cmd_mps") for _, a, _ in runs]
    shared = _same(cmds)
    ser = []
    if shared:
        k = int(np.argmax([_t(a).size for _, a, _ in runs]))
        tk = _t(runs[k][1])
        _plot(ax, tk, cmds[k], color="k", ls="--", lw=1.1, zorder=5, label="airspeed command")
        ser.append((tk, cmds[k], "k"))
    for i, (label, a, m) in enumerate(runs):
        c = _color(i)
        t = _t(a)
        v = _get(a, "airspeed_mps")
        _plot(ax, t, v, color=c, zorder=_z(i, runs), lw=1.3, label=_run_label(label, m, t))
        if not shared:
            _plot(ax, t, cmds[i], color=c, ls="--", lw=1.0, label=f"{label}: command")
            ser.append((t, cmds[i], c))
        _end_marker(ax, t, v, c, m)
        ser.append((t, v, c))
    _set_ylim(ax, ser, unit="m/s", min_span=1.0)
    ax.set_ylabel("airspeed $V$ [m/s]")
    _title(ax, "Airspeed")
    _cmp_finish([ax], runs, iv)
    _legend(ax, _fault_handle(iv))
    return fig


_CMP_BUILDERS = {"gamma": _cmp_gamma, "errors": _cmp_errors, "elevator": _cmp_elevator,
                 "disturbances": _cmp_disturbances, "airspeed": _cmp_airspeed}


def plot_compare(runs: list[tuple[str, dict, dict]], out_dir: Path, prefix: str = "compare", *,
                 formats=("png",), dpi: float | None = None, style: str = "screen",
                 figures: Sequence[str] = COMPARE_FIGURES) -> list[Path]:
    """Overlay several runs (label, arrays, meta): write <prefix>_{gamma, errors, elevator,
    disturbances, airspeed} (or the keys in `figures`) into out_dir in every format of
    `formats`; return their paths.

    Runs may differ in length (a terminated run is shorter: it ends with an X marker and its
    legend entry names the exit status). Fault bands are the union of all runs' events.
    """
    if not runs:
        raise ValueError("plot_compare: no runs")
    for k in figures:
        if k not in _CMP_BUILDERS:
            raise ValueError(f"plot_compare: unknown figure {k!r} (choose from {', '.join(COMPARE_FIGURES)})")
    L = make_look(formats, dpi, style)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    runs = [(str(label), a, m or {}) for label, a, m in runs]
    iv = _fault_intervals([m for _, _, m in runs])
    paths = []
    with matplotlib.rc_context(L.rc):
        for key in figures:
            fig = _CMP_BUILDERS[key](L, runs, iv, key)
            paths.extend(_save(fig, out_dir, f"{prefix}_{key}", f"{prefix}_{key}",
                               [m for _, _, m in runs], [lab for lab, _, _ in runs]))
    return paths


def load_compare_folder(folder: Path) -> list[tuple[str, dict, dict]]:
    """The runs of a `ftcbed compare` folder, from its comparison.json (labels, order,
    sub-folders) and each sub-folder's record.npz: [(label, arrays, meta), ...].
    ValueError (one line) when the folder is not a complete comparison."""
    folder = Path(folder)
    path = folder / "comparison.json"
    try:
        doc = json.loads(path.read_text())
        entries = doc["runs"]
        if not isinstance(entries, list) or not entries:
            raise ValueError("no runs")
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise ValueError(f"{path}: not a comparison ({e})") from None
    runs = []
    for r in entries:
        try:
            label = str(r["label"])
            sub = folder / str(r.get("folder") or label)
        except (KeyError, TypeError):
            raise ValueError(f"{path}: a run entry without a label") from None
        try:
            arrays, meta = load_record(sub / "record.npz")
        except RecordError as e:
            raise ValueError(f"{path}: run {label}: {e}") from None
        runs.append((label, arrays, meta))
    return runs
