"""The defects found trying ftcbed as a new user would (issue 23), one test each (2, 4 and 7
are in tests/test_campaign_store.py, 3 in tests/test_paper_wind_blocks.py; 9 is not done:
the live stream and the .tlog send the same packets, so the .tlog cannot leave out what the
stream cannot know is all NaN), and the
sensor-input class (a step too small to compute with, YAML 1.1's unsigned exponent)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ftcbed.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
MINI = ROOT / "tests" / "data" / "mini.yaml"
CALM = ROOT / "scenarios" / "paper-calm.yaml"


def _err(capsys) -> list[str]:
    return [e for e in capsys.readouterr().err.splitlines() if e.strip()]


@pytest.mark.slow
def test_1_compare_stays_callable_after_any_import_order():
    code = ("import importlib, pkgutil, ftcbed\n"
            "import ftcbed.flight.compare, ftcbed.cli.main, ftcbed.api\n"
            "for m in pkgutil.walk_packages(ftcbed.__path__, 'ftcbed.'):\n"
            "    if not m.name.startswith(('ftcbed.fdm', 'ftcbed.controller'))"
            " and not m.name.endswith('__main__'):\n"
            "        try:\n"
            "            importlib.import_module(m.name)\n"
            "        except Exception:\n"
            "            pass\n"
            "for _ in range(2):\n"
            f"    c = ftcbed.compare({str(MINI)!r}, plants=('ideal',),"
            " controllers=('proposed', 'pid'), set={'duration_s': 1.0})\n"
            "    assert sorted(c.records) == ['ideal-pid', 'ideal-proposed'], c.records\n"
            "assert callable(ftcbed.compare) and callable(ftcbed.fly)\n"
            "top = {m.name for m in pkgutil.iter_modules(ftcbed.__path__)}\n"
            "assert not top & set(ftcbed.__all__), top & set(ftcbed.__all__)\n"
            "print('ok')\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and r.stdout.strip().endswith("ok"), r.stderr[-2000:]


def test_5_to_pandas_has_t_s_as_its_index_only():
    pd = pytest.importorskip("pandas")
    import ftcbed
    rec = ftcbed.fly(MINI, set={"duration_s": 1.0})
    df = rec.to_pandas()
    assert df.index.name == "t_s" and "t_s" not in df.columns
    flat = df.reset_index()                        # raised before: t_s both index and column
    assert np.array_equal(flat["t_s"].to_numpy(), rec["t_s"])
    assert len(df.groupby("t_s").size()) == len(rec["t_s"])
    assert isinstance(flat, pd.DataFrame)


@pytest.mark.parametrize("spec, want", [
    ("lin(-0.15,0.15,5)", [-0.15, -0.075, 0.0, 0.075, 0.15]),
    ("lin(0.2,1.0,5)", [0.2, 0.4, 0.6, 0.8, 1.0]),
    ("log(0.01,1,3)", [0.01, 0.1, 1.0]),
])
def test_6_grid_points_are_the_decimals_they_stand_for(spec, want):
    from ftcbed.campaign.sweep import parse_axis_flag
    assert parse_axis_flag(f"faults.0.magnitude={spec}").grid_values() == want


def test_8_a_controller_flag_that_does_not_import_names_the_flag_and_where(tmp_path, capsys,
                                                                          monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(MINI), "--controller", "no_such_law23:Law", "--out", "o"]) == 2
    err = _err(capsys)
    assert len(err) == 1 and err[0].startswith("ftcbed: error: --controller: "), err
    assert "PYTHONPATH" in err[0] and str(tmp_path) in err[0], err


def test_10_a_condition_that_cannot_be_trimmed_says_why(tmp_path, capsys):
    assert main(["run", str(CALM), "--set", "initial.airspeed_mps=16",
                 "--out", str(tmp_path / "o")]) == 2
    err = _err(capsys)
    assert len(err) == 1 and "wdot" in err[0] and "stall speed" in err[0], err
    assert not (tmp_path / "o").exists()


def test_11_a_misspelt_sensor_fault_key_gets_a_did_you_mean_and_no_cascade(tmp_path, capsys):
    p = tmp_path / "s.yaml"
    p.write_text(MINI.read_text() + "sensors:\n  preset: adis16470_ins\n  faults:\n"
                 "    - {signal: q_rad_s, kind: bias, start_s: 1.0, magnitude: 0.01}\n")
    assert main(["validate", str(p)]) == 2
    err = _err(capsys)
    assert len(err) == 1 and "did you mean 'sensor'?" in err[0], err


def test_11_the_docs_show_what_a_new_user_needs():
    sensors = (ROOT / "docs" / "sensors.md").read_text()
    assert "{sensor: q_rad_s, kind: bias" in sensors
    cli = (ROOT / "docs" / "cli.md").read_text()
    assert "=lin(" not in cli.replace("'faults.0.magnitude=lin(0.2,1.0,5)'", "")
    table = (ROOT / "docs" / "scenarios.md").read_text()
    for f in sorted((ROOT / "scenarios").glob("*.yaml")):
        assert f"`{f.name}`" in table, f.name


@pytest.mark.parametrize("text, message", [
    ("resolution: 1.0e-320", "is below 1e-12 of the signal's unit"),
    ("rate_hz: 1.0e9", "write 1.0e+9"),
])
def test_sensor_values_beyond_arithmetic_are_one_line(tmp_path, capsys, text, message):
    p = tmp_path / "s.yaml"
    p.write_text(MINI.read_text() + f"sensors:\n  preset: adis16470_ins\n  q_rad_s: {{{text}}}\n")
    assert main(["run", str(p), "--out", str(tmp_path / "o")]) == 2
    err = _err(capsys)
    assert len(err) == 1 and message in err[0], err
