"""No network from an aircraft file: the wrapper removes every top-level <input port=...>
(a listener taking property commands) and <output> (socket sender or file) directive, and
keeps the FCS components' own <input> elements. Issue 23 (Network)."""
from __future__ import annotations

import os
import re

import pytest

from ftcbed.fdm.jsbsim import aircraft as acm


def _sockets() -> set[str]:
    """The socket inodes this process holds open (/proc/self/fd links 'socket:[N]')."""
    out = set()
    for fd in os.listdir("/proc/self/fd"):
        try:
            link = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            continue
        if link.startswith("socket:"):
            out.add(link)
    return out


def test_strip_io_removes_top_level_directives_only():
    xml = """<?xml version="1.0"?>
<fdm_config name="x">
  <input port="5137"/>
  <input port="5139" type="QTJSBSIM" rate="20">
    <property> fcs/elevator-cmd-norm </property>
  </input>
  <flight_control name="fcs">
    <channel name="pitch">
      <summer name="s"><input>fcs/elevator-cmd-norm</input><output>fcs/x</output></summer>
    </channel>
  </flight_control>
  <!-- <input port="1"/> in a comment stays a comment -->
  <output name="localhost" type="SOCKET" port="1140" rate="40"><rates>ON</rates></output>
  <output name="out.csv" type="CSV" rate="10"/>
</fdm_config>
"""
    text, removed = acm._strip_io(xml)
    assert len(removed) == 4, removed
    body = acm._strip_comments(text)
    assert "port=" not in body and "SOCKET" not in body and "CSV" not in body
    # the component's own input and output stay, with their content
    assert "<input>fcs/elevator-cmd-norm</input><output>fcs/x</output>" in body
    assert "<!-- <input port=\"1\"/> in a comment stays a comment -->" in text


@pytest.mark.slow
def test_every_bundled_aircraft_opens_no_socket(tmp_path, monkeypatch):
    """Wrap and load every aircraft JSBSim bundles (those that cannot be wrapped are
    loaded as far as the wrapper gets): the process holds no new socket. The 737 alone has
    <input port="5137"/> and a QTJSBSIM input on 5139 (JSBSim 1.3.3)."""
    monkeypatch.setenv("FTCBED_CACHE_DIR", str(tmp_path / "cache"))
    acm.resolve_aircraft.cache_clear()
    names = acm.bundled_names()
    assert "737" in names and len(names) >= 40
    src_737 = acm._strip_comments((acm.BUNDLED_ROOT / "aircraft/737/737.xml").read_text())
    assert re.search(r"<input\s+port=", src_737), "the test's premise: the 737 listens"
    before = _sockets()
    alive, wrapped = [], 0
    try:
        for n in names:
            try:
                ac = acm.resolve_aircraft(n)
            except (acm.AircraftError, RuntimeError):
                continue                       # not a fixed-wing ftcbed can wrap
            wrapped += 1
            fdm = ac.new_fdm(1.0 / 120.0)
            fdm.run_ic()
            alive.append(fdm)                  # sockets live as long as the exec
            assert _sockets() == before, f"{n} opened a socket"
        assert wrapped >= 30 and any(a is not None for a in alive)
        assert "737" in {f.get_model_name() for f in alive}
    finally:
        acm.resolve_aircraft.cache_clear()
