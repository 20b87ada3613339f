"""Issue 23, new-user defect 9: the law's named values (NAMED_VALUE_FLOAT of its internals)
are the ones the law declares it reports (`diagnostics_fields`, the registry entry's
`diagnostics`, the record's meta `controller_diagnostics`), decided before the flight, the
same for the live stream and the .tlog: a law that reports no internals sends none of
them, where it used to send 11 to 13 names that were NaN the whole flight."""
from __future__ import annotations

import socket
import textwrap
import threading
import time
from pathlib import Path

import pytest
from pymavlink import mavutil

from ftcbed.cli.main import main
from ftcbed.outputs.telemetry import NAMED_VALUES

ROOT = Path(__file__).resolve().parent.parent
# the named values of the law's internals (record columns of source "controller") and e1
LAW_NAMES = {"gamma_ref", "e1", "x2d", "x3d", "z1", "z2", "z3", "dhat1", "dhat2", "dhat3",
             "phat1", "phat2", "phat3"}
TRUTH_NAMES = {"gamma", "gamma_d", "alpha", "elev_cmd", "elev", "thr_cmd", "throttle",
               "dtrue1", "fault_eff"}

LAWS = textwrap.dedent('''
    from ftcbed.controller.base import NO_DIAGNOSTICS, Diagnostics
    from ftcbed.fdm.plant import Command
    NAN = float("nan")

    class Hold:
        """holds the trimmed surface and throttle; reports no internals"""
        name = "laws:Hold"

        def __init__(self, setup, params=None):
            self.period_s = setup.period_s
            self.reset()

        def reset(self):
            self._u = None

        def update(self, t_s, obs, ref):
            if self._u is None:
                self._u = (obs.elevator_rad, obs.throttle)
            return Command(*self._u)

        @property
        def diagnostics(self):
            return NO_DIAGNOSTICS

    class HoldWithError(Hold):
        """the same, reporting its tracking error z1 (and declaring it)"""
        name = "laws:HoldWithError"
        diagnostics_fields = frozenset({"z"})

        def update(self, t_s, obs, ref):
            self._z = ref.gamma_cmd_rad - obs.gamma_rad
            return super().update(t_s, obs, ref)

        @property
        def diagnostics(self):
            return Diagnostics(z=(self._z, NAN, NAN))
    ''')


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _names(conn_or_path) -> set[str]:
    conn = mavutil.mavlink_connection(str(conn_or_path)) if isinstance(conn_or_path, Path) \
        else conn_or_path
    names = set()
    while True:
        m = conn.recv_match(type="NAMED_VALUE_FLOAT", blocking=False)
        if m is None:
            return names
        names.add(m.name)


def _run(tmp_path: Path, controller: str) -> tuple[set[str], set[str]]:
    """(names in the .tlog, names received live) of a 3 s ideal flight of `controller`."""
    (tmp_path / "laws.py").write_text(LAWS)
    port = _free_port()
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}")
    conn.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 * 1024 * 1024)
    live: set[str] = set()
    done = threading.Event()
    stop = threading.Event()

    def listen():
        while not stop.is_set():
            m = conn.recv_match(blocking=True, timeout=0.1)
            if m is None:
                continue
            if m.get_type() == "NAMED_VALUE_FLOAT":
                live.add(m.name)
            elif m.get_type() == "STATUSTEXT" and "EXIT" in m.text.upper():
                done.set()

    th = threading.Thread(target=listen, daemon=True)
    th.start()
    time.sleep(0.05)
    out = tmp_path / controller.replace(":", "-")
    rc = main(["run", str(ROOT / "scenarios" / "paper-calm.yaml"), "--plant", "ideal",
               "--out", str(out), "--no-figures", "--set", f"controller.name={controller}",
               "--mavlink", f"udpout:127.0.0.1:{port}", "--speedup", "20",
               "--set", "duration_s=3", "--set", "faults=[]",
               "--set", "reference.segments=[]"])
    done.wait(5.0)
    time.sleep(0.1)
    stop.set()
    th.join()
    conn.close()
    assert rc == 0
    return _names(out / "telemetry.tlog"), live


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)          # plug-ins are found in the working directory
    return tmp_path


def test_a_law_with_no_internals_sends_none_of_them_live_or_in_the_tlog(in_tmp):
    tlog, live = _run(in_tmp, "laws:Hold")
    assert TRUTH_NAMES <= tlog                     # the plant's and the command's are sent
    assert not tlog & LAW_NAMES, sorted(tlog & LAW_NAMES)
    assert live == tlog


def test_a_law_sends_what_it_declares_and_only_that(in_tmp):
    tlog, live = _run(in_tmp, "laws:HoldWithError")
    assert tlog & LAW_NAMES == {"z1", "z2", "z3"}
    assert TRUTH_NAMES <= tlog
    assert live == tlog


def test_the_papers_law_sends_its_own(in_tmp):
    tlog, live = _run(in_tmp, "proposed")
    assert LAW_NAMES <= tlog
    assert tlog == {n for n, _, _ in NAMED_VALUES}      # every one: it declares them all
    assert live == tlog


def test_an_unknown_declared_field_is_a_registry_error():
    from ftcbed.registry import RegistryError, entry_of

    class Law:
        diagnostics_fields = ("z", "d_hat_typo")
    with pytest.raises(RegistryError, match="d_hat_typo"):
        entry_of("x:Law", Law, builtin=False)
