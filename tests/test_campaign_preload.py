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
