"""MAVLink telemetry: .tlog round trip, mavlogdump, replay and live UDP streams.

The record is synthetic but physically consistent (no other ftcbed module is used):
a 40 s climb at 25 m/s, 100 Hz, with a sinusoidal flight-path (hence pitch) motion,
position integrated from the velocity, two elevator faults.
"""
from __future__ import annotations

import json
import math
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as apm

from ftcbed.outputs.telemetry import (FLOAT32_MAX, MESSAGE_GROUPS, NAMED_VALUES, SLOW_RATE_HZ,
                              TIMESTAMP_STEP_US, LiveMavlinkSink, TelemetryConfig,
                              parse_udpout_url, stream_mavlink, write_tlog)
from tlog_reader import read_tlog  # noqa: E402

CONTROL_HZ = 100.0
DURATION_S = 40.0
START_US = 1735689600 * 1_000_000          # 2025-01-01T00:00:00Z, the default start
MAVLOGDUMP = Path(sys.executable).with_name("mavlogdump.py")
FAST_TYPES = MESSAGE_GROUPS["fast"]
SLOW_TYPES = ("HEARTBEAT", "SYS_STATUS", "SYSTEM_TIME")
# a tick has at most 3 slow + 7 fast + len(NAMED_VALUES) + a few STATUSTEXT messages
MAX_STAGGER_US = TIMESTAMP_STEP_US * (3 + len(FAST_TYPES) + len(NAMED_VALUES) + 4)
ELEV_LIMIT_RAD = math.radians(25.0)


def make_record(duration_s: float = DURATION_S, rate_hz: float = CONTROL_HZ,
                with_latlon: bool = False) -> tuple[dict[str, np.ndarray], dict]:
    n = int(round(duration_s * rate_hz)) + 1
    t = np.arange(n) / rate_hz
    V = 25.0
    psi = math.radians(30.0)
    w = 2 * math.pi * 0.2
    gamma = math.radians(5.0) + math.radians(2.0) * np.sin(w * t)
    gamma_dot = math.radians(2.0) * w * np.cos(w * t)
    alpha = np.full(n, math.radians(6.0))
    theta = gamma + alpha
    q = gamma_dot
    climb = V * np.sin(gamma)
    gs = V * np.cos(gamma)
    dt = 1.0 / rate_hz

    def integrate(x):
        out = np.zeros(n)
        out[1:] = np.cumsum(0.5 * (x[1:] + x[:-1]) * dt)
        return out

    alt = 1000.0 + integrate(climb)
    north = integrate(gs * math.cos(psi))
    east = integrate(gs * math.sin(psi))
    g = 9.80665
    # specific force (body x fwd, z down) for flight at constant V on a curving path
    a_up = V * np.cos(gamma) * gamma_dot + g
    a_fwd = -V * np.sin(gamma) * gamma_dot * 0.0 + g * np.sin(gamma)
    fx = a_fwd * np.cos(alpha)
    fz = -a_up * np.cos(theta)
    wind = np.stack([-3.0 + 0.5 * np.sin(0.7 * t), 2.0 + 0.3 * np.cos(0.9 * t),
                     0.1 * np.sin(1.3 * t)], axis=1)
    eff = np.where((t >= 20.0) & (t < 30.0), 0.5, 1.0)
    bias = np.where(t >= 25.0, math.radians(2.0), 0.0)
    elev_cmd = math.radians(-7.2) + math.radians(3.0) * np.sin(w * t + 0.3)
    elev = eff * elev_cmd + bias
    thr_cmd = 0.26 + 0.05 * np.sin(0.5 * t)
    rng = np.random.default_rng(7)
    rec = {
        "t_s": t, "gamma_rad": gamma, "alpha_rad": alpha, "q_rad_s": q, "theta_rad": theta,
        "phi_rad": 0.02 * np.sin(0.3 * t), "psi_rad": np.full(n, psi),
        "p_rad_s": 0.006 * np.cos(0.3 * t), "r_rad_s": np.zeros(n), "beta_rad": np.zeros(n),
        "gamma_cmd_rad": np.full(n, math.radians(5.0)),
        "gamma_ref_rad": gamma - 0.001 * np.sin(3 * t),
        "airspeed_mps": np.full(n, V) + 0.01 * np.sin(t), "airspeed_cmd_mps": np.full(n, V),
        "groundspeed_mps": gs, "climb_rate_mps": climb, "altitude_m": alt,
        "north_m": north, "east_m": east,
        "elevator_cmd_rad": elev_cmd, "elevator_rad": elev, "throttle_cmd": thr_cmd,
        "throttle": thr_cmd, "thrust_n": 40.0 * thr_cmd,
        "accel_body_mps2": np.stack([fx, np.zeros(n), fz], axis=1),
        "d_true": rng.normal(size=(n, 3)) * 0.1, "d_hat": rng.normal(size=(n, 3)) * 0.1,
        "p_hat": np.full((n, 3), np.nan),            # a controller without p_hat: NaN
        "z": rng.normal(size=(n, 3)) * 0.01, "y": np.stack([gamma, alpha], axis=1),
        "x2d_rad": alpha + 0.001, "x3d_rad_s": q + 0.002, "wind_ned_mps": wind,
        "gust_pqr_rad_s": np.zeros((n, 3)),
        "fault_elevator_effectiveness": eff, "fault_elevator_bias_rad": bias,
        "fault_throttle_effectiveness": np.ones(n),
    }
    if with_latlon:
        rec["latitude_deg"] = 47.0 + north / 111_000.0
        rec["longitude_deg"] = 8.0 + east / 75_000.0
    meta = {
        "scenario_name": "synthetic-climb", "plant": "ideal", "controller": "proposed",
        "exit_status": "completed", "exit_time_s": float(t[-1]),
        "fault_events": [
            {"target": "elevator", "kind": "effectiveness", "start_s": 20.0, "end_s": 30.0,
             "magnitude": 0.5},
            {"target": "elevator", "kind": "bias", "start_s": 25.0, "end_s": None,
             "magnitude": math.radians(2.0)},
        ],
    }
    return rec, meta


def load_record(path):
    """The lead's record.npz layout: arrays + a JSON `meta` string (local helper)."""
    with np.load(path) as z:
        meta = json.loads(str(z["meta"]))
        return {k: z[k] for k in z.files if k != "meta"}, meta


def ts_us(m) -> int:
    return int(round(m._timestamp * 1e6))


def free_udp_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


@pytest.fixture(scope="module")
def climb(tmp_path_factory):
    rec, meta = make_record()
    d = tmp_path_factory.mktemp("tlog")
    np.savez(d / "record.npz", meta=json.dumps(meta), **rec)
    rec, meta = load_record(d / "record.npz")
    cfg = TelemetryConfig()
    path = d / "run.tlog"
    t0 = time.perf_counter()
    counts = write_tlog(rec, meta, path, cfg)
    wall = time.perf_counter() - t0
    msgs = read_tlog(path)
    return {"rec": rec, "meta": meta, "cfg": cfg, "path": path, "counts": counts,
            "wall": wall, "msgs": msgs, "dir": d}


def by_type(msgs, name):
    return [m for m in msgs if m.get_type() == name]


def rows_for(rec, msgs):
    """Record row index of each message (from its timestamp: the tick's row)."""
    t = rec["t_s"]
    idx = []
    for m in msgs:
        rel = (ts_us(m) - START_US) / 1e6
        i = int(np.searchsorted(t, rel + 1e-9, side="right") - 1)
        idx.append(i)
    return np.array(idx)


# ------------------------------------------------------------------------ config

def test_config_defaults_and_validation():
    c = TelemetryConfig()
    assert c.enabled and c.rate_hz == 50.0 and c.system_id == 1 and c.component_id == 1
    assert c.start_time_unix_us == START_US
    assert TelemetryConfig(rate_hz=20).rate_hz == 20.0 and isinstance(TelemetryConfig(rate_hz=20).rate_hz, float)
    bad = [("rate_hz", 0.0), ("rate_hz", -1.0), ("rate_hz", math.nan), ("rate_hz", 5000.0),
           ("rate_hz", True), ("start_time_utc", "yesterday"),
           ("start_time_utc", "2025-01-01T00:00:00"), ("start_time_utc", "1960-01-01T00:00:00Z"),
           ("origin_lat_deg", 91.0), ("origin_lat_deg", 90.0), ("origin_lon_deg", 181.0),
           ("origin_alt_m", math.inf), ("system_id", 0), ("system_id", 256),
           ("component_id", 1.5), ("enabled", "yes"), ("elevator_limit_deg", 0.0),
           ("named_value_rate_hz", -1.0), ("named_value_rate_hz", 1001.0),
           ("named_value_rate_hz", math.inf), ("named_value_rate_hz", "10")]
    for field, value in bad:
        with pytest.raises(ValueError) as e:
            TelemetryConfig(**{field: value})
        assert str(e.value).startswith(field + ":"), str(e.value)


def test_config_from_meta():
    c = TelemetryConfig.from_meta({"telemetry": {"start_time_unix_us": START_US + 500_000,
                                                 "origin_lat_deg": 10.0, "origin_lon_deg": 20.0,
                                                 "origin_alt_m": 5.0}}, rate_hz=10.0)
    assert c.start_time_unix_us == START_US + 500_000 and c.origin_lat_deg == 10.0
    assert c.rate_hz == 10.0
    c2 = TelemetryConfig.from_meta({"telemetry": {"start_time_utc": "2024-06-01T12:00:00+02:00"}})
    assert c2.start_time_unix_us == 1717236000 * 1_000_000
    assert TelemetryConfig.from_meta(c.to_meta() and {"telemetry": c.to_meta()}) == \
        TelemetryConfig(start_time_utc=c.start_time_utc, origin_lat_deg=10.0,
                        origin_lon_deg=20.0, origin_alt_m=5.0)
    # the resolved scenario's outputs.telemetry gives the other fields; meta.telemetry
    # (start, origin) and then the overrides win
    meta = {"scenario": {"outputs": {"telemetry": {
                "rate_hz": 25.0, "named_value_rate_hz": 5.0, "system_id": 7,
                "elevator_limit_deg": 30.0, "origin_lat_deg": 1.0}}},
            "telemetry": {"origin_lat_deg": 10.0}}
    c3 = TelemetryConfig.from_meta(meta, named_value_rate_hz=0.0)
    assert (c3.rate_hz, c3.named_value_rate_hz, c3.system_id, c3.elevator_limit_deg,
            c3.origin_lat_deg) == (25.0, 0.0, 7, 30.0, 10.0)
    with pytest.raises(ValueError, match="^rate_hz:"):
        TelemetryConfig.from_meta({"scenario": {"outputs": {"telemetry": {"rate_hz": -1}}}})


# ---------------------------------------------------------------------- tlog file

def test_counts_match_rates(climb):
    """Counts per type: rate x 40 s + 1 (t = 0 included), tolerance +-1 message."""
    counts, msgs = climb["counts"], climb["msgs"]
    n_fast = int(DURATION_S * climb["cfg"].rate_hz) + 1      # 2001
    n_slow = int(DURATION_S * SLOW_RATE_HZ) + 1              # 41
    for name in FAST_TYPES:
        assert abs(counts[name] - n_fast) <= 1, (name, counts[name])
    assert abs(counts["SYS_STATUS"] - n_slow) <= 1
    assert abs(counts["SYSTEM_TIME"] - n_slow) <= 1
    assert abs(counts["HEARTBEAT"] - (n_slow + 1)) <= 1      # + the final one at exit
    # named values at their own rate (default 10 Hz): all columns are in the record
    # (p_hat is NaN-filled: sent as NaN)
    n_named = int(DURATION_S * climb["cfg"].named_value_rate_hz) + 1      # 401
    assert counts["NAMED_VALUE_FLOAT"] == n_named * len(NAMED_VALUES)
    assert counts["STATUSTEXT"] == 4                          # 2 onsets, 1 end, exit
    # what the reader sees is what write_tlog counted
    seen = {}
    for m in msgs:
        seen[m.get_type()] = seen.get(m.get_type(), 0) + 1
    assert seen == counts
    assert msgs[0].get_type() == "HEARTBEAT"


def test_timestamps_strictly_increasing_and_on_record_time(climb):
    msgs, rec = climb["msgs"], climb["rec"]
    ts = np.array([ts_us(m) for m in msgs])
    assert np.all(np.diff(ts) > 0)
    assert np.all(ts % TIMESTAMP_STEP_US == 0)               # link bits stay 0
    assert all(m._link == 0 for m in msgs[:100])
    att = by_type(msgs, "ATTITUDE")
    t_rec = rec["t_s"][::2]                                  # 50 Hz of 100 Hz rows
    assert len(att) == len(t_rec)
    expected = START_US + np.round(t_rec * 1e6).astype(np.int64)
    d = np.array([ts_us(m) for m in att]) - expected
    assert d.min() >= 0 and d.max() <= MAX_STAGGER_US, (d.min(), d.max())
    # messages of one tick carry the tick's boot time
    assert [m.time_boot_ms for m in att[:3]] == [0, 20, 40]
    # the first message of a tick is exactly on the record's time
    hb = by_type(msgs, "HEARTBEAT")[:-1]
    assert [ts_us(m) - START_US for m in hb[:3]] == [0, 1_000_000, 2_000_000]


def test_values_equal_record(climb):
    msgs, rec = climb["msgs"], climb["rec"]
    f32 = np.float32
    att = by_type(msgs, "ATTITUDE")
    i = rows_for(rec, att)
    assert np.array_equal(i, np.arange(0, len(rec["t_s"]), 2))
    assert np.array_equal([f32(m.roll) for m in att], rec["phi_rad"][i].astype(f32))
    assert np.array_equal([f32(m.pitch) for m in att], rec["theta_rad"][i].astype(f32))
    assert np.array_equal([f32(m.pitchspeed) for m in att], rec["q_rad_s"][i].astype(f32))
    hud = by_type(msgs, "VFR_HUD")
    i = rows_for(rec, hud)
    assert np.array_equal([f32(m.airspeed) for m in hud], rec["airspeed_mps"][i].astype(f32))
    assert np.array_equal([f32(m.alt) for m in hud], rec["altitude_m"][i].astype(f32))
    assert np.array_equal([f32(m.climb) for m in hud], rec["climb_rate_mps"][i].astype(f32))
    # GLOBAL_POSITION_INT.alt is int mm MSL: quantisation <= 0.5 mm
    gpi = by_type(msgs, "GLOBAL_POSITION_INT")
    i = rows_for(rec, gpi)
    alt_mm = np.array([m.alt for m in gpi])
    assert np.max(np.abs(alt_mm / 1000.0 - rec["altitude_m"][i])) <= 0.0005 + 1e-9
    # vz cm/s: -climb, <= 0.5 cm/s; lat/lon from north/east (no lat/lon columns): the
    # flat-earth plane at the default origin; 1e-7 deg ~ 1.1 cm
    assert np.max(np.abs(np.array([m.vz for m in gpi]) / 100.0 + rec["climb_rate_mps"][i])) <= 0.005 + 1e-9
    lat = np.array([m.lat for m in gpi]) / 1e7
    north = (lat - 47.397742) * math.radians(1.0) * 6_367_000  # ~meridian radius, 0.2 %
    assert np.allclose(north, rec["north_m"][i], rtol=3e-3, atol=0.05)
    # elevator via SERVO_OUTPUT_RAW (servo2): 1 us PWM = 25 deg / 500; rounding <= 0.5 us
    sor = by_type(msgs, "SERVO_OUTPUT_RAW")
    i = rows_for(rec, sor)
    pwm = np.array([m.servo2_raw for m in sor], dtype=float)
    elev = (pwm - 1500.0) / 500.0 * ELEV_LIMIT_RAD
    assert np.max(np.abs(elev - rec["elevator_cmd_rad"][i])) <= 0.5 * ELEV_LIMIT_RAD / 500 + 1e-12
    thr = (np.array([m.servo3_raw for m in sor]) - 1000.0) / 1000.0
    assert np.max(np.abs(thr - rec["throttle_cmd"][i])) <= 0.0005 + 1e-12
    # exactly (float32) via NAMED_VALUE_FLOAT
    nvf = by_type(msgs, "NAMED_VALUE_FLOAT")
    for name, col, j in (("elev_cmd", "elevator_cmd_rad", None), ("elev", "elevator_rad", None),
                         ("gamma_d", "gamma_cmd_rad", None), ("dhat3", "d_hat", 2),
                         ("fault_eff", "fault_elevator_effectiveness", None),
                         ("fault_bias", "fault_elevator_bias_rad", None)):
        sel = [m for m in nvf if m.name == name]
        i = rows_for(rec, sel)
        ref = rec[col][i] if j is None else rec[col][i, j]
        assert np.array_equal([f32(m.value) for m in sel], ref.astype(f32)), name
    e1 = [m for m in nvf if m.name == "e1"]
    i = rows_for(rec, e1)
    assert np.array_equal([f32(m.value) for m in e1],
                          (rec["gamma_rad"][i] - rec["gamma_ref_rad"][i]).astype(f32))
    # NaN-filled p_hat goes out as NaN
    assert all(math.isnan(m.value) for m in nvf if m.name == "phat1")
    # IMU and wind
    imu = by_type(msgs, "HIGHRES_IMU")
    i = rows_for(rec, imu)
    assert np.array_equal([f32(m.zacc) for m in imu], rec["accel_body_mps2"][i, 2].astype(f32))
    assert np.array_equal([f32(m.ygyro) for m in imu], rec["q_rad_s"][i].astype(f32))
    wind = by_type(msgs, "WIND")
    i = rows_for(rec, wind)
    wn, we = rec["wind_ned_mps"][i, 0], rec["wind_ned_mps"][i, 1]
    assert np.allclose([m.speed for m in wind], np.hypot(wn, we), rtol=1e-6)
    # wn < 0 (blowing towards the south), we > 0 (towards the east): the wind comes
    # from the north-west; MAVLink's direction is where it comes from: atan2(-we, -wn)
    assert np.allclose([m.direction for m in wind],
                       np.degrees(np.arctan2(-we, -wn)) % 360.0, atol=1e-4)
    assert np.array_equal([f32(m.speed_z) for m in wind], rec["wind_ned_mps"][i, 2].astype(f32))


def test_statustext_at_fault_events_and_exit(climb):
    msgs = climb["msgs"]
    st = by_type(msgs, "STATUSTEXT")
    got = [(m.text, ts_us(m) - START_US, m.severity) for m in st]
    assert [g[0].split(" t=")[0] for g in got] == [
        "FAULT ON elevator effectiveness=0.5", "FAULT ON elevator bias=0.03491",
        "FAULT OFF elevator effectiveness", "EXIT completed"]
    for (text, dt_us, _), t_s in zip(got, (20.0, 25.0, 30.0, 40.0)):
        assert 0 <= dt_us - int(t_s * 1e6) <= MAX_STAGGER_US, (text, dt_us)
    assert got[0][2] == apm.MAV_SEVERITY_WARNING and got[3][2] == apm.MAV_SEVERITY_INFO
    # system state and health follow the fault
    hb = by_type(msgs, "HEARTBEAT")
    states = {ts_us(m) // 1_000_000 - START_US // 1_000_000: m.system_status for m in hb[:-1]}
    assert states[19] == apm.MAV_STATE_ACTIVE and states[20] == apm.MAV_STATE_CRITICAL
    assert states[35] == apm.MAV_STATE_CRITICAL                # bias has no end
    assert hb[0].base_mode & apm.MAV_MODE_FLAG_SAFETY_ARMED
    assert hb[0].type == apm.MAV_TYPE_FIXED_WING
    assert not hb[-1].base_mode & apm.MAV_MODE_FLAG_SAFETY_ARMED   # final heartbeat
    sysst = by_type(msgs, "SYS_STATUS")
    assert sysst[10].onboard_control_sensors_health & apm.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    assert not sysst[21].onboard_control_sensors_health & apm.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS


def test_event_between_ticks_and_abnormal_exit(tmp_path):
    rec, meta = make_record(duration_s=5.0)
    meta["fault_events"] = [{"target": "throttle", "kind": "stuck", "start_s": 2.005,
                             "end_s": 9.0, "magnitude": None}]           # ends after exit
    meta["exit_status"], meta["exit_time_s"] = "stall", 5.0
    counts = write_tlog(rec, meta, tmp_path / "a.tlog", TelemetryConfig(rate_hz=10.0))
    msgs = read_tlog(tmp_path / "a.tlog")
    st = by_type(msgs, "STATUSTEXT")
    assert [m.text for m in st] == ["FAULT ON throttle stuck t=2.005s", "EXIT stall t=5.000s"]
    assert ts_us(st[0]) - START_US == 2_005_000                # its own time, between ticks
    assert st[1].severity == apm.MAV_SEVERITY_ERROR
    assert by_type(msgs, "HEARTBEAT")[-1].system_status == apm.MAV_STATE_EMERGENCY
    sysst = by_type(msgs, "SYS_STATUS")
    assert not sysst[3].onboard_control_sensors_health & apm.MAV_SYS_STATUS_SENSOR_PROPULSION
    assert counts["ATTITUDE"] == 51


def test_missing_and_nan_columns_do_not_break(tmp_path):
    rec, meta = make_record(duration_s=2.0, with_latlon=True)
    for k in ("p_hat", "d_true", "z", "x2d_rad", "x3d_rad_s", "wind_ned_mps", "accel_body_mps2"):
        del rec[k]
    rec["theta_rad"] = np.full_like(rec["t_s"], np.nan)
    rec["altitude_m"][50:] = np.inf
    rec["elevator_cmd_rad"][10:] = np.nan
    meta = {}                                                  # no events, no exit status
    counts = write_tlog(rec, meta, tmp_path / "b.tlog", TelemetryConfig())
    msgs = read_tlog(tmp_path / "b.tlog")
    names = {m.name for m in by_type(msgs, "NAMED_VALUE_FLOAT")}
    assert "phat1" not in names and "z1" not in names and "dhat1" in names
    att = by_type(msgs, "ATTITUDE")
    assert all(math.isnan(m.pitch) for m in att)
    gpi = by_type(msgs, "GLOBAL_POSITION_INT")
    assert gpi[0].lat == int(round(47.0 * 1e7))                # the record's own lat/lon
    assert gpi[-1].alt == 2 ** 31 - 1                          # inf clipped to the int range
    assert by_type(msgs, "SERVO_OUTPUT_RAW")[-1].servo2_raw == 0   # NaN: not driven
    assert [m.text for m in by_type(msgs, "STATUSTEXT")] == ["EXIT unknown t=2.000s"]
    assert counts["WIND"] == 101 and all(math.isnan(m.speed) for m in by_type(msgs, "WIND"))


def tlog_packets_of(path) -> list[bytes]:
    return tlog_packets(path)


def assert_pymavlink_identical(path, expect_types=None):
    """Every packet decodes with pymavlink, and pymavlink's MAVLink.send() of the decoded
    values (same seq, system and component) gives the same bytes: framing, MAVLink 2
    trailing-zero truncation, CRC with CRC extra, field layout. Returns the types seen."""
    parser = apm.MAVLink(None)
    out: list[bytes] = []

    class Capture:
        def write(self, b):
            out.append(bytes(b))

    seen = set()
    for pkt in tlog_packets(path):
        msgs = parser.parse_buffer(pkt)
        assert msgs is not None and len(msgs) == 1, pkt
        m = msgs[0]
        assert m.get_type() != "BAD_DATA", pkt
        enc = apm.MAVLink(Capture(), pkt[5], pkt[6])
        enc.seq = pkt[4]
        out.clear()
        enc.send(m)
        assert out[0] == pkt, (m.get_type(), out[0].hex(), pkt.hex())
        seen.add(m.get_type())
    if expect_types is not None:
        assert seen == set(expect_types)
    return seen


ALL_TYPES = (*MESSAGE_GROUPS["slow"], *MESSAGE_GROUPS["fast"], *MESSAGE_GROUPS["named"],
             "STATUSTEXT")


def test_packets_byte_identical_to_pymavlink(climb, tmp_path):
    """All 12 message types, with the record's values and several sequence-number wraps
    (26 000 packets); and with another system/component id and 20 Hz named values."""
    assert_pymavlink_identical(climb["path"], ALL_TYPES)
    rec, meta = make_record(duration_s=3.0)
    cfg = TelemetryConfig(system_id=42, component_id=190, named_value_rate_hz=20.0)
    write_tlog(rec, meta, tmp_path / "ids.tlog", cfg)
    assert_pymavlink_identical(tmp_path / "ids.tlog")


def hostile_record():
    """2 s at 100 Hz with values no MAVLink field can hold as they are: beyond float32
    (1e300), -inf, NaN, integers beyond their field range, a diverged position."""
    rec, meta = make_record(duration_s=2.0)
    rec["theta_rad"][10:60] = 1e300
    rec["theta_rad"][60:120] = -np.inf
    rec["theta_rad"][120:] = np.nan
    rec["q_rad_s"][:] = -1e300
    rec["phi_rad"][:] = np.inf
    rec["altitude_m"][50:] = 1e300                 # alt mm far beyond int32
    rec["north_m"][100:] = 1e300                   # flat-earth latitude beyond the pole
    rec["east_m"][150:] = -np.inf                  # no position at all
    rec["groundspeed_mps"][:] = 1e300              # vx, vy, GPS vel beyond int16/uint16
    rec["climb_rate_mps"][:] = -np.inf
    rec["elevator_cmd_rad"][:] = 1e300
    rec["throttle_cmd"][:] = -np.inf
    rec["wind_ned_mps"][:, :] = 1e300
    rec["d_hat"][:, 0] = 1e300
    rec["d_hat"][:, 1] = -np.inf
    rec["d_hat"][:, 2] = np.nan
    rec["accel_body_mps2"][:, 2] = 3.5e38          # just beyond float32's 3.4028235e38
    return rec, meta


def test_out_of_range_values_are_encoded_as_documented(tmp_path):
    """Float fields: NaN stays NaN, +-inf and beyond-float32 values become +-FLOAT32_MAX;
    integer fields are clipped to their range; a diverged position is clamped (latitude)
    or reported as no GPS fix. The file reads back with pymavlink and mavlogdump."""
    rec, meta = hostile_record()
    meta["exit_status"], meta["exit_time_s"] = "diverged", 2.0
    counts = write_tlog(rec, meta, tmp_path / "h.tlog", TelemetryConfig(named_value_rate_hz=50.0))
    assert_pymavlink_identical(tmp_path / "h.tlog", ALL_TYPES)
    msgs = read_tlog(tmp_path / "h.tlog")
    f32max = float(np.float32(FLOAT32_MAX))
    assert f32max == FLOAT32_MAX
    att = by_type(msgs, "ATTITUDE")
    i = rows_for(rec, att)
    pitch = np.array([m.pitch for m in att])
    src = rec["theta_rad"][i]
    assert np.all(pitch[src == 1e300] == f32max) and np.any(src == 1e300)
    assert np.all(pitch[src == -np.inf] == -f32max) and np.any(src == -np.inf)
    assert np.all(np.isnan(pitch[np.isnan(src)])) and np.any(np.isnan(src))
    small = np.abs(src) < 1.0
    assert np.any(small) and np.all(pitch[small] == src[small].astype(np.float32))
    assert all(m.pitchspeed == -f32max and m.roll == f32max for m in att)
    imu = by_type(msgs, "HIGHRES_IMU")
    assert all(m.zacc == f32max for m in imu)
    gpi = by_type(msgs, "GLOBAL_POSITION_INT")
    i = rows_for(rec, gpi)
    assert all(m.alt == 2 ** 31 - 1 for m, k in zip(gpi, i) if k >= 50)
    assert all(m.vx == 2 ** 15 - 1 and m.vz == 2 ** 15 - 1 for m in gpi)   # -(-inf) climb
    lat = np.array([m.lat for m in gpi])
    assert np.all(lat[(i >= 100) & (i < 150)] == 900_000_000)          # clamped to the pole
    assert np.all(np.abs(lat) <= 900_000_000)
    gps = by_type(msgs, "GPS_RAW_INT")
    i = rows_for(rec, gps)
    fix = np.array([m.fix_type for m in gps])
    assert np.all(fix[(i < 50)] == apm.GPS_FIX_TYPE_3D_FIX)
    assert np.all(fix[i >= 50] == apm.GPS_FIX_TYPE_NO_FIX)            # altitude 1e300 and on
    assert all(m.lat == 0 and m.lon == 0 and m.satellites_visible == 0
               for m, k in zip(gps, i) if k >= 150)
    assert all(m.vel == 65534 for m in gps)                           # clipped, not "unknown"
    sysst = by_type(msgs, "SYS_STATUS")
    assert not sysst[-1].onboard_control_sensors_health & apm.MAV_SYS_STATUS_SENSOR_GPS
    assert sysst[0].onboard_control_sensors_health & apm.MAV_SYS_STATUS_SENSOR_GPS
    assert all(m.servo2_raw == 2000 and m.servo3_raw == 1000 for m in by_type(msgs, "SERVO_OUTPUT_RAW"))
    assert all(m.throttle == 0 for m in by_type(msgs, "VFR_HUD"))
    wind = by_type(msgs, "WIND")
    assert all(m.speed == f32max and m.speed_z == f32max for m in wind)
    nvf = by_type(msgs, "NAMED_VALUE_FLOAT")
    for name, want in (("dhat1", f32max), ("dhat2", -f32max)):
        assert {m.value for m in nvf if m.name == name} == {want}
    assert all(math.isnan(m.value) for m in nvf if m.name == "dhat3")
    assert counts["ATTITUDE"] == 101
    r = subprocess.run([sys.executable, str(MAVLOGDUMP), str(tmp_path / "h.tlog")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    assert len(r.stdout.splitlines()) == sum(counts.values())


def test_zero_row_record_gives_a_valid_log(tmp_path):
    """A run that diverged before its first row: HEARTBEAT, the exit STATUSTEXT, HEARTBEAT
    (and the fault onset at t = 0, which was due)."""
    rec = {k: (v[:0] if v.ndim == 1 else v[:0, :]) for k, v in make_record(0.1)[0].items()}
    meta = {"exit_status": "diverged", "exit_time_s": 0.0,
            "fault_events": [{"target": "elevator", "kind": "zero", "start_s": 0.0,
                              "end_s": None, "magnitude": None},
                             {"target": "elevator", "kind": "bias", "start_s": 5.0,
                              "end_s": None, "magnitude": 0.1}]}
    counts = write_tlog(rec, meta, tmp_path / "z.tlog", TelemetryConfig())
    msgs = read_tlog(tmp_path / "z.tlog")
    assert [m.get_type() for m in msgs] == ["HEARTBEAT", "STATUSTEXT", "STATUSTEXT", "HEARTBEAT"]
    assert [m.text for m in msgs[1:3]] == ["FAULT ON elevator zero t=0.000s",
                                           "EXIT diverged t=0.000s"]
    assert msgs[-1].system_status == apm.MAV_STATE_EMERGENCY
    assert counts == {"HEARTBEAT": 2, "STATUSTEXT": 2}
    assert_pymavlink_identical(tmp_path / "z.tlog")
    # no columns at all but t_s
    write_tlog({"t_s": np.zeros(0)}, {}, tmp_path / "z2.tlog", TelemetryConfig())
    assert [m.get_type() for m in read_tlog(tmp_path / "z2.tlog")] == \
        ["HEARTBEAT", "STATUSTEXT", "HEARTBEAT"]


def test_named_value_rate(tmp_path):
    rec, meta = make_record(duration_s=3.0)
    c = write_tlog(rec, meta, tmp_path / "a.tlog", TelemetryConfig(named_value_rate_hz=0.0))
    assert "NAMED_VALUE_FLOAT" not in c and c["ATTITUDE"] == 151
    c = write_tlog(rec, meta, tmp_path / "b.tlog", TelemetryConfig(named_value_rate_hz=25.0))
    assert c["NAMED_VALUE_FLOAT"] == 76 * len(NAMED_VALUES)
    nvf = by_type(read_tlog(tmp_path / "b.tlog"), "NAMED_VALUE_FLOAT")
    assert sorted({m.time_boot_ms for m in nvf})[:3] == [0, 40, 80]
    # above the record's 100 Hz: each row once
    c = write_tlog(rec, meta, tmp_path / "c.tlog", TelemetryConfig(named_value_rate_hz=500.0))
    assert c["NAMED_VALUE_FLOAT"] == len(rec["t_s"]) * len(NAMED_VALUES)


def test_resampling_other_rates(tmp_path):
    rec, meta = make_record(duration_s=3.0)
    # 30 Hz from 100 Hz rows: the row at or before k/30 s
    counts = write_tlog(rec, meta, tmp_path / "c.tlog", TelemetryConfig(rate_hz=30.0))
    att = by_type(read_tlog(tmp_path / "c.tlog"), "ATTITUDE")
    assert counts["ATTITUDE"] == 91
    expect = [int(math.floor(k / 30.0 * 100 + 1e-6)) for k in range(91)]
    assert [m.time_boot_ms for m in att] == [10 * i for i in expect]
    # faster than the record: each row once
    counts = write_tlog(rec, meta, tmp_path / "d.tlog", TelemetryConfig(rate_hz=400.0))
    assert counts["ATTITUDE"] == len(rec["t_s"])


def test_byte_identical_exports(climb, tmp_path):
    p2 = tmp_path / "again.tlog"
    write_tlog(climb["rec"], climb["meta"], p2, climb["cfg"])
    assert p2.read_bytes() == climb["path"].read_bytes()


def test_bad_record_raises():
    with pytest.raises(ValueError, match="t_s"):
        write_tlog({"theta_rad": np.zeros(3)}, {}, "/nonexistent/x.tlog", TelemetryConfig())
    with pytest.raises(ValueError, match="strictly increasing"):
        write_tlog({"t_s": np.array([0.0, 0.0])}, {}, "/nonexistent/x.tlog", TelemetryConfig())
    with pytest.raises(ValueError, match="rows"):
        write_tlog({"t_s": np.arange(3.0), "theta_rad": np.zeros(2)}, {}, "/nonexistent/x.tlog",
                   TelemetryConfig())


# ------------------------------------------------------------------- mavlogdump

@pytest.mark.slow
def test_mavlogdump_reads_file(climb):
    r = subprocess.run([sys.executable, str(MAVLOGDUMP), str(climb["path"])],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    assert len(r.stdout.splitlines()) == sum(climb["counts"].values())
    r = subprocess.run([sys.executable, str(MAVLOGDUMP), "--format", "csv", "--types",
                        "ATTITUDE", str(climb["path"])],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in r.stdout.splitlines() if ln.strip()]
    assert lines[0].startswith("timestamp,") and "pitch" in lines[0]
    assert len(lines) - 1 == climb["counts"]["ATTITUDE"]


# ------------------------------------------------------------------------- urls

@pytest.mark.parametrize("url", [
    "udpin:127.0.0.1:14550", "udp:127.0.0.1:14550", "udpout:127.0.0.1", "udpout:127.0.0.1:0",
    "udpout:127.0.0.1:70000", "udpout::14550", "udpout:0.0.0.0:14550",
    "udpout:255.255.255.255:14550", "udpout:224.0.0.1:14550", "udpout:127.0.0.1:14550:1",
    "udpout:127.0.0.1:14550 ", "udpout:bad_host!:14550", "udpout:[::1:14550",
    "udpout:999.1.1.1:14550", "tcp:127.0.0.1:5760", "", None, 14550,
    "udpout:no-such-host.invalid:14550"])
def test_bad_url_raises(url):
    with pytest.raises(ValueError, match="^url:"):
        parse_udpout_url(url, resolve=True)
    rec, meta = make_record(duration_s=0.1)
    with pytest.raises(ValueError, match="^url:"):
        stream_mavlink(rec, meta, url, TelemetryConfig(), speedup=1e6)
    with pytest.raises(ValueError, match="^url:"):
        LiveMavlinkSink(url, TelemetryConfig())


def test_good_urls():
    assert parse_udpout_url("udpout:127.0.0.1:14550") == ("127.0.0.1", 14550)
    assert parse_udpout_url("udpout:localhost:14550") == ("localhost", 14550)
    assert parse_udpout_url("udpout:[::1]:14550") == ("::1", 14550)


def test_bad_speedup():
    rec, meta = make_record(duration_s=0.1)
    for s in (0.0, -1.0, math.nan, "fast"):
        with pytest.raises(ValueError, match="^speedup:"):
            stream_mavlink(rec, meta, "udpout:127.0.0.1:14550", TelemetryConfig(), speedup=s)


# ----------------------------------------------------------------------- streams

class RawReceiver:
    """Collects UDP datagrams in a thread (big buffer: nothing lost on localhost)."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        for opt in (getattr(socket, "SO_RCVBUFFORCE", None), socket.SO_RCVBUF):
            if opt is None:
                continue
            try:
                self.sock.setsockopt(socket.SOL_SOCKET, opt, 32 * 1024 * 1024)
                break
            except OSError:
                pass
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.packets: list[bytes] = []
        self._stop = False
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        while not self._stop:
            try:
                self.packets.append(self.sock.recv(65535))
            except socket.timeout:
                continue
            except OSError:
                return

    def stop(self, expected: int, timeout: float = 5.0):
        end = time.monotonic() + timeout
        while len(self.packets) < expected and time.monotonic() < end:
            time.sleep(0.01)
        self._stop = True
        self._thread.join()
        self.sock.close()
        return self.packets


def tlog_packets(path) -> list[bytes]:
    data = Path(path).read_bytes()
    out, i = [], 0
    while i < len(data):
        i += 8
        length = data[i + 1]
        out.append(data[i:i + 12 + length])                   # MAVLink 2, unsigned
        i += 12 + length
    return out


def test_stream_received_by_pymavlink_listener():
    rec, meta = make_record(duration_s=2.0)
    meta["fault_events"] = [{"target": "elevator", "kind": "zero", "start_s": 1.0,
                             "end_s": 1.5, "magnitude": None}]
    meta["exit_time_s"] = 2.0
    port = free_udp_port()
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}")
    # a tick's packets leave in one burst: give the in-process listener (which competes
    # for the GIL with the sender) a receive buffer that holds the whole 2 s stream
    conn.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 * 1024 * 1024)
    got: dict[str, int] = {}
    stop = threading.Event()

    def listen():
        while not stop.is_set():
            m = conn.recv_match(blocking=True, timeout=0.1)
            if m is not None and m.get_type() != "BAD_DATA":
                got[m.get_type()] = got.get(m.get_type(), 0) + 1

    th = threading.Thread(target=listen, daemon=True)
    th.start()
    time.sleep(0.05)
    t0 = time.monotonic()
    sent = stream_mavlink(rec, meta, f"udpout:127.0.0.1:{port}",
                          TelemetryConfig(rate_hz=10.0), speedup=8.0)
    wall = time.monotonic() - t0
    deadline = time.monotonic() + 3.0
    while sum(got.values()) < sum(sent.values()) and time.monotonic() < deadline:
        time.sleep(0.02)
    stop.set()
    th.join()
    conn.close()
    # paced: 2 s of flight at 8x cannot take less than 0.25 s (how long it may take at
    # most is a speed claim: bench/run_bench.py, "mavlink_stream_2s_at_8x")
    assert wall >= 0.2, wall
    assert set(got) == set(sent), (got, sent)
    assert got["STATUSTEXT"] == sent["STATUSTEXT"] == 3
    assert sum(got.values()) >= 0.95 * sum(sent.values())


def test_live_sink_sends_the_tlog_packets(tmp_path):
    """Rows fed one by one produce exactly the .tlog's packets, paced by t_s."""
    rec, meta = make_record(duration_s=6.0)
    cfg = TelemetryConfig(rate_hz=25.0)
    meta["fault_events"] = [{"target": "elevator", "kind": "hardover", "start_s": 2.013,
                             "end_s": 4.0, "magnitude": -1.0}]
    counts = write_tlog(rec, meta, tmp_path / "e.tlog", cfg)
    assert counts["STATUSTEXT"] == 3
    expected = tlog_packets(tmp_path / "e.tlog")
    assert len(expected) == sum(counts.values())
    now = [100.0]
    sleeps: list[float] = []

    def clock():
        return now[0]

    def sleep(dt):
        sleeps.append(dt)
        now[0] += dt

    rx = RawReceiver()
    sink = LiveMavlinkSink(f"udpout:127.0.0.1:{rx.port}", cfg, speedup=2.0,
                           fault_events=meta["fault_events"], clock=clock, sleep=sleep)
    n = len(rec["t_s"])
    for i in range(n):
        row = {k: (v[i] if v.ndim == 1 else v[i].copy()) for k, v in rec.items()}
        sink.send_tick(row)
        now[0] += 1e-4                                          # the runner's own work
    live_counts = sink.close(meta["exit_status"], meta["exit_time_s"])
    packets = rx.stop(len(expected))
    assert live_counts == counts
    assert packets == expected
    # paced: the fake wall clock advanced by ~6 s / 2
    assert abs((now[0] - 100.0) - 3.0) < 0.05, now[0]
    assert sink.close() == counts                               # idempotent
    with pytest.raises(RuntimeError):
        sink.send_tick({"t_s": 99.0})


def test_live_sink_survives_out_of_range_rows(tmp_path):
    """Issue 15.3: values beyond float32 killed the live stream (OverflowError). The live
    packets of the hostile record are the .tlog's, byte for byte."""
    rec, meta = hostile_record()
    cfg = TelemetryConfig(named_value_rate_hz=50.0)
    counts = write_tlog(rec, meta, tmp_path / "h.tlog", cfg)
    expected = tlog_packets(tmp_path / "h.tlog")
    rx = RawReceiver()
    sink = LiveMavlinkSink(f"udpout:127.0.0.1:{rx.port}", cfg, speedup=math.inf,
                           fault_events=meta["fault_events"])
    for i in range(len(rec["t_s"])):
        sink.send_tick({k: v[i] for k, v in rec.items()})
    live = sink.close(meta["exit_status"], meta["exit_time_s"])
    packets = rx.stop(len(expected))
    assert live == counts
    assert packets == expected


def test_live_sink_batches_ahead_of_and_behind_the_clock():
    """Ahead of the wall clock (a fast run) ticks are sent in batches of 0.05 s x speedup
    of sim time; behind it (a run slower than real time: here 0.1 s of wall per 10 ms
    row) each decided tick goes out at once instead of waiting for a batch to fill."""
    rec, meta = make_record(duration_s=1.0)
    rows = [{k: v[i] for k, v in rec.items()} for i in range(len(rec["t_s"]))]

    def feed(wall_per_row):
        now = [0.0]
        sink = LiveMavlinkSink("udpout:127.0.0.1:9", TelemetryConfig(rate_hz=100.0),
                               speedup=1.0, clock=lambda: now[0],
                               sleep=lambda dt: now.__setitem__(0, now[0] + dt))
        lag = []
        for i, r in enumerate(rows):
            sink.send_tick(r)
            now[0] += wall_per_row
            lag.append(i - sink._encoder.counts.get("ATTITUDE", 0))   # rows not yet sent
        sink.close()
        return max(lag)

    assert feed(0.1) == 1            # behind: only the row still undecided is pending
    assert 5 <= feed(1e-5) <= 7      # ahead: up to 0.05 s of 10 ms rows wait for the batch


def test_live_sink_rejects_time_going_back():
    sink = LiveMavlinkSink("udpout:127.0.0.1:9", TelemetryConfig(), speedup=math.inf)
    sink.send_tick({"t_s": 0.0})
    sink.send_tick({"t_s": 0.01})
    with pytest.raises(ValueError, match="t_s"):
        sink.send_tick({"t_s": 0.005})
    sink.close()


def test_live_sink_meta_keyword():
    """The meta= form: events from meta, exit status and time read from it at close() (a
    time between ticks, 0.095 s, not the last tick's 0.1 s)."""
    rx = RawReceiver()
    meta = {"fault_events": [{"target": "elevator", "kind": "stuck", "start_s": 0.05,
                              "end_s": None, "magnitude": None}], "exit_status": None}
    sink = LiveMavlinkSink(f"udpout:127.0.0.1:{rx.port}", TelemetryConfig(), math.inf,
                           meta=meta)
    for i in range(11):
        sink.send_tick({"t_s": i / 100.0, "theta_rad": np.float64(0.1),
                        "wind_ned_mps": np.array([1.0, 0.0, 0.0])})
    meta["exit_status"], meta["exit_time_s"] = "diverged", 0.095
    counts = sink.close()
    packets = rx.stop(sum(counts.values()))
    texts = [m.text for m in apm.MAVLink(None).parse_buffer(b"".join(packets))
             if m.get_type() == "STATUSTEXT"]
    assert texts == ["FAULT ON elevator stuck t=0.050s", "EXIT diverged t=0.095s"]


def test_config_ranges_hold_at_both_ends():
    """Each documented interval of TelemetryConfig at its ends: a closed end accepted, just
    past it refused, an open end refused."""
    edges = {"rate_hz": ((1e-9, 1000.0), (0.0, 1000.001)),
             "named_value_rate_hz": ((0.0, 1000.0), (-1e-9, 1000.001)),
             "origin_lat_deg": ((-89.999, 89.999), (-90.0, 90.0)),
             "origin_lon_deg": ((-180.0, 180.0), (-180.001, 180.001)),
             "origin_alt_m": ((-1000.0, 100000.0), (-1000.001, 100000.001)),
             "elevator_limit_deg": ((2.0, 90.0), (1.999, 90.001))}
    for name, (good, bad) in edges.items():
        for v in good:
            assert getattr(TelemetryConfig(**{name: v}), name) == v
        for v in bad:
            with pytest.raises(ValueError, match=f"^{name}:"):
                TelemetryConfig(**{name: v})
