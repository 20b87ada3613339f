"""ftcbed.campaign.store.preload: a worker forked from a preloaded process imports nothing
while it flies and writes its run (the imports, pymavlink's dialect for the .tlog, and
numpy's lazily imported parts are paid once, in the parent), so each worker's CPU is its
run's. Both plants, two laws, telemetry on, in a forked child."""
from __future__ import annotations

import json
import os
import sys

import pytest

from ftcbed.campaign.sweep import RunSpec, scenario_data
from ftcbed.flight.assemble import scenario_for_controller
from ftcbed.resources import scenarios_dir
from ftcbed.scenario.schema import load_scenario


@pytest.mark.slow   # a campaign flown by forked worker processes, end to end
@pytest.mark.skipif(not hasattr(os, "fork"), reason="fork: the campaign's local workers")
def test_forked_worker_of_a_preloaded_process_imports_nothing(tmp_path):
    base = load_scenario(scenarios_dir() / "paper-case14.yaml",
                         ("duration_s=1", "faults=[]", "reference.segments=[]"))
    specs = []
    for law in ("proposed", "pid"):
        sc = scenario_for_controller(base, law)
        for plant in ("jsbsim", "ideal"):
            d = scenario_data(sc)
            d["plant"]["name"] = plant
            d["outputs"]["figures"] = False
            assert d["outputs"]["telemetry"]["enabled"]
            specs.append(RunSpec(len(specs), (), sc.seed, plant, law, d))
    code = f"""
import json, os, sys
from ftcbed.campaign import store as st
from ftcbed.campaign.sweep import RunSpec
specs = [RunSpec.from_json(s) for s in json.loads(sys.argv[1])]
st.preload(specs)
store = st.Store({str(tmp_path / "store")!r}); store.lock()
out = []
for spec in specs:
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:
        before = set(sys.modules)
        doc = st.local_task(spec.to_json(), str(store.root), None)
        os.write(w, json.dumps([doc["status"], sorted(set(sys.modules) - before)]).encode())
        os._exit(0)
    os.close(w)
    data = b""
    while chunk := os.read(r, 1 << 16):
        data += chunk
    os.waitpid(pid, 0)
    out.append(json.loads(data))
print(json.dumps(out))
"""
    import subprocess
    r = subprocess.run([sys.executable, "-c", code, json.dumps([s.to_json() for s in specs])],
                       capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, FTCBED_JIT="0"))
    assert r.returncode == 0, r.stderr[-2000:]
    got = json.loads(r.stdout.strip().splitlines()[-1])
    assert [status for status, _ in got] == ["completed"] * 4
    assert [new for _, new in got] == [[]] * 4, got
    assert all((p / "telemetry.tlog").is_file() for p in (tmp_path / "store" / "runs").iterdir()
               if not p.name.startswith("."))


@pytest.mark.slow   # a campaign flown by forked worker processes, end to end
@pytest.mark.skipif(not hasattr(os, "fork"), reason="fork: the campaign's local workers")
def test_a_worker_flying_a_wind_not_preloaded_imports_no_scipy(tmp_path):
    """More distinct turbulent winds than PRELOAD_WINDS, the first PRELOAD_WINDS in the
    disk cache (a campaign before wrote them), the last not: the parent builds the cached
    ones without scipy; the last misses the cache in its worker, which computes its
    Dryden coefficients with the scipy.linalg the parent imported (no scipy module
    imported in the worker); the run completes."""
    from ftcbed.campaign.store import PRELOAD_WINDS
    base = load_scenario(scenarios_dir() / "light-turbulence.yaml",
                         ("duration_s=1", "faults=[]", "plant.name=ideal", "reference.segments=[]",
                          "wind.gusts=[]",
                          "outputs.figures=false", "outputs.telemetry.enabled=false"))
    specs = []
    for i in range(PRELOAD_WINDS + 1):       # airspeed: other filters, other coefficients
        d = scenario_data(scenario_for_controller(base, "proposed"))
        d["initial"]["airspeed_mps"] = 24.0 + 0.5 * i
        specs.append(RunSpec(i, (), base.seed, "ideal", "proposed", d))
    code = f"""
import json, os, sys
from ftcbed.campaign import store as st
from ftcbed.campaign.sweep import RunSpec
specs = [RunSpec.from_json(s) for s in json.loads(sys.argv[1])]
st.warm_up = lambda plants: None        # the kernels: not what this test is about
st.preload(specs[:int(sys.argv[2])])
if sys.argv[2] != str(len(specs)):
    sys.exit(0)
store = st.Store({str(tmp_path / "store")!r}); store.lock()
r, w = os.pipe()
pid = os.fork()
if pid == 0:
    before = set(sys.modules)
    doc = st.local_task(specs[-1].to_json(), str(store.root), None)
    new = sorted(m for m in set(sys.modules) - before if m.split(".")[0] == "scipy")
    os.write(w, json.dumps([doc["status"], new]).encode())
    os._exit(0)
os.close(w)
data = b""
while chunk := os.read(r, 1 << 16):
    data += chunk
os.waitpid(pid, 0)
print(data.decode())
"""
    import subprocess
    for n in (PRELOAD_WINDS, len(specs)):       # the cache written, then the campaign
        r = subprocess.run([sys.executable, "-c", code, json.dumps([s.to_json() for s in specs]),
                            str(n)], capture_output=True, text=True, timeout=300,
                           env=dict(os.environ, FTCBED_JIT="0", FTCBED_ARRAY_CACHE="1",
                                    FTCBED_CACHE_DIR=str(tmp_path / "cache")))
        assert r.returncode == 0, r.stderr[-2000:]
    assert len(list((tmp_path / "cache" / "arrays").glob("*.bin"))) > 0
    status, new = json.loads(r.stdout.strip().splitlines()[-1])
    assert status == "completed" and new == [], (status, new)


_NO_KERNEL_LOAD = """
import json, os, sys
from ftcbed.campaign import store as st
from ftcbed.campaign.sweep import RunSpec
from ftcbed.fdm import jit
specs = [RunSpec.from_json(s) for s in json.loads(sys.argv[1])]
st.preload(specs)
assert jit.enabled()
store = st.Store(sys.argv[2]); store.lock()
loaded = lambda: sum(len(d.overloads) for d in jit._SWITCH.forms.values())
out = []
for spec in specs:
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:
        before = loaded()
        doc = st.local_task(spec.to_json(), str(store.root), None)
        os.write(w, json.dumps([doc["status"], loaded() - before]).encode())
        os._exit(0)
    os.close(w)
    data = os.read(r, 1 << 16)
    os.waitpid(pid, 0)
    out.append(json.loads(data))
print(json.dumps(out))
"""


@pytest.mark.skipif(not hasattr(os, "fork"), reason="fork: the campaign's local workers")
def test_forked_worker_of_a_preloaded_process_loads_no_kernel(tmp_path):
    """With compiled kernels, `preload` (its warm-up) loads every compiled kernel a run
    calls, the metrics' common reference (prefilter_run) included: a forked worker
    flying and writing a turbulent JSBSim run and an ideal one loads none from the disk
    cache (each load is the dispatcher reading, unpickling and linking machine code)."""
    base = load_scenario(scenarios_dir() / "paper-case15.yaml",
                         ("duration_s=1", "faults.0.start_s=0.5", "faults.1.start_s=0.5",
                          "reference.segments.0.start_s=0.5", "outputs.figures=false",
                          "outputs.telemetry.enabled=false"))
    specs = []
    for plant in ("jsbsim", "ideal"):
        d = scenario_data(base)
        d["plant"]["name"] = plant
        specs.append(RunSpec(len(specs), (), base.seed, plant, "proposed", d))
    import subprocess
    r = subprocess.run([sys.executable, "-c", _NO_KERNEL_LOAD,
                        json.dumps([s.to_json() for s in specs]), str(tmp_path / "store")],
                       capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, FTCBED_JIT="1"))
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads(r.stdout.strip().splitlines()[-1]) == [["completed", 0]] * 2


_ONE_PLANT = """
import json, os, sys
from ftcbed.campaign import store as st
from ftcbed.campaign.sweep import RunSpec
specs = [RunSpec.from_json(s) for s in json.loads(sys.argv[1])]
st.preload(specs)
store = st.Store(sys.argv[2]); store.lock()
r, w = os.pipe()
pid = os.fork()
if pid == 0:
    before = set(sys.modules)
    doc = st.local_task(specs[0].to_json(), str(store.root), None)
    os.write(w, json.dumps([doc["status"], sorted(set(sys.modules) - before)]).encode())
    os._exit(0)
os.close(w)
data = os.read(r, 1 << 16)
os.waitpid(pid, 0)
print(json.dumps(["ftcbed.fdm.ideal" in sys.modules] + json.loads(data)))
"""


@pytest.mark.skipif(not hasattr(os, "fork"), reason="fork: the campaign's local workers")
@pytest.mark.parametrize("jit_mode", ["0", "1"])
def test_a_campaign_of_one_plant_does_not_preload_the_other(tmp_path, jit_mode):
    """`preload` of JSBSim runs only imports no ideal model (nor its kernels), and the
    forked worker flying one still imports nothing while it flies and writes its run."""
    base = load_scenario(scenarios_dir() / "paper-case14.yaml",
                         ("duration_s=1", "faults=[]", "reference.segments=[]",
                          "outputs.figures=false", "outputs.telemetry.enabled=false"))
    d = scenario_data(base)
    d["plant"]["name"] = "jsbsim"
    spec = RunSpec(0, (), base.seed, "jsbsim", "proposed", d)
    import subprocess
    r = subprocess.run([sys.executable, "-c", _ONE_PLANT, json.dumps([spec.to_json()]),
                        str(tmp_path / "store")], capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, FTCBED_JIT=jit_mode))
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads(r.stdout.strip().splitlines()[-1]) == [False, "completed", []]
