"""Issue 13 item 4 on the outputs: a record of a run with `sensors:` holds the truth and
meas_* columns; its telemetry sends the measurement in the standard messages (what a
ground station would receive) and the truth as tru_* NAMED_VALUE_FLOAT; its figures draw
the measured signal next to the true one. Records without sensors are unchanged."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ftcbed.outputs import figures as plots
from ftcbed import fly
from ftcbed.scenario.schema import load_scenario
from ftcbed.outputs.telemetry import TRUTH_NAMED_VALUES, TelemetryConfig, write_tlog
from tlog_reader import read_tlog  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _fly(*sets: str):
    sc = load_scenario(ROOT / "scenarios" / "sensor-gyro-bias.yaml", ("duration_s=22",) + sets)
    r = fly(sc, plant="ideal")
    return dict(r.arrays), dict(r.meta)


@pytest.fixture(scope="module")
def flown():
    return _fly()


def _rows(a, ms):
    """Record rows of the telemetry ticks: time_boot_ms = int(t_s * 1000) (rows >= 1 ms apart)."""
    t_ms = a["t_s"] * 1000.0
    i = np.searchsorted(t_ms, np.asarray(ms, float) - 0.5)
    assert np.all(np.abs(t_ms[i] - ms) < 1.0)
    return i


def test_tlog_sends_the_measurement_and_the_truth_as_named_values(flown, tmp_path):
    a, meta = flown
    assert {"theta_rad", "q_rad_s"} <= set(meta["sensed_signals"])
    assert not np.array_equal(a["meas_theta_rad"], a["theta_rad"])   # they differ here
    write_tlog(a, meta, tmp_path / "t.tlog", TelemetryConfig())
    msgs = read_tlog(tmp_path / "t.tlog")
    att = [m for m in msgs if m.get_type() == "ATTITUDE"]
    assert len(att) > 50
    i = _rows(a, [m.time_boot_ms for m in att])
    # exact: the float32 of the measured pitch and pitch rate, not of the truth
    np.testing.assert_array_equal(np.float32([m.pitch for m in att]),
                                  a["meas_theta_rad"][i].astype(np.float32))
    np.testing.assert_array_equal(np.float32([m.pitchspeed for m in att]),
                                  a["meas_q_rad_s"][i].astype(np.float32))
    hud = [m for m in msgs if m.get_type() == "VFR_HUD"]
    j = _rows(a, [m.time_boot_ms for m in att][:len(hud)])   # same ticks, same order
    if "airspeed_mps" in meta["sensed_signals"]:
        np.testing.assert_array_equal(np.float32([m.airspeed for m in hud]),
                                      a["meas_airspeed_mps"][j].astype(np.float32))
    named: dict[str, list] = {}
    for m in msgs:
        if m.get_type() == "NAMED_VALUE_FLOAT":
            named.setdefault(m.name, []).append(m)
    truths = dict(TRUTH_NAMED_VALUES)
    for name, col in truths.items():   # a tru_* name exactly for each sensed signal
        assert (name in named) == (col in meta["sensed_signals"]), name
    th = named["tru_th"]
    k = _rows(a, [m.time_boot_ms for m in th])
    np.testing.assert_array_equal(np.float32([m.value for m in th]),
                                  a["theta_rad"][k].astype(np.float32))
    q = named["tru_q"]
    np.testing.assert_array_equal(np.float32([m.value for m in q]),
                                  a["q_rad_s"][_rows(a, [m.time_boot_ms for m in q])].astype(np.float32))


def test_tlog_of_a_record_without_sensors_is_unchanged(flown, tmp_path):
    """Dropping the meas_* columns gives the tlog of the truth: ATTITUDE pitch = theta_rad
    and no tru_* name (the encoder's sensorless path, byte-identical to before)."""
    a, meta = flown
    bare = {k: v for k, v in a.items() if not k.startswith("meas_")}
    write_tlog(bare, meta, tmp_path / "b.tlog", TelemetryConfig())
    msgs = read_tlog(tmp_path / "b.tlog")
    att = [m for m in msgs if m.get_type() == "ATTITUDE"]
    np.testing.assert_array_equal(np.float32([m.pitch for m in att]),
                                  a["theta_rad"][_rows(a, [m.time_boot_ms for m in att])].astype(np.float32))
    assert not any(m.get_type() == "NAMED_VALUE_FLOAT" and m.name.startswith("tru_") for m in msgs)


def _lines(fig):
    return [ln for ax in fig.axes for ln in ax.get_lines()]


@pytest.mark.parametrize("stem,truth,unit_scale", [
    ("fig_gamma", "gamma_rad", math.degrees),
    ("fig_elevator", "elevator_rad", math.degrees),
    ("fig_throttle_airspeed", "airspeed_mps", None),
    ("fig_trajectory", "altitude_m", None),
])
def test_figures_draw_the_measured_signal(flown, stem, truth, unit_scale):
    a, meta = flown
    if truth not in meta["sensed_signals"]:
        pytest.skip(f"{truth} not sensed by the preset")
    fig = plots.run_figure(stem, a, meta)
    meas = [ln for ln in _lines(fig) if "measured" in ln.get_label()]
    assert len(meas) == 1, [ln.get_label() for ln in _lines(fig)]
    y = np.asarray(meas[0].get_ydata(), float)
    want = a[f"meas_{truth}"][:y.size]
    want = np.degrees(want) if unit_scale else want
    np.testing.assert_array_equal(y, want)
    assert meas[0].get_linestyle() == ":"
    # and a record without the meas_* columns has no such line
    bare = {k: v for k, v in a.items() if not k.startswith("meas_")}
    assert not any("measured" in ln.get_label() for ln in _lines(plots.run_figure(stem, bare, meta)))


def test_plot_run_writes_the_gamma_figure_of_a_sensor_run(flown, tmp_path):
    a, meta = flown
    paths = plots.plot_run(a, meta, tmp_path, figures=("fig_gamma",))
    assert [p.name for p in paths] == ["fig_gamma.png"] and paths[0].stat().st_size > 1000


def test_the_measured_overlay_changes_only_records_with_meas_columns(flown, tmp_path):
    """The sensor record's gamma figure differs from the same record without meas_*,
    and the bare one keeps exactly the three lines of a sensorless gamma panel (byte
    identity with the code before this change was checked outside the suite: 7 figures
    x png/svg on three sensorless records, identical)."""
    a, meta = flown
    bare = {k: v for k, v in a.items() if not k.startswith("meas_")}
    p1 = plots.plot_run(bare, meta, tmp_path / "1", formats=("svg",), figures=("fig_gamma",))
    with_meas = plots.plot_run(a, meta, tmp_path / "2", formats=("svg",), figures=("fig_gamma",))
    assert p1[0].read_bytes() != with_meas[0].read_bytes()
    fig = plots.run_figure("fig_gamma", bare, meta)
    # (a law whose own reported x1c differs from the scored one gets a fourth, dashed line)
    assert [ln.get_label() for ln in fig.axes[0].get_lines()
            if "not scored" not in ln.get_label()][:3] == [
        r"$\gamma_{cmd}$ (raw $y_d$)", r"$\gamma_{ref}$ (prefiltered $x_{1c}$)", r"$\gamma$ (flight)"]


@pytest.mark.slow
def test_fig_sensors_only_for_records_with_measured_attitude(flown, tmp_path):
    """plot_run adds fig_sensors (alpha, q, theta: true solid, measured dotted, same
    colour) to the seven run figures when the record measured them, not otherwise."""
    a, meta = flown
    names = {p.name for p in plots.plot_run(a, meta, tmp_path / "s")}
    assert names == set(plots.RUN_FIGURES) | {plots.SENSOR_FIGURE}
    bare = {k: v for k, v in a.items() if not k.startswith("meas_")}
    assert {p.name for p in plots.plot_run(bare, meta, tmp_path / "b")} == set(plots.RUN_FIGURES)
    fig = plots.run_figure("fig_sensors", a, meta)
    panels = [ax for ax in fig.axes if ax.get_lines()]
    assert len(panels) == 3
    for ax, key in zip(panels, ("alpha_rad", "q_rad_s", "theta_rad")):
        lines = {ln.get_label(): ln for ln in ax.get_lines()}
        np.testing.assert_array_equal(lines["true"].get_ydata(), np.degrees(a[key]))
        np.testing.assert_array_equal(lines["measured"].get_ydata(), np.degrees(a[f"meas_{key}"]))
        assert lines["measured"].get_color() == lines["true"].get_color()
