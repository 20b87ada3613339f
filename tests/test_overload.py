"""The envelope's load-factor limit: a pull-up (elevator hard-over to its negative limit,
trailing edge up, at 2 s) ends the flight with ExitStatus.OVERLOAD on both plants when
envelope.load_factor_max is set, at the first recorded row whose normal load factor
n = -accel_body_z / g0 passes the limit (every earlier row inside it); left out, the same
flight is not ended by its load factor (the Aerosonde has no limit by default). Otherwise a
limit comes only from a known category: envelope.category, or the bundled aircraft's
documented one (load_category.BUNDLED_CATEGORIES); military, research and unknown aircraft
have none."""
from __future__ import annotations

import numpy as np
import pytest

import ftcbed
from ftcbed.fdm.jsbsim.load_category import BUNDLED_CATEGORIES, limit_load_factors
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


@pytest.mark.parametrize("category,weight_lbf,expected", [
    ("normal", 2000.0, (3.8, -1.52)),           # the formula's 4.10 capped at 3.8
    ("normal", 12500.0, (2.1 + 24000.0 / 22500.0, -0.4 * (2.1 + 24000.0 / 22500.0))),
    ("commuter", 14000.0, (3.1, -1.24)),        # 2.1 + 1.0, negative 0.4 n
    ("transport", 14000.0, (3.1, -1.0)),        # 25.337: 2.1 + 1.0, negative -1
    ("transport", 150000.0, (2.5, -1.0)),       # the formula's 2.25 raised to 2.5
    ("utility", None, (4.4, -1.76)),
    ("aerobatic", None, (6.0, -3.0)),
    ("sailplane", None, (5.3, -2.65)),          # CS-22.337 utility
])
def test_category_load_factors(category, weight_lbf, expected):
    n_max, n_min, _ = limit_load_factors(category, weight_lbf)
    assert (n_max, n_min) == pytest.approx(expected, abs=1e-12)


def _envelope(tmp_path, aircraft: str | None, extra: str = ""):
    v = {"T38": 150.0}.get(aircraft, 45.0)      # inside the aircraft's speed range
    path = tmp_path / "env.yaml"
    text = SCENARIO if aircraft is None else SCENARIO.replace(
        "plant: {name: jsbsim}", f"plant: {{name: jsbsim, aircraft: {aircraft}}}").replace(
        "airspeed_mps: 25.0", f"airspeed_mps: {v}")
    path.write_text(text + extra)
    return load_scenario(path).envelope


def test_load_limit_only_where_the_category_is_known(tmp_path):
    """The c172x (tabled: normal, 2450 lbf) gets 3.8 / -1.52 g; the T38 (military, not
    tabled) none, unless the scenario names its category; the scenario's load-factor keys
    win over either; the Aerosonde stays without a limit (its records unchanged)."""
    assert BUNDLED_CATEGORIES["c172x"] == ("normal", 2450.0)
    env = _envelope(tmp_path, "c172x")
    assert (env.load_factor_max, env.load_factor_min) == pytest.approx((3.8, -1.52), abs=1e-12)
    env = _envelope(tmp_path, "T38")
    assert env.load_factor_max is None and env.load_factor_min is None
    env = _envelope(tmp_path, "T38", "  category: aerobatic\n")
    assert (env.load_factor_max, env.load_factor_min) == (6.0, -3.0)
    env = _envelope(tmp_path, "c172x", "  category: transport\n  design_weight_kg: 6350.29318\n"
                    "  load_factor_min: -2.0\n")            # 14 000 lb
    assert (env.load_factor_max, env.load_factor_min) == pytest.approx((3.1, -2.0), abs=1e-9)
    env = _envelope(tmp_path, None)
    assert env.load_factor_max is None and env.load_factor_min is None


@pytest.mark.parametrize("extra,match", [
    ("  category: fighter\n", r"envelope\.category: 'fighter' is not one of"),
    ("  category: transport\n", r"envelope\.category: transport needs envelope\.design_weight_kg"),
    ("  category: utility\n  design_weight_kg: 1000\n", r"envelope\.design_weight_kg: only with"),
])
def test_category_keys_are_strict(tmp_path, extra, match):
    with pytest.raises(ValueError, match=match):
        _envelope(tmp_path, "T38", extra)
