"""`ftcbed export` and the .tlog and live stream of real runs: what a ground station reads
back matches the record; export never writes onto its input or over a file without
--force, writes atomically, and reports non-records clearly; the named-value rate option;
a diverging run streams to its end."""
from __future__ import annotations

import errno
import math
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as apm

import ftcbed.outputs.telemetry as telemetry
from ftcbed.cli.main import main
from ftcbed.flight.record import load_record
from ftcbed.outputs.telemetry import MESSAGE_GROUPS, NAMED_VALUES, TelemetryConfig, write_tlog
from tlog_reader import read_tlog  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DOUBLET = ROOT / "scenarios" / "doublet-ideal.yaml"        # the ideal plant
DURATION_S = 5.0


def by_type(msgs, name):
    return [m for m in msgs if m.get_type() == name]


def row_of(t_s: np.ndarray, msgs) -> np.ndarray:
    """Record row of each message, from its time_boot_ms / time_usec (the row's t_s)."""
    t = np.array([m.time_boot_ms / 1e3 if hasattr(m, "time_boot_ms") else m.time_usec / 1e6
                  for m in msgs])
    i = np.searchsorted(t_s, t - 5e-4)
    assert np.all(np.abs(t_s[i] - t) <= 5e-4)
    return i


def counts_of(msgs) -> dict:
    c: dict[str, int] = {}
    for m in msgs:
        c[m.get_type()] = c.get(m.get_type(), 0) + 1
    return c


def err_of(capsys) -> str:
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err + cap.out
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ftcbed: error:"), cap.err
    return lines[0]


@pytest.fixture(scope="module")
def run5(tmp_path_factory):
    """`ftcbed run doublet-ideal.yaml --set duration_s=5` (a 3 deg doublet at 3 s)."""
    out = tmp_path_factory.mktemp("run") / "d5"
    rc = main(["run", str(DOUBLET), "--out", str(out), "--no-figures",
               "--set", f"duration_s={DURATION_S}", "--set", "faults=[]"])
    assert rc == 0
    arrays, meta = load_record(out / "record.npz")
    return {"out": out, "arrays": arrays, "meta": meta,
            "msgs": read_tlog(out / "telemetry.tlog")}


# ------------------------------------------------------------- a real run, read back

def test_run_tlog_attitude_and_gps_match_the_record(run5):
    a, msgs = run5["arrays"], run5["msgs"]
    t = a["t_s"]
    att = by_type(msgs, "ATTITUDE")
    i = row_of(t, att)
    # ATTITUDE.pitch is theta_rad to float32, exactly (the doublet moves theta by ~3 deg)
    assert np.ptp(a["theta_rad"][i]) > math.radians(2.0)
    assert np.array_equal(np.array([m.pitch for m in att], dtype=np.float32),
                          a["theta_rad"][i].astype(np.float32))
    assert np.array_equal(np.array([m.pitchspeed for m in att], dtype=np.float32),
                          a["q_rad_s"][i].astype(np.float32))
    # GPS_RAW_INT lat/lon: the record's degrees in 1e-7 deg, rounded (<= 0.5e-7 deg)
    gps = by_type(msgs, "GPS_RAW_INT")
    i = row_of(t, gps)
    lat = np.array([m.lat for m in gps]) / 1e7
    lon = np.array([m.lon for m in gps]) / 1e7
    assert np.max(np.abs(lat - a["latitude_deg"][i])) <= 0.5e-7 + 1e-12
    assert np.max(np.abs(lon - a["longitude_deg"][i])) <= 0.5e-7 + 1e-12
    assert np.ptp(a["latitude_deg"][i]) > 1e-4                   # it moved ~125 m north
    alt_mm = np.array([m.alt for m in gps])
    assert np.max(np.abs(alt_mm / 1e3 - a["altitude_m"][i])) <= 0.5e-3 + 1e-9
    assert {m.fix_type for m in gps} == {apm.GPS_FIX_TYPE_3D_FIX}
    assert {m.satellites_visible for m in gps} == {telemetry.GPS_SATELLITES}
    vel = np.array([m.vel for m in gps]) / 100.0                 # cm/s, <= 0.5 cm/s
    assert np.max(np.abs(vel - a["groundspeed_mps"][i])) <= 0.005 + 1e-9
    # the ground station's view of health: every sensor present, enabled and healthy
    for m in by_type(msgs, "SYS_STATUS"):
        assert m.onboard_control_sensors_health == m.onboard_control_sensors_present != 0
        assert (m.voltage_battery, m.current_battery, m.battery_remaining) == (65535, -1, -1)


def test_run_tlog_counts_follow_the_configured_rates(run5):
    """5 s: floor(T r) + 1 ticks per group (t = 0 included): fast 50 Hz -> 251, named
    values 10 Hz -> 51 x 28, slow 1 Hz -> 6 (+1 final HEARTBEAT), one EXIT text."""
    cfg = TelemetryConfig()
    n_fast = int(DURATION_S * cfg.rate_hz) + 1
    n_named = int(DURATION_S * cfg.named_value_rate_hz) + 1
    n_slow = int(DURATION_S * telemetry.SLOW_RATE_HZ) + 1
    want = {name: n_fast for name in MESSAGE_GROUPS["fast"]}
    want.update({"SYS_STATUS": n_slow, "SYSTEM_TIME": n_slow, "HEARTBEAT": n_slow + 1,
                 "NAMED_VALUE_FLOAT": n_named * len(NAMED_VALUES), "STATUSTEXT": 1})
    assert counts_of(run5["msgs"]) == want
    assert by_type(run5["msgs"], "STATUSTEXT")[0].text == "EXIT completed t=5.000s"


def test_export_reproduces_the_run_log(run5, tmp_path, capsys):
    """TelemetryConfig.from_meta gives the run's own config: the same bytes."""
    out = tmp_path / "again.tlog"
    assert main(["export", str(run5["out"] / "record.npz"), "--tlog", str(out)]) == 0
    assert out.read_bytes() == (run5["out"] / "telemetry.tlog").read_bytes()
    assert "messages" in capsys.readouterr().out


def test_telemetry_rate_on_export_and_run(run5, tmp_path, capsys):
    rec = str(run5["out"] / "record.npz")
    assert main(["export", rec, "--tlog", str(tmp_path / "none.tlog"), "--telemetry-rate", "0"]) == 0
    c = counts_of(read_tlog(tmp_path / "none.tlog"))
    assert "NAMED_VALUE_FLOAT" not in c and c["ATTITUDE"] == 251
    assert main(["export", rec, "--tlog", str(tmp_path / "fifty.tlog"), "--telemetry-rate", "50"]) == 0
    c = counts_of(read_tlog(tmp_path / "fifty.tlog"))
    assert c["NAMED_VALUE_FLOAT"] == 251 * len(NAMED_VALUES)
    for bad in ("-1", "1001", "nan", "inf"):
        assert main(["export", rec, "--tlog", str(tmp_path / "x.tlog"), "--telemetry-rate", bad]) == 2
        assert "--telemetry-rate" in err_of(capsys)
    assert not (tmp_path / "x.tlog").exists()
    # run: the flag becomes outputs.telemetry.named_value_rate_hz of the resolved scenario
    out = tmp_path / "run25"
    capsys.readouterr()
    assert main(["run", str(DOUBLET), "--out", str(out), "--no-figures", "--set", "duration_s=4",
                 "--set", "faults=[]", "--telemetry-rate", "25"]) == 0
    assert "named_value_rate_hz: 25.0" in (out / "scenario.yaml").read_text()
    c = counts_of(read_tlog(out / "telemetry.tlog"))
    assert c["NAMED_VALUE_FLOAT"] == (4 * 25 + 1) * len(NAMED_VALUES)
    capsys.readouterr()
    assert main(["run", str(DOUBLET), "--out", str(tmp_path / "bad"), "--set", "duration_s=4",
                 "--telemetry-rate", "-5"]) == 2
    assert "--telemetry-rate" in err_of(capsys)
    assert not (tmp_path / "bad").exists()
    assert main(["validate", str(DOUBLET), "--set",
                 "outputs.telemetry.named_value_rate_hz=2000"]) == 2
    assert "named_value_rate_hz" in capsys.readouterr().err


# ------------------------------------------------------------------ refusing to write

def test_export_refuses_to_write_onto_its_input(run5, tmp_path, capsys):
    rec = run5["out"] / "record.npz"
    before = rec.read_bytes()
    for extra in ([], ["--force"]):
        assert main(["export", str(rec), "--tlog", str(rec), *extra]) == 2
        assert "is the input record" in err_of(capsys)
    link = tmp_path / "link.tlog"                       # another name for the same file
    link.symlink_to(rec)
    assert main(["export", str(rec), "--tlog", str(link), "--force"]) == 2
    assert "is the input record" in err_of(capsys)
    assert rec.read_bytes() == before
    assert load_record(rec)[0]["t_s"].size == 501


def test_export_refuses_an_existing_file_without_force(run5, tmp_path, capsys):
    rec = str(run5["out"] / "record.npz")
    out = tmp_path / "flight.tlog"
    out.write_bytes(b"precious")
    assert main(["export", rec, "--tlog", str(out)]) == 2
    line = err_of(capsys)
    assert "exists" in line and "--force" in line
    assert out.read_bytes() == b"precious"
    assert main(["export", rec, "--tlog", str(out), "--force"]) == 0
    assert out.read_bytes() == (run5["out"] / "telemetry.tlog").read_bytes()
    assert oct(out.stat().st_mode & 0o777) == oct(0o666 & ~_umask())


def _umask() -> int:
    import os
    m = os.umask(0)
    os.umask(m)
    return m


def test_export_says_what_a_non_record_is(tmp_path, capsys):
    text = tmp_path / "notes.npz"
    text.write_text("t_s,theta\n0,0.1\n")
    assert main(["export", str(text), "--tlog", str(tmp_path / "a.tlog")]) == 2
    line = err_of(capsys)
    assert "not an npz file" in line and "text file" in line and "Python objects" not in line
    assert main(["export", str(tmp_path), "--tlog", str(tmp_path / "a.tlog")]) == 2
    line = err_of(capsys)
    assert "is a folder" in line and "no such file" not in line
    empty = tmp_path / "empty.npz"
    empty.write_bytes(b"")
    assert main(["export", str(empty), "--tlog", str(tmp_path / "a.tlog")]) == 2
    assert "empty" in err_of(capsys)
    np.save(tmp_path / "one.npy", np.zeros(3))
    assert main(["export", str(tmp_path / "one.npy"), "--tlog", str(tmp_path / "a.tlog")]) == 2
    assert ".npy" in err_of(capsys)
    assert main(["export", str(tmp_path / "nothing.npz"), "--tlog", str(tmp_path / "a.tlog")]) == 2
    assert "no such file" in err_of(capsys)
    assert not (tmp_path / "a.tlog").exists()


# ------------------------------------------------------------------------- atomicity

class _DiskFull:
    """Makes the .tlog writer fail on its n-th chunk, as a full disk would."""

    def __init__(self, monkeypatch, fail_on: int):
        self.calls = 0
        real = telemetry._Packets.tlog_bytes

        def tlog_bytes(pk):
            self.calls += 1
            if self.calls == fail_on:
                raise OSError(errno.ENOSPC, "No space left on device")
            return real(pk)

        monkeypatch.setattr(telemetry._Packets, "tlog_bytes", tlog_bytes)


def test_failing_writer_leaves_no_temporary_file_and_the_old_log(run5, tmp_path, monkeypatch,
                                                                 capsys):
    arrays, meta = run5["arrays"], run5["meta"]
    dest = tmp_path / "telemetry.tlog"
    dest.write_bytes(b"older run")
    _DiskFull(monkeypatch, fail_on=2)            # the first chunk is written, then ENOSPC
    with pytest.raises(OSError, match="No space"):
        write_tlog(arrays, meta, dest, TelemetryConfig())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["telemetry.tlog"]
    assert dest.read_bytes() == b"older run"
    # through the CLI: one line, exit 3 (outputs not written), nothing left behind
    monkeypatch.undo()
    _DiskFull(monkeypatch, fail_on=1)
    assert main(["export", str(run5["out"] / "record.npz"), "--tlog", str(dest), "--force"]) == 3
    assert "could not write" in err_of(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["telemetry.tlog"]
    assert dest.read_bytes() == b"older run"


def test_interrupted_writer_leaves_no_temporary_file(run5, tmp_path, monkeypatch):
    """Ctrl-C while writing (KeyboardInterrupt is not an Exception) removes the temp file."""
    def interrupt(pk):
        raise KeyboardInterrupt
    monkeypatch.setattr(telemetry._Packets, "tlog_bytes", interrupt)
    with pytest.raises(KeyboardInterrupt):
        write_tlog(run5["arrays"], run5["meta"], tmp_path / "t.tlog", TelemetryConfig())
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------- a diverging live run

def test_diverging_run_streams_live_to_its_end_and_keeps_its_outputs(tmp_path):
    """Issue 15.3: with huge gains the state passes float32 (theta ~1e84 rad) and the
    live sender died with OverflowError, exit 1, no --out. Now: exit 1 (terminated), the
    outputs written, the listener receives the exit text."""
    import socket
    import threading
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 * 1024 * 1024)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(0.2)
    port = sock.getsockname()[1]
    packets: list[bytes] = []
    stop = threading.Event()

    def listen():
        while not stop.is_set():
            try:
                packets.append(sock.recv(65535))
            except socket.timeout:
                continue

    th = threading.Thread(target=listen, daemon=True)
    th.start()
    out = tmp_path / "div"
    rc = main(["run", str(ROOT / "scenarios" / "paper-calm.yaml"), "--plant", "ideal",
               "--out", str(out), "--no-figures", "--mavlink", f"udpout:127.0.0.1:{port}",
               "--speedup", "50", "--set", "controller.gains.k11=1.0e+30",
               "--set", "controller.gains.k21=1.0e+30",
               # every 100 Hz row sent: the diverged last row (t = 0.01 s) too
               "--set", "outputs.telemetry.rate_hz=100.0", "--telemetry-rate", "100"])
    stop.set()
    th.join()
    while True:            # what the listener had not read when the run returned
        try:
            packets.append(sock.recv(65535))
        except socket.timeout:
            break
    sock.close()
    assert rc == 1
    arrays, meta = load_record(out / "record.npz")
    status = meta["exit_status"]                  # the envelope's verdict (stall here)
    assert status != "completed"
    assert np.nanmax(np.abs(arrays["theta_rad"])) > 3.5e38          # beyond float32
    msgs = apm.MAVLink(None).parse_buffer(b"".join(packets)) or []
    texts = [m.text for m in msgs if m.get_type() == "STATUSTEXT"]
    assert any(t.startswith(f"EXIT {status}") for t in texts), texts
    log = read_tlog(out / "telemetry.tlog")
    assert [m.text for m in by_type(log, "STATUSTEXT")][-1].startswith(f"EXIT {status}")
    pitch = [m.pitch for m in by_type(log, "ATTITUDE")]
    assert pitch[-1] == float(np.float32(telemetry.FLOAT32_MAX))   # theta 5e84 rad, clamped
    assert len(packets) == len(log)                                # the live stream = the log


def test_campaign_tlog_of_runs_that_diverge_at_once(tmp_path, capsys):
    """Issue 15.4: zero-row records (gains of 1e308: diverged before the first row) made
    the .tlog writer raise, so `campaign --tlog` aborted without its table. Now every run
    keeps a readable log (HEARTBEAT, exit text, HEARTBEAT) and the table is written."""
    out = tmp_path / "camp"
    rc = main(["campaign", str(ROOT / "scenarios" / "paper-calm.yaml"), "--seeds", "1-2",
               "--plants", "ideal", "--tlog", "--jobs", "1", "--out", str(out),
               "--set", "controller.gains.k11=1.0e+308"])
    assert rc == 1
    assert (out / "campaign.csv").is_file() and (out / "campaign.json").is_file()
    logs = sorted(out.glob("*/telemetry.tlog"))
    assert len(logs) == 2
    for log in logs:
        arrays, meta = load_record(log.parent / "record.npz")
        assert arrays["t_s"].size == 0
        msgs = read_tlog(log)
        assert [m.get_type() for m in msgs] == ["HEARTBEAT", "STATUSTEXT", "HEARTBEAT"]
        assert msgs[1].text.startswith(f"EXIT {meta['exit_status']}")
