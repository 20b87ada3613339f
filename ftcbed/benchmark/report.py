"""The benchmark report: tables, figures and one self-contained HTML page.

    write_report([result docs], out_dir, style="screen", formats=("png",)) -> {name: path}

Files (out_dir/):
- leaderboard.md / leaderboard.csv: one row per law: aggregate score, flights by
  outcome (survived, lost, failed), cells, median post-fault RMS e1 over the cells, the
  result hash and the suite's hash;
- scorecard.md / scorecard.csv: per law and cell (airframe x fault x severity x onset x
  wind x sensors): flights, survival with its 95 % Wilson interval, medians of the scored
  metrics over the survivors (ftcbed.benchmark.score.SCORED), the deterministic flag;
- benchmark_survival.<fmt>: per law a heat map of survival, rows fault x severity,
  columns airframe x wind (every design axis its own cell: no pooling), k/n in each cell;
- benchmark_recovery_cdf.<fmt>: per law the empirical CDF of the post-fault recovery
  time over all flights of the tier (a flight that never recovers or is lost keeps the
  curve below 1);
- benchmark.html: everything above in one page (figures as embedded PNG, sortable
  tables, no network at view time).
Figures use ftcbed's screen or paper look (ftcbed.outputs.figures.make_look).
"""
from __future__ import annotations

import base64
import csv
import html
import io
import math
from pathlib import Path

import numpy as np

from ftcbed.benchmark.browser import find_chromium, screenshot
from ftcbed.benchmark.score import CELL_KEYS, SCORED

LEADER_COLUMNS = ("controller", "score", "survived", "lost", "failed", "cells",
                  "median_post_rms_e1_deg", "result_sha256", "suite", "tier", "suite_sha256")


def leaderboard(results: list[dict]) -> list[dict]:
    rows = []
    for d in results:
        rms = [c["post_fault.e1_rms_deg"] for c in d["cells"] if c["post_fault.e1_rms_deg"] is not None]
        rows.append({"controller": d["controller"], "score": d["aggregate"]["score"],
                     **d["counts"], "cells": len(d["cells"]),
                     "median_post_rms_e1_deg": float(np.median(rms)) if rms else None,
                     "result_sha256": d["result_sha256"], "suite": d["suite"],
                     "tier": d["tier"], "suite_sha256": d["suite_sha256"]})
    rows.sort(key=lambda r: -(r["score"] if r["score"] is not None else -1.0))
    return rows


def scorecard_rows(results: list[dict]) -> list[dict]:
    out = []
    for d in results:
        for c in d["cells"]:
            ci = c["survival_ci"] or [None, None]
            out.append({"controller": d["controller"], **{k: c[k] for k in CELL_KEYS},
                        "n": c["n"], "survived": c["survived"], "lost": c["lost"],
                        "failed": c["failed"], "deterministic": c["deterministic"],
                        "survival": c["survival"], "survival_ci_low": ci[0],
                        "survival_ci_high": ci[1],
                        "lost_as": " ".join(c["lost_as"]), "failed_as": " ".join(c["failed_as"]),
                        **{k: c[k] for k in SCORED}})
    return out


def _cell_text(v, digits=3) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "yes" if v else ""
    if isinstance(v, float):
        return f"{v:.{digits}g}" if abs(v) >= 1e-3 or v == 0 else f"{v:.2e}"
    return str(v)


def _header(k: str) -> str:
    if k in SCORED:
        label, unit = SCORED[k]
        return f"{label} [{unit}]"
    return k


def write_csv(path: Path, rows: list[dict], cols) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(cols)
        for r in rows:
            w.writerow(["" if r.get(c) is None else (repr(r[c]) if isinstance(r[c], float)
                                                      else r[c]) for c in cols])


def markdown_table(rows: list[dict], cols, short_hash=True) -> str:
    lines = ["| " + " | ".join(_header(c) for c in cols) + " |",
             "|" + "|".join("---" for _ in cols) + "|"]
    for r in rows:
        cells = []
        for c in cols:
            v = r.get(c)
            if c.endswith("sha256") and isinstance(v, str) and short_hash:
                v = f"`{v[:16]}`"
            cells.append(_cell_text(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


SCORECARD_COLUMNS = ("controller",) + CELL_KEYS + ("n", "survived", "lost", "failed",
                                                   "survival", "survival_ci_low",
                                                   "survival_ci_high", "deterministic",
                                                   "lost_as", "failed_as") + tuple(SCORED)


# ------------------------------------------------------------------ figures

def _luminance(rgba) -> float:
    r, g, b = rgba[:3]
    return 0.2126 * r + 0.7152 * g + 0.0722 * b


def survival_figure(results: list[dict], look):
    """Heat maps of survival (Figure): one panel per law, rows fault x severity, columns
    airframe x wind (x onset x sensors when the tier has several)."""
    from matplotlib.figure import Figure  # lazy: start-up budget: loads matplotlib only when used
    keys_r = ("fault", "severity")
    vary = [k for k in ("airframe", "wind", "onset_s", "sensors")
            if len({c[k] for d in results for c in d["cells"]}) > 1] or ["airframe"]
    rows = list(dict.fromkeys(tuple(c[k] for k in keys_r) for d in results for c in d["cells"]))
    cols = list(dict.fromkeys(tuple(c[k] for k in vary) for d in results for c in d["cells"]))
    n = len(results)
    paper = look.paper
    w_in = 3.5 if paper else max(5.0, 1.0 + 0.55 * len(cols))
    panel_h = 0.16 * len(rows) + 0.9 if paper else 0.3 * len(rows) + 1.2
    fig = Figure(figsize=(w_in, panel_h * n + (0.5 if paper else 0.6)), layout="constrained")
    axes = fig.subplots(n, 1, squeeze=False)[:, 0]
    import matplotlib  # lazy: start-up budget: loads matplotlib only when used
    cmap = matplotlib.colormaps["viridis"]
    fs = 5.5 if paper else 7.5
    for ax, d in zip(axes, results):
        grid = np.full((len(rows), len(cols)), np.nan)
        text = [["" for _ in cols] for _ in rows]
        for c in d["cells"]:
            i, j = rows.index(tuple(c[k] for k in keys_r)), cols.index(tuple(c[k] for k in vary))
            if c["survival"] is not None:
                grid[i, j] = c["survival"]
            judged = c["survived"] + c["lost"]
            text[i][j] = f"{c['survived']}/{judged}" + ("!" if c["failed"] else "")
        im = ax.imshow(grid, cmap=cmap, vmin=0.0, vmax=1.0, aspect="auto")
        for i in range(len(rows)):
            for j in range(len(cols)):
                v = grid[i, j]
                color = "black" if math.isfinite(v) and _luminance(cmap(v)) > 0.45 else "white"
                ax.text(j, i, text[i][j], ha="center", va="center", fontsize=fs, color=color)
        ax.set_yticks(range(len(rows)), [f"{f} {s}" for f, s in rows], fontsize=fs)
        ax.set_xticks(range(len(cols)), [" / ".join(str(x) for x in c) for c in cols],
                      fontsize=fs, rotation=35, ha="right", rotation_mode="anchor")
        ax.grid(False)
        ax.set_title(d["controller"], fontsize=fs + 1)
    fig.suptitle("survival per cell: survived/judged flights (! a flight failed: not judged)",
                 fontsize=fs + 1)
    cb = fig.colorbar(im, ax=list(axes), shrink=0.8, pad=0.01)
    cb.set_label("survival [fraction of judged flights]", fontsize=fs)
    cb.ax.tick_params(labelsize=fs)
    return fig


LINESTYLES = ("-", "--", "-.", ":")
MARKERS = ("o", "s", "^", "D", "v", "P")


def recovery_figure(results: list[dict], look):
    """Empirical CDF of the post-fault recovery time per law (Figure): over all flights,
    a lost or never-recovered flight counted at +inf; distinct line styles and markers,
    so that identical curves stay visible."""
    from matplotlib.figure import Figure  # lazy: start-up budget: loads matplotlib only when used
    paper = look.paper
    fig = Figure(figsize=(3.5, 2.4) if paper else (6.5, 3.8), layout="constrained")
    ax = fig.subplots()
    t_max = 0.0
    curves = []
    for d in results:
        times = []
        for r in d["rows"]:
            if r["outcome"] == "failed":
                continue
            v = r.get("post_fault.recovery_time_s")
            times.append(v if (r["outcome"] == "survived" and v is not None) else math.inf)
        rec = np.sort(np.array(times, dtype=float))
        fin = rec[np.isfinite(rec)]
        t_max = max(t_max, float(fin.max()) if fin.size else 0.0)
        curves.append((d["controller"], rec))
    t_max = t_max * 1.05 or 1.0
    for k, (name, rec) in enumerate(curves):
        n = rec.size
        fin = rec[np.isfinite(rec)]
        x = np.concatenate(([0.0], fin, [t_max]))
        y = np.concatenate(([0.0], np.arange(1, fin.size + 1) / n,
                            [fin.size / n if n else 0.0]))
        ax.step(x, y, where="post", ls=LINESTYLES[k % len(LINESTYLES)], lw=1.4,
                marker=MARKERS[k % len(MARKERS)], markevery=max(1, fin.size // 6 or 1),
                ms=3.5, label=f"{name} ({fin.size}/{n} recovered)", alpha=0.9,
                zorder=3 + k)
    ax.set_xlim(0.0, t_max)
    ax.set_ylim(0.0, 1.02)
    ax.set_xlabel("post-fault recovery time [s] (|e1| back inside the settling band)")
    ax.set_ylabel("fraction of judged flights")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=6 if paper else 8)
    return fig


def _png_bytes(fig, dpi) -> bytes:
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # lazy: start-up budget: loads matplotlib only when used
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


# ------------------------------------------------------------------ HTML

_JS = """
// each figure says whether it decoded (checked from the DOM by tests/test_benchmark_html.py)
document.querySelectorAll('figure img').forEach(function (img) {
  function mark() { img.setAttribute('data-decoded', img.naturalWidth > 0 ? 'yes' : 'no'); }
  if (img.complete) { mark(); } else { img.addEventListener('load', mark);
                                       img.addEventListener('error', mark); }
});
document.querySelectorAll('table.sortable th').forEach(function (th, i) {
  th.addEventListener('click', function () {
    var table = th.closest('table'), body = table.tBodies[0];
    var rows = Array.prototype.slice.call(body.rows);
    var asc = th.getAttribute('data-order') !== 'asc';
    rows.sort(function (a, b) {
      var x = a.cells[i].getAttribute('data-v'), y = b.cells[i].getAttribute('data-v');
      var nx = parseFloat(x), ny = parseFloat(y);
      var c = (!isNaN(nx) && !isNaN(ny)) ? nx - ny : String(x).localeCompare(String(y));
      return asc ? c : -c;
    });
    rows.forEach(function (r) { body.appendChild(r); });
    table.querySelectorAll('th').forEach(function (h) { h.removeAttribute('data-order'); });
    th.setAttribute('data-order', asc ? 'asc' : 'desc');
  });
});
"""

_CSS = """
body { font-family: sans-serif; margin: 1.5em; color: #222; }
table { border-collapse: collapse; font-size: 12px; margin-bottom: 1.5em; }
th, td { border: 1px solid #ccc; padding: 2px 6px; text-align: right; }
th { background: #eee; cursor: pointer; }
td.t { text-align: left; }
img { max-width: 100%; border: 1px solid #ddd; }
code { font-size: 11px; }
"""


def html_table(rows: list[dict], cols, table_id: str) -> str:
    out = [f'<table class="sortable" id="{table_id}"><thead><tr>']
    out += [f"<th>{html.escape(_header(c))}</th>" for c in cols]
    out.append("</tr></thead><tbody>")
    for r in rows:
        out.append("<tr>")
        for c in cols:
            v = r.get(c)
            txt = _cell_text(v) if not (c.endswith("sha256") and v) else v[:16]
            cls = "" if isinstance(v, (int, float)) and not isinstance(v, bool) else ' class="t"'
            dv = "" if v is None else (repr(v) if isinstance(v, float) else str(v))
            out.append(f'<td{cls} data-v="{html.escape(dv)}">{html.escape(txt)}</td>')
        out.append("</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def html_page(results: list[dict], figures: dict[str, bytes], title: str) -> str:
    lb = leaderboard(results)
    sc = scorecard_rows(results)
    d0 = results[0]
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>",
             f"<h1>{html.escape(title)}</h1>",
             f"<p>Suite <code>{html.escape(d0['suite'])}</code> (sha256 "
             f"<code>{d0['suite_sha256']}</code>), tier <code>{html.escape(d0['tier'])}</code>. "
             "e1 is measured against the suite's own reference (the scenario's command through "
             "the scenario's prefilter, computed by ftcbed). Survival = survived / (survived + "
             "lost); failed flights (timeout, error) are their own category. "
             f"Aggregate: {html.escape(d0['aggregate']['formula'])}. Click a column to sort.</p>",
             "<h2>Leaderboard</h2>", html_table(lb, LEADER_COLUMNS, "leaderboard")]
    for name, png in figures.items():
        b64 = base64.b64encode(png).decode()
        parts.append(f"<h2>{html.escape(name)}</h2><figure id='fig-{html.escape(name)}'>"
                     f"<img alt='{html.escape(name)}' src='data:image/png;base64,{b64}'>"
                     "</figure>")
    parts += ["<h2>Scorecard</h2>", html_table(sc, SCORECARD_COLUMNS, "scorecard"),
              f"<script>{_JS}</script></body></html>"]
    return "\n".join(parts)


FIGURES = {"benchmark_survival": survival_figure, "benchmark_recovery_cdf": recovery_figure}


def write_report(results: list[dict], out_dir, *, style: str = "screen",
                 formats=("png",), dpi: float | None = None,
                 title: str = "ftcbed FTC benchmark") -> dict[str, Path]:
    """Write every report file for results of one suite and tier (ValueError otherwise)."""
    import matplotlib  # lazy: start-up budget: loads matplotlib only when used

    from ftcbed.outputs.figures import make_look  # lazy: start-up budget: loads matplotlib only when used
    if not results:
        raise ValueError("no results to report")
    keys = {(d["suite_sha256"], d["tier"]) for d in results}
    if len(keys) > 1:
        raise ValueError("results of different suites or tiers cannot share one report")
    look = make_look(formats, dpi, style)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    lb, sc = leaderboard(results), scorecard_rows(results)
    write_csv(out / "leaderboard.csv", lb, LEADER_COLUMNS)
    write_csv(out / "scorecard.csv", sc, SCORECARD_COLUMNS)
    (out / "leaderboard.md").write_text(markdown_table(lb, LEADER_COLUMNS) + "\n")
    (out / "scorecard.md").write_text(markdown_table(sc, SCORECARD_COLUMNS) + "\n")
    paths.update({n: out / n for n in ("leaderboard.csv", "scorecard.csv", "leaderboard.md",
                                       "scorecard.md")})
    pngs = {}
    with matplotlib.rc_context(look.rc):
        for stem, make in FIGURES.items():
            fig = make(results, look)
            from ftcbed.outputs.figures import save_figure  # lazy: start-up budget: loads matplotlib only when used
            from matplotlib.backends.backend_agg import FigureCanvasAgg  # lazy: start-up budget: loads matplotlib only when used
            FigureCanvasAgg(fig)
            for fmt in look.formats:
                paths[f"{stem}.{fmt}"] = save_figure(fig, out / f"{stem}.{fmt}", fmt, look.dpi)
            pngs[stem] = _png_bytes(fig, min(look.dpi, 150.0))
    (out / "benchmark.html").write_text(html_page(results, pngs, title))
    paths["benchmark.html"] = out / "benchmark.html"
    return paths


# ------------------------------------------------------------------ docs/benchmark.md

BEGIN, END = "<!-- generated by `make benchmark-docs`: begin -->", \
    "<!-- generated by `make benchmark-docs`: end -->"


def compact_scorecard(d: dict) -> str:
    """One law's cells as a Markdown grid: rows fault x severity, columns airframe /
    wind (/ onset / sensors when varied); each cell 'survived/judged, median RMS e1'."""
    vary = [k for k in ("airframe", "wind", "onset_s", "sensors")
            if len({c[k] for c in d["cells"]}) > 1] or ["airframe"]
    rows = list(dict.fromkeys((c["fault"], c["severity"]) for c in d["cells"]))
    cols = list(dict.fromkeys(tuple(c[k] for k in vary) for c in d["cells"]))
    grid = {((c["fault"], c["severity"]), tuple(c[k] for k in vary)): c for c in d["cells"]}
    out = ["| fault | " + " | ".join(" / ".join(str(x) for x in col) for col in cols) + " |",
           "|---|" + "---|" * len(cols)]
    for r in rows:
        cells = []
        for col in cols:
            c = grid.get((r, col))
            if c is None:
                cells.append("")
                continue
            txt = f"{c['survived']}/{c['survived'] + c['lost']}"
            if c["failed"]:
                txt += f" ({c['failed']} failed)"
            rms = c["post_fault.e1_rms_deg"]
            if rms is not None:
                txt += f", {rms:.2f}"
            cells.append(txt + (" *" if c["deterministic"] else ""))
        out.append(f"| {r[0]} {r[1]} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def docs_section(results: list[dict]) -> str:
    lb = leaderboard(results)
    d0 = results[0]
    lines = [BEGIN, "",
             f"Suite `{d0['suite']}` (sha256 `{d0['suite_sha256']}`), tier `{d0['tier']}`, "
             f"code `{d0['code'].get('sources_sha256', '')[:12]}`.", "",
             markdown_table(lb, ("controller", "score", "survived", "lost", "failed", "cells",
                                 "median_post_rms_e1_deg", "result_sha256")), "",
             "Wall time of the run that produced each result (2 cores shared with other "
             "jobs; `ftcbed benchmark run --jobs 2`): " + ", ".join(
                 f"{d['controller']} {d['run']['wall_time_s']:.0f} s ({d['run']['flown_now']} "
                 "flown)" for d in results if d.get("run")) + ".", "",
             "Per law: survived/judged flights and the median post-fault RMS e1 (deg, over "
             "the survivors) per cell; `*`: a deterministic cell (calm air, true state), "
             "flown once because every seed gives the same flight.", ""]
    for d in results:
        lines += [f"#### {d['controller']}", "", compact_scorecard(d), ""]
    lines += ["![The benchmark page (benchmark.html) in headless Chromium]"
              "(benchmark-page.png)", "", END]
    return "\n".join(lines)


def write_docs(results: list[dict], docs_path, html_path) -> list[Path]:
    """Replace the generated section of docs_path (between BEGIN and END; appended when
    absent) and write the page's screenshot next to it (benchmark-page.png)."""
    docs_path = Path(docs_path)
    text = docs_path.read_text() if docs_path.exists() else "# The FTC benchmark\n\n"
    sec = docs_section(results)
    if BEGIN in text and END in text:
        head, _, rest = text.partition(BEGIN)
        _, _, tail = rest.partition(END)
        text = head + sec + tail
    else:
        text = text.rstrip("\n") + "\n\n" + sec + "\n"
    docs_path.write_text(text)
    out = [docs_path]
    if find_chromium() is None:
        raise FileNotFoundError("no Chromium for the page's screenshot (apt-get install chromium)")
    out.append(screenshot(Path(html_path), docs_path.parent / "benchmark-page.png"))
    return out
