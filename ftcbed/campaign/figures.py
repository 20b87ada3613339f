"""Figures of a campaign, drawn from its stored table (OUT/campaign.csv + campaign.json):
no flight is flown again.

    plot_campaign(folder, out_dir, formats=("png",), dpi=None, style=None) -> [paths]

campaign_envelope_survival.<fmt> (survival heatmaps over the first two swept numeric
axes), campaign_envelope_<metric>.<fmt> (the same grid coloured by a metric's mean),
campaign_vs_<axis>.<fmt> (survival and the metric against each swept axis, with 95 %
bands over the seeds of one point) and campaign_distributions.<fmt> (box plots of the
headline metrics). Survival everywhere is completed / judged flights. What each figure
marks: docs/campaigns.md ("How ftcbed/campaign/figures.py works").

Rendering uses matplotlib's object API (Figure + Agg canvas), never pyplot; `style` is
ftcbed's "screen" (default) or "paper" look (ftcbed.outputs.figures.make_look), or a
matplotlib style name or file, applied in a context (no rcParams leak).
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from ftcbed.campaign.orchestrate import bootstrap_mean_interval, wilson_interval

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
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # lazy: start-up budget: loads matplotlib only when used

    from ftcbed.outputs.figures import save_figure  # lazy: start-up budget: loads matplotlib only when used
    FigureCanvasAgg(fig)
    return [save_figure(fig, out_dir / f"{stem}.{fmt}", fmt, dpi or DPI) for fmt in formats]


UNITS = (("_deg2_s", "deg² s"), ("_deg_s2", "deg s²"), ("_deg_s", "deg/s"), ("_rad_s2", "rad/s²"),
         ("_rad_s", "rad/s"), ("_mps", "m/s"), ("_deg", "deg"), ("_rad", "rad"), ("_hz", "Hz"),
         ("_s", "s"), ("_m", "m"))
WINDOWS = {"pre_fault": "pre-fault", "post_fault": "post-fault", "run": "whole run"}
WORDS = {"e1_max_abs": "max |e1|", "e1_rms": "RMS e1", "e1_law_max_abs": "max |e1| (law's ref)",
         "e1_law_rms": "RMS e1 (law's ref)", "elevator_tv": "elevator total variation",
         "elevator_max_abs": "max |elevator command|",
         "elevator_surface_max_abs": "max |elevator surface|"}
JUDGED = ("completed", "diverged", "ground_impact", "stall", "overspeed", "overload", "controller_error")


def label(key: str) -> str:
    """A table key as an axis label with its unit: 'post_fault.e1_max_abs_deg' ->
    'post-fault max |e1| [deg]', 'faults.0.magnitude' -> 'fault 0 magnitude'."""
    parts = key.split(".")
    window = WINDOWS.get(parts[0]) if len(parts) > 1 else None
    name = parts[-1]
    unit = ""
    for suffix, u in UNITS:
        if name.endswith(suffix):
            name, unit = name[: -len(suffix)], u
            break
    head = " ".join(p.replace("_", " ") for p in parts[1 if window else 0:-1])
    head = head.replace("faults", "fault")
    text = " ".join(x for x in (window, head, WORDS.get(name, name.replace("_", " "))) if x)
    return f"{text} [{unit}]" if unit else text


def _flights(cell: list[dict]) -> list[dict]:
    """The distinct flights of a cell (seeds of a deterministic case share one run id)."""
    return list({r.get("run_id") or id(r): r for r in cell}.values())


def _judged(cell):
    return [r for r in _flights(cell) if r["status"] in JUDGED]


def _text_color(cmap, v: float) -> str:
    r, g, b = cmap(v)[:3]
    return "black" if 0.2126 * r + 0.7152 * g + 0.0722 * b > 0.45 else "white"


LINESTYLES = ("-", "--", "-.", ":")
MARKERS = ("o", "s", "^", "D", "v", "P", "X")


def _envelope(rows, doc, out_dir, formats, dpi, metric, paper=False) -> list[Path]:
    import matplotlib  # lazy: start-up budget: loads matplotlib only when used
    from matplotlib.figure import Figure  # lazy: start-up budget: loads matplotlib only when used
    ax_keys = _axes(rows, doc)
    if len(ax_keys) < 2:
        return []
    kx, ky = ax_keys[0], ax_keys[1]
    xs = sorted({r[kx] for r in rows})
    ys = sorted({r[ky] for r in rows})
    groups = _groups(rows)
    cells = _cells(rows, kx, ky)
    paths = []
    fs = 6 if paper else 7
    for what in ("survival", metric):
        n = len(groups)
        size = (3.5, 2.3 * n + 0.5) if paper else (4.2 * n + 1.0, 4.0)
        fig = Figure(figsize=size, layout="constrained")
        axs = fig.subplots(n, 1, squeeze=False)[:, 0] if paper else \
            fig.subplots(1, n, squeeze=False)[0]
        grids = []
        for g in groups:
            z = np.full((len(ys), len(xs)), np.nan)
            mark = np.zeros((len(ys), len(xs)), dtype=int)      # 1 terminated, 2 failed
            for i, y in enumerate(ys):
                for j, x in enumerate(xs):
                    cell = cells.get((*g, x, y), [])
                    if not cell:
                        continue
                    judged = _judged(cell)
                    done = [r for r in judged if r["status"] == "completed"]
                    if what == "survival":
                        z[i, j] = len(done) / len(judged) if judged else np.nan
                    else:
                        v = [r.get(metric) for r in done if isinstance(r.get(metric), float)]
                        z[i, j] = float(np.mean(v)) if v else np.nan
                    if len(judged) < len(_flights(cell)):
                        mark[i, j] = 2
                    elif len(done) < len(judged):
                        mark[i, j] = 1
            grids.append((z, mark))
        finite = [z[np.isfinite(z)] for z, _ in grids]
        allv = np.concatenate(finite) if finite else np.array([])
        if what == "survival":
            vmin, vmax, cmap = 0.0, 1.0, matplotlib.colormaps["RdYlGn"]
        else:
            vmin = float(allv.min()) if allv.size else 0.0
            vmax = float(allv.max()) if allv.size else 1.0
            cmap = matplotlib.colormaps["viridis"]
        vmax = vmax if vmax > vmin else vmin + 1e-12
        im = None
        for ax, g, (z, mark) in zip(axs, groups, grids):
            im = ax.imshow(np.ma.masked_invalid(z), origin="lower", aspect="auto", cmap=cmap,
                           vmin=vmin, vmax=vmax,
                           extent=(-0.5, len(xs) - 0.5, -0.5, len(ys) - 0.5))
            ax.set_facecolor("0.85")
            ax.grid(False)
            for i in range(len(ys)):
                for j in range(len(xs)):
                    if np.isfinite(z[i, j]) and len(xs) * len(ys) <= 100:
                        ax.text(j, i, f"{z[i, j]:.2g}", ha="center", va="center", fontsize=fs,
                                color=_text_color(cmap, (z[i, j] - vmin) / (vmax - vmin)))
            for kind, marker, color in ((1, "x", "black"), (2, "$!$", "red")):
                i_m, j_m = np.nonzero(mark == kind)
                if i_m.size:
                    ax.plot(j_m + 0.32, i_m + 0.3, marker=marker, color=color, ms=5, ls="none")
            ax.set_xticks(range(len(xs)), [f"{x:.3g}" for x in xs], rotation=45, fontsize=fs)
            ax.set_yticks(range(len(ys)), [f"{y:.3g}" for y in ys], fontsize=fs)
            ax.set_xlabel(label(kx))
            ax.set_ylabel(label(ky))
            ax.set_title(f"{g[0]} / {g[1]}")
        if im is None:
            raise CampaignPlotError(f"{what}: no ({kx}, {ky}) panel to draw")
        fig.colorbar(im, ax=list(axs), label="survival (completed / judged flights)"
                     if what == "survival" else f"{label(metric)}, mean over completed",
                     shrink=0.9)
        nseed = len({r["seed"] for r in rows})
        fig.suptitle(f"{'survival' if what == 'survival' else label(metric)} over "
                     f"{label(kx)} x {label(ky)}: {nseed} seeds per cell; x a flight "
                     "terminated, ! a run failed (not judged)", fontsize=fs + 1)
        stem = "campaign_envelope_survival" if what == "survival" else \
            f"campaign_envelope_{what.replace('.', '_')}"
        paths += _save(fig, out_dir, stem, formats, dpi)
    return paths


def _versus(rows, doc, out_dir, formats, dpi, metric, paper=False) -> list[Path]:
    """Survival and the metric against each swept axis: one line per plant/controller
    and value of the other swept axes (a confidence band is over the seeds of one cell,
    never pooled over a design axis)."""
    from matplotlib.figure import Figure  # lazy: start-up budget: loads matplotlib only when used

    paths = []
    axes = _axes(rows, doc)
    for key in axes:
        others = [k for k in axes if k != key]
        xs = sorted({r[key] for r in rows})
        cells = _cells(rows, key, *others)
        lines = sorted({(*g, *(r[k] for k in others)) for g in _groups(rows)
                        for r in rows if (r["plant"], r["controller"]) == g})
        fig = Figure(figsize=(3.5, 4.2) if paper else (7.5, 5.8), layout="constrained")
        a1, a2 = fig.subplots(2, 1, sharex=True)
        for n_line, ln_key in enumerate(lines):
            g, ov = ln_key[:2], ln_key[2:]
            surv, slo, shi, mean, mlo, mhi = ([] for _ in range(6))
            for x in xs:
                cell = cells.get((*g, x, *ov), [])
                judged = _judged(cell)
                done = [r for r in judged if r["status"] == "completed"]
                if judged:
                    lo, hi = wilson_interval(len(done), len(judged))
                    surv.append(len(done) / len(judged))
                else:
                    lo = hi = math.nan
                    surv.append(math.nan)
                slo.append(lo)
                shi.append(hi)
                v = np.array([r[metric] for r in done if isinstance(r.get(metric), float)])
                if v.size:
                    mean.append(float(v.mean()))
                    a, b = bootstrap_mean_interval(v, f"plot/{ln_key}/{key}/{x}")
                    mlo.append(a)
                    mhi.append(b)
                else:
                    mean.append(math.nan)
                    mlo.append(math.nan)
                    mhi.append(math.nan)
            text = f"{g[0]}/{g[1]}" + "".join(f", {label(k)} = {v:.3g}" for k, v in zip(others, ov))
            # distinct line style and marker per line, drawn in order with rising zorder:
            # a line exactly over another stays visible
            style = dict(ls=LINESTYLES[n_line % len(LINESTYLES)],
                         marker=MARKERS[n_line % len(MARKERS)], ms=6 - 0.6 * (n_line % 4),
                         lw=1.4, zorder=3 + n_line, alpha=0.9, label=text)
            ln, = a1.plot(xs, surv, **style)
            a1.fill_between(xs, slo, shi, color=ln.get_color(), alpha=0.15, lw=0)
            ln2, = a2.plot(xs, mean, **style)
            a2.fill_between(xs, mlo, mhi, color=ln2.get_color(), alpha=0.15, lw=0)
        a1.set_ylabel("survival (completed / judged)")
        a1.set_ylim(-0.05, 1.05)
        a1.set_title("survival, 95 % Wilson band (seeds of a point)" if paper else
                     "survival, 95 % Wilson band over the seeds of each point")
        a2.set_ylabel(label(metric))
        a2.set_title("mean of completed, 95 % bootstrap band" if paper else
                     "mean over completed runs, 95 % bootstrap band over the seeds")
        a2.set_xlabel(label(key))
        fig.legend(*a1.get_legend_handles_labels(), loc="outside lower center",
                   ncols=1 if paper else 2, fontsize=6 if paper else 8)
        paths += _save(fig, out_dir, f"campaign_vs_{key.replace('.', '_')}", formats, dpi)
    return paths


def _distributions(rows, out_dir, formats, dpi, paper=False) -> list[Path]:
    from matplotlib.figure import Figure  # lazy: start-up budget: loads matplotlib only when used
    groups = _groups(rows)
    metrics = [m for m in HEADLINE if any(isinstance(r.get(m), float) for r in rows)]
    if not metrics or not groups:
        return []
    w = 3.5 if paper else max(6.0, 1.3 * len(groups) * 2)
    fig = Figure(figsize=(w, (1.4 if paper else 2.3) * len(metrics) + 0.6), layout="constrained")
    axs = fig.subplots(len(metrics), 1, squeeze=False, sharex=True)[:, 0]
    by_group = _cells(rows)
    labels = []
    for g in groups:
        fl = _flights(by_group[g])
        judged = [r for r in fl if r["status"] in JUDGED]
        k = sum(r["status"] == "completed" for r in judged)
        labels.append(f"{g[0]}/{g[1]}\n{k}/{len(judged)} completed"
                      + (f", {len(fl) - len(judged)} failed" if len(fl) > len(judged) else ""))
    for ax, m in zip(axs, metrics):
        data = [np.array([r[m] for r in _flights(by_group[g])
                          if r["status"] == "completed" and isinstance(r.get(m), float)])
                for g in groups]
        pos = [j for j, d in enumerate(data) if d.size]
        if pos:
            ax.boxplot([data[j] for j in pos], positions=pos, widths=0.5, showmeans=True)
        ax.set_xticks(range(len(groups)), labels)
        ax.set_xlim(-0.6, len(groups) - 0.4)
        ax.set_ylabel(label(m), fontsize=6 if paper else 8)
    fig.suptitle("Distributions over the completed flights (box: quartiles, triangle: mean)")
    return _save(fig, out_dir, "campaign_distributions", formats, dpi)


def plot_campaign(folder, out_dir=None, formats=("png",), dpi=None, style=None,
                  metric: str = DEFAULT_METRIC) -> list[Path]:
    """Draw the campaign figures of `folder` into out_dir (default: folder); return the
    paths written. CampaignPlotError if the folder holds no campaign table."""
    import matplotlib  # lazy: start-up budget: loads matplotlib only when used
    import matplotlib.style  # lazy: start-up budget: loads matplotlib only when used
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
        from ftcbed.outputs.figures import make_look  # lazy: start-up budget: loads matplotlib only when used
        look = make_look(formats, dpi, style or "screen")
        formats, dpi = look.formats, look.dpi
        ctx = matplotlib.rc_context(look.rc)
    else:                                # a matplotlib style name or file
        ctx = matplotlib.style.context(style)
    with ctx:
        paper = style == "paper"
        paths = _envelope(rows, doc, out, formats, dpi, metric, paper)
        paths += _versus(rows, doc, out, formats, dpi, metric, paper)
        paths += _distributions(rows, out, formats, dpi, paper)
    return paths
