"""ftcbed.outputs.figures: every figure is written, is a real non-blank PNG of the documented size,
degenerate inputs (NaN arrays, a short terminated run) do not break it, and the robust
y-range is not blown up by a one-sample spike."""
from __future__ import annotations

import math

import matplotlib
import matplotlib.image as mpimg
import numpy as np
import pytest

from ftcbed.outputs import figures as plots
from ftcbed.outputs.figures import (COMPARE_FIGURES, RUN_FIGURES, figure_pixels, plot_compare, plot_run,
                          robust_limits)

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
FAULT_S = 20.0


def synthetic_record(duration_s: float = 40.0, rate_hz: float = 100.0, *, baseline: bool = False,
                     terminated_at: float | None = None, spike_deg: float = 300.0):
    """A plausible 40 s run at 100 Hz: gamma_cmd steps 3 -> 5 deg at 20 s, elevator fault
    (effectiveness 0.7, bias 0.07 rad) at 20 s with a one-tick elevator command spike."""
    n = int(round(duration_s * rate_hz)) + 1
    t = np.arange(n) / rate_hz
    d2r = math.radians
    g_cmd = np.where(t < FAULT_S, d2r(3.0), d2r(5.0))
    g_ref = np.empty(n)
    g_ref[0] = 0.0
    for k in range(1, n):   # 5/(s+5) prefilter, Euler
        g_ref[k] = g_ref[k - 1] + 5.0 / rate_hz * (g_cmd[k - 1] - g_ref[k - 1])
    lag = np.exp(-np.clip(t - FAULT_S, 0, None) / 0.8) * (t >= FAULT_S)
    gamma = g_ref - d2r(1.2) * lag * np.sin(3 * (t - FAULT_S)) - d2r(0.4) * np.exp(-t)
    eff = np.where(t < FAULT_S, 1.0, 0.7)
    bias = np.where(t < FAULT_S, 0.0, 0.07)
    de_cmd = d2r(-8.0) + d2r(1.5) * np.sin(2 * np.pi * 0.3 * t) + d2r(-9.0) * (t >= FAULT_S)
    k_f = int(FAULT_S * rate_hz)
    de_cmd[k_f] = d2r(-spike_deg)                       # the 10 ms spike at the fault
    de = np.clip(eff * de_cmd + bias, d2r(-25), d2r(25))
    d_true = np.column_stack([0.02 + 0.002 * np.sin(t), 1e-4 * np.cos(2 * t),
                              -2.5 * (t >= FAULT_S) + 0.3 * np.sin(5 * t)])
    d_true[k_f, 2] = -70.0
    d_hat = d_true + 0.05 * np.exp(-(t - FAULT_S) ** 2 / 0.1)[:, None] * np.array([0.01, 1e-3, 3.0])
    z = np.column_stack([gamma - g_ref, d2r(0.5) * lag, d2r(2.0) * lag * np.cos(4 * t)])
    if baseline:
        d_hat[:] = np.nan
        z[:, 1:] = np.nan
    v = 25.0 + 0.5 * np.sin(0.2 * t)
    a = {
        "t_s": t, "gamma_rad": gamma, "gamma_ref_rad": g_ref, "gamma_cmd_rad": g_cmd,
        "alpha_rad": np.full(n, 0.05), "q_rad_s": np.gradient(gamma, t),
        "airspeed_mps": v, "airspeed_cmd_mps": np.full(n, 25.0),
        "altitude_m": 1000.0 + np.cumsum(v * np.sin(gamma)) / rate_hz,
        "north_m": np.cumsum(v * np.cos(gamma)) / rate_hz, "east_m": np.zeros(n),
        "elevator_cmd_rad": de_cmd, "elevator_rad": de,
        "throttle_cmd": 0.5 + 0.1 * np.sin(0.1 * t), "throttle": 0.5 + 0.1 * np.sin(0.1 * t),
        "d_true": d_true, "d_hat": d_hat, "z": z,
        "wind_ned_mps": np.column_stack([2 * np.sin(0.3 * t), np.cos(0.2 * t), 0.3 * np.sin(t)]),
        "gust_pqr_rad_s": np.column_stack([np.zeros(n), 0.01 * np.sin(2 * t), np.zeros(n)]),
        "fault_elevator_effectiveness": eff, "fault_elevator_bias_rad": bias,
        "fault_throttle_effectiveness": np.ones(n),
    }
    status = "completed"
    if terminated_at is not None:
        keep = t <= terminated_at
        a = {k: v[keep] for k, v in a.items()}
        status = "diverged"
    meta = {
        "scenario_name": "synthetic", "plant": "ideal", "controller": "baseline" if baseline else "proposed",
        "exit_status": status, "exit_time_s": float(a["t_s"][-1]), "duration_s": duration_s,
        "fault_events": [
            {"target": "elevator", "kind": "effectiveness", "start_s": FAULT_S, "end_s": None, "magnitude": 0.7},
            {"target": "elevator", "kind": "bias", "start_s": FAULT_S, "end_s": None, "magnitude": 0.07},
            {"target": "throttle", "kind": "effectiveness", "start_s": 30.0, "end_s": 35.0, "magnitude": 0.8},
        ],
    }
    return a, meta


def assert_good_png(path, expected_px):
    assert path.is_file(), path
    with open(path, "rb") as f:
        assert f.read(8) == PNG_SIGNATURE, f"{path.name}: not a PNG"
    img = mpimg.imread(path)
    h, w = img.shape[:2]
    assert (w, h) == expected_px, f"{path.name}: {w}x{h} px, expected {expected_px}"
    assert float(np.var(img[..., :3])) > 0.0, f"{path.name}: blank image"


def test_plot_run_writes_every_figure(tmp_path):
    a, meta = synthetic_record()
    rc_before = dict(matplotlib.rcParams)
    paths = plot_run(a, meta, tmp_path)
    assert [p.name for p in paths] == list(RUN_FIGURES)
    for p in paths:
        assert p.parent == tmp_path
        assert_good_png(p, figure_pixels(p.name))
    assert dict(matplotlib.rcParams) == rc_before, "plot_run leaked rcParams"
    # (its speed is measured in bench/run_bench.py, not asserted here)


def test_plot_run_baseline_with_nan_arrays(tmp_path):
    a, meta = synthetic_record(baseline=True)
    paths = plot_run(a, meta, tmp_path)
    for p in paths:
        assert_good_png(p, figure_pixels(p.name))


def test_plot_run_tolerates_missing_arrays_and_tiny_record(tmp_path):
    a, meta = synthetic_record(terminated_at=0.01)   # two rows
    for k in ("d_hat", "wind_ned_mps", "fault_elevator_bias_rad", "z"):
        del a[k]
    paths = plot_run(a, {**meta, "fault_events": []}, tmp_path)
    assert [p.name for p in paths] == list(RUN_FIGURES)
    for p in paths:
        assert_good_png(p, figure_pixels(p.name))


@pytest.mark.slow
def test_plot_compare_overlays_a_shorter_terminated_run(tmp_path):
    full = synthetic_record()
    short = synthetic_record(terminated_at=23.5, baseline=True)
    paths = plot_compare([("proposed", *full), ("baseline", *short)], tmp_path)
    assert [p.name for p in paths] == [f"compare_{k}.png" for k in COMPARE_FIGURES]
    for p, key in zip(paths, COMPARE_FIGURES):
        assert_good_png(p, figure_pixels(key))
    paths = plot_compare([("only", *short)], tmp_path / "sub", prefix="x")
    assert all(p.name.startswith("x_") and p.is_file() for p in paths)


def test_plot_compare_rejects_no_runs(tmp_path):
    with pytest.raises(ValueError):
        plot_compare([], tmp_path)


def test_robust_range_ignores_a_300_deg_spike():
    t = np.arange(4001) / 100.0
    de = -8.0 + 2.0 * np.sin(t)                      # deg, within [-10, -6]
    de[2000] = -300.0
    lo, hi = robust_limits(de, min_span=1.0)
    assert -12.0 < lo < -10.0 and -6.0 < hi < -4.0   # the spike does not widen the view
    # the +/-25 deg position limits are soft includes: shown when the data come near them...
    big = 10.0 * np.sin(t)
    big[2000] = -300.0
    lo, hi = robust_limits(big, min_span=1.0, include=(-25.0, 25.0))
    assert lo <= -25.0 and hi >= 25.0
    # ...and the stated bound holds: never beyond the limits plus the margin (+/-30 deg)
    assert lo >= -30.0 and hi <= 30.0
    # far-away limits do not squash a small signal
    lo, hi = robust_limits(de, min_span=1.0, include=(-25.0, 25.0))
    assert lo > -13.0 and hi < -4.0

def test_robust_range_keeps_a_genuine_transient_and_handles_degenerate_input():
    t = np.arange(4001) / 100.0
    y = np.where(t < 20, 3.0, 5.0)                    # a step is data, not a spike
    lo, hi = robust_limits(y)
    assert lo < 3.0 and hi > 5.0
    assert robust_limits(np.full(10, np.nan)) is None
    lo, hi = robust_limits(np.zeros(5))
    assert lo < 0.0 < hi
    lo, hi = robust_limits(np.array([1.0]), min_span=2.0)
    assert hi - lo >= 2.0


def _offscale_texts(ax):
    """The strip labels of a panel: texts in data-x/axes-y coordinates (see plots)."""
    return [c for c in ax.texts if c.get_transform() != ax.transAxes and c.get_text().strip()]


def _label_boxes(fig, ax):
    """Pixel boxes of the off-scale labels (chunks of one label merged)."""
    r = fig.canvas.get_renderer()
    boxes = []
    for c in _offscale_texts(ax):
        bb = c.get_window_extent(r)
        if c.get_text().startswith(("\u25b2", "\u25bc")):
            boxes.append([bb.x0, bb.y0, bb.x1, bb.y1])
        else:
            boxes[-1] = [min(boxes[-1][0], bb.x0), min(boxes[-1][1], bb.y0),
                         max(boxes[-1][2], bb.x1), max(boxes[-1][3], bb.y1)]
    return boxes


def _overlap(a, b, tol=0.5):
    return a[0] < b[2] - tol and b[0] < a[2] - tol and a[1] < b[3] - tol and b[1] < a[3] - tol


@pytest.mark.parametrize("style", ["screen", "paper"])
def test_off_scale_labels_never_overlap_each_other_or_the_data(style):
    """Six runs with spikes at the same instants (the compare_elevator case of issue 16):
    every cut extreme is labelled with its value and time, no two labels overlap (measured
    extents), every label lies outside the data band and every curve is clipped to it."""
    runs = []
    for i in range(6):
        a, meta = synthetic_record(spike_deg=250.0 + 3 * i)
        a = dict(a)
        a["elevator_cmd_rad"] = a["elevator_cmd_rad"].copy()
        a["elevator_cmd_rad"][1 + i] = math.radians(30.0 + 5 * i)      # start-up spikes up
        runs.append((f"run{i}", a, meta))
    fig = plots.compare_figure("elevator", runs, plots.make_look(style=style))
    ax = fig.axes[0]
    boxes = _label_boxes(fig, ax)
    text = " ".join(c.get_text() for c in _offscale_texts(ax))
    for i in range(6):
        assert f"{-(250.0 + 3 * i):.3g}" in text and f"{30.0 + 5 * i:.3g}" in text, text
    assert len(boxes) >= 2
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            assert not _overlap(boxes[i], boxes[j]), (boxes[i], boxes[j])
    off = ax._ftc_off
    band = ax.transData.transform([(0.0, off.lo), (0.0, off.hi)])[:, 1]
    for b in boxes:   # entirely in a strip, above or below the band
        assert b[1] >= band[1] - 0.5 or b[3] <= band[0] + 0.5, (b, band)
    data_lines = [ln for ln in ax.lines if len(ln.get_xdata()) > 10]
    assert data_lines
    for ln in data_lines:   # curves end at the band: the strips hold only the labels
        cb = ln.get_clip_box()
        assert cb.y0 == pytest.approx(band[0], abs=0.5) and cb.y1 == pytest.approx(band[1], abs=0.5)


def test_off_scale_peak_is_annotated():
    a, meta = synthetic_record(spike_deg=300.0)
    fig = plots.run_figure("fig_elevator", a, meta)
    texts = " ".join(c.get_text() for c in _offscale_texts(fig.axes[0]))
    assert "-300" in texts and "20 s" in texts, texts
    assert fig.axes[0]._ftc_off.lo > -40.0          # the view is not blown up by the spike


def _all_texts(fig):
    out = []
    for ax in fig.axes:
        out += [ax.title, ax.xaxis.label, ax.yaxis.label] + list(ax.texts)
        out += list(ax.get_xticklabels()) + list(ax.get_yticklabels())
        if ax.get_legend():
            out += list(ax.get_legend().get_texts())
    for leg in fig.legends:
        out += list(leg.get_texts())
    return [t for t in out if t.get_text().strip()]


@pytest.mark.slow
def test_paper_style_single_column_8pt_no_title(tmp_path):
    a, meta = synthetic_record()
    L = plots.make_look(style="paper")
    for stem in plots.RUN_STEMS:
        fig = plots.run_figure(stem, a, meta, L)
        w, h = fig.get_size_inches()
        assert w == pytest.approx(plots.PAPER_WIDTH_IN, abs=1e-9), stem
        assert fig._suptitle is None and all(not ax.get_title() for ax in fig.axes), stem
        small = [(t.get_text(), t.get_fontsize()) for t in _all_texts(fig) if t.get_fontsize() < 8.0]
        assert not small, (stem, small)
        assert not [ax for ax in fig.axes if ax.get_legend()], "paper: one legend below"
    paths = plot_run(a, meta, tmp_path, style="paper", formats="pdf,png", dpi=200,
                     figures=("fig_gamma", "fig_wind"))
    assert [p.name for p in paths] == ["fig_gamma.pdf", "fig_gamma.png", "fig_wind.pdf", "fig_wind.png"]
    img = mpimg.imread(tmp_path / "fig_gamma.png")
    assert img.shape[1] == round(plots.PAPER_WIDTH_IN * 200)


@pytest.mark.slow
def test_file_metadata_and_deterministic_vector_output(tmp_path):
    from PIL import Image
    a, meta = synthetic_record()
    meta = {**meta, "seed": 7, "versions": {"git_commit": "abc123def"}}
    few = ("fig_gamma", "fig_errors", "fig_elevator")
    plot_run(a, meta, tmp_path / "a", formats=("png", "pdf", "svg"), style="paper", figures=few)
    plot_run(a, meta, tmp_path / "b", formats=("pdf", "svg"), style="paper", figures=few)
    png = Image.open(tmp_path / "a" / "fig_gamma.png").text
    assert png["ftcbed:scenario_name"] == "synthetic" and png["ftcbed:seed"] == "7"
    assert png["ftcbed:git_commit"] == "abc123def" and "exit=completed" in png["Description"]
    pdf = (tmp_path / "a" / "fig_gamma.pdf").read_bytes()
    assert b"abc123def" in pdf and b"plant=ideal" in pdf and b"seed=7" in pdf
    assert b"CreationDate" not in pdf
    svg = (tmp_path / "a" / "fig_gamma.svg").read_text()
    assert "<dc:description>" in svg and "controller=proposed" in svg
    for name in ("fig_gamma.pdf", "fig_errors.svg", "fig_elevator.pdf"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def test_panels_with_nothing_to_show_are_left_out():
    a, meta = synthetic_record()
    n = a["t_s"].size
    full = {s: len(plots.run_figure(s, a, meta).axes) for s in ("fig_wind", "fig_elevator", "fig_errors")}
    assert full == {"fig_wind": 2, "fig_elevator": 3, "fig_errors": 3}    # elevator: twin axis
    # a JSBSim run of a (56) scenario: (56) wind signals recorded, additive terms zero,
    # no rotational gust -> one wind panel (decided from the data, not the plant name)
    j = dict(a, paper_wind_mps=np.column_stack([np.sin(a["t_s"]), 0.1 * np.cos(a["t_s"])]),
             paper_delta=np.zeros((n, 3)), gust_pqr_rad_s=np.zeros((n, 3)))
    assert len(plots.run_figure("fig_wind", j, {**meta, "plant": "ideal"}).axes) == 1
    # the same record with (56) terms: shown, unless meta's capabilities exclude them
    i = dict(j, paper_delta=np.column_stack([0.01 * np.sin(a["t_s"])] * 3))
    assert len(plots.run_figure("fig_wind", i, meta).axes) == 3                # + twin
    assert len(plots.run_figure("fig_wind", i, {**meta, "plant_capabilities": ["actuator_dynamics"]}).axes) == 1
    assert len(plots.run_figure("fig_wind", i, {**meta, "plant_capabilities": ["paper56_terms"]}).axes) == 3
    # no elevator fault: no fault-state panel
    nf = dict(a, fault_elevator_effectiveness=np.ones(n), fault_elevator_bias_rad=np.zeros(n))
    m_nf = {**meta, "fault_events": [e for e in meta["fault_events"] if e["target"] != "elevator"]}
    assert len(plots.run_figure("fig_elevator", nf, m_nf).axes) == 1
    # a baseline without z: e1 only, and the legend says why
    b, mb = synthetic_record(baseline=True)
    fig = plots.run_figure("fig_errors", b, mb)
    assert len(fig.axes) == 1
    assert any("not logged" in t.get_text() for t in fig.axes[0].get_legend().get_texts())


@pytest.mark.slow
def test_y_labels_name_quantity_and_unit():
    a, meta = synthetic_record()
    runs = [("jsbsim-proposed", a, {**meta, "plant": "jsbsim"}), ("ideal-proposed", a, meta)]
    for style in plots.STYLES:
        L = plots.make_look(style=style)
        figs = [plots.run_figure(s, a, meta, L) for s in plots.RUN_STEMS]
        figs += [plots.compare_figure(k, runs, L) for k in COMPARE_FIGURES]
        for fig in figs:
            for ax in fig.axes:
                lab = ax.get_ylabel()
                assert "[" in lab and not lab.startswith("["), (style, lab)


def test_compact_compare_header():
    a, meta = synthetic_record()
    runs = [(f"{p}-{c}", a, {**meta, "plant": p, "controller": c})
            for c in ("proposed", "fractional", "pid") for p in ("jsbsim", "ideal")]
    title = plots._cmp_title(runs)
    assert title.count("\n") == 1, title
    assert "jsbsim/proposed" not in title and title.count("completed") == 1, title
    assert "plants jsbsim, ideal" in title and "controllers proposed, fractional, pid" in title
    runs[3] = (runs[3][0], runs[3][1], {**runs[3][2], "exit_status": "stall", "exit_time_s": 5.5})
    assert "5 of 6 completed; ideal-fractional STALL at 5.50 s" in plots._cmp_title(runs)


def test_bad_figure_options():
    for kw in ({"formats": "png,jpg"}, {"formats": "png,png"}, {"formats": ""},
               {"dpi": 5}, {"style": "poster"}):
        with pytest.raises(ValueError):
            plots.make_look(**kw)


@pytest.mark.slow
def test_plot_command_redraws_a_compare_folder_without_flying(tmp_path, capsys):
    import json
    from ftcbed.cli.main import main
    from ftcbed.flight.record import save_record
    a, meta = synthetic_record()
    short = synthetic_record(terminated_at=23.5, baseline=True)
    entries = []
    for label, (arr, m) in (("ideal-proposed", (a, meta)), ("ideal-pid", short)):
        save_record(tmp_path / "cmp" / label / "record.npz", arr, m)
        entries.append({"label": label, "folder": label})
    (tmp_path / "cmp" / "comparison.json").write_text(json.dumps({"runs": entries}))
    rc = main(["plot", str(tmp_path / "cmp"), "--out", str(tmp_path / "figs"),
               "--format", "pdf,svg", "--style", "paper"])
    assert rc == 0
    names = sorted(p.name for p in (tmp_path / "figs").iterdir())
    assert names == sorted(f"compare_{k}.{f}" for k in COMPARE_FIGURES for f in ("pdf", "svg"))
    assert b"ideal-pid" in (tmp_path / "figs" / "compare_gamma.pdf").read_bytes()
    # a run folder and a record path both give the run figures
    assert main(["plot", str(tmp_path / "cmp" / "ideal-pid"), "--out", str(tmp_path / "r")]) == 0
    assert sorted(p.name for p in (tmp_path / "r").iterdir()) == sorted(RUN_FIGURES)
    # broken inputs: exit 2, one line
    (tmp_path / "cmp" / "ideal-pid" / "record.npz").unlink()
    capsys.readouterr()
    assert main(["plot", str(tmp_path / "cmp"), "--out", str(tmp_path / "f2")]) == 2
    err = capsys.readouterr().err
    assert "ideal-pid" in err and "no such file" in err and err.count("\n") == 1
    assert main(["plot", str(tmp_path / "figs")]) == 2
    assert main(["plot", str(tmp_path / "cmp"), "--format", "gif"]) == 2


def test_plot_command_dispatches_a_campaign_folder(tmp_path, capsys):
    """A folder with campaign.csv goes to the campaign figures (an empty table: their own
    one-line error, exit 2, not the run figures' "no record.npz")."""
    from ftcbed.cli.main import main
    (tmp_path / "campaign.csv").write_text("plant,controller,seed\n")
    rc = main(["plot", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc in (0, 2)
    assert "record.npz" not in err


@pytest.mark.slow
def test_run_and_compare_write_the_requested_formats(tmp_path):
    from ftcbed.cli.main import main
    args = ["--set", "duration_s=20.2", "--format", "svg,pdf", "--style", "paper"]
    assert main(["run", "scenarios/paper-calm.yaml", "--plant", "ideal", "--out",
                 str(tmp_path / "r"), *args]) == 0
    names = {p.name for p in (tmp_path / "r").iterdir()}
    assert {f"{s}.{f}" for s in plots.RUN_STEMS for f in ("svg", "pdf")} <= names
    assert not any(n.endswith(".png") for n in names)
    assert main(["compare", "scenarios/paper-calm.yaml", "--plants", "ideal", "--controllers",
                 "proposed,pid", "--out", str(tmp_path / "c"), *args]) == 0
    names = {p.name for p in (tmp_path / "c").iterdir()}
    assert {f"compare_{k}.pdf" for k in COMPARE_FIGURES} <= names
    assert main(["run", "scenarios/paper-calm.yaml", "--plant", "ideal", "--out",
                 str(tmp_path / "bad"), "--dpi", "0"]) == 2
    assert not (tmp_path / "bad").exists()


@pytest.mark.parametrize("style", ["screen", "paper"])
@pytest.mark.slow
def test_every_legend_and_text_lies_inside_its_figure(style):
    """Nothing is cut at the figure's edge (before: fig_elevator's fault-state legend,
    anchored right of the twin axis, ran 0.4 in past the right edge: "effectiveness p1
    (left ax"). Measured extents after the layout, every run and compare figure, with the
    elevator fault (twin axis) and a baseline run; 0.01 in of tolerance."""
    tol = 0.01
    a, meta = synthetic_record()
    b, meta_b = synthetic_record(baseline=True)
    L = plots.make_look(style=style)
    figs = [(stem, plots.run_figure(stem, a, meta, L)) for stem in plots.RUN_STEMS]
    figs += [(key, plots.compare_figure(key, [("proposed", a, meta), ("baseline", b, meta_b)], L))
             for key in COMPARE_FIGURES]
    for name, fig in figs:
        fig.canvas.draw()                       # the positions a saved file has
        r = fig.canvas.get_renderer()
        assert any(ax.get_legend() for ax in fig.axes) or fig.legends, name
        w, h = fig.get_size_inches()
        bb = fig.get_tightbbox(r)               # inches: every drawn artist, legends too
        assert bb.x0 >= -tol and bb.y0 >= -tol and bb.x1 <= w + tol and bb.y1 <= h + tol, (
            name, bb.bounds, (w, h),
            [leg.get_texts()[0].get_text() for leg in
             [ax.get_legend() for ax in fig.axes if ax.get_legend()] + list(fig.legends)
             if leg.get_window_extent(r).x1 > fig.bbox.x1 + 1])
