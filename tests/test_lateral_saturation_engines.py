"""Aileron / rudder saturation metrics and the per-engine record columns (declared once in
ftcbed.flight.record: ENGINE_COLUMN_TEMPLATES), against closed forms on synthetic records and
on the JSBSim scenarios rudder-hardover (the rudder held at its -25 deg stop) and
c310-engine-out (a twin: each engine's command, applied throttle and thrust recorded; the
.tlog's servo5/servo6 carry them; the metrics read them). Single-engine and ideal records
have no such columns, and the metrics that need them are null."""
from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("JSBSIM_DEBUG", "0")

import ftcbed  # noqa: E402
from ftcbed.flight.metrics import compute_metrics, engine_metrics, lateral_metrics  # noqa: E402
from ftcbed.flight.record import column_of, engine_columns, engine_count  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
LIM = math.radians(25.0)


def test_saturation_against_closed_forms():
    """t = 0..10 s at 0.01 s: aileron at +25 deg on [2, 4) s and at -25 deg on [7, 7.5) s,
    elsewhere 10 deg: 2.5 s at the limit, fraction 0.25; a rudder 1e-5 rad inside its stop
    all along: 0 s (the margin: 0.1 % of the travel, 8.7e-4 rad; 1e-3 rad inside: 0 s).
    Without limits: NaN. A sideslip command of 0.02 rad against beta -0.05 rad: error max
    0.07 rad; without the command column: NaN."""
    t = np.arange(0, 1001) * 0.01
    ail = np.full_like(t, math.radians(10.0))
    ail[(t >= 2.0 - 1e-9) & (t < 4.0 - 1e-9)] = LIM
    ail[(t >= 7.0 - 1e-9) & (t < 7.5 - 1e-9)] = -LIM
    a = {"t_s": t, "aileron_rad": ail, "rudder_rad": np.full_like(t, LIM - 1e-3),
         "beta_rad": np.full_like(t, -0.05), "sideslip_cmd_rad": np.full_like(t, 0.02)}
    lim = {"aileron": (-LIM, LIM), "rudder": (-LIM, LIM)}
    m = lateral_metrics(a, np.ones(t.size, bool), t, lim)
    assert m["aileron_at_limit_s"] == pytest.approx(2.5, abs=1e-9)
    assert m["aileron_at_limit_fraction"] == pytest.approx(0.25, abs=1e-9)
    assert m["rudder_at_limit_s"] == 0.0 and m["rudder_at_limit_fraction"] == 0.0
    assert m["sideslip_error_max_abs_deg"] == pytest.approx(math.degrees(0.07), rel=1e-12)
    m = lateral_metrics(a, np.ones(t.size, bool), t)
    assert math.isnan(m["aileron_at_limit_s"]) and math.isnan(m["rudder_at_limit_fraction"])
    del a["sideslip_cmd_rad"]
    assert math.isnan(lateral_metrics(a, np.ones(t.size, bool), t)["sideslip_error_max_abs_deg"])


def test_engine_columns_declared_once_and_metrics():
    """engine_columns(2): the three templates for engines 0 and 1 (names, units from the
    declaration, column_of finds them); none for one engine. A synthetic twin: thrusts 1000
    and 1000 - 100 t N over 0..10 s (largest spread 1000 N), throttle commands 0.5 and 0.5
    then 0.2 from 5 s (0.3)."""
    names = [c.name for c in engine_columns(2)]
    assert names == ["engine0_throttle_cmd", "engine0_throttle", "engine0_thrust_n",
                     "engine1_throttle_cmd", "engine1_throttle", "engine1_thrust_n"]
    assert engine_columns(1) == () and column_of("engine1_thrust_n").unit == "N"
    assert column_of("engine7_throttle").unit == "1"
    t = np.arange(0, 1001) * 0.01
    a = {"t_s": t, "engine0_thrust_n": np.full_like(t, 1000.0),
         "engine1_thrust_n": 1000.0 - 100.0 * t, "engine0_throttle_cmd": np.full_like(t, 0.5),
         "engine1_throttle_cmd": np.where(t >= 5.0, 0.2, 0.5)}
    assert engine_count(a) == 2
    m = engine_metrics(a, np.ones(t.size, bool))
    assert m["engine_thrust_asymmetry_max_n"] == pytest.approx(1000.0, rel=1e-12)
    assert m["engine_throttle_cmd_asymmetry_max"] == pytest.approx(0.3, rel=1e-12)
    assert all(math.isnan(v) for v in engine_metrics({"t_s": t}, np.ones(t.size, bool)).values())


def test_rudder_hardover_saturation():
    """rudder-hardover.yaml: the rudder reaches its -25 deg stop (the record's rudder_rad,
    JSBSim's fcs/rudder-pos-rad; within 0.1 % of the travel) 0.14 s after the fault at 10 s
    (200 deg/s rate limit, then the lag) and stays: post_fault saturated 29.85..29.87 s of
    30 s, pre_fault 0 s; the aileron never at a stop. The Aerosonde
    has no per-engine columns (one engine). The summary `ftcbed run` prints has the lateral
    line (paper-calm's, longitudinal, has none)."""
    rec = ftcbed.fly(ROOT / "scenarios/rudder-hardover.yaml")
    assert rec.meta.lateral_limits_rad == {"aileron": [-LIM, LIM], "rudder": [-LIM, LIM]}
    m = compute_metrics(rec, rec.meta)
    post, pre = m["windows"]["post_fault"], m["windows"]["pre_fault"]
    assert post["rudder_at_limit_s"] == pytest.approx(29.86, abs=0.011)
    assert post["rudder_at_limit_fraction"] == pytest.approx(29.86 / 30.0, abs=0.0004)
    assert pre["rudder_at_limit_s"] == 0.0 and post["aileron_at_limit_s"] == 0.0
    assert engine_count(rec) == 0 and post["engine_thrust_asymmetry_max_n"] is None
    # the run's summary prints the lateral line for a flight that used the lateral axis
    from ftcbed.outputs.summary import format_summary
    assert m["lateral_axis"] is True
    assert "rudder max 25.0 deg, at its limit 29.8" in format_summary(m, "rudder-hardover", "jsbsim")
    calm = ftcbed.fly(ROOT / "scenarios/paper-calm.yaml", plant="ideal")
    mc = compute_metrics(calm, calm.meta)
    assert mc["lateral_axis"] is False and "bank max" not in format_summary(mc, "c", "ideal")


def test_twin_engine_columns_metrics_and_tlog(tmp_path):
    """c310-engine-out.yaml through the CLI: engine1_throttle_cmd is the shared throttle_cmd
    (the law gives none of its own), engine 1's applied throttle is 0 after the flame-out
    at 10 s and its thrust falls under 20 % of engine 0's; post_fault thrust spread > 1 kN,
    pre_fault < 50 N; the .tlog's SERVO_OUTPUT_RAW servo5/servo6 are 1000 + 1000 x each
    engine's throttle command (0.5 us rounding), read back with pymavlink."""
    out = tmp_path / "o"
    r = subprocess.run([sys.executable, "-m", "ftcbed.cli", "run",
                        str(ROOT / "scenarios/c310-engine-out.yaml"), "--out", str(out),
                        "--no-figures"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode in (0, 1), r.stderr
    rec = ftcbed.load(out / "record.npz")
    assert engine_count(rec) == 2
    np.testing.assert_array_equal(rec["engine1_throttle_cmd"], rec["throttle_cmd"])
    t = np.asarray(rec["t_s"])
    after = t >= 11.0
    assert np.all(np.asarray(rec["engine1_throttle"])[after] == 0.0)
    assert rec["engine1_thrust_n"][-1] < 0.2 * rec["engine0_thrust_n"][-1]
    import json
    m = json.loads((out / "metrics.json").read_text())
    assert m["windows"]["post_fault"]["engine_thrust_asymmetry_max_n"] > 1000.0
    assert m["windows"]["pre_fault"]["engine_thrust_asymmetry_max_n"] < 50.0
    sys.path.insert(0, str(Path(__file__).parent))
    from tlog_reader import read_tlog
    msgs = [m for m in read_tlog(out / "telemetry.tlog") if m.get_type() == "SERVO_OUTPUT_RAW"]
    t0 = msgs[0].time_usec
    n = 0
    for msg in msgs[::20]:
        k = int(np.argmin(np.abs(t - (msg.time_usec - t0) * 1e-6 - t[0])))
        for ch, i in (("servo5_raw", 0), ("servo6_raw", 1)):
            want = 1000.0 + 1000.0 * float(rec[f"engine{i}_throttle_cmd"][k])
            assert abs(getattr(msg, ch) - want) <= 0.5 + 1e-9
            n += 1
    assert n > 20


def test_sideslip_command_recorded():
    """reference.sideslip_deg 3 on the ideal model (5 s): the record's sideslip_cmd_rad is
    radians(3) on every row (the reference as the law got it); paper-calm's default 0."""
    rec = ftcbed.fly(ROOT / "scenarios/paper-calm.yaml", plant="ideal",
                     set={"reference.sideslip_deg": 3.0, "duration_s": 5.0, "faults": [],
                          "reference.segments": []})
    assert np.all(np.asarray(rec["sideslip_cmd_rad"]) == math.radians(3.0))
    rec = ftcbed.fly(ROOT / "scenarios/paper-calm.yaml", plant="ideal",
                     set={"duration_s": 1.0, "faults": [], "reference.segments": []})
    assert np.all(np.asarray(rec["sideslip_cmd_rad"]) == 0.0)
