"""The ideal plant's compiled kernels (fdm/ideal.py through ftcbed.fdm.jit.kernel).

- Compiled == Python, bit for bit: the same flights (the plant stepped directly under every
  fault kind, a varying wind with gust and (56) terms, both speed models, travel limits on
  and off; and paper-case15 through the loop with its faults and wind) in two fresh
  processes, FTCBED_JIT=1 (Numba) and FTCBED_JIT=0 (the same source as Python), every
  Observation field and record column compared with ==.
- `_hypot_cpython` (the compiled model's hypotenuse) == math.hypot bit for bit, compiled
  and as Python, over random arguments of several scales and the special values.
- One RK4 step (`_rk4`) against scipy's DOP853 at rtol 1e-13 on the same right-hand side,
  from a state off trim in a wind: the local error of a 4th-order method is O(h^5), so it
  is bounded by C h^5 and halving h divides it by ~32 (asserted 28..36).
- The fault model kernels (`surface`, `thrust_n`) against values written out by hand, and
  `_clip` against the builtins min/max on signed zeros and NaN.
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ftcbed.fdm import ideal
from ftcbed.fdm.jsbsim.airframe import atmosphere_density_kgm3, load_airframe
from ftcbed.fdm.plant import FaultState

ROOT = Path(__file__).resolve().parent.parent

# Flown in a fresh process per backend (the backend is chosen at import): writes every
# Observation field of a directly stepped plant and every record column of paper-case15
# (100 Hz plant) to an .npz, and the backend to stdout.
_FLIGHTS = r'''
import dataclasses, math, sys
import numpy as np
from ftcbed.fdm import jit
from ftcbed.fdm.ideal import IdealPlant
from ftcbed.fdm.plant import Command, FaultState, InitialCondition, NOMINAL, WindSample
from ftcbed.flight.assemble import assemble
from ftcbed.scenario.schema import load_scenario

FAULTS = [NOMINAL, FaultState(elevator_effectiveness=0.4, elevator_bias_rad=0.01),
          FaultState(elevator_stuck=True), FaultState(elevator_zero=True),
          FaultState(elevator_hardover=1), FaultState(elevator_hardover=-1),
          FaultState(elevator_runaway_rate_rad_s=0.05), FaultState(elevator_limit_scale=0.3),
          FaultState(throttle_effectiveness=0.2, throttle_bias=-0.1),
          FaultState(throttle_stuck=True), FaultState(elevator_effectiveness=-1.0)]
out = {}
for sm in ("constant", "dynamic"):
    for lim in (False, True):
        p = IdealPlant(sim_rate_hz=200.0, speed_model=sm, elevator_limits=lim)
        rows = [dataclasses.astuple(p.reset(InitialCondition(heading_rad=0.7, gamma_rad=0.02), 0))]
        tc = p.trim_command()
        for i in range(1200):              # 6 s, a new fault every 0.5 s
            t = i / 200.0
            if i % 100 == 0:
                p.apply_faults(FAULTS[(i // 100) % len(FAULTS)])
            cmd = Command(tc.elevator_cmd_rad + 0.5 * math.sin(3 * t),
                          tc.throttle_cmd + 0.3 * math.sin(t))
            w = WindSample((2 * math.sin(t), 1.5 * math.cos(2 * t), 0.5 * math.sin(5 * t)),
                           (0.0, 0.02 * math.sin(7 * t), 0.0),
                           (0.001 * math.sin(t), 0.002 * math.cos(t), 0.01 * math.sin(2 * t)))
            if i % 3 == 0:
                p.advance(cmd, w)
            else:
                rows.append(dataclasses.astuple(p.step(cmd, w)))
        flat = [[float(v) for f in r[:-1] for v in (f if isinstance(f, tuple) else (f,))]
                for r in rows]
        out[f"direct_{sm}_{lim}"] = np.array(flat)
rec = assemble(load_scenario("scenarios/paper-case15.yaml", ("sim_rate_hz=100",)), "ideal").fly()
for k, a in rec.items():
    a = np.asarray(a)
    if a.dtype.kind == "f":
        out["case15_" + k] = a
np.savez(sys.argv[1], **out)
print(jit.backend())
'''


def _fly(tmp_path, jit_flag):
    path = tmp_path / f"flights_{jit_flag}.npz"
    env = dict(os.environ, FTCBED_JIT=jit_flag)
    r = subprocess.run([sys.executable, "-c", _FLIGHTS, str(path)], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    with np.load(path) as z:
        return r.stdout.strip(), {k: z[k] for k in z.files}


def test_compiled_equals_python_bit_for_bit(tmp_path):
    backend, compiled = _fly(tmp_path, "1")
    if not backend.startswith("numba"):
        pytest.skip("Numba not available: nothing is compiled")
    backend_py, python = _fly(tmp_path, "0")
    assert backend_py == "python"
    assert compiled.keys() == python.keys()
    assert any(k.startswith("case15_") for k in compiled) and len(compiled) > 20
    differ = {k: float(np.nanmax(np.abs(compiled[k] - python[k]))) for k in compiled
              if compiled[k].shape != python[k].shape
              or not np.array_equal(compiled[k], python[k], equal_nan=True)}
    assert not differ, differ
    # the flights are not trivial: faults and wind moved the state
    d = compiled["direct_dynamic_True"]
    assert np.ptp(d[:, 3]) > 0.1 and np.ptp(compiled["case15_alpha_rad"]) > 0.01


def _hypot_cases():
    rng = np.random.default_rng(14)
    xs, ys = [], []
    for sx, sy in ((25.0, 3.0), (1.0, 1.0), (1e3, 1e-3), (1e-300, 1e-300), (1e-309, 1e-310), (1e150, 1e160)):
        xs += (rng.normal(size=20000) * sx).tolist()
        ys += (rng.normal(size=20000) * sy).tolist()
    special = [0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 1.7976931348623157e308,
               math.inf, -math.inf, math.nan, 3.0, 4.0, 1.0]
    for a in special:
        for b in special:
            xs.append(a)
            ys.append(b)
    return xs, ys


@pytest.mark.parametrize("which", ["compiled", "python"])
def test_hypot_port_equals_math_hypot(which):
    """Equal bits (NaN where math.hypot gives NaN) over 120 000 random pairs and 144 pairs
    of special values (zeros, subnormals, the largest float, infinities, NaN)."""
    fn = ideal._hypot_cpython
    if which == "python":
        fn = getattr(fn, "py_func", fn)
    bad = []
    for x, y in zip(*_hypot_cases()):
        want, got = math.hypot(x, y), fn(x, y)
        if not (got == want or (math.isnan(got) and math.isnan(want))) or \
                math.copysign(1.0, got) != math.copysign(1.0, want):
            bad.append((x, y, want, got))
    assert not bad, bad[:5]


AF = load_airframe()
RHO = atmosphere_density_kgm3(1000.0)


@pytest.mark.parametrize("speed_model", ["constant", "dynamic"])
def test_one_rk4_step_against_dop853(speed_model):
    """From a state off trim (q = 0.2 rad/s, alpha 4 deg above trim, elevator 3 deg off,
    a tailwind, an updraft, a pitch gust, (56) terms), one `_rk4` step of h against DOP853
    (rtol 1e-13, atol 1e-15) on `_rhs` over the same h, all six states (north and altitude
    from 0 so that the reference's relative tolerance is tight on them). The local error of
    RK4 is C h^5: measured max 4.1e-9 (h = 20 ms), 1.3e-10 (10 ms), 4.0e-12 (5 ms) for
    both speed models (altitude the largest; ratios 32.1-32.2 = 2^5). Asserted: below
    4e-8 (h / 20 ms)^5 (10x margin) and each halving dividing it by 28..36 (a 3rd-order
    local error would give 16)."""
    p = ideal.IdealParams(AF, RHO, speed_model)
    par = ideal.constants(p)
    a0, de0, t0 = ideal.trim(AF, RHO, 25.0, 0.0)
    x0 = (0.01, a0 + math.radians(4.0) + 0.01, 0.2, 25.0, 0.0, 0.0)
    u = (de0 + math.radians(3.0), t0, 2.0, 0.8, 0.03, 0.002, -0.001, 0.05)

    def f(t, x):
        return ideal._rhs(x[0], x[1], x[2], x[3], u, par)

    errs = []
    for h in (0.02, 0.01, 0.005):
        ref = solve_ivp(f, (0.0, h), x0, method="DOP853", rtol=1e-13, atol=1e-15).y[:, -1]
        got = np.array(ideal._rk4(x0, u, par, h))
        errs.append(float(np.max(np.abs(got - ref))))
    for h, e in zip((0.02, 0.01, 0.005), errs):
        assert e < 4e-8 * (h / 0.02) ** 5, errs
    for coarse, fine in zip(errs[:-1], errs[1:]):
        assert 28.0 < coarse / fine < 36.0, errs
    # the step did something: q moved by more than the error by orders of magnitude
    assert abs(ideal._rk4(x0, u, par, 0.02)[2] - x0[2]) > 1e-3


P_LIM = ideal.IdealParams(AF, RHO, "constant", elevator_limits=True)
P_FREE = ideal.IdealParams(AF, RHO, "constant", elevator_limits=False)
LO, HI = AF.elevator_min_rad, AF.elevator_max_rad


@pytest.mark.parametrize("fault, de0, de_prev, p, want", [
    (FaultState(), 0.1, 0.0, P_FREE, 0.1),
    (FaultState(), 10.0, 0.0, P_FREE, 10.0),                          # the paper: no limits
    (FaultState(), 10.0, 0.0, P_LIM, HI),
    (FaultState(elevator_effectiveness=0.4, elevator_bias_rad=0.01), 0.1, 0.0, P_FREE,
     0.4 * 0.1 + 0.01),
    (FaultState(elevator_stuck=True), 0.3, -0.05, P_FREE, -0.05),
    (FaultState(elevator_zero=True), 0.3, -0.05, P_FREE, 0.0),
    (FaultState(elevator_hardover=1), 0.0, 0.0, P_FREE, HI),
    (FaultState(elevator_hardover=-1), 0.0, 0.0, P_FREE, LO),
    (FaultState(elevator_runaway_rate_rad_s=0.5), 0.0, 0.1, P_FREE, 0.1 + 0.5 * 0.01),
    (FaultState(elevator_runaway_rate_rad_s=0.5), 0.0, HI, P_FREE, HI),  # stops at travel
    (FaultState(elevator_limit_scale=0.5), 1.0, 0.0, P_FREE, HI * 0.5),
    (FaultState(elevator_limit_scale=0.5), -1.0, 0.0, P_FREE, LO * 0.5),
])
def test_surface_fault_model(fault, de0, de_prev, p, want):
    assert ideal.surface(de0, fault, de_prev, p, 0.01) == want


def test_thrust_fault_model():
    tmax = AF.thrust_max_n
    assert ideal.thrust_n(0.5, FaultState(), P_FREE) == tmax * 0.5
    assert ideal.thrust_n(0.5, FaultState(throttle_effectiveness=0.2, throttle_bias=0.1),
                          P_FREE) == tmax * (0.2 * 0.5 + 0.1)
    assert ideal.thrust_n(1.5, FaultState(), P_FREE) == tmax
    assert ideal.thrust_n(-0.5, FaultState(), P_FREE) == 0.0
    assert ideal.thrust_n(0.5, FaultState(throttle_stuck=True), P_FREE, 12.5) == 12.5
    # stuck with no previous thrust: as if healthy
    assert ideal.thrust_n(0.5, FaultState(throttle_stuck=True), P_FREE) == tmax * 0.5


@pytest.mark.parametrize("x, lo, hi", [(-0.0, 0.0, 1.0), (0.0, -0.0, 1.0), (math.nan, 0.0, 1.0),
                                       (2.0, 0.0, math.nan), (0.5, 0.0, 1.0), (-1.0, 0.0, 1.0),
                                       (1.0, 0.0, 1.0), (3.0, 0.0, 1.0), (0.5, math.nan, 1.0)])
def test_clip_has_the_builtins_semantics(x, lo, hi):
    want = min(max(x, lo), hi)
    for fn in (ideal._clip, getattr(ideal._clip, "py_func", ideal._clip)):
        got = fn(x, lo, hi)
        assert json.dumps(got) == json.dumps(want)          # NaN and the sign of zero too
        assert math.copysign(1.0, got) == math.copysign(1.0, want)


def test_a_pickled_plant_flies_on_as_the_original():
    """The plant holds its kernels' compiled entry points (not picklable): a pickled copy
    (and a deep copy) finds them again and steps to the same state, bit for bit."""
    import copy
    import pickle
    from ftcbed.fdm.ideal import IdealPlant
    from ftcbed.fdm.plant import Command, InitialCondition, WindSample
    cmd, wind = Command(-0.02, 0.45), WindSample(wind_ned_mps=(1.0, -0.5, 0.2))
    for duplicate in (lambda p: pickle.loads(pickle.dumps(p)), copy.deepcopy):
        p = IdealPlant(sim_rate_hz=100.0)
        p.reset(InitialCondition(), 0)
        p.step(cmd, wind)
        q = duplicate(p)
        for plant in (p, q):
            plant.advance(cmd, wind)
        a, b = p.step(cmd, wind), q.step(cmd, wind)
        assert a == b and abs(a.t_s - 0.03) < 1e-12
        assert [x.hex() for x in p.x] == [x.hex() for x in q.x]
