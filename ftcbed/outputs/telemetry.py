"""MAVLink telemetry of a run: .tlog export, replay over UDP, live sink during a run.

Three outputs share one scheduler and one vectorised encoder (`_Encoder`), so a .tlog,
a replayed stream and a live stream of the same rows carry the same packets, byte for
byte:

- `write_tlog(record, meta, path, config)`: a MAVLink 2 telemetry log (.tlog), written in
  chunks into a temporary file beside `path`, then renamed;
- `stream_mavlink(record, meta, url, config, speedup)`: the same messages over UDP
  (`udpout:HOST:PORT`), paced at real time / speedup;
- `LiveMavlinkSink(url, config, speedup)`: the same, fed one record row at a time during a
  run (`send_tick(row)`, `close()`).

The encoder packs a whole batch of ticks per message type through a numpy structured dtype
built from pymavlink's own message definition and frames it as MAVLink 2 (CRC column by
column); tests/test_telemetry.py holds every type byte-identical to pymavlink's send().
Message set, rates, PWM mapping, names, resampling (the row at or before each tick) and the
timestamps (a 4 us grid: pymavlink reads a timestamp's two low bits as the link) are in
docs/telemetry.md; the constants below are the single source of those numbers. pymavlink is
imported on first use only (encoding), not by `TelemetryConfig`.
"""
from __future__ import annotations

import functools
import ipaddress
import math
import os
import re
import secrets
import socket
import time
from dataclasses import dataclass
from datetime import datetime, timedelta, timezone
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

import numpy as np

from ftcbed.flight.record import COLUMN_BY_NAME, read_rows

__all__ = [
    "TelemetryConfig", "write_tlog", "stream_mavlink", "LiveMavlinkSink",
    "parse_udpout_url", "NAMED_VALUES", "TRUTH_NAMED_VALUES", "SLOW_RATE_HZ", "MESSAGE_GROUPS",
    "pwm_from_elevator", "pwm_from_throttle", "TIMESTAMP_STEP_US", "FLOAT32_MAX",
]

_EPOCH = datetime(1970, 1, 1, tzinfo=timezone.utc)
NAN = float("nan")

SLOW_RATE_HZ = 1.0          # HEARTBEAT, SYS_STATUS, SYSTEM_TIME
TIMESTAMP_STEP_US = 4       # stagger within a tick; timestamps stay multiples of 4 us
MAX_RATE_HZ = 1000.0
_TICK_TOL = 1e-6            # tolerance in tick units when matching rows to ticks
STATUSTEXT_MAX = 50         # MAVLink STATUSTEXT text field length
FLOAT32_MAX = float(np.finfo(np.float32).max)   # +-inf and beyond-float32 values -> +-this
GPS_SATELLITES = 10         # GPS_RAW_INT.satellites_visible with a fix (ArduPilot SITL's 10)
_CHUNK_TICKS = 4096         # telemetry ticks encoded per batch when writing a record
_FIRES_BLOCK = 65536        # record rows scheduled per block (memory: a few MB)
LIVE_BATCH_WALL_S = 0.05    # the live sink encodes ticks spanning this much wall time at once
_LIVE_BATCH_MAX = 256       # ... and at most this many ticks (speedup = inf)

# WGS-84, for the flat-earth tangent plane at the origin
_WGS84_A = 6378137.0
_WGS84_E2 = 6.69437999014e-3

_I32 = 2 ** 31 - 1
_I16 = 2 ** 15 - 1
_U16 = 2 ** 16 - 1
_U32 = 2 ** 32 - 1

# Messages of each rate group, in sending order within a tick (docs/telemetry.md).
MESSAGE_GROUPS = {
    "slow": ("HEARTBEAT", "SYS_STATUS", "SYSTEM_TIME"),
    "fast": ("ATTITUDE", "GLOBAL_POSITION_INT", "GPS_RAW_INT", "VFR_HUD", "SERVO_OUTPUT_RAW",
             "HIGHRES_IMU", "WIND"),
    "named": ("NAMED_VALUE_FLOAT",),
}
_NORMAL_EXITS = frozenset({"completed"})

# NAMED_VALUE_FLOAT: (name <= 10 chars, record column, component index or None).
# "e1" is computed: gamma_rad - gamma_ref_rad. Sent at named_value_rate_hz; a name
# whose column is absent from the record (or the live rows) is not sent at all, nor one
# of the law's internals (a column of source "controller") that the law does not declare
# in its `diagnostics_fields` (`law_reports`); NaN is sent as NaN.
NAMED_VALUES: tuple[tuple[str, str, int | None], ...] = (
    ("gamma", "gamma_rad", None),
    ("gamma_d", "gamma_cmd_rad", None),
    ("gamma_ref", "gamma_ref_rad", None),
    ("e1", "", None),
    ("alpha", "alpha_rad", None),
    ("x2d", "x2d_rad", None),
    ("x3d", "x3d_rad_s", None),
    ("z1", "z", 0), ("z2", "z", 1), ("z3", "z", 2),
    ("dhat1", "d_hat", 0), ("dhat2", "d_hat", 1), ("dhat3", "d_hat", 2),
    ("dtrue1", "d_true", 0), ("dtrue2", "d_true", 1), ("dtrue3", "d_true", 2),
    ("phat1", "p_hat", 0), ("phat2", "p_hat", 1), ("phat3", "p_hat", 2),
    ("elev_cmd", "elevator_cmd_rad", None),
    ("elev", "elevator_rad", None),
    ("thr_cmd", "throttle_cmd", None),
    ("throttle", "throttle", None),
    ("thrust", "thrust_n", None),
    ("V_cmd", "airspeed_cmd_mps", None),
    ("fault_eff", "fault_elevator_effectiveness", None),
    ("fault_bias", "fault_elevator_bias_rad", None),
    ("fault_thr", "fault_throttle_effectiveness", None),
)
assert all(len(n) <= 10 for n, _, _ in NAMED_VALUES)


def _law_field(column: str) -> str | None:
    """The Diagnostics field a named value's record column comes from (None: not the law's
    internals). "e1" ("" here) is computed from gamma_ref_rad."""
    c = COLUMN_BY_NAME[column or "gamma_ref_rad"]
    if c.source != "controller" or c.path is None:
        return None
    return c.path.removeprefix("diag.")


def law_reports(meta: Mapping | None) -> frozenset | None:
    """The Diagnostics fields a record's law declares it reports (meta
    `controller_diagnostics`); None for a record that does not say (all are sent)."""
    d = (meta or {}).get("controller_diagnostics")
    return None if d is None else frozenset(d)

# Records of runs with sensors (fdm/sensors.py) hold meas_<signal> next to each sensed
# truth column. Every message field and named value of a sensed signal then carries
# the measurement (what a ground station would receive) and the truth goes out as the
# NAMED_VALUE_FLOAT below (name, truth column), only for signals that were sensed.
TRUTH_NAMED_VALUES: tuple[tuple[str, str], ...] = (
    ("tru_gam", "gamma_rad"), ("tru_alp", "alpha_rad"), ("tru_q", "q_rad_s"),
    ("tru_th", "theta_rad"), ("tru_v", "airspeed_mps"), ("tru_alt", "altitude_m"),
    ("tru_elev", "elevator_rad"),
)
assert all(len(n) <= 10 for n, _ in TRUTH_NAMED_VALUES)


# --------------------------------------------------------------------------- config

def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _parse_utc(text: str) -> int:
    """ISO 8601 time with a zone -> integer microseconds since the Unix epoch."""
    try:
        dt = datetime.fromisoformat(text)
    except (TypeError, ValueError):
        raise ValueError(f"start_time_utc: {text!r} is not an ISO 8601 time "
                         "(e.g. 2025-01-01T00:00:00Z)") from None
    if dt.tzinfo is None or dt.utcoffset() is None:
        raise ValueError(f"start_time_utc: {text!r} has no time zone (append Z for UTC)")
    us = (dt - _EPOCH) // timedelta(microseconds=1)
    if us < 0:
        raise ValueError(f"start_time_utc: {text!r} is before 1970")
    return us


@dataclass(frozen=True)
class TelemetryConfig:
    """The scenario's `outputs.telemetry` section (YAML keys = field names).

    enabled: whether the runner writes telemetry.tlog (read by the runner; the
      functions of this module always do what they are called for).
    rate_hz: rate of the fast messages (attitude, position, GPS, HUD, servos, IMU,
      wind); capped by the record's own rate (each row is sent once).
    named_value_rate_hz: rate of the NAMED_VALUE_FLOAT controller internals (28 per
      tick), [0, 1000], 0 = not sent; capped by the record's rate like rate_hz.
    start_time_utc: the scenario's start (t_s = 0) as an ISO 8601 time with a zone;
      fixed by default so that exports are reproducible.
    origin_lat_deg, origin_lon_deg, origin_alt_m: the local tangent plane's origin,
      used for rows without latitude/longitude (lat/lon from north_m/east_m, flat
      earth); origin_alt_m is the home altitude (GLOBAL_POSITION_INT.relative_alt).
    system_id, component_id: MAVLink source of every message (1..255).
    elevator_limit_deg: elevator deflection that maps to 1000/2000 us PWM.
    """

    enabled: bool = True
    rate_hz: float = 50.0
    named_value_rate_hz: float = 10.0
    start_time_utc: str = "2025-01-01T00:00:00Z"
    origin_lat_deg: float = 47.397742
    origin_lon_deg: float = 8.545594
    origin_alt_m: float = 0.0
    system_id: int = 1
    component_id: int = 1
    elevator_limit_deg: float = 25.0

    def __post_init__(self):
        if not isinstance(self.enabled, bool):
            raise ValueError(f"enabled: must be true or false, got {self.enabled!r}")
        # (field, interval text, check)
        for name, text, ok in (
                ("rate_hz", f"(0, {MAX_RATE_HZ:g}]", lambda v: 0.0 < v <= MAX_RATE_HZ),
                ("named_value_rate_hz", f"[0, {MAX_RATE_HZ:g}] (0: not sent)",
                 lambda v: 0.0 <= v <= MAX_RATE_HZ),
                ("origin_lat_deg", "(-90, 90)", lambda v: -90.0 < v < 90.0),
                ("origin_lon_deg", "[-180, 180]", lambda v: -180.0 <= v <= 180.0),
                ("origin_alt_m", "[-1000, 100000]", lambda v: -1000.0 <= v <= 100000.0),
                ("elevator_limit_deg", "[2, 90] (degrees, not radians)", lambda v: 2.0 <= v <= 90.0)):
            v = getattr(self, name)
            if not _is_number(v) or not math.isfinite(v):
                raise ValueError(f"{name}: must be a finite number, got {v!r}")
            if not ok(v):
                raise ValueError(f"{name}: must be in {text}, got {v!r}")
            object.__setattr__(self, name, float(v))
        if not isinstance(self.start_time_utc, str):
            raise ValueError(f"start_time_utc: must be a string, got {self.start_time_utc!r}")
        _parse_utc(self.start_time_utc)
        for name in ("system_id", "component_id"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 255:
                raise ValueError(f"{name}: must be an integer in [1, 255], got {v!r}")

    @property
    def start_time_unix_us(self) -> int:
        """start_time_utc as integer microseconds since the Unix epoch."""
        return _parse_utc(self.start_time_utc)

    def to_meta(self) -> dict:
        """The record meta's `telemetry` section for this config."""
        return {"start_time_utc": self.start_time_utc,
                "start_time_unix_us": self.start_time_unix_us,
                "origin_lat_deg": self.origin_lat_deg, "origin_lon_deg": self.origin_lon_deg,
                "origin_alt_m": self.origin_alt_m}

    @classmethod
    def from_meta(cls, meta: Mapping, **overrides) -> "TelemetryConfig":
        """The config a record was flown with, from its meta: every field of the
        resolved scenario's `outputs.telemetry` (meta["scenario"]), then the start time
        and origin of meta["telemetry"] (`start_time_utc` or `start_time_unix_us`,
        `origin_*`), then the keyword overrides (e.g. rate_hz=...); defaults for the
        rest. ValueError("<field>: ...") when the meta holds an invalid value."""
        meta = meta or {}
        sc = meta.get("scenario")
        sc_tel = ((sc.get("outputs") or {}).get("telemetry") or {}) if isinstance(sc, Mapping) else {}
        names = set(cls.__dataclass_fields__)
        kw: dict[str, Any] = {k: v for k, v in dict(sc_tel).items() if k in names}
        tel = dict(meta.get("telemetry") or {})
        if isinstance(tel.get("start_time_utc"), str):
            kw["start_time_utc"] = tel["start_time_utc"]
        elif tel.get("start_time_unix_us") is not None:
            us = int(tel["start_time_unix_us"])
            dt = _EPOCH + timedelta(microseconds=us)
            kw["start_time_utc"] = dt.isoformat().replace("+00:00", "Z")
        for k in ("origin_lat_deg", "origin_lon_deg", "origin_alt_m"):
            if tel.get(k) is not None:
                kw[k] = tel[k]
        kw.update(overrides)
        return cls(**kw)


# ------------------------------------------------------------------------ dialect

_STRUCT_TO_NUMPY = {"B": "u1", "b": "i1", "H": "<u2", "h": "<i2", "I": "<u4", "i": "<i4",
                    "Q": "<u8", "q": "<i8", "f": "<f4", "d": "<f8", "c": "S1"}


@dataclass(frozen=True)
class _MsgType:
    """One MAVLink message type: id, CRC extra and the wire layout as a numpy dtype
    (fields in wire order, packed little-endian), all read from pymavlink."""

    name: str
    msgid: int
    crc_extra: int
    dtype: np.dtype


@functools.lru_cache(maxsize=None)
def _dialect():
    """pymavlink's ardupilotmega dialect (common + WIND), imported on first use."""
    from pymavlink.dialects.v20 import ardupilotmega  # lazy: pymavlink, only to encode (validate imports this module)
    return ardupilotmega


@functools.lru_cache(maxsize=None)
def _msg_type(name: str) -> _MsgType:
    d = _dialect()
    cls = d.mavlink_map[getattr(d, "MAVLINK_MSG_ID_" + name)]
    items = re.findall(r"(\d*)([a-zA-Z])", cls.unpacker.format.lstrip("<>="))
    if len(items) != len(cls.ordered_fieldnames):
        raise RuntimeError(f"{name}: cannot map {cls.unpacker.format} to fields")
    fields: list[tuple] = []
    for (count, code), fname in zip(items, cls.ordered_fieldnames):
        if code == "s":
            fields.append((fname, f"S{count}"))
        elif count:
            fields.append((fname, _STRUCT_TO_NUMPY[code], (int(count),)))
        else:
            fields.append((fname, _STRUCT_TO_NUMPY[code]))
    dt = np.dtype(fields)
    if dt.itemsize != cls.unpacker.size:
        raise RuntimeError(f"{name}: numpy layout {dt.itemsize} B != pymavlink {cls.unpacker.size} B")
    return _MsgType(name, cls.id, cls.crc_extra, dt)


def load_dialect() -> None:
    """Import pymavlink's dialect and read its constants now (a campaign or `compare
    --jobs` calls it before its workers fork, when they write .tlog files)."""
    _consts()


@functools.lru_cache(maxsize=None)
def _consts() -> dict:
    """Enum values used by the builder (from the dialect)."""
    d = _dialect()
    sensors = (d.MAV_SYS_STATUS_SENSOR_3D_GYRO | d.MAV_SYS_STATUS_SENSOR_3D_ACCEL
               | d.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
               | d.MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE
               | d.MAV_SYS_STATUS_SENSOR_GPS
               | d.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
               | d.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
               | d.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
               | d.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
               | d.MAV_SYS_STATUS_AHRS
               | d.MAV_SYS_STATUS_SENSOR_PROPULSION)
    return {
        "sensors": sensors,
        "elevator_bit": d.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS,
        "throttle_bit": d.MAV_SYS_STATUS_SENSOR_PROPULSION,
        "gps_bit": d.MAV_SYS_STATUS_SENSOR_GPS,
        "ahrs_bit": d.MAV_SYS_STATUS_AHRS,
        "mode_flying": (d.MAV_MODE_FLAG_SAFETY_ARMED | d.MAV_MODE_FLAG_STABILIZE_ENABLED
                        | d.MAV_MODE_FLAG_AUTO_ENABLED),
        "mode_ended": d.MAV_MODE_FLAG_STABILIZE_ENABLED | d.MAV_MODE_FLAG_AUTO_ENABLED,
        "highres_fields": (d.HIGHRES_IMU_UPDATED_XACC | d.HIGHRES_IMU_UPDATED_YACC
                           | d.HIGHRES_IMU_UPDATED_ZACC | d.HIGHRES_IMU_UPDATED_XGYRO
                           | d.HIGHRES_IMU_UPDATED_YGYRO | d.HIGHRES_IMU_UPDATED_ZGYRO
                           | d.HIGHRES_IMU_UPDATED_PRESSURE_ALT),
        "fixed_wing": d.MAV_TYPE_FIXED_WING, "generic": d.MAV_AUTOPILOT_GENERIC,
        "active": d.MAV_STATE_ACTIVE, "critical": d.MAV_STATE_CRITICAL,
        "standby": d.MAV_STATE_STANDBY, "emergency": d.MAV_STATE_EMERGENCY,
        "fix_3d": d.GPS_FIX_TYPE_3D_FIX, "no_fix": d.GPS_FIX_TYPE_NO_FIX,
        "sev_info": d.MAV_SEVERITY_INFO, "sev_error": d.MAV_SEVERITY_ERROR,
        "sev_warning": d.MAV_SEVERITY_WARNING, "sev_notice": d.MAV_SEVERITY_NOTICE,
    }


# ------------------------------------------------------------------------ mappings
# Out-of-range policy (docs/telemetry.md): float fields keep NaN, +-inf and values
# beyond float32 become +-FLOAT32_MAX; integer fields are rounded half up and clipped
# to their range, NaN -> the field's "unknown" value.

def _f32(x) -> np.ndarray:
    """float64 -> float32 field: NaN stays NaN, +-inf / beyond float32 -> +-FLOAT32_MAX."""
    return np.clip(np.asarray(x, dtype=np.float64), -FLOAT32_MAX, FLOAT32_MAX).astype(np.float32)


def _int(x, lo: int, hi: int, unknown: int = 0) -> np.ndarray:
    """Round half up to an integer, clipped to [lo, hi]; NaN -> unknown."""
    x = np.asarray(x, dtype=np.float64)
    r = np.clip(np.floor(x + 0.5), lo, hi)
    return np.where(np.isnan(x), unknown, r).astype(np.int64)


def _pwm(v, nan_in) -> np.ndarray | int:
    out = np.where(nan_in, 0, np.clip(np.floor(np.asarray(v) + 0.5), 1000, 2000)).astype(np.int64)
    return int(out) if out.ndim == 0 else out


def pwm_from_elevator(elevator_rad, limit_rad: float):
    """Elevator deflection -> PWM us: 1500 + 500 * delta / limit, clipped to
    [1000, 2000], rounded to the nearest us; positive delta (trailing edge down,
    the record's sign) -> above 1500. NaN -> 0 (output not driven). Scalars give an
    int, arrays an int array."""
    e = np.asarray(elevator_rad, dtype=np.float64)
    with np.errstate(invalid="ignore", over="ignore"):
        return _pwm(1500.0 + 500.0 * e / limit_rad, np.isnan(e))


def pwm_from_throttle(throttle):
    """Throttle 0..1 -> 1000..2000 us (clipped, nearest us). NaN -> 0."""
    u = np.asarray(throttle, dtype=np.float64)
    with np.errstate(invalid="ignore", over="ignore"):
        return _pwm(1000.0 + 1000.0 * u, np.isnan(u))


def _finite(x: float) -> bool:
    return x == x and x not in (math.inf, -math.inf)


# --------------------------------------------------------------------------- framing

def _crc_tables() -> tuple[np.ndarray, np.ndarray]:
    """CRC-16/MCRF4XX (reflected polynomial 0x8408, init 0xFFFF): the byte table T8
    (crc' = (crc >> 8) ^ T8[(crc ^ b) & 0xFF]) and the two-byte table T16
    (crc' = T16[crc ^ (b0 | b1 << 8)], the two byte steps composed)."""
    t8 = np.zeros(256, dtype=np.uint16)
    for i in range(256):
        c = i
        for _ in range(8):
            c = (c >> 1) ^ 0x8408 if c & 1 else c >> 1
        t8[i] = c
    x = np.arange(65536, dtype=np.uint32)
    a = t8[x & 0xFF].astype(np.uint32)
    t16 = ((a >> 8) ^ t8[((x >> 8) ^ a) & 0xFF]).astype(np.uint16)
    return t8, t16


_CRC_T8, _CRC_T16 = _crc_tables()


def _truncated_len(payload: np.ndarray) -> np.ndarray:
    """MAVLink 2 payload length: trailing zero bytes dropped, at least 1 byte."""
    nz = payload != 0
    last = payload.shape[1] - np.argmax(nz[:, ::-1], axis=1)
    return np.where(nz.any(axis=1), last, 1)


def _crc(data: np.ndarray, nbytes: np.ndarray) -> np.ndarray:
    """CRC-16/MCRF4XX of data[i, :nbytes[i]] for every row i, two bytes per step
    (data: uint8 (k, w), w even). Rows are processed longest first, so that the rows
    still running at byte 2j are a prefix: no masks."""
    order = np.argsort(-nbytes, kind="stable")
    nb = nbytes[order]
    d = data[order]
    words = d.view("<u2")
    crc = np.full(d.shape[0], 0xFFFF, dtype=np.uint16)
    neg = -nb                                  # ascending, for searchsorted
    for j in range(words.shape[1]):
        c2 = int(np.searchsorted(neg, -(2 * j + 2), side="right"))   # rows with >= 2j+2 bytes
        c1 = int(np.searchsorted(neg, -(2 * j + 1), side="right"))   # rows with >= 2j+1 bytes
        if c2:
            crc[:c2] = _CRC_T16[crc[:c2] ^ words[:c2, j]]
        if c1 > c2:                            # rows ending on the first byte of word j
            c = crc[c2:c1]
            crc[c2:c1] = _CRC_T8[(c ^ d[c2:c1, 2 * j]) & 0xFF] ^ (c >> 8)
        if c1 == 0:
            break
    out = np.empty_like(crc)
    out[order] = crc
    return out


def _frame(mt: _MsgType, payload: np.ndarray, seq: np.ndarray, ts_us: np.ndarray,
           sysid: int, compid: int) -> tuple[np.ndarray, np.ndarray]:
    """.tlog records of one message type: rows [uint64 BE timestamp | 0xFD len 0 0 seq
    sysid compid msgid(3) | payload[:len] | CRC lo hi | zero padding]; returns
    (rows uint8 (k, w), record length of each row)."""
    k, plen = payload.shape
    length = _truncated_len(payload)
    width = 20 + plen + (plen % 2)             # bytes 9.. (CRC input) in whole words
    pk = np.zeros((k, width), np.uint8)
    pk[:, :8] = ts_us.astype(">u8").view(np.uint8).reshape(k, 8)
    mid = mt.msgid
    pk[:, 8:18] = np.array([0xFD, 0, 0, 0, 0, sysid, compid, mid & 0xFF, (mid >> 8) & 0xFF,
                            (mid >> 16) & 0xFF], np.uint8)
    pk[:, 9] = length
    pk[:, 12] = seq
    pk[:, 18:18 + plen] = payload
    rows = np.arange(k)
    pk[rows, 18 + length] = mt.crc_extra      # CRC input: header after the magic,
    crc = _crc(pk[:, 9:width - 1], length + 10)  # payload, CRC extra
    pk[rows, 18 + length] = crc & 0xFF
    pk[rows, 19 + length] = crc >> 8
    return pk, 20 + length


class _Part:
    """Packets of one message type in a batch, with their sort keys.

    pos: tick index in the batch (the batch's final group: n_ticks); slot: the order
    within a tick; sub: the order within a slot; group: packets of one group share a
    base timestamp and are staggered by 4 us; base_us: the group's timestamp; pace_t:
    the sim time at which a stream sends it."""

    __slots__ = ("mt", "payload", "pos", "slot", "sub", "group", "base_us", "pace_t")

    def __init__(self, mt, payload, pos, slot, sub, group, base_us, pace_t):
        n = payload.shape[0]
        self.mt, self.payload = mt, payload
        self.pos, self.slot, self.sub, self.group = (np.broadcast_to(np.asarray(a, np.int64), (n,))
                                                     for a in (pos, slot, sub, group))
        self.base_us = np.broadcast_to(np.asarray(base_us, np.int64), (n,))
        self.pace_t = np.broadcast_to(np.asarray(pace_t, np.float64), (n,))


class _Packets:
    """Framed packets of one batch in sending order: `data` holds the .tlog records
    (uint64 BE timestamp + packet) back to back, `rec_len` the length of each."""

    def __init__(self, data: np.ndarray, rec_len: np.ndarray, ts_us: np.ndarray,
                 pace_t: np.ndarray):
        self.data, self.rec_len, self.ts_us, self.pace_t = data, rec_len, ts_us, pace_t

    def __len__(self) -> int:
        return len(self.rec_len)

    def tlog_bytes(self) -> memoryview:
        """The .tlog records of the batch (a view, no copy)."""
        return memoryview(self.data)

    def packets(self) -> list[bytes]:
        """The MAVLink packets alone (UDP datagrams)."""
        flat = self.data.tobytes()
        ends = np.cumsum(self.rec_len)
        starts = ends - self.rec_len + 8
        return [flat[a:b] for a, b in zip(starts.tolist(), ends.tolist())]


# --------------------------------------------------------------------------- events

@dataclass(frozen=True)
class _Event:
    t_s: float
    phase: str              # "on" or "off"
    target: str
    kind: str
    start_s: float
    end_s: float | None
    magnitude: Any
    order: int


def _ev_get(ev, name):
    if isinstance(ev, Mapping):
        return ev.get(name)
    return getattr(ev, name, None)


def _events_from(fault_events) -> list[_Event]:
    out: list[_Event] = []
    for i, ev in enumerate(fault_events or ()):
        start = _ev_get(ev, "start_s")
        if start is None or not _finite(float(start)):
            raise ValueError(f"fault_events[{i}].start_s: must be a finite number, got {start!r}")
        start = float(start)
        end = _ev_get(ev, "end_s")
        end = None if end is None else float(end)
        target = str(_ev_get(ev, "target") or "?")
        kind = str(_ev_get(ev, "kind") or "?")
        mag = _ev_get(ev, "magnitude")
        out.append(_Event(start, "on", target, kind, start, end, mag, 2 * i))
        if end is not None and _finite(end):
            out.append(_Event(end, "off", target, kind, start, end, mag, 2 * i + 1))
    out.sort(key=lambda e: (e.t_s, e.order))
    return out


def _fmt_num(v) -> str:
    if isinstance(v, bool) or v is None:
        return str(v)
    if _is_number(v) or isinstance(v, np.floating):
        return f"{float(v):.4g}"
    return str(v)


def _event_text(e: _Event) -> tuple[int, str]:
    c = _consts()
    if e.phase == "on":
        mag = "" if e.magnitude is None else f"={_fmt_num(e.magnitude)}"
        return c["sev_warning"], f"FAULT ON {e.target} {e.kind}{mag} t={e.t_s:.3f}s"
    return c["sev_notice"], f"FAULT OFF {e.target} {e.kind} t={e.t_s:.3f}s"


def _exit_text(status, t: float) -> tuple[int, str]:
    c = _consts()
    s = "unknown" if status is None else str(getattr(status, "value", status))
    sev = c["sev_info"] if s in _NORMAL_EXITS else c["sev_error"]
    return sev, f"EXIT {s} t={t:.3f}s"


def _text_bytes(text: str) -> bytes:
    return text.encode("ascii", "replace")[:STATUSTEXT_MAX]


# ------------------------------------------------------------------------ scheduling

def _fires(t, t_next, rates: np.ndarray) -> np.ndarray:
    """Whether the row at t is sent in each rate group: some tick k / rate lies in
    [t, t_next) (t_next NaN: the last row, whose ticks are those at or before t).
    Broadcasts t, t_next (shape (n,) or scalars) against rates (shape (g,)) -> (n, g).
    A rate of 0 never fires. The one scheduling rule of the three outputs."""
    t = np.asarray(t, dtype=np.float64)[..., None]
    t_next = np.asarray(t_next, dtype=np.float64)[..., None]
    h = np.ceil(t * rates - _TICK_TOL)
    h_next = np.where(np.isnan(t_next), np.floor(t * rates + _TICK_TOL) + 1.0,
                      np.ceil(t_next * rates - _TICK_TOL))
    return (h < h_next) & (rates > 0)


class _Scheduler:
    """Row-by-row form of `_fires` for the live sink: row i's groups are decided when
    row i+1 arrives (or at flush)."""

    def __init__(self, rates: Sequence[float]):
        self.rates = np.asarray(rates, dtype=np.float64)
        self._pending: tuple | None = None
        self._prev = None

    def push(self, t: float, row):
        out = None
        if self._pending is not None:
            pt, prow = self._pending
            if not t > pt:
                raise ValueError(f"t_s: rows must be strictly increasing in time "
                                 f"({t!r} after {pt!r})")
            flags = _fires(pt, t, self.rates)
            if flags.any():
                out = (pt, prow, self._prev, flags)
            self._prev = prow
        self._pending = (t, row)
        return out

    def flush(self):
        if self._pending is None:
            return None
        pt, prow = self._pending
        self._pending = None
        flags = _fires(pt, NAN, self.rates)
        out = (pt, prow, self._prev, flags) if flags.any() else None
        self._prev = prow
        return out


# ------------------------------------------------------------------------- encoder

_SLOTS = {"HEARTBEAT": 1, "SYS_STATUS": 2, "SYSTEM_TIME": 3, "STATUSTEXT": 4,
          **{n: 5 + i for i, n in enumerate(MESSAGE_GROUPS["fast"])}}
_SLOT_NAMED = 5 + len(MESSAGE_GROUPS["fast"])
_SLOT_FINAL_HB = _SLOTS["STATUSTEXT"] + 1     # the final group: exit text, HEARTBEAT


def _tick_group(pos):
    """Timestamp group of a tick's own messages (they share its base time)."""
    return pos * 4096 + 4095


def _event_group(pos, i: int):
    """Timestamp group of the i-th event text, alone at its own time (sub-keys 1..4094)."""
    return pos * 4096 + 1 + i % 4094


_MEAS_PREFIX = "meas_"   # ftcbed/flight/record.py measured_column


class _Columns:
    """Column access for the ticks of one rate group: cols[key][rows], gathered on
    first use (as float64); missing columns read as NaN."""

    def __init__(self, cols: Mapping[str, np.ndarray], rows: np.ndarray):
        self.cols, self.rows, self.n = cols, rows, rows.size
        self._cache: dict[str, np.ndarray] = {}

    def has(self, key: str) -> bool:
        return key in self.cols

    def _get(self, key: str) -> np.ndarray | None:
        a = self._cache.get(key)
        if a is None and key in self.cols:
            a = self._cache[key] = np.asarray(self.cols[key][self.rows], dtype=np.float64)
        return a

    def sensed(self, key: str) -> np.ndarray:
        """The measurement of `key` (column meas_<key>) where the record has one, else
        the column itself: what a ground station would receive."""
        m = _MEAS_PREFIX + key
        return self(m) if m in self.cols else self(key)

    def __call__(self, key: str, j: int | None = None) -> np.ndarray:
        a = self._get(key)
        if a is None:
            return np.full(self.n, NAN)
        if j is None:
            return a if a.ndim == 1 else np.full(self.n, NAN)
        return a[:, j] if a.ndim == 2 and a.shape[1] > j else np.full(self.n, NAN)


class _Encoder:
    """Turns batches of telemetry ticks into framed packets; keeps the state that runs
    across batches (MAVLink sequence number, last timestamp, pending events, counts)."""

    def __init__(self, config: TelemetryConfig, fault_events=(), reports: frozenset | None = None):
        if not isinstance(config, TelemetryConfig):
            raise TypeError(f"config: must be a TelemetryConfig, got {type(config).__name__}")
        self.config = config
        # the named values this stream may send, decided before the first tick from what
        # the law declares (reports: Diagnostics fields; None: every one)
        self.named = tuple((i, name, col, j) for i, (name, col, j) in enumerate(NAMED_VALUES)
                           if reports is None or _law_field(col) is None
                           or _law_field(col) in reports)
        self.rates = np.array([SLOW_RATE_HZ, config.rate_hz, config.named_value_rate_hz])
        self.start_us = config.start_time_unix_us
        self.events = _events_from(fault_events)
        self.next_event = 0
        self.seq = 0
        self.last_ts = -TIMESTAMP_STEP_US
        self.counts: dict[str, int] = {}
        self.t_first: float | None = None
        self.ticks_sent = 0
        lat0 = config.origin_lat_deg
        phi = math.radians(lat0)
        s2 = math.sin(phi) ** 2
        r_n = _WGS84_A * (1.0 - _WGS84_E2) / (1.0 - _WGS84_E2 * s2) ** 1.5  # meridian
        r_e = _WGS84_A / math.sqrt(1.0 - _WGS84_E2 * s2)                    # prime vertical
        self.deg_per_m_north = math.degrees(1.0 / r_n)
        self.deg_per_m_east = math.degrees(1.0 / (r_e * math.cos(phi)))
        self.elev_limit_rad = math.radians(config.elevator_limit_deg)
        # (start, end or inf, target) of events with an onset
        self.windows = [(e.start_s, e.end_s if e.end_s is not None else math.inf, e.target)
                        for e in self.events if e.phase == "on"]

    # ---- time
    def _us(self, t) -> np.ndarray:
        us = self.start_us + np.round(np.asarray(t, dtype=np.float64) * 1e6).astype(np.int64)
        return us - us % TIMESTAMP_STEP_US

    def _event_us(self, e: _Event) -> int:
        t_e = max(e.t_s, self.t_first if self.t_first is not None else e.t_s)
        return int(self._us(t_e))

    # ---- messages
    def _statustexts(self, items) -> list[_Part]:
        """items: (severity, text, pos, slot, sub, group, base_us, pace_t)."""
        if not items:
            return []
        mt = _msg_type("STATUSTEXT")
        a = np.zeros(len(items), mt.dtype)
        a["severity"] = [it[0] for it in items]
        a["text"] = [_text_bytes(it[1]) for it in items]
        cols = list(zip(*[it[2:] for it in items]))
        return [_Part(mt, a.view(np.uint8).reshape(len(items), -1), *map(np.array, cols))]

    def _part(self, name, n, fields, pos, slot, base_us, pace_t, sub=0, group=None):
        mt = _msg_type(name)
        a = np.zeros(n, mt.dtype)
        for k, v in fields.items():
            a[k] = v
        return _Part(mt, a.view(np.uint8).reshape(n, mt.dtype.itemsize), pos, slot, sub,
                     _tick_group(pos) if group is None else group, base_us, pace_t)

    def _lat_lon(self, c: _Columns):
        """(lat, lon, lat_ok): the record's own latitude/longitude, else the flat-earth
        position from north_m/east_m, else NaN; lat_ok: within [-90, 90] before clamping."""
        lat, lon = c("latitude_deg"), c("longitude_deg")
        own = np.isfinite(lat) & np.isfinite(lon) & ~((lat == 0.0) & (lon == 0.0))
        n, e = c("north_m"), c("east_m")
        flat = ~own & np.isfinite(n) & np.isfinite(e)
        lat = np.where(own, lat, np.where(flat, self.config.origin_lat_deg + n * self.deg_per_m_north, NAN))
        lon = np.where(own, lon, np.where(flat, self.config.origin_lon_deg + e * self.deg_per_m_east, NAN))
        # a diverged state: latitude clamped to the poles, longitude wrapped
        return np.clip(lat, -90.0, 90.0), (lon + 180.0) % 360.0 - 180.0, np.abs(lat) <= 90.0

    def _fix(self, c: _Columns, lat_ok: np.ndarray) -> np.ndarray:
        """A 3D GPS fix: latitude, longitude, altitude finite and sent as they are (not
        clamped to the pole or to the int32 millimetre range)."""
        alt = c.sensed("altitude_m")
        return lat_ok & np.isfinite(alt) & (np.abs(alt) * 1000.0 <= _I32)

    def _faulted(self, t: np.ndarray, c: _Columns):
        elev = np.zeros(t.shape, bool)
        thr = np.zeros(t.shape, bool)
        for start, end, target in self.windows:
            inside = (start <= t + 1e-9) & (t < end - 1e-9)
            if target == "throttle":
                thr |= inside
            else:
                elev |= inside
        eff, bias = c("fault_elevator_effectiveness"), c("fault_elevator_bias_rad")
        teff = c("fault_throttle_effectiveness")
        elev |= (~np.isnan(eff) & (eff != 1.0)) | (~np.isnan(bias) & (bias != 0.0))
        thr |= ~np.isnan(teff) & (teff != 1.0)
        return elev, thr

    def _tick_parts(self, t, pos, base, c: _Columns, prev_ne, which: str) -> list[_Part]:
        """Messages of one rate group for the ticks where it fires."""
        n = t.size
        if n == 0:
            return []
        k = _consts()
        boot_ms = _int(t * 1000.0, 0, _U32)
        boot_us = _int(t * 1e6, 0, 2 ** 53)
        parts: list[_Part] = []
        P = functools.partial
        if which == "slow":
            part = P(self._part, n=n, pos=pos, base_us=base, pace_t=t)
            elev_f, thr_f = self._faulted(t, c)
            state = np.where(elev_f | thr_f, k["critical"], k["active"])
            parts.append(part("HEARTBEAT", fields={
                "type": k["fixed_wing"], "autopilot": k["generic"], "base_mode": k["mode_flying"],
                "system_status": state, "mavlink_version": 3}, slot=_SLOTS["HEARTBEAT"]))
            _, _, lat_ok = self._lat_lon(c)
            health = np.full(n, k["sensors"], dtype=np.int64)
            health &= ~np.where(elev_f, k["elevator_bit"], 0)
            health &= ~np.where(thr_f, k["throttle_bit"], 0)
            health &= ~np.where(self._fix(c, lat_ok), 0, k["gps_bit"])
            att_bad = ~(np.isfinite(c("phi_rad")) & np.isfinite(c("theta_rad"))
                        & np.isfinite(c("psi_rad")))
            health &= ~np.where(att_bad, k["ahrs_bit"], 0)
            parts.append(part("SYS_STATUS", fields={
                "onboard_control_sensors_present": k["sensors"],
                "onboard_control_sensors_enabled": k["sensors"],
                "onboard_control_sensors_health": health,
                "voltage_battery": _U16, "current_battery": -1, "battery_remaining": -1},
                slot=_SLOTS["SYS_STATUS"]))
            parts.append(part("SYSTEM_TIME", fields={
                "time_unix_usec": self.start_us + np.round(t * 1e6).astype(np.int64),
                "time_boot_ms": boot_ms}, slot=_SLOTS["SYSTEM_TIME"]))
            return parts

        if which == "named":
            names, values, slots = [], [], []
            for i, name, col, j in self.named:
                if not col:  # e1
                    if not (c.has("gamma_rad") and c.has("gamma_ref_rad")):
                        continue
                    v = c.sensed("gamma_rad") - c("gamma_ref_rad")
                elif not c.has(col):
                    continue
                else:
                    v = c(col, j) if j is not None else c.sensed(col)
                names.append(name.encode("ascii"))
                values.append(v)
                slots.append(_SLOT_NAMED + i)
            for i, (name, col) in enumerate(TRUTH_NAMED_VALUES):
                if c.has(_MEAS_PREFIX + col) and c.has(col):
                    names.append(name.encode("ascii"))
                    values.append(c(col))
                    slots.append(_SLOT_NAMED + len(NAMED_VALUES) + i)
            if not names:
                return []
            m = len(names)     # tick-major: all names of a tick together
            def rep(a):
                return np.repeat(a, m)
            return [self._part("NAMED_VALUE_FLOAT", n * m, {
                "time_boot_ms": rep(boot_ms), "value": _f32(np.stack(values, axis=1).ravel()),
                "name": np.tile(np.array(names, dtype="S10"), n)},
                pos=rep(pos), slot=np.tile(slots, n), base_us=rep(base), pace_t=rep(t))]

        # fast group
        part = P(self._part, n=n, pos=pos, base_us=base, pace_t=t)
        phi, theta, psi = c("phi_rad"), c.sensed("theta_rad"), c("psi_rad")
        p, q, r = c("p_rad_s"), c.sensed("q_rad_s"), c("r_rad_s")
        parts.append(part("ATTITUDE", fields={
            "time_boot_ms": boot_ms, "roll": _f32(phi), "pitch": _f32(theta), "yaw": _f32(psi),
            "rollspeed": _f32(p), "pitchspeed": _f32(q), "yawspeed": _f32(r)},
            slot=_SLOTS["ATTITUDE"]))

        lat, lon, lat_ok = self._lat_lon(c)
        alt, gs, climb = c.sensed("altitude_m"), c("groundspeed_mps"), c("climb_rate_mps")
        dn, de = c("north_m") - prev_ne[:, 0], c("east_m") - prev_ne[:, 1]
        moved = np.isfinite(dn) & np.isfinite(de) & ((dn * dn + de * de) > 1e-18)
        course = np.where(moved, np.arctan2(de, dn), psi)
        ok = np.isfinite(course) & np.isfinite(gs)
        vx = np.where(ok, gs * np.cos(course) * 100.0, NAN)
        vy = np.where(ok, gs * np.sin(course) * 100.0, NAN)
        hdg_deg = np.where(np.isfinite(psi), np.degrees(psi) % 360.0, NAN)
        hdg_ok = ~np.isnan(hdg_deg)
        lat_e7, lon_e7 = _int(lat * 1e7, -_I32, _I32), _int(lon * 1e7, -_I32, _I32)
        alt_mm = _int(alt * 1000.0, -_I32, _I32)
        parts.append(part("GLOBAL_POSITION_INT", fields={
            "time_boot_ms": boot_ms, "lat": lat_e7, "lon": lon_e7, "alt": alt_mm,
            "relative_alt": _int((alt - self.config.origin_alt_m) * 1000.0, -_I32, _I32),
            "vx": _int(vx, -_I16, _I16), "vy": _int(vy, -_I16, _I16),
            "vz": _int(-climb * 100.0, -_I16, _I16),
            "hdg": np.where(hdg_ok, _int(hdg_deg * 100.0, 0, 36000) % 36000, _U16)},
            slot=_SLOTS["GLOBAL_POSITION_INT"]))

        fix = self._fix(c, lat_ok)
        cog_deg = np.where(np.isfinite(course), np.degrees(course) % 360.0, NAN)
        parts.append(part("GPS_RAW_INT", fields={
            "time_usec": boot_us, "lat": np.where(fix, lat_e7, 0), "lon": np.where(fix, lon_e7, 0),
            "alt": np.where(fix, alt_mm, 0), "eph": _U16, "epv": _U16,
            "vel": _int(gs * 100.0, 0, _U16 - 1, unknown=_U16),
            "cog": np.where(np.isnan(cog_deg), _U16, _int(cog_deg * 100.0, 0, 36000) % 36000),
            "fix_type": np.where(fix, k["fix_3d"], k["no_fix"]),
            "satellites_visible": np.where(fix, GPS_SATELLITES, 0)}, slot=_SLOTS["GPS_RAW_INT"]))

        thr = c("throttle")
        thr = np.where(np.isnan(thr), c("throttle_cmd"), thr)
        parts.append(part("VFR_HUD", fields={
            "airspeed": _f32(c.sensed("airspeed_mps")), "groundspeed": _f32(gs), "alt": _f32(alt),
            "climb": _f32(climb), "heading": np.where(hdg_ok, _int(hdg_deg, 0, 360) % 360, 0),
            "throttle": _int(thr * 100.0, 0, 100)}, slot=_SLOTS["VFR_HUD"]))

        # ArduPilot plane channel order: 1 aileron, 2 elevator, 3 throttle, 4 rudder. The
        # lateral channels: the law's command where it flies them, else the surface the
        # plant's own hold moved (record columns aileron_cmd_rad / aileron_rad, ...), scaled
        # by the elevator's travel (the Aerosonde's surfaces all travel +-25 deg); 0 (not
        # driven) where the record has neither
        lateral = {}
        for ch, name in (("servo1_raw", "aileron"), ("servo4_raw", "rudder")):
            u = c(f"{name}_cmd_rad")
            lateral[ch] = pwm_from_elevator(np.where(np.isnan(u), c(f"{name}_rad"), u),
                                            self.elev_limit_rad)
        # a twin's engines (record columns engine<i>_throttle_cmd): servo5.. servo8, engine
        # 0 first (ArduPilot's throttle left / right are assigned to channels by the user)
        for i in range(4):
            if c.has(f"engine{i}_throttle_cmd"):
                lateral[f"servo{5 + i}_raw"] = pwm_from_throttle(c(f"engine{i}_throttle_cmd"))
        parts.append(part("SERVO_OUTPUT_RAW", fields={
            "time_usec": boot_us & _U32, **lateral,
            "servo2_raw": pwm_from_elevator(c("elevator_cmd_rad"), self.elev_limit_rad),
            "servo3_raw": pwm_from_throttle(c("throttle_cmd"))}, slot=_SLOTS["SERVO_OUTPUT_RAW"]))

        acc = [c("accel_body_mps2", j) for j in range(3)]
        parts.append(part("HIGHRES_IMU", fields={
            "time_usec": boot_us, "xacc": _f32(acc[0]), "yacc": _f32(acc[1]), "zacc": _f32(acc[2]),
            "xgyro": _f32(p), "ygyro": _f32(q), "zgyro": _f32(r),
            "xmag": NAN, "ymag": NAN, "zmag": NAN, "abs_pressure": NAN, "diff_pressure": NAN,
            "pressure_alt": _f32(alt), "temperature": NAN,
            "fields_updated": k["highres_fields"]}, slot=_SLOTS["HIGHRES_IMU"]))

        wn, we, wd = (c("wind_ned_mps", j) for j in range(3))
        speed = np.hypot(wn, we)
        direction = np.where(speed > 1e-9, np.degrees(np.arctan2(-we, -wn)) % 360.0,
                             np.where(np.isnan(speed), NAN, 0.0))
        # WIND only, not also WIND_COV: QGroundControl shows both in one wind display but
        # derives WIND_COV's direction as atan2(wind_y, wind_x) (where the wind blows TO),
        # opposite to WIND's: sending both would flip its display by 180 deg every tick.
        parts.append(part("WIND", fields={"direction": _f32(direction), "speed": _f32(speed),
                                          "speed_z": _f32(wd)}, slot=_SLOTS["WIND"]))
        return parts

    def encode(self, t: np.ndarray, flags: np.ndarray, cols: Mapping[str, np.ndarray],
               rows: np.ndarray, prev_ne: np.ndarray, final: tuple | None = None) -> _Packets:
        """Packets of a batch of ticks: t (n,) strictly increasing, flags (n, 3) (slow,
        fast, named), cols[key][rows[i]]: the record row of tick i, prev_ne (n, 2):
        north_m, east_m of the row before each tick's row (NaN: none). The events due
        by the last tick go out with it; final = (t_end, exit_status) adds the events
        due by t_end, the exit STATUSTEXT and the final HEARTBEAT."""
        t = np.asarray(t, dtype=np.float64)
        n = t.size
        base = self._us(t)
        parts: list[_Part] = []
        with np.errstate(all="ignore"):
            for g, which in enumerate(("slow", "fast", "named")):
                sel = np.flatnonzero(flags[:, g]) if n else np.zeros(0, np.int64)
                if sel.size:
                    parts += self._tick_parts(t[sel], sel, base[sel], _Columns(cols, rows[sel]),
                                              prev_ne[sel], which)
        texts = []
        evs = self.events
        while self.next_event < len(evs):      # events due by a tick of this batch
            e = evs[self.next_event]
            p = int(np.searchsorted(t + 1e-9, e.t_s, side="left")) if n else 0
            if p >= n:
                break
            self.next_event += 1
            e_us = self._event_us(e)
            if e_us < base[p]:                 # before the tick: at its own time
                texts.append((*_event_text(e), p, 0, self.next_event,
                              _event_group(p, self.next_event), e_us, t[p]))
            else:                              # with the tick, after its slow messages
                texts.append((*_event_text(e), p, _SLOTS["STATUSTEXT"], self.next_event,
                              _tick_group(p), base[p], t[p]))
        self.ticks_sent += n
        if final is not None:
            t_end, status = final
            end_us = int(self._us(t_end))
            while self.next_event < len(evs) and evs[self.next_event].t_s <= t_end + 1e-9:
                e = evs[self.next_event]
                self.next_event += 1
                texts.append((*_event_text(e), n, 0, self.next_event,
                              _event_group(n, self.next_event), self._event_us(e), t_end))
            c = _consts()
            sev, text = _exit_text(status, t_end)
            texts.append((sev, text, n, _SLOTS["STATUSTEXT"], 0, _tick_group(n), end_us, t_end))
            state = c["standby"] if sev == c["sev_info"] else c["emergency"]
            hb = {"type": c["fixed_wing"], "autopilot": c["generic"], "base_mode": c["mode_ended"],
                  "system_status": state, "mavlink_version": 3}
            parts.append(self._part("HEARTBEAT", 1, hb, n, _SLOT_FINAL_HB, end_us, t_end))
            if self.ticks_sent == 0:           # nothing flew: announce the vehicle first
                parts.append(self._part("HEARTBEAT", 1, hb, n, 0, end_us, t_end, sub=0,
                                        group=n * 4096))   # a group of its own (sub-key 0)
        parts += self._statustexts(texts)
        return self._assemble(parts)

    def _assemble(self, parts: list[_Part]) -> _Packets:
        if not parts:
            return _Packets(np.zeros(0, np.uint8), np.zeros(0, np.int64),
                            np.zeros(0, np.int64), np.zeros(0))
        def cat(name):
            return np.concatenate([getattr(pt, name) for pt in parts])
        pos, slot, sub, group = cat("pos"), cat("slot"), cat("sub"), cat("group")
        order = np.lexsort((sub, slot, pos))
        m = order.size
        rank = np.empty(m, np.int64)
        rank[order] = np.arange(m)
        # timestamps: a group's first packet at max(base, previous + 4 us), then +4 us each
        g_sorted, b_sorted = group[order], cat("base_us")[order]
        first = np.ones(m, bool)
        first[1:] = g_sorted[1:] != g_sorted[:-1]
        step = TIMESTAMP_STEP_US * np.arange(m, dtype=np.int64)
        v = np.where(first, b_sorted - step, np.iinfo(np.int64).min // 2)
        v[0] = max(v[0], self.last_ts + TIMESTAMP_STEP_US)
        ts = np.maximum.accumulate(v) + step
        self.last_ts = int(ts[-1])
        seq = (self.seq + rank) % 256         # in concatenation order
        self.seq = (self.seq + m) % 256
        ts_cat = ts[rank]
        width = 21 + max(pt.payload.shape[1] for pt in parts)
        rows = np.zeros((m, width), np.uint8)   # sending order, padded
        rec_len = np.empty(m, np.int64)
        offset = 0
        for pt in parts:
            k = pt.payload.shape[0]
            sl = slice(offset, offset + k)
            offset += k
            pk, n = _frame(pt.mt, pt.payload, seq[sl], ts_cat[sl], self.config.system_id,
                           self.config.component_id)
            r = rank[sl]
            rows[r, :pk.shape[1]] = pk
            rec_len[r] = n
            self.counts[pt.mt.name] = self.counts.get(pt.mt.name, 0) + k
        data = rows[np.arange(width) < rec_len[:, None]]
        return _Packets(data, rec_len, ts, cat("pace_t")[order])


# ------------------------------------------------------------------------- records

def _columns(record: Mapping[str, np.ndarray]) -> tuple[dict, np.ndarray]:
    """The numeric columns of a record, checked ({name: array, or None for a column of a
    record on disk, read a chunk of rows at a time}), and its t_s."""
    if "t_s" not in record:
        raise ValueError("record: t_s is missing")
    t = np.asarray(record["t_s"], dtype=float)
    if t.ndim != 1:
        raise ValueError(f"record: t_s must be a 1-D array, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("record: t_s has non-finite values")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        raise ValueError("record: t_s must be strictly increasing")
    n = t.size
    on_disk = bool(getattr(record, "on_disk", False))
    cols: dict[str, np.ndarray | None] = {}
    for k in record:
        if k == "meta":
            continue
        if on_disk:                        # float64 columns: checked by their shape alone
            a, shape = None, record.shape_of(k)
        else:
            a = np.asarray(record[k])
            if a.dtype.kind not in "fiub":
                continue
            shape = a.shape
        if len(shape) not in (1, 2):
            continue
        if shape[0] != n:
            raise ValueError(f"record: {k} has {shape[0]} rows, t_s has {n}")
        cols[k] = a
    return cols, t


def _record_batches(record, meta, encoder: _Encoder) -> Iterator[_Packets]:
    """Encode a whole record in chunks of ticks (bounded memory: a record on disk is read
    a chunk of rows at a time), then the exit."""
    cols, t = _columns(record)
    meta = meta or {}
    n = t.size
    if n:
        encoder.t_first = float(t[0])
        t_next = np.append(t[1:], NAN)
        # elementwise, so in blocks of rows: no (rows x rate groups) float temporaries
        flags = np.empty((n, np.size(encoder.rates)), bool)
        for a in range(0, n, _FIRES_BLOCK):
            flags[a:a + _FIRES_BLOCK] = _fires(t[a:a + _FIRES_BLOCK],
                                               t_next[a:a + _FIRES_BLOCK], encoder.rates)
        rows = np.flatnonzero(flags.any(axis=1))
        for a in range(0, rows.size, _CHUNK_TICKS):
            sel = rows[a:a + _CHUNK_TICKS]
            # the rows this chunk reads: its ticks' and the one before the first
            lo, hi = max(int(sel[0]) - 1, 0), int(sel[-1]) + 1
            chunk = {k: v[lo:hi] if v is not None else read_rows(record, k, lo, hi)
                     for k, v in cols.items()}
            local = sel - lo
            prev = local - 1
            prev_ne = np.full((sel.size, 2), NAN)
            has_prev = sel >= 1
            for j, col in enumerate((chunk.get("north_m"), chunk.get("east_m"))):
                if col is not None and col.ndim == 1:
                    prev_ne[has_prev, j] = col[prev[has_prev]]
            yield encoder.encode(t[sel], flags[sel], chunk, local, prev_ne)
    t_end = float(t[-1]) if n else 0.0
    exit_time = meta.get("exit_time_s")
    if exit_time is not None and _finite(float(exit_time)):
        t_end = max(float(exit_time), float(t[0]) if n else 0.0)
    yield encoder.encode(np.zeros(0), np.zeros((0, 3), bool), {}, np.zeros(0, np.int64),
                         np.zeros((0, 2)), final=(t_end, meta.get("exit_status")))


class _AtomicFile:
    """A file written into a temporary sibling, renamed over `path` on success, removed
    on any failure (no orphan .tmp). Mode 0666 minus the umask, like open()."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.tmp = self.path.with_name(f".{self.path.name}.{secrets.token_hex(4)}.tmp")

    def __enter__(self):
        fd = os.open(self.tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        self.f = os.fdopen(fd, "wb")
        return self.f

    def __exit__(self, exc_type, exc, tb):
        try:
            self.f.close()
            if exc_type is None:
                os.replace(self.tmp, self.path)
        finally:
            if os.path.lexists(self.tmp):
                os.unlink(self.tmp)
        return False


# ------------------------------------------------------------------------- streams

class _Pacer:
    """Sleeps so that sim time t goes out at wall time w0 + (t - t0) / speedup."""

    def __init__(self, speedup: float, clock: Callable[[], float], sleep: Callable[[float], Any]):
        self.speedup = speedup
        self.clock = clock
        self.sleep = sleep
        self._t0: float | None = None
        self._w0 = 0.0

    def start(self, t: float) -> None:
        if self._t0 is None:
            self._t0 = t
            self._w0 = self.clock()

    def wait(self, t: float) -> None:
        self.start(t)
        if self.speedup == math.inf:
            return
        delay = self._w0 + (t - self._t0) / self.speedup - self.clock()
        if delay > 0:
            self.sleep(delay)


class _UdpSink:
    """One datagram per packet to one fixed address."""

    def __init__(self, url: str):
        family, self.addr = parse_udpout_url(url, resolve=True)
        self.sock = socket.socket(family, socket.SOCK_DGRAM)
        self.dropped = 0

    def send_paced(self, pk: _Packets, pacer: _Pacer) -> None:
        last = None
        for packet, t in zip(pk.packets(), pk.pace_t.tolist()):
            if t != last:
                pacer.wait(t)
                last = t
            try:
                self.sock.sendto(packet, self.addr)
            except ConnectionRefusedError:  # nobody listening (yet): UDP, keep going
                self.dropped += 1

    def close(self) -> None:
        self.sock.close()


# ------------------------------------------------------------------------- public

def write_tlog(record: Mapping[str, np.ndarray], meta: dict, path, config: TelemetryConfig
               ) -> dict[str, int]:
    """Write the record as a MAVLink 2 .tlog at `path`; message counts per type.

    meta: the record's meta (fault_events, exit_status, exit_time_s are used).
    Encoded and written in chunks of ticks (memory bounded by the chunk, not the
    record), into a temporary file beside `path`, renamed over it at the end; on any
    error the temporary file is removed and `path` is left as it was. A zero-row
    record gives a valid log: HEARTBEAT, the exit STATUSTEXT, HEARTBEAT.
    """
    encoder = _Encoder(config, (meta or {}).get("fault_events") or (), law_reports(meta))
    _columns(record)                       # bad records raise before any file exists
    with _AtomicFile(Path(path)) as f:
        for pk in _record_batches(record, meta, encoder):
            f.write(pk.tlog_bytes())
    return dict(sorted(encoder.counts.items()))


def _check_speedup(speedup) -> float:
    if not _is_number(speedup) and not isinstance(speedup, np.floating):
        raise ValueError(f"speedup: must be a number, got {speedup!r}")
    s = float(speedup)
    if not s > 0.0:
        raise ValueError(f"speedup: must be > 0, got {speedup!r}")
    return s


def stream_mavlink(record: Mapping[str, np.ndarray], meta: dict, url: str,
                   config: TelemetryConfig, speedup: float = 1.0,
                   clock: Callable[[], float] = time.monotonic,
                   sleep: Callable[[float], Any] = time.sleep) -> dict[str, int]:
    """Replay a record over UDP (`udpout:HOST:PORT`) at real time / speedup
    (speedup=math.inf: as fast as possible). Returns message counts per type."""
    speedup = _check_speedup(speedup)
    encoder = _Encoder(config, (meta or {}).get("fault_events") or (), law_reports(meta))
    sink = _UdpSink(url)
    pacer = _Pacer(speedup, clock, sleep)
    try:
        for pk in _record_batches(record, meta, encoder):
            sink.send_paced(pk, pacer)
    finally:
        sink.close()
    return dict(sorted(encoder.counts.items()))


def _freeze_row(row: Mapping) -> dict:
    """A copy of a live row: numbers as floats, vectors as tuples of floats (the caller
    may reuse its arrays); other values (strings, None, bools) are dropped."""
    out = {}
    for k, v in row.items():
        tp = type(v)
        if tp is float or tp is np.float64:
            out[k] = float(v)
        elif tp is np.ndarray:
            out[k] = float(v) if v.ndim == 0 else tuple(v.astype(np.float64).tolist())
        elif tp is bool or tp is np.bool_:
            continue
        elif isinstance(v, (int, float, np.number)):
            out[k] = float(v)
        elif isinstance(v, (list, tuple)):
            out[k] = tuple(float(x) for x in v)
    return out


class LiveMavlinkSink:
    """Live MAVLink during a run: call `send_tick(row)` every control tick, then
    `close(exit_status, exit_time_s)`.

    row: a record row as a dict (same keys as the record; vector columns as
    sequences or arrays; `t_s` required, strictly increasing). Messages go out
    paced by the rows' t_s at real time / speedup: send_tick sleeps when the run is
    ahead of the wall clock. Decided ticks are encoded in batches: a batch is sent when
    its ticks span LIVE_BATCH_WALL_S x speedup of sim time (a run ahead of the clock),
    or LIVE_BATCH_WALL_S of wall time has passed since its first tick (a run behind
    it), or it holds _LIVE_BATCH_MAX ticks; so the run computes at most one batch ahead
    of what has been sent, every packet still leaves at its own paced time, and a slow
    run sends bursts of at most ~LIVE_BATCH_WALL_S of its output. The columns of a
    batch are those of its first row.
    fault_events: the scenario's events ({target, kind, start_s, end_s, magnitude}
    mappings or objects with those attributes) for the STATUSTEXT announcements.
    meta: alternatively a meta-like dict; its "fault_events" are used when
    fault_events is not given, and its "exit_status" / "exit_time_s", read at
    close() time, when close() gets none.
    reports: the Diagnostics fields the law declares it reports (the registry entry's
    `diagnostics`, as the record's meta `controller_diagnostics`): the law's named values
    sent are those, as in the run's .tlog; None: meta's "controller_diagnostics", else all.
    """

    def __init__(self, url: str, config: TelemetryConfig, speedup: float = 1.0, *,
                 fault_events=None, meta: Mapping | None = None,
                 reports: frozenset | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], Any] = time.sleep):
        speedup = _check_speedup(speedup)
        if not isinstance(config, TelemetryConfig):
            raise TypeError(f"config: must be a TelemetryConfig, got {type(config).__name__}")
        self._meta = meta
        if fault_events is None:
            fault_events = (meta or {}).get("fault_events") or ()
        if reports is None:
            reports = law_reports(meta)
        self._encoder = _Encoder(config, fault_events,
                                 None if reports is None else frozenset(reports))
        self._sink = _UdpSink(url)
        self._pacer = _Pacer(speedup, clock, sleep)
        self._sched = _Scheduler(self._encoder.rates)
        self._batch_span_s = LIVE_BATCH_WALL_S * speedup
        self._clock = clock
        self._batch_wall0 = 0.0
        self._ticks: list = []
        self._t_last = None
        self.counts: dict[str, int] = {}
        self.closed = False

    def _send(self, final=None) -> None:
        ticks, self._ticks = self._ticks, []
        n = len(ticks)
        cols: dict[str, np.ndarray] = {}
        if n:
            for k, v0 in ticks[0][1].items():
                fill = tuple([NAN] * len(v0)) if isinstance(v0, tuple) else NAN
                cols[k] = np.array([tk[1].get(k, fill) for tk in ticks], dtype=np.float64)
        prev_ne = np.array([(prev.get("north_m", NAN), prev.get("east_m", NAN))
                            if prev is not None else (NAN, NAN) for _, _, prev, _ in ticks],
                           dtype=np.float64).reshape(n, 2)
        t = np.array([tk[0] for tk in ticks], dtype=np.float64)
        flags = np.array([tk[3] for tk in ticks], dtype=bool).reshape(n, 3)
        pk = self._encoder.encode(t, flags, cols, np.arange(n), prev_ne, final=final)
        self._sink.send_paced(pk, self._pacer)

    def send_tick(self, row: Mapping[str, Any]) -> None:
        if self.closed:
            raise RuntimeError("LiveMavlinkSink: send_tick after close")
        frozen = _freeze_row(row)
        if "t_s" not in frozen:
            raise ValueError("row: t_s is missing")
        t = frozen["t_s"]
        if not _finite(t):
            raise ValueError(f"t_s: must be finite, got {t!r}")
        if self._encoder.t_first is None:
            self._encoder.t_first = t
            self._pacer.start(t)
        tick = self._sched.push(t, frozen)
        self._t_last = t
        if tick is not None:
            if not self._ticks:
                self._batch_wall0 = self._clock()
            self._ticks.append(tick)
            if (tick[0] - self._ticks[0][0] >= self._batch_span_s        # ahead of the clock
                    or self._clock() - self._batch_wall0 >= LIVE_BATCH_WALL_S   # behind it
                    or len(self._ticks) >= _LIVE_BATCH_MAX):
                self._send()

    def close(self, exit_status=None, exit_time_s=None) -> dict[str, int]:
        """Send the last row, the exit STATUSTEXT and a final HEARTBEAT; close the
        socket. Returns message counts per type. Idempotent."""
        if not self.closed:
            if self._meta is not None:
                if exit_status is None:
                    exit_status = self._meta.get("exit_status")
                if exit_time_s is None:
                    exit_time_s = self._meta.get("exit_time_s")
            try:
                tick = self._sched.flush()
                if tick is not None:
                    self._ticks.append(tick)
                t_first = self._encoder.t_first
                t_end = self._t_last if self._t_last is not None else 0.0
                if exit_time_s is not None and _finite(float(exit_time_s)):
                    t_end = max(float(exit_time_s), t_first if t_first is not None else 0.0)
                self._send(final=(t_end, exit_status))
            finally:
                self.closed = True
                self._sink.close()
                self.counts = dict(sorted(self._encoder.counts.items()))
        return self.counts

    def __enter__(self) -> "LiveMavlinkSink":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close("exception" if exc_type is not None else None)


# ---------------------------------------------------------------------------- urls

_HOSTNAME = re.compile(r"(?=.{1,253}$)[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?"
                       r"(?:\.[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?)*")


def parse_udpout_url(url: str, resolve: bool = False):
    """Validate `udpout:HOST:PORT` (HOST: IPv4, [IPv6] or a host name; unicast only;
    PORT 1-65535). Returns (host, port); with resolve=True, (family, sockaddr) of the
    one address the packets will go to. ValueError("url: ...") otherwise."""
    if not isinstance(url, str):
        raise ValueError(f"url: must be a string like udpout:127.0.0.1:14550, got {url!r}")
    m = re.fullmatch(r"udpout:(\[[^\]\s]+\]|[^:\[\]\s]+):([0-9]{1,5})", url)
    if m is None:
        raise ValueError(f"url: {url!r} is not udpout:HOST:PORT (e.g. udpout:127.0.0.1:14550)")
    host, port = m.group(1), int(m.group(2))
    if not 1 <= port <= 65535:
        raise ValueError(f"url: port {port} is not in 1-65535")
    ip = None
    if host.startswith("["):
        try:
            ip = ipaddress.IPv6Address(host[1:-1])
        except ValueError:
            raise ValueError(f"url: {host} is not an IPv6 address") from None
        host = host[1:-1]
    else:
        try:
            ip = ipaddress.IPv4Address(host)
        except ValueError:
            if re.fullmatch(r"[0-9.]+", host) or not _HOSTNAME.fullmatch(host):
                raise ValueError(f"url: {host!r} is not an IPv4 address or host name") from None
    if ip is not None:
        if ip.is_multicast or ip.is_unspecified or (
                isinstance(ip, ipaddress.IPv4Address) and ip == ipaddress.IPv4Address("255.255.255.255")):
            raise ValueError(f"url: {host} is not a unicast address")
    if not resolve:
        return host, port
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_DGRAM)
    except socket.gaierror as e:
        raise ValueError(f"url: cannot resolve {host!r}: {e}") from None
    infos.sort(key=lambda info: info[0] != socket.AF_INET)  # IPv4 first (GCSs listen there)
    family, _, _, _, sockaddr = infos[0]
    addr = ipaddress.ip_address(sockaddr[0].split("%")[0])
    if addr.is_multicast or addr.is_unspecified:
        raise ValueError(f"url: {host} resolves to {sockaddr[0]}, not a unicast address")
    return family, sockaddr
