"""The lateral-fault scenarios flown on JSBSim, each checked for the outcome its description
states: scenarios/aileron-stuck.yaml (the plant's hold: rolls away, stall),
examples/aileron-stuck-rudder.yaml (the example full-axis plug-in rolls with the rudder:
completes, bank error back under 10 deg within 10 s of the fault), scenarios/
rudder-hardover.yaml (completes in a steady sideslipping right turn) and scenarios/
c310-engine-out.yaml (the twin loses its right engine: yaws right, stalls 5-10 s later); and
the ideal model refusing lateral faults and laws (exit 2, one line)."""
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
from ftcbed.controller.lateral import wrap_rad  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
FAULT_S = 10.0


def _fly(path, **kw):
    return ftcbed.fly(ROOT / path, **kw)


def _after(rec, t0, name):
    t = np.asarray(rec["t_s"])
    return np.asarray(rec[name])[t >= t0]


def test_aileron_stuck_under_the_plants_hold_rolls_away():
    rec = _fly("scenarios/aileron-stuck.yaml")
    assert rec.meta.exit_status == "stall" and rec.meta.exit_time_s < 20.0
    t, phi = np.asarray(rec["t_s"]), np.degrees(np.asarray(rec["phi_rad"]))
    assert phi[t <= FAULT_S + 5.0].max() > 45.0


def test_aileron_stuck_flown_by_the_rudder_assist_example():
    """The example's lateral LQR (designed on the Aerosonde's linear model): the bank error
    (its bank command from the heading error, k_psi 0.5, +-0.35 rad, minus the bank) is
    under 10 deg from 10 s after the fault to the end, the
    aileron stays stuck where it was (JSBSim's fcs/aileron-pos-rad, from the record's
    aileron_rad) and the rudder carries a steady deflection."""
    rec = _fly("examples/aileron-stuck-rudder.yaml")
    assert rec.meta.exit_status == "completed"
    psi, phi = _after(rec, FAULT_S + 10.0, "psi_rad"), _after(rec, FAULT_S + 10.0, "phi_rad")
    phi_c = np.clip([0.5 * wrap_rad(-p) for p in psi], -0.35, 0.35)
    assert np.degrees(np.abs(phi_c - phi)).max() < 10.0
    ail = _after(rec, FAULT_S + 1.0, "aileron_rad")
    assert ail.max() - ail.min() < 1e-9 and ail[0] == pytest.approx(0.035, abs=0.005)
    rud = _after(rec, FAULT_S + 20.0, "rudder_rad")
    assert abs(rud.mean()) > math.radians(2.0)


def test_rudder_hardover_steady_sideslipping_turn():
    rec = _fly("scenarios/rudder-hardover.yaml")
    assert rec.meta.exit_status == "completed"
    beta = np.degrees(_after(rec, 15.0, "beta_rad"))
    assert -9.0 < beta.min() and beta.max() < -5.0
    assert np.degrees(np.abs(_after(rec, 15.0, "phi_rad"))).max() < 5.0
    psi = np.unwrap(_after(rec, 15.0, "psi_rad"))
    t = _after(rec, 15.0, "t_s")
    rate = math.degrees((psi[-1] - psi[0]) / (t[-1] - t[0]))
    assert 1.5 < rate < 3.5
    err = np.degrees(np.abs(_after(rec, 15.0, "gamma_rad") - _after(rec, 15.0, "gamma_cmd_rad")))
    assert err.max() < 0.5
    assert np.degrees(_after(rec, 11.0, "rudder_rad")).max() == pytest.approx(-25.0, abs=1e-6)


def test_c310_engine_out_yaws_right_and_stalls():
    """... and its record is one the lateral figure is drawn for (a fault on engine[1], read
    from the record's own meta as the outputs read it)."""
    from ftcbed.outputs.figures import uses_lateral_axis
    rec = _fly("scenarios/c310-engine-out.yaml")
    assert uses_lateral_axis(rec, rec.meta)
    assert rec.meta.exit_status == "stall"
    assert FAULT_S + 5.0 <= rec.meta.exit_time_s <= FAULT_S + 10.0
    psi = np.degrees(np.unwrap(_after(rec, FAULT_S, "psi_rad")))
    assert psi.max() - psi[0] > 5.0
    assert np.degrees(np.abs(_after(rec, FAULT_S, "beta_rad"))).max() > 10.0


@pytest.mark.parametrize("what", ["fault", "law"])
@pytest.mark.slow
def test_ideal_model_refuses_the_lateral_axis(tmp_path, what):
    """`ftcbed run --plant ideal` of a lateral fault or a lateral law: exit 2, one line
    naming the key, no traceback."""
    path = "scenarios/rudder-hardover.yaml" if what == "fault" else \
        "examples/aileron-stuck-rudder.yaml"
    args = [sys.executable, "-m", "ftcbed.cli", "run", str(ROOT / path), "--plant", "ideal",
            "--out", str(tmp_path / "o"), "--no-figures"]
    if what == "law":
        args += ["--set", "faults=[]"]
    r = subprocess.run(args, capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2, r.stderr
    lines = [x for x in r.stderr.splitlines() if x.strip()]
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert ("faults.0.target" in lines[0]) if what == "fault" else ("aileron and rudder" in lines[0])


@pytest.mark.slow
def test_tlog_servo_channels_carry_aileron_and_rudder(tmp_path):
    """The example's .tlog, read back with pymavlink: SERVO_OUTPUT_RAW servo1 (aileron) and
    servo4 (rudder) are 1500 + 500 x command / 25 deg of the record's aileron_cmd_rad and
    rudder_cmd_rad at the same tick (to the 0.5 us rounding); with the plant's own hold
    (aileron-stuck.yaml: no lateral command) servo1 follows the surface aileron_rad."""
    sys.path.insert(0, str(Path(__file__).parent))
    from tlog_reader import read_tlog
    for path, col in (("examples/aileron-stuck-rudder.yaml", "_cmd_rad"),
                      ("scenarios/aileron-stuck.yaml", "_rad")):
        out = tmp_path / Path(path).stem
        r = subprocess.run([sys.executable, "-m", "ftcbed.cli", "run", str(ROOT / path),
                            "--out", str(out), "--no-figures"], capture_output=True, text=True,
                           cwd=ROOT)
        assert r.returncode in (0, 1), r.stderr
        rec = ftcbed.load(out / "record.npz")
        msgs = [m for m in read_tlog(out / "telemetry.tlog")
                if m.get_type() == "SERVO_OUTPUT_RAW"]
        t = np.asarray(rec["t_s"])
        t0 = msgs[0].time_usec
        lim = math.radians(25.0)
        n_checked = 0
        for m in msgs[::25]:
            k = int(np.argmin(np.abs(t - (m.time_usec - t0) * 1e-6 - t[0])))
            for ch, name in (("servo1_raw", "aileron"), ("servo4_raw", "rudder")):
                u = float(rec[name + col][k])
                want = min(2000.0, max(1000.0, 1500.0 + 500.0 * u / lim))
                assert abs(getattr(m, ch) - want) <= 0.5 + 1e-9, (path, ch, k)
                n_checked += 1
        assert n_checked > 20
