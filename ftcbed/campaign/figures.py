"""Figures of a campaign, drawn from its stored table (OUT/campaign.csv + campaign.json):
no flight is flown again.

    plot_campaign(folder, out_dir, formats=("png",), dpi=None, style=None) -> [paths]

- campaign_envelope_survival.<fmt>: for the first two swept numeric axes with more than
  one value, one heatmap per plant/controller of the survival rate (completed fraction
  over the seeds of the cell), the value written in each cell; a cell with a terminated
  flight is marked x, a cell with an infrastructure failure (error, timeout,
  worker_died) is marked !.
- campaign_envelope_<metric>.<fmt>: the same grid coloured by the metric's mean over the
  completed runs of the cell (default metric post_fault.e1_max_abs_deg); an empty
  (grey) cell had no completed run.
- campaign_vs_<axis>.<fmt>: for each swept numeric axis, survival (95 % Wilson band)
  and the metric's mean (95 % bootstrap band) against that axis, one line per
  plant/controller, pooled over the seeds and the other axes.
- campaign_distributions.<fmt>: per plant/controller, box plots of headline metrics over
  the completed runs, with the survival rate in the labels.

Rendering uses matplotlib's object API (Figure + Agg canvas), never pyplot; `style` is
ftcbed's "screen" (default) or "paper" look (ftcbed.outputs.figures.make_look, as `ftcbed plot
--style`), or a matplotlib style name or file, applied in a context (no rcParams leak).
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

DEFAULT_METRIC = "post_fault.e1_max_abs_deg"
HEADLINE = ("post_fault.e1_max_abs_deg", "post_fault.e1_rms_deg", "elevator_tv_deg_s",
            "elevator_surface_max_abs_deg")
DPI = 110
INFRA = ("error", "timeout", "worker_died")


class CampaignPlotError(ValueError):
    """The folder holds no campaign table."""


def _num(v: str):
    if v == "" or v is None:
        return None
    try:
        return float(v)
    except ValueError:
        return v


def load_table(folder: Path) -> tuple[list[dict], dict]:
    folder = Path(folder)
    csv_path = folder / "campaign.csv"
    if not csv_path.is_file():
        raise CampaignPlotError(f"{folder}: no campaign.csv (not a campaign folder)")
    with open(csv_path, newline="") as f:
        rows = [{k: _num(v) if k not in ("label", "run_id", "plant", "controller", "status",
                                          "error") else v for k, v in r.items()}
                for r in csv.DictReader(f)]
    doc = {}
    if (folder / "campaign.json").is_file():
        doc = json.loads((folder / "campaign.json").read_text())
    return rows, doc


def _axes(rows: list[dict], doc: dict) -> list[str]:
    """Swept numeric axes with more than one value, in the campaign's order."""
    keys = [a["key"] for a in (doc.get("campaign") or {}).get("axes", [])]
    out = []
    for k in keys:
        vals = {r.get(k) for r in rows}
        if len(vals) > 1 and all(isinstance(v, float) for v in vals):
            out.append(k)
    return out


def _groups(rows):
    return sorted({(r["plant"], r["controller"]) for r in rows}, key=lambda g: (g[0], g[1]))


def _cells(rows, *keys) -> dict[tuple, list[dict]]:
    """The rows by (plant, controller, row[key] for key in keys), each cell in table order:
    one pass over the table instead of one per cell (a campaign has thousands of rows)."""
    out: dict[tuple, list[dict]] = {}
    for r in rows:
        out.setdefault((r["plant"], r["controller"], *(r[k] for k in keys)), []).append(r)
    return out


def _save(fig, out_dir: Path, stem: str, formats, dpi) -> list[Path]:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from ftcbed.outputs.figures import save_figure
    FigureCanvasAgg(fig)
    return [save_figure(fig, out_dir / f"{stem}.{fmt}", fmt, dpi or DPI) for fmt in formats]


def _short(key: str) -> str:
    return key.replace("faults.", "f").replace(".magnitude", ".mag")


def _envelope(rows, doc, out_dir, formats, dpi, metric) -> list[Path]:
    from matplotlib.figure import Figure
    ax_keys = _axes(rows, doc)
    if len(ax_keys) < 2:
        return []
    kx, ky = ax_keys[0], ax_keys[1]
    xs = sorted({r[kx] for r in rows})
    ys = sorted({r[ky] for r in rows})
    groups = _groups(rows)
    cells = _cells(rows, kx, ky)
    paths = []
    for what in ("survival", metric):
        n = len(groups)
        fig = Figure(figsize=(4.6 * n + 1.2, 4.4))
        axs = [fig.add_subplot(1, n, i + 1) for i in range(n)]
        fig.subplots_adjust(left=0.08, right=0.9, bottom=0.14, top=0.84, wspace=0.3)
        grids = []
        for g in groups:
            z = np.full((len(ys), len(xs)), np.nan)
            mark = np.zeros((len(ys), len(xs)), dtype=int)      # 1 terminated, 2 infra
            for i, y in enumerate(ys):
                for j, x in enumerate(xs):
                    cell = cells.get((*g, x, y), [])
                    if not cell:
                        continue
                    done = [r for r in cell if r["status"] == "completed"]
                    if what == "survival":
                        z[i, j] = len(done) / len(cell)
                    else:
                        v = [r.get(metric) for r in done if isinstance(r.get(metric), float)]
                        z[i, j] = float(np.mean(v)) if v else np.nan
                    if any(r["status"] in INFRA for r in cell):
                        mark[i, j] = 2
                    elif len(done) < len(cell):
                        mark[i, j] = 1
            grids.append((z, mark))
        finite = [z[np.isfinite(z)] for z, _ in grids]
        allv = np.concatenate(finite) if finite else np.array([])
        if what == "survival":
            vmin, vmax, cmap = 0.0, 1.0, "RdYlGn"
        else:
            vmin = float(allv.min()) if allv.size else 0.0
            vmax = float(allv.max()) if allv.size else 1.0
            cmap = "viridis"
        im = None
        for ax, g, (z, mark) in zip(axs, groups, grids):
            im = ax.imshow(np.ma.masked_invalid(z), origin="lower", aspect="auto", cmap=cmap,
                           vmin=vmin, vmax=vmax if vmax > vmin else vmin + 1e-12,
                           extent=(-0.5, len(xs) - 0.5, -0.5, len(ys) - 0.5))
            ax.set_facecolor("0.85")
            for i in range(len(ys)):
                for j in range(len(xs)):
                    if np.isfinite(z[i, j]) and len(xs) * len(ys) <= 100:
                        ax.text(j, i, f"{z[i, j]:.2g}", ha="center", va="center", fontsize=7,
                                color="black")
            # the marks of a kind as one marker line (cells never overlap)
            for kind, marker, color in ((1, "x", "black"), (2, "$!$", "red")):
                i_m, j_m = np.nonzero(mark == kind)
                if i_m.size:
                    ax.plot(j_m + 0.32, i_m + 0.3, marker=marker, color=color, ms=6, ls="none")
            ax.set_xticks(range(len(xs)))
            ax.set_xticklabels([f"{x:.3g}" for x in xs], rotation=45, fontsize=7)
            ax.set_yticks(range(len(ys)))
            ax.set_yticklabels([f"{y:.3g}" for y in ys], fontsize=7)
            ax.set_xlabel(kx)
            ax.set_ylabel(ky)
            ax.set_title(f"{g[0]} / {g[1]}", fontsize=10)
        cax = fig.add_axes([0.92, 0.14, 0.015, 0.7])
        fig.colorbar(im, cax=cax, label="survival (completed fraction)" if what == "survival"
                     else f"mean {metric} (completed runs)")
        nseed = len({r["seed"] for r in rows})
        fig.suptitle(f"Envelope: {what} over {kx} x {ky} ({nseed} seeds per cell; x = a flight "
                     "terminated, ! = a run failed)", fontsize=10)
        stem = "campaign_envelope_survival" if what == "survival" else \
            f"campaign_envelope_{what.replace('.', '_')}"
        paths += _save(fig, out_dir, stem, formats, dpi)
    return paths


def _versus(rows, doc, out_dir, formats, dpi, metric) -> list[Path]:
    from matplotlib.figure import Figure

    from ftcbed.campaign.orchestrate import bootstrap_mean_interval, wilson_interval
    paths = []
    for key in _axes(rows, doc):
        xs = sorted({r[key] for r in rows})
        cells = _cells(rows, key)
        fig = Figure(figsize=(8.0, 6.0))
        a1, a2 = fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2, sharex=None)
        fig.subplots_adjust(left=0.1, right=0.78, top=0.92, bottom=0.1, hspace=0.3)
        for g in _groups(rows):
            surv, slo, shi, mean, mlo, mhi = ([] for _ in range(6))
            for x in xs:
                cell = cells.get((*g, x), [])
                done = [r for r in cell if r["status"] == "completed"]
                if cell:
                    lo, hi = wilson_interval(len(done), len(cell))
                    surv.append(len(done) / len(cell))
                else:
                    lo = hi = math.nan
                    surv.append(math.nan)
                slo.append(lo)
                shi.append(hi)
                v = np.array([r[metric] for r in done if isinstance(r.get(metric), float)])
                if v.size:
                    mean.append(float(v.mean()))
                    a, b = bootstrap_mean_interval(v, f"plot/{g}/{key}/{x}")
                    mlo.append(a)
                    mhi.append(b)
                else:
                    mean.append(math.nan)
                    mlo.append(math.nan)
                    mhi.append(math.nan)
            label = f"{g[0]}/{g[1]}"
            ln, = a1.plot(xs, surv, marker="o", label=label)
            a1.fill_between(xs, slo, shi, color=ln.get_color(), alpha=0.2)
            ln2, = a2.plot(xs, mean, marker="o", label=label)
            a2.fill_between(xs, mlo, mhi, color=ln2.get_color(), alpha=0.2)
        a1.set_ylabel("survival")
        a1.set_ylim(-0.05, 1.05)
        a1.set_title("survival (95 % Wilson band)", fontsize=9)
        a2.set_ylabel(metric, fontsize=8)
        a2.set_title("mean over completed runs (95 % bootstrap band)", fontsize=9)
        a2.set_xlabel(key)
        a1.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
        fig.suptitle(f"{metric} and survival against {key} (pooled over seeds and other axes)",
                     fontsize=10)
        paths += _save(fig, out_dir, f"campaign_vs_{key.replace('.', '_')}", formats, dpi)
    return paths


def _distributions(rows, out_dir, formats, dpi) -> list[Path]:
    from matplotlib.figure import Figure
    groups = _groups(rows)
    metrics = [m for m in HEADLINE if any(isinstance(r.get(m), float) for r in rows)]
    if not metrics or not groups:
        return []
    fig = Figure(figsize=(max(6.0, 1.3 * len(groups) * 2), 2.6 * len(metrics) + 0.6))
    fig.subplots_adjust(left=0.12, right=0.97, top=0.93, bottom=0.14, hspace=0.45)
    by_group = _cells(rows)
    labels = []
    for g in groups:
        rs = by_group[g]
        k = sum(r["status"] == "completed" for r in rs)
        labels.append(f"{g[0]}/{g[1]}\n{k}/{len(rs)} completed")
    for i, m in enumerate(metrics):
        ax = fig.add_subplot(len(metrics), 1, i + 1)
        data = [np.array([r[m] for r in by_group[g]
                          if r["status"] == "completed" and isinstance(r.get(m), float)])
                for g in groups]
        pos = [j for j, d in enumerate(data) if d.size]
        if pos:
            ax.boxplot([data[j] for j in pos], positions=pos, widths=0.5, showmeans=True)
        ax.set_xticks(range(len(groups)))
        ax.set_xticklabels(labels if i == len(metrics) - 1 else [""] * len(groups), fontsize=8)
        ax.set_xlim(-0.6, len(groups) - 0.4)
        ax.set_ylabel(m, fontsize=8)
    fig.suptitle("Distributions over the completed runs (box: quartiles, triangle: mean)",
                 fontsize=10)
    return _save(fig, out_dir, "campaign_distributions", formats, dpi)


def plot_campaign(folder, out_dir=None, formats=("png",), dpi=None, style=None,
                  metric: str = DEFAULT_METRIC) -> list[Path]:
    """Draw the campaign figures of `folder` into out_dir (default: folder); return the
    paths written. CampaignPlotError if the folder holds no campaign table."""
    import matplotlib
    import matplotlib.style
    folder = Path(folder)
    out = Path(out_dir) if out_dir else folder
    out.mkdir(parents=True, exist_ok=True)
    rows, doc = load_table(folder)
    if not rows:
        raise CampaignPlotError(f"{folder}: campaign.csv has no runs yet")
    if metric not in rows[0] and not any(metric in r for r in rows):
        raise CampaignPlotError(f"metric {metric!r} is not a column of campaign.csv")
    if style is None or style in ("screen", "paper"):
        # the run figures' looks (ftcbed.outputs.figures: sizes, fonts, dpi of 'screen' and 'paper')
        from ftcbed.outputs.figures import make_look
        look = make_look(formats, dpi, style or "screen")
        formats, dpi = look.formats, look.dpi
        ctx = matplotlib.rc_context(look.rc)
    else:                                # a matplotlib style name or file
        ctx = matplotlib.style.context(style)
    with ctx:
        paths = _envelope(rows, doc, out, formats, dpi, metric)
        paths += _versus(rows, doc, out, formats, dpi, metric)
        paths += _distributions(rows, out, formats, dpi)
    return paths
