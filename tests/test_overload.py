"""The envelope's load-factor limit: a pull-up (elevator hard-over to its negative limit,
trailing edge up, at 2 s) ends the flight with ExitStatus.OVERLOAD on both plants when
envelope.load_factor_max is set, at the first recorded row whose normal load factor
n = -accel_body_z / g0 passes the limit (every earlier row inside it); left out, the same
flight is not ended by its load factor (no limit by default)."""
from __future__ import annotations

import numpy as np
import pytest

import ftcbed
from ftcbed.fdm.units import G0_MPS2
from ftcbed.flight.record import ExitStatus
from ftcbed.scenario.schema import load_scenario

N_MAX = 2.0
SCENARIO = """\
name: pull-up
seed: 3
duration_s: 6.0
initial: {altitude_m: 1000.0, airspeed_mps: 25.0}
reference: {initial_deg: 0.0, prefilter: second_order}
plant: {name: jsbsim}
faults:
  - {target: elevator, kind: hardover, start_s: 2.0, magnitude: -1}
envelope:
  alpha_stall_deg: 60.0
  gamma_max_deg: 90.0
  pitch_rate_max_deg_s: 3600.0
"""


def _fly(tmp_path, plant: str, limit: bool):
    text = SCENARIO + (f"  load_factor_max: {N_MAX}\n" if limit else "")
    path = tmp_path / f"pull-up-{plant}-{limit}.yaml"
    path.write_text(text)
    return ftcbed.fly(path, plant=plant)


@pytest.mark.parametrize("plant", ["jsbsim", "ideal"])
def test_pull_up_beyond_the_limit_ends_in_overload(tmp_path, plant):
    rec = _fly(tmp_path, plant, limit=True)
    assert rec.meta["exit_status"] == ExitStatus.OVERLOAD.value
    n = -np.asarray(rec["accel_body_mps2"])[:, 2] / G0_MPS2
    assert n[-1] > N_MAX
    assert np.all(n[:-1] <= N_MAX)
    t = np.asarray(rec["t_s"])
    assert t[-1] > 2.0                  # after the fault, not at the start


@pytest.mark.parametrize("plant", ["jsbsim", "ideal"])
def test_no_limit_by_default(tmp_path, plant):
    rec = _fly(tmp_path, plant, limit=False)
    assert rec.meta["exit_status"] != ExitStatus.OVERLOAD.value
    n = -np.asarray(rec["accel_body_mps2"])[:, 2] / G0_MPS2
    assert n.max() > N_MAX              # the same pull-up passes the limit unlimited


def test_schema_checks_the_limit(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(SCENARIO + "  load_factor_max: 0.5\n")
    with pytest.raises(ValueError, match="load_factor_max"):
        load_scenario(path)
