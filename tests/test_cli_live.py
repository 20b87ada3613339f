"""`ftcbed run --mavlink udpout:...`: a ground station on 127.0.0.1 watches a run live,
including the fault's onset and the exit (STATUSTEXT), as in the run's .tlog."""
from __future__ import annotations

import socket
import threading
import time
from pathlib import Path

from pymavlink import mavutil

from ftcbed.cli.main import main

ROOT = Path(__file__).resolve().parent.parent


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_run_streams_live_mavlink_with_fault_and_exit_texts(tmp_path):
    port = _free_port()
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}")
    # at 20x a tick's packets arrive in bursts (~14 000 messages/s): a receive buffer
    # large enough that the in-process listener, which shares the GIL with the run,
    # drops nothing
    conn.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 * 1024 * 1024)
    texts: list[str] = []
    types: set[str] = set()
    stop = threading.Event()

    def listen():
        while not stop.is_set():
            m = conn.recv_match(blocking=True, timeout=0.1)
            if m is None or m.get_type() == "BAD_DATA":
                continue
            types.add(m.get_type())
            if m.get_type() == "STATUSTEXT":
                texts.append(m.text)

    th = threading.Thread(target=listen, daemon=True)
    th.start()
    time.sleep(0.05)
    # 4 s of flight with the fault at 2 s, streamed at 20x real time (about 0.2 s)
    rc = main(["run", str(ROOT / "scenarios" / "paper-calm.yaml"), "--plant", "ideal",
               "--out", str(tmp_path / "o"), "--no-figures",
               "--mavlink", f"udpout:127.0.0.1:{port}", "--speedup", "20",
               "--set", "duration_s=4", "--set", "faults.0.start_s=2",
               "--set", "faults.1.start_s=2", "--set", "reference.segments=[]"])
    deadline = time.monotonic() + 3.0
    while not any("EXIT" in t.upper() for t in texts) and time.monotonic() < deadline:
        time.sleep(0.02)
    stop.set()
    th.join()
    conn.close()
    assert rc == 0
    assert {"HEARTBEAT", "ATTITUDE", "GLOBAL_POSITION_INT", "VFR_HUD", "NAMED_VALUE_FLOAT",
            "STATUSTEXT"} <= types
    assert sum("effectiveness" in t for t in texts) >= 1, texts   # fault onset
    assert any("EXIT" in t.upper() and "COMPLETED" in t.upper() for t in texts), texts
