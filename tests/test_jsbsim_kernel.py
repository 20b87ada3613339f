"""The JSBSim plant's observed step: the compiled observation kernel against its own Python
source bit for bit, `new_observation` against the Observation constructor, every raw value
the plant passes on against its JSBSim property, and the reused previous wind against a
fresh read."""
from __future__ import annotations

import dataclasses
import math
import os
import pickle
import random
import struct

import pytest

os.environ.setdefault("JSBSIM_DEBUG", "0")

from ftcbed.fdm import jit  # noqa: E402
from ftcbed.fdm.jsbsim.airframe import FT_M  # noqa: E402
from ftcbed.fdm.jsbsim.observation import observation_fields  # noqa: E402
from ftcbed.fdm.jsbsim.plant import _OBSERVED, PROPERTIES, JSBSimPlant  # noqa: E402
from ftcbed.fdm.plant import (Command, FaultState, InitialCondition, Observation,  # noqa: E402
                       WindSample, new_observation)

IC = InitialCondition(altitude_m=1000.0, airspeed_mps=25.0)
FIELDS = [f.name for f in dataclasses.fields(Observation)]


def _bits(x):
    """x with every float as its IEEE bit pattern (NaN == NaN, -0.0 != 0.0), recursively."""
    if isinstance(x, tuple):
        return tuple(_bits(v) for v in x)
    if isinstance(x, float):
        return struct.pack("<d", x)
    return (type(x).__name__, x)


def _values(seed=0):
    """27 distinct field values of the types an Observation holds."""
    rnd = random.Random(seed)
    vals = [rnd.uniform(-1.0, 1.0) for _ in FIELDS]
    for name in ("d_true", "accel_body_mps2", "wind_ned_mps"):
        vals[FIELDS.index(name)] = tuple(rnd.uniform(-1.0, 1.0) for _ in range(3))
    vals[FIELDS.index("on_ground")] = True
    vals[FIELDS.index("extra")] = {"x": rnd.random()}
    return vals


# ----------------------------------------------------------------- new_observation
def test_new_observation_is_the_constructed_observation():
    vals = _values()
    fast, slow = new_observation(*vals), Observation(*vals)
    assert type(fast) is Observation
    assert fast == slow and repr(fast) == repr(slow)
    assert [getattr(fast, n) for n in FIELDS] == vals
    assert dataclasses.is_dataclass(fast) and dataclasses.fields(fast) == dataclasses.fields(slow)


def test_new_observation_is_frozen_and_replaceable():
    o = new_observation(*_values(1))
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.alpha_rad = 0.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        del o.q_rad_s
    # no new attribute either (CPython's frozen slots dataclass raises TypeError here, from
    # its __setattr__'s super() call: the same as a constructed Observation)
    with pytest.raises((AttributeError, TypeError)):
        o.not_a_field = 1.0
    r = dataclasses.replace(o, alpha_rad=0.25)
    assert type(r) is Observation and r.alpha_rad == 0.25 and r.q_rad_s == o.q_rad_s
    assert pickle.loads(pickle.dumps(o)) == o


def test_new_observation_needs_every_field():
    vals = _values(2)
    with pytest.raises(TypeError):
        new_observation(*vals[:-1])
    with pytest.raises(TypeError):
        new_observation(*vals, 0.0)


# ----------------------------------------------------------------- the kernel
def _raw(rnd):
    """A plausible raw property tuple (JSBSim units), in the order of _OBSERVED."""
    at = {k: rnd.uniform(-1.0, 1.0) for k in _OBSERVED}
    at.update(vt=rnd.uniform(30.0, 120.0), u=rnd.uniform(30.0, 110.0),
              vn=rnd.uniform(-100.0, 100.0), ve=rnd.uniform(-100.0, 100.0),
              rho=rnd.uniform(1.5e-3, 2.4e-3), thrust=rnd.uniform(0.0, 10.0),
              lat=rnd.uniform(-80.0, 80.0), lon=rnd.uniform(-180.0, 180.0),
              h=rnd.uniform(0.0, 3000.0), mass=rnd.uniform(0.5, 2.0),
              wow=float(rnd.random() < 0.5))
    return tuple(at[k] for k in _OBSERVED)


_SITE = (1.0 / 120.0, 120.0, math.radians(47.4), math.radians(8.5), 6.36e6, 6.39e6,
         math.cos(math.radians(47.4)))
_MODEL = (0.55, 13.5, 0.28, 3.45, 0.19, -0.38, -0.02, -3.6, -0.5, 1.13, 9.80665)


@pytest.mark.skipif(not jit.enabled(), reason="kernels run as Python (FTCBED_JIT=0)")
def test_kernel_compiled_equals_python_bit_for_bit():
    rnd = random.Random(14)
    py = observation_fields.py_func
    cases = []
    for _ in range(2000):
        raw = list(_raw(rnd))
        cases.append(raw)
    # the guarded branches: no horizontal speed (gamma' NaN), no airspeed (d_true NaN),
    # no air-relative u, w (alpha' NaN)
    for key in (("vn", "ve"), ("vt",), ("u", "w", "wind_n", "wind_e", "wind_d", "phi", "theta",
                                       "psi")):
        raw = list(_raw(rnd))
        for k in key:
            raw[_OBSERVED.index(k)] = 0.0
        cases.append(raw)
    nan_seen = [0, 0, 0]
    for raw in cases:
        raw = tuple(raw)
        wp = (rnd.uniform(-5, 5), rnd.uniform(-5, 5), rnd.uniform(-5, 5)) if raw[0] else (0.0,) * 3
        args = (raw, wp, _SITE, _MODEL, rnd.uniform(-0.3, 0.3), float(rnd.randrange(10**6)))
        got, want = observation_fields(*args), py(*args)
        assert _bits(got) == _bits(want)
        fields, gamma_dot, alpha_dot = got
        nan_seen[0] += math.isnan(gamma_dot)
        nan_seen[1] += math.isnan(alpha_dot)
        nan_seen[2] += math.isnan(fields[FIELDS.index("d_true")][0])
        assert isinstance(fields[FIELDS.index("on_ground")], bool)
    assert all(nan_seen), nan_seen      # every guarded branch was taken


def test_kernel_returns_the_observation_fields_in_order():
    """Kernel output t_s ... on_ground maps onto the dataclass's fields (everything but extra)."""
    raw = _raw(random.Random(3))
    fields, _, _ = observation_fields(raw, (0.0, 0.0, 0.0), _SITE, _MODEL, 0.0, 7.0)
    assert len(fields) == len(FIELDS) - 1 and FIELDS[-1] == "extra"
    o = new_observation(*fields, {})
    at = dict(zip(_OBSERVED, raw))
    assert o.t_s == 7.0 * _SITE[0]
    for name, key in (("gamma_rad", "gamma"), ("alpha_rad", "alpha"), ("q_rad_s", "q"),
                      ("theta_rad", "theta"), ("altitude_m", "h"), ("phi_rad", "phi"),
                      ("psi_rad", "psi"), ("beta_rad", "beta"), ("p_rad_s", "p"),
                      ("r_rad_s", "r"), ("elevator_rad", "elevator_pos"),
                      ("throttle", "throttle_applied")):
        assert getattr(o, name) == at[key], name
    assert o.airspeed_mps == at["vt"] * FT_M and o.groundspeed_mps == at["vg"] * FT_M
    assert o.climb_rate_mps == -at["vd"] * FT_M
    assert o.wind_ned_mps == (at["wind_n"] * FT_M, at["wind_e"] * FT_M, at["wind_d"] * FT_M)
    assert o.on_ground is (at["wow"] > 0.0)
    assert abs(o.latitude_deg - at["lat"]) <= 1e-12 * abs(at["lat"])


# ----------------------------------------------------------------- the plant
def _gusty(k):
    """A wind that changes every step (so alpha' sees a wind derivative)."""
    return WindSample(wind_ned_mps=(2.0 * math.sin(0.3 * k), -1.0 + 0.5 * math.cos(0.2 * k),
                                    0.3 * math.sin(0.7 * k)),
                      gust_pqr_rad_s=(0.0, 0.01 * math.sin(0.5 * k), 0.0))


@pytest.fixture(scope="module")
def plant():
    return JSBSimPlant()


def test_passed_on_values_are_their_properties(plant):
    """Each value _observe passes on by position is the property it names."""
    plant.reset(IC, 0)
    plant.apply_faults(FaultState(elevator_bias_rad=0.01))
    trim = plant.trim_command()
    for k in range(30):
        o = plant.step(Command(trim.elevator_cmd_rad + 0.002 * math.sin(k), trim.throttle_cmd),
                       _gusty(k))
    g = plant._get
    for key, prop in (("elevator_cmd_rad", "u0"), ("elevator_faulted_cmd_rad", "elevator_faulted"),
                      ("aileron_rad", "aileron_pos"), ("rudder_rad", "rudder_pos"),
                      ("q_aero_rad_s", "q_aero"), ("turb_p_rad_s", "turb_p"),
                      ("turb_q_rad_s", "turb_q"), ("turb_r_rad_s", "turb_r"),
                      ("q_dot_rad_s2", "qdot")):
        assert o.extra[key] == g[prop](), (key, PROPERTIES[prop])
    assert o.alpha_rad == g["alpha"]() and o.elevator_rad == g["elevator_pos"]()
    assert o.wind_ned_mps == tuple(g[k]() * FT_M for k in ("wind_n", "wind_e", "wind_d"))
    assert plant._wind_prev == tuple(g[k]() for k in ("wind_n", "wind_e", "wind_d"))
    assert o.t_s == 30 * plant.dt_s


def test_reused_previous_wind_equals_a_fresh_read(plant):
    """step() after step() takes the previous total wind from the last observation, after
    advance() it reads JSBSim: either must be JSBSim's total wind at the start of the step
    (the reference run sets it so), bit for bit."""
    trim = plant.trim_command()
    runs = []
    for force_read in (False, True):
        plant.reset(IC, 5)
        obs = []
        for k in range(60):
            if force_read:     # the reference: JSBSim's total wind read at the step's start
                plant._wind_prev = tuple(plant._get[k]() for k in ("wind_n", "wind_e", "wind_d"))
                plant._k_observed = plant._k     # (and step() must not read it again)
            cmd = Command(trim.elevator_cmd_rad, trim.throttle_cmd)
            if k % 3 == 2:
                plant.advance(cmd, _gusty(k))    # a sub-step now and then
            else:
                obs.append(plant.step(cmd, _gusty(k)))
        runs.append([(o.extra["alpha_dot_rad_s"], o.d_true) for o in obs])
    assert _bits(tuple(runs[0])) == _bits(tuple(runs[1]))
    assert any(abs(a) > 1e-3 for a, _ in runs[0])   # the wind derivative mattered
