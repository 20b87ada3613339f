"""The envelope's load-factor limit: a pull-up (elevator hard-over to its negative limit,
trailing edge up, at 2 s) ends the flight with ExitStatus.OVERLOAD on both plants when
envelope.load_factor_max is set, at the first recorded row whose normal load factor
n = -accel_body_z / g0 passes the limit (every earlier row inside it); left out, the same
flight is not ended by its load factor (the Aerosonde has no limit by default). A wrapped
aircraft's default is its certification category's limit load factor by weight (14 CFR
23.337 / 25.337, CS-22.337 for a glider)."""
from __future__ import annotations

import numpy as np
import pytest

import ftcbed
from ftcbed.fdm.jsbsim.aircraft import load_factor_limits, resolve_aircraft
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


@pytest.mark.parametrize("weight_lbf,n_engines,expected", [
    (2000.0, 1, (3.8, -1.52)),                  # part 23: the formula's 4.10 capped at 3.8
    (12500.0, 2, (2.1 + 24000.0 / 22500.0, -0.4 * (2.1 + 24000.0 / 22500.0))),
    (14000.0, 2, (3.1, -1.0)),                  # part 25: 2.1 + 1.0, negative -1
    (150000.0, 4, (2.5, -1.0)),                 # part 25: the formula's 2.25 raised to 2.5
    (1000.0, 0, (5.3, -2.65)),                  # a sailplane: CS-22 utility
])
def test_category_load_factors(weight_lbf, n_engines, expected):
    n_max, n_min, _ = load_factor_limits(weight_lbf, n_engines)
    assert (n_max, n_min) == pytest.approx(expected, abs=1e-12)


def test_wrapped_aircraft_default_limit_from_its_weight(tmp_path):
    """The c172x's envelope without load-factor keys gets 14 CFR 23.337 at the weight JSBSim
    loads it with; the Aerosonde's stays without a limit (its records unchanged)."""
    from ftcbed.fdm.jsbsim.fgfdm import c_stdout_silenced
    with c_stdout_silenced():
        w = resolve_aircraft("c172x").new_fdm(1.0 / 120.0)["inertia/weight-lbs"]
    n = min(3.8, 2.1 + 24000.0 / (w + 10000.0))
    path = tmp_path / "c172x.yaml"
    path.write_text(SCENARIO.replace("plant: {name: jsbsim}",
                                     "plant: {name: jsbsim, aircraft: c172x}")
                    .replace("airspeed_mps: 25.0", "airspeed_mps: 45.0"))
    env = load_scenario(path).envelope
    assert env.load_factor_max == pytest.approx(n, rel=1e-12)
    assert env.load_factor_min == pytest.approx(-0.4 * n, rel=1e-12)
    path.write_text(SCENARIO)
    env = load_scenario(path).envelope
    assert env.load_factor_max is None and env.load_factor_min is None
