"""An aircraft given by path: malformed XML and symbolic-link loops are one line naming the
user's file (issue 23, Aircraft input); properties only FlightGear sets are created neutral
and said in the run's notes (issue 24, item 4)."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile

import pytest

os.environ.setdefault("FTCBED_CACHE_DIR", tempfile.mkdtemp(prefix="ftcbed-test-cache-"))

from ftcbed.fdm.jsbsim import aircraft as acm  # noqa: E402


def _copy_c172x(tmp_path, name="myplane"):
    dst = tmp_path / name
    shutil.copytree(acm.BUNDLED_ROOT / "aircraft" / "c172x", dst)
    (dst / "c172x.xml").rename(dst / f"{name}.xml")
    return dst


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "ftcbed.cli", *args], capture_output=True,
                          text=True, env={**os.environ}, timeout=120)


def test_malformed_xml_names_the_users_file(tmp_path):
    d = _copy_c172x(tmp_path)
    lines = (d / "myplane.xml").read_text().splitlines()
    lines[299] += " <1oops/>"                     # line 300 broken
    (d / "myplane.xml").write_text("\n".join(lines) + "\n")
    with pytest.raises(acm.AircraftError) as ei:
        acm.resolve_aircraft(str(d))
    msg = str(ei.value)
    assert msg.startswith(f"{d / 'myplane.xml'}:300:"), msg
    assert "\n" not in msg and "cache" not in msg
    r = _cli("aircraft", "identify", str(d), "--airspeed-mps", "40", "--altitude-m", "1000")
    assert r.returncode == 2 and r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert str(d / "myplane.xml") + ":300:" in r.stderr and "cache" not in r.stderr


def test_malformed_engine_file_names_it(tmp_path):
    d = _copy_c172x(tmp_path, "engplane")
    (d / "Engines").mkdir(exist_ok=True)
    (d / "Engines" / "eng_io320.xml").write_text("<piston_engine name='x'>\n<oops\n")
    with pytest.raises(acm.AircraftError, match=r"engplane/Engines/eng_io320\.xml:2:1: XML unclosed token"):
        acm.resolve_aircraft(str(d))


def test_symlink_loop_is_one_line_exit_2(tmp_path):
    a, b = tmp_path / "loop_a", tmp_path / "loop_b"
    os.symlink(b, a)
    os.symlink(a, b)
    with pytest.raises(acm.AircraftError, match="symbolic-link loop"):
        acm.locate(str(a))
    r = _cli("aircraft", "identify", str(a), "--airspeed-mps", "40", "--altitude-m", "1000")
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip().count("\n") == 0 and "Traceback" not in r.stderr
    assert "symbolic-link loop" in r.stderr


def test_flightgear_only_properties_created_neutral_and_noted():
    """Pterosaur reads /controls/flight/wing-fold, f104 systems/radar/range: JSBSim raises
    'does not exist' at the first run() without them (JSBSim 1.3.3)."""
    ac = acm.resolve_aircraft("Pterosaur")
    assert ac.neutral_properties == ("/controls/flight/wing-fold",)
    fdm = ac.new_fdm(1.0 / 120.0)
    assert fdm["/controls/flight/wing-fold"] == 0.0
    assert fdm.run_ic() and fdm.run()
    assert acm.resolve_aircraft("f104").neutral_properties == ("systems/radar/range",)
    note = acm.neutral_note("f104")
    assert "systems/radar/range" in note and "FlightGear" in note
    assert acm.neutral_note("c172x") == "" and acm.neutral_note("aerosonde") == ""
