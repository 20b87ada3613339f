"""A controller that fails ends the flight at one time: the tick at which its method was
called, the same in the run's summary line, its error line and the record's meta."""
from __future__ import annotations

import re
from pathlib import Path

from ftcbed.cli.common import ExitCode
from ftcbed.cli.main import main
from ftcbed.flight.record import load_record

ROOT = Path(__file__).resolve().parents[1]

LAW = '''
from pitch_pi import PitchPI


class Late(PitchPI):
    Params = PitchPI.Params

    def update(self, t_s, obs, ref):
        if t_s > 12.0:
            raise RuntimeError("late failure")
        return super().update(t_s, obs, ref)
'''


def test_one_time_for_one_controller_failure(tmp_path, capsys, monkeypatch):
    (tmp_path / "pitch_pi.py").write_text((ROOT / "examples" / "pitch_pi.py").read_text())
    (tmp_path / "c_late.py").write_text(LAW)
    text = (ROOT / "examples" / "pitch-pi.yaml").read_text()
    (tmp_path / "late.yaml").write_text(text.replace("pitch_pi:PitchPI", "c_late:Late")
                                        .replace("duration_s: 40.0", "duration_s: 25.0"))
    monkeypatch.chdir(tmp_path)
    rc = main(["run", "late.yaml", "--plant", "ideal", "--no-figures", "--out", "o"])
    assert rc == ExitCode.TERMINATED
    cap = capsys.readouterr()
    summary = re.search(r"TERMINATED \(controller_error\) at t = ([0-9.]+) of", cap.out)
    line = re.search(r"failed in update\(\) at t=([0-9.]+) s: RuntimeError: late failure",
                     cap.err)
    assert summary and line, (cap.out, cap.err)
    cols, meta = load_record(tmp_path / "o" / "record.npz")
    rate = meta["control_rate_hz"]
    # the first tick after 12 s (ticks k / rate): where update() was called and raised
    k = next(k for k in range(10**6) if k / rate > 12.0)
    assert summary.group(1) == line.group(1) == f"{k / rate:.2f}"
    assert meta["exit_time_s"] == k / rate
    assert cols["t_s"][-1] == (k - 1) / rate        # that tick's row is not recorded
