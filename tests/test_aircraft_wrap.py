"""Foreign aircraft: resolution, the generated wrapper, every fault kind on every aircraft, a
user's folder flown by path (left byte-identical), and bad aircraft as one-line exit-2 errors."""
from __future__ import annotations

import hashlib
import math
import os
import re
import shutil
import tempfile
from pathlib import Path

import pytest

os.environ.setdefault("JSBSIM_DEBUG", "0")
os.environ.setdefault("FTCBED_CACHE_DIR", tempfile.mkdtemp(prefix="ftcbed-test-cache-"))

from ftcbed.fdm.jsbsim.aircraft import (BUNDLED_ROOT, Actuators, AircraftError, locate,  # noqa: E402
                          resolve_aircraft)
from ftcbed.fdm.plant import CALM, NOMINAL, Command, FaultState, InitialCondition  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
C172X = BUNDLED_ROOT / "aircraft" / "c172x"
DEG = 0.01745  # the c172x's own aerosurface_scale gain (deg -> rad) in its XML


def test_names_resolve_to_project_bundled_and_path(tmp_path):
    assert locate("aerosonde")[0] == "project"
    assert locate("c172x")[0] == "bundled"
    assert resolve_aircraft("aerosonde").native
    ac = resolve_aircraft("c172x")
    assert ac.wrapped and ac.n_engines == 1
    text = (ac.root / "aircraft" / "c172x" / "c172x.xml").read_text()
    assert '<system file="ftcbed_wrap"/>' in text
    # the wrapper goes ahead of the aircraft's own flight control (load order = run order)
    assert text.index("ftcbed_wrap") < text.index("<flight_control")
    with pytest.raises(AircraftError, match="no such folder"):
        locate(str(tmp_path / "nothing-here"))
    with pytest.raises(AircraftError, match="not in the project's aircraft"):
        locate("no_such_plane")


def test_c172x_elevator_map_is_its_xml():
    """The measured static map equals the c172x's FCS text: summer clipped to [-1, 1],
    aerosurface_scale -28..23 deg x 0.01745, actuator bias +0.002 rad, clip +-0.34 rad.
    Tolerance 1e-12 rad (double rounding); the travel ends are found by bisection."""
    emap = resolve_aircraft("c172x").elevator
    assert emap.sign == 1
    assert emap.min_rad == pytest.approx(-0.34, abs=1e-12)
    assert emap.max_rad == pytest.approx(0.34, abs=1e-12)
    for r, n in zip(emap.rad, emap.norm):
        want = (n * 28.0 if n < 0 else n * 23.0) * DEG + 0.002
        assert r == pytest.approx(min(0.34, max(-0.34, want)), abs=1e-12)
    # the ends: where the clip starts, the norm of 0.34 - 0.002 over 23 deg
    assert emap.to_norm(0.34) == pytest.approx((0.34 - 0.002) / (23 * DEG), abs=1e-9)


@pytest.mark.parametrize("name", ["c172x", "pa28", "J3Cub"])
def test_radian_command_is_the_surface(name):
    """Trim mode (actuators pass through): ftcbed's radian command reaches the aircraft's
    fcs/elevator-pos-rad through the inverse map in the same run(), to 1e-12 rad."""
    ac = resolve_aircraft(name)
    fdm = ac.new_fdm(1 / 120)
    fdm["ic/h-sl-ft"] = 3000.0
    fdm["ic/vt-fps"] = 150.0
    assert fdm.run_ic()
    fdm.set_trim_status(True)
    fdm.suspend_integration()
    lo, hi = ac.elevator.min_rad, ac.elevator.max_rad
    for u in (lo, 0.7 * lo, -0.01, 0.0, 0.013, 0.5 * hi, hi):
        fdm["ftcbed/elevator-cmd-in-rad"] = u
        fdm.run()
        assert fdm["fcs/elevator-pos-rad"] == pytest.approx(u, abs=1e-12)


def _plant(name, **act):
    from ftcbed.fdm.jsbsim.plant import JSBSimPlant
    p = JSBSimPlant(name, 200.0, actuators=Actuators(**act))
    v = {"c172x": 45.0, "pa28": 45.0, "J3Cub": 25.0}[name]
    p.reset(InitialCondition(altitude_m=1000.0, airspeed_mps=v), seed=1)
    return p


def _steps(p, cmd, n):
    o = None
    for _ in range(n):
        o = p.step(cmd, CALM)
    return o


@pytest.mark.parametrize("name", ["c172x", "pa28", "J3Cub"])
def test_every_fault_kind_on_every_aircraft(name):
    """Each elevator and throttle fault acts in ftcbed_wrap exactly as in the Aerosonde's FCS.
    Servo output ftcbed/elevator-servo-rad: exact (1e-12). The surface: exact through the
    inverse map where the aircraft has no actuator of its own (pa28, J3Cub: 1e-9 rad); the
    c172x's own actuator has a 0.05 rad hysteresis, so its surface sits within 0.025 rad."""
    p = _plant(name, elevator_rate_max_rad_s=math.radians(100.0))
    g = p.fdm.__getitem__
    tol_surface = 0.0251 if name == "c172x" else 1e-9
    trim = p.trim_command()
    u = trim.elevator_cmd_rad + 0.02
    cmd = Command(u, trim.throttle_cmd)
    lo, hi = g("ftcbed/elevator/min-rad"), g("ftcbed/elevator/max-rad")

    p.apply_faults(FaultState(elevator_effectiveness=0.5, elevator_bias_rad=0.01))
    o = _steps(p, cmd, 100)
    assert g("ftcbed/elevator-servo-rad") == pytest.approx(0.5 * u + 0.01, abs=1e-12)
    assert o.elevator_rad == pytest.approx(0.5 * u + 0.01, abs=tol_surface)

    p.apply_faults(FaultState(elevator_stuck=True))
    held = g("ftcbed/elevator-servo-rad")
    _steps(p, Command(u + 0.05, trim.throttle_cmd), 50)
    assert g("ftcbed/elevator-servo-rad") == held

    p.apply_faults(FaultState(elevator_zero=True))
    o = _steps(p, cmd, 100)
    assert g("ftcbed/elevator-servo-rad") == 0.0
    assert abs(o.elevator_rad) <= tol_surface + 0.0021   # + the c172x's own 0.002 rad bias

    p.apply_faults(FaultState(elevator_hardover=1))
    before = g("ftcbed/elevator-servo-rad")
    p.step(cmd, CALM)
    step = g("ftcbed/elevator-servo-rad") - before
    assert step == pytest.approx(math.radians(100.0) * p.dt_s, rel=1e-9)   # the rate limit
    _steps(p, cmd, 200)
    assert g("ftcbed/elevator-servo-rad") == hi

    p.apply_faults(FaultState(elevator_hardover=-1, elevator_rate_limit_scale=0.5))
    before = g("ftcbed/elevator-servo-rad")
    p.step(cmd, CALM)
    assert before - g("ftcbed/elevator-servo-rad") == pytest.approx(
        0.5 * math.radians(100.0) * p.dt_s, rel=1e-9)                      # rate_limit scale
    _steps(p, cmd, 400)
    assert g("ftcbed/elevator-servo-rad") == lo

    # throttle: effectiveness and bias, runaway (eff 0 + bias 1), engine out, stuck
    p.apply_faults(FaultState(throttle_effectiveness=0.5, throttle_bias=0.1))
    o = _steps(p, cmd, 2)
    assert o.throttle == pytest.approx(0.5 * trim.throttle_cmd + 0.1, abs=1e-12)
    assert g("fcs/throttle-pos-norm") == pytest.approx(o.throttle, abs=1e-12)
    p.apply_faults(FaultState(throttle_effectiveness=0.0, throttle_bias=1.0))
    assert _steps(p, cmd, 2).throttle == 1.0
    p.apply_faults(FaultState(throttle_effectiveness=0.0, throttle_bias=0.0))
    assert _steps(p, cmd, 2).throttle == 0.0
    p.apply_faults(NOMINAL)
    _steps(p, cmd, 2)
    p.apply_faults(FaultState(throttle_stuck=True))
    o = _steps(p, Command(u, 0.2), 5)
    assert o.throttle == pytest.approx(trim.throttle_cmd, abs=1e-12)


def test_servo_keys_reach_the_wrapper():
    """plant.actuators values are what the servo does: a tau = 0.1 s lag answers a step
    as JSBSim's Tustin lag C/(s+C), C = 1/tau, does: y_n = 1 - cb^(n-1) (1 - ca) with
    ca = C dt/(2 + C dt), cb = (2 - C dt)/(2 + C dt) (to 1e-9; 0.6228 after 0.1 s at 200 Hz,
    near the continuous 1 - e^-1 = 0.632)."""
    p = _plant("pa28", elevator_tau_s=0.1)
    trim = p.trim_command()
    base = p.fdm["ftcbed/elevator-servo-rad"]
    _steps(p, Command(trim.elevator_cmd_rad + 0.01, trim.throttle_cmd), 20)
    frac = (p.fdm["ftcbed/elevator-servo-rad"] - base) / 0.01
    cdt = 10.0 * p.dt_s
    ca, cb = cdt / (2 + cdt), (2 - cdt) / (2 + cdt)
    assert frac == pytest.approx(1 - cb ** 19 * (1 - ca), abs=1e-9)
    # the throttle servo: a 0.5 /s rate limit moves a 0.05 step 0.5 dt per step
    p = _plant("pa28", throttle_rate_max_1_s=0.5, throttle_max=0.95)
    trim = p.trim_command()
    o = _steps(p, Command(trim.elevator_cmd_rad, trim.throttle_cmd - 0.05), 4)
    assert o.throttle == pytest.approx(trim.throttle_cmd - 4 * 0.5 * p.dt_s, abs=1e-12)
    o = _steps(p, Command(trim.elevator_cmd_rad, 1.0), 400)
    assert o.throttle == 0.95                                       # throttle.max
    with pytest.raises(Exception, match="beyond the pa28's own travel"):
        _plant("pa28", elevator_max_rad=math.radians(40.0))


def _sha_tree(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _user_copy(tmp: Path) -> Path:
    """A user's aircraft folder outside the repository: the bundled c172x with the engine
    and propeller it names in its own Engines/."""
    dst = tmp / "hangar" / "c172x"
    shutil.copytree(C172X, dst)
    (dst / "Engines").mkdir()
    for f in ("eng_io320.xml", "prop_75in2f.xml"):
        shutil.copyfile(BUNDLED_ROOT / "engine" / f, dst / "Engines" / f)
    return dst


def _cli(args, capsys):
    from ftcbed.cli.main import main
    rc = main([str(a) for a in args])
    out = capsys.readouterr()
    return rc, out.out, out.err


SHORT = ["--set", "duration_s=3", "--set", "reference.segments.0.start_s=1",
         "--set", "faults.0.start_s=1.5", "--set", "faults.1.start_s=1.5",
         "--set", "initial.airspeed_mps=45", "--no-figures"]


@pytest.mark.slow
def test_user_folder_flies_by_path_and_stays_byte_identical(tmp_path, capsys):
    folder = _user_copy(tmp_path)
    assert not str(folder).startswith(str(ROOT))
    before = _sha_tree(folder)
    rc, out, err = _cli(["run", ROOT / "scenarios" / "paper-calm.yaml", "--set",
                         f"plant.aircraft={folder}", "--out", tmp_path / "out", *SHORT], capsys)
    assert rc == 0, err
    assert "Traceback" not in err
    assert _sha_tree(folder) == before          # same files, same bytes, nothing added
    import numpy as np
    with np.load(tmp_path / "out" / "record.npz", allow_pickle=False) as z:
        t = z["t_s"]
        assert t[-1] == pytest.approx(3.0)
        assert np.all(np.isfinite(z["gamma_rad"]))
        # the fault (effectiveness 0.7, bias 0.07 rad) is in force from 1.5 s
        assert z["fault_elevator_bias_rad"][t > 1.501][0] == 0.07
        assert z["fault_elevator_bias_rad"][t < 1.499].max() == 0.0


def _bad(tmp_path, capsys, spec):
    rc, out, err = _cli(["run", ROOT / "scenarios" / "paper-calm.yaml", "--set",
                         f"plant.aircraft={spec}", "--out", tmp_path / "out", *SHORT], capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2, err
    assert len(lines) == 1 and "Traceback" not in err, err
    assert not (tmp_path / "out").exists()
    return lines[0]


def test_missing_folder_is_one_line_exit_2(tmp_path, capsys):
    line = _bad(tmp_path, capsys, tmp_path / "no-such-plane")
    assert "no such folder" in line and "plant.aircraft" in line


def test_no_elevator_is_one_line_exit_2(tmp_path, capsys):
    folder = _user_copy(tmp_path)
    xml = folder / "c172x.xml"
    xml.write_text(xml.read_text().replace("<output>fcs/elevator-pos-rad</output>",
                                           "<output>fcs/elevator-pos-rad-nowhere</output>"))
    line = _bad(tmp_path, capsys, folder)
    assert "no elevator" in line


def test_engine_not_found_is_one_line_exit_2(tmp_path, capsys):
    folder = _user_copy(tmp_path)
    xml = folder / "c172x.xml"
    xml.write_text(re.sub(r'<engine file="eng_io320">', '<engine file="eng_nowhere">',
                          xml.read_text()))
    line = _bad(tmp_path, capsys, folder)
    assert "engine file 'eng_nowhere' not found" in line


def test_no_trim_is_one_line_exit_2(tmp_path, capsys):
    """The pa28 cannot climb at 3 deg at 45 m/s (full throttle is not enough): the line
    names the residuals and the bound."""
    rc, out, err = _cli(["run", ROOT / "scenarios" / "paper-calm.yaml", "--set",
                         "plant.aircraft=pa28", "--set", "initial.gamma_deg=3",
                         "--out", tmp_path / "out", *SHORT], capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2 and len(lines) == 1 and "Traceback" not in err, err
    assert "no trim" in lines[0] and "udot" in lines[0]
    assert "throttle at its upper limit" in lines[0]


def test_wrapped_runs_are_bit_identical():
    """Same scenario, same seed: a wrapped aircraft's record repeats bit for bit (a fresh
    exec per run; the trim solver and the identification are deterministic)."""
    import numpy as np
    import ftcbed
    sets = {"plant.aircraft": "J3Cub", "initial.airspeed_mps": 25.0, "duration_s": 2.0,
            "reference.segments.0.start_s": 1.0, "faults.0.start_s": 1.0, "faults.1.start_s": 1.0}
    a = ftcbed.fly(ROOT / "scenarios" / "paper-calm.yaml", set=sets)
    b = ftcbed.fly(ROOT / "scenarios" / "paper-calm.yaml", set=sets)
    for k in ("gamma_rad", "elevator_rad", "elevator_cmd_rad", "throttle", "d_true"):
        assert np.array_equal(np.asarray(a[k]), np.asarray(b[k]), equal_nan=True), k


def test_unwritable_cache_is_one_line(tmp_path, monkeypatch):
    """A wrapper cache that cannot be written (here: its path runs through a file) is an
    AircraftError naming the fix."""
    import ftcbed.fdm.jsbsim.aircraft as A
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("FTCBED_CACHE_DIR", str(blocker))
    folder = _user_copy(tmp_path)
    with pytest.raises(AircraftError, match="FTCBED_CACHE_DIR"):
        A.resolve_aircraft.__wrapped__(str(folder))


def test_cache_is_keyed_by_content_and_rebuilt_when_damaged(tmp_path, monkeypatch):
    """Editing the aircraft gives a new cache entry (the key is the files' sha256); a
    damaged entry (its ftcbed-wrapper.json gone) is rebuilt, not trusted."""
    import ftcbed.fdm.jsbsim.aircraft as A
    monkeypatch.setenv("FTCBED_CACHE_DIR", str(tmp_path / "cache"))
    folder = _user_copy(tmp_path)
    a = A.resolve_aircraft.__wrapped__(str(folder))
    xml = folder / "c172x.xml"
    xml.write_text(xml.read_text().replace("<max> 23</max>", "<max> 15</max>", 1))
    b = A.resolve_aircraft.__wrapped__(str(folder))
    assert a.root != b.root and a.sha256 != b.sha256
    assert b.elevator.max_rad == pytest.approx(15 * DEG + 0.002, abs=1e-12)   # the edit shows
    (b.root / "ftcbed-wrapper.json").unlink()
    c = A.resolve_aircraft.__wrapped__(str(folder))
    assert c.root == b.root and (c.root / "ftcbed-wrapper.json").is_file()
    assert c.elevator == b.elevator


@pytest.mark.parametrize("name", ["c172x", "pa28", "J3Cub"])
def test_lateral_hold_on_any_aircraft(name):
    """The plant's wings-level / heading hold, placed from the identified roll and yaw
    control power, holds each aircraft at its trim commands against propeller torque: the
    bank stays within 5 deg while the bank integral winds up (measured 3.9, 4.3, 0.5 deg at
    1-7 s), and over 20-30 s bank and heading stay within 1 deg (measured <= 0.45 deg).
    Without the bank integral the c172x and pa28 sit 4 deg off their heading."""
    p = _plant(name)
    cmd = p.trim_command()
    worst_phi = late = 0.0
    for k in range(30 * 200):
        o = p.step(cmd, CALM)
        worst_phi = max(worst_phi, abs(o.phi_rad))
        if k >= 20 * 200:
            err = math.atan2(math.sin(o.psi_rad), math.cos(o.psi_rad))
            late = max(late, abs(err), abs(o.phi_rad))
    assert math.degrees(worst_phi) < 5.0
    assert math.degrees(late) < 1.0
