"""The JSBSim plant's direct property reads (fdm/jsbsim/direct.py): with compiled kernels the
observation kernel calls SGPropertyNode::getDoubleValue itself. Checked here: it is used with
the pinned jsbsim, every node it reads gives exactly what the bindings' get_double_value()
gives at every step of a flight that moves every observed value, a whole record is the same
bit for bit either way, and anything that does not check out falls back to the getters."""
from __future__ import annotations

import math
import os

import numpy as np
import pytest

os.environ.setdefault("JSBSIM_DEBUG", "0")

from ftcbed.fdm import jit  # noqa: E402
from ftcbed.fdm.jsbsim.plant import _OBSERVED, JSBSimPlant  # noqa: E402
from ftcbed.fdm.plant import Command, FaultState, InitialCondition, WindSample  # noqa: E402

IC = InitialCondition(altitude_m=1000.0, airspeed_mps=25.0)
TURB = {"type": "milspec", "severity": 3, "w20_mps": 8.0}


def _compiled():
    if not jit.enabled():
        pytest.skip("Numba is off (FTCBED_JIT=0): the plant reads through the getters only")
    from ftcbed.fdm.jsbsim import direct as jsbsim_direct
    return jsbsim_direct


def _gust(k):
    return WindSample(wind_ned_mps=(2.0 * math.sin(0.3 * k), -1.0 + 0.5 * math.cos(0.2 * k),
                                    0.3 * math.sin(0.7 * k)),
                      gust_pqr_rad_s=(0.0, 0.01 * math.sin(0.5 * k), 0.0))


def test_the_pinned_jsbsim_is_read_directly_and_exactly():
    """Every observed node, read by the compiled kernel and by its getter, bit for bit, at
    each of 240 steps with a fault, native turbulence, a changing wind and command (so that
    every value moves), and on the wrapper's object layout (pointer after the vtable)."""
    jd = _compiled()
    plant = JSBSimPlant(native_turbulence=TURB)
    plant.reset(IC, 3)
    assert plant.reads == "direct"
    plant.apply_faults(FaultState(elevator_effectiveness=0.6, elevator_bias_rad=0.01))
    trim = plant.trim_command()
    addr, ptrs = plant._reads
    nodes = plant._observed_nodes
    out = np.empty(len(nodes))
    seen = []
    for k in range(240):
        plant.step(Command(trim.elevator_cmd_rad + 0.01 * math.sin(0.1 * k),
                           trim.throttle_cmd + 0.05 * math.sin(0.13 * k)), _gust(k))
        jd.read_nodes(np.uintp(addr), ptrs, out)
        want = np.array([n.get_double_value() for n in nodes])
        assert np.array_equal(out.view(np.uint64), want.view(np.uint64)), [
            (_OBSERVED[i], out[i], want[i]) for i in np.flatnonzero(out != want)]
        seen.append(want)
    moved = np.ptp(np.array(seen), axis=0) > 0
    # everything but the constants of this flight moved (mass, wheels off the ground,
    # density at a nearly constant altitude)
    assert {_OBSERVED[i] for i in np.flatnonzero(~moved)} <= {"mass", "wow", "rho"}


def test_a_record_is_the_same_either_way():
    """paper-case15 (faults, wind) flown with direct reads and with the getters: every
    record column equal bit for bit (the same C++ getter behind both)."""
    _compiled()
    from ftcbed.flight.assemble import assemble
    from ftcbed.scenario.schema import load_scenario
    from pathlib import Path
    sc = load_scenario(Path(__file__).resolve().parent.parent / "scenarios" / "paper-case15.yaml",
                       ("duration_s=25",))
    recs = []
    for direct in (True, False):
        flight = assemble(sc, "jsbsim")
        assert flight.plant.reads == "direct"
        if not direct:
            flight.plant._reads = None
        recs.append(flight.fly())
        assert flight.plant.reads == ("direct" if direct else "bindings")
        # the record says which way its plant read (meta.versions.plant_reads)
        assert recs[-1].meta.versions["plant_reads"] == flight.plant.reads
    a, b = (r.arrays for r in recs)
    assert a.keys() == b.keys()
    for name in a:
        assert np.array_equal(a[name].view(np.uint64), b[name].view(np.uint64)), name


def test_the_pointer_is_located_or_nothing_is():
    """node_pointer_offset finds the one word that tells nodes apart, and refuses when no
    word or more than one does, or when the objects are not one type of wrapper."""
    jd = _compiled()
    plant = JSBSimPlant()
    pm = plant.fdm.get_property_manager()
    a = plant._observed_nodes[0]
    a2 = pm.get_node(a.get_fully_qualified_name(), False)
    b = plant._observed_nodes[1]
    assert jd.node_pointer_offset(a, a2, b) == 3 * 8      # jsbsim 1.3.3: after the vtable
    assert jd.node_pointer_offset(a, a2, a2) is None      # nothing tells them apart
    assert jd.node_pointer_offset(a, b, a2) is None       # different nodes, not "same"
    assert jd.node_pointer_offset(a, a2, object()) is None


def test_anything_unverified_falls_back_to_the_getters(monkeypatch):
    """Another jsbsim version, a missing symbol, a kernel that reads wrong values: the
    plant reads through the getters (the numbers stay those of the getters)."""
    jd = _compiled()
    import jsbsim
    monkeypatch.setattr(jsbsim, "__version__", "9.9.9")
    assert JSBSimPlant().reads == "bindings"
    monkeypatch.undo()
    monkeypatch.setattr(jd, "GETTER_SYMBOL", "_ZNK14SGPropertyNode13noSuchFunctionEv")
    assert JSBSimPlant().reads == "bindings"
    monkeypatch.undo()
    assert JSBSimPlant().reads == "direct"

    read = jd.read_nodes

    def shifted(addr, ptrs, out):         # reads each node's neighbour: must be refused
        read(addr, np.roll(ptrs, 1), out)
    monkeypatch.setattr(jd, "read_nodes", shifted)
    assert JSBSimPlant().reads == "bindings"


def test_python_kernels_read_through_the_getters():
    """With FTCBED_JIT=0 there is no compiled reader: direct_reads declines (a child
    process, since the choice is made once per process)."""
    import subprocess
    import sys
    code = ("from ftcbed.fdm.jsbsim.plant import JSBSimPlant; from ftcbed.fdm.jsbsim import direct as jd; "
            "print(JSBSimPlant().reads, jd.read_nodes)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, "FTCBED_JIT": "0", "JSBSIM_DEBUG": "0"},
                         cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["bindings", "None"]
