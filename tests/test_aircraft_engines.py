"""Engines of every kind running at the trim (issue 24, item 1): per engine type, a bundled
aircraft that has it trims with the engine reporting running and nonzero thrust. Piston:
c172x (JSBSim's trim) and p51d (its propeller is at rest after init_running and its
autothrottle writes the throttle: trimmed by flying), turbine: T37, turboprop: DHC6,
electric: JSBSim bundles no fixed-wing with a working electric engine (the Pterosaur's
'dummy' has 0 W), so the pa28 with JSBSim's electric147kW. Rocket: the bundled X15 and x24b
carry empty propellant tanks (gliders as bundled): not here."""
from __future__ import annotations

import os
import shutil
import tempfile

import pytest

os.environ.setdefault("FTCBED_CACHE_DIR", tempfile.mkdtemp(prefix="ftcbed-test-cache-"))

from ftcbed.fdm.jsbsim import aircraft as acm  # noqa: E402
from ftcbed.fdm.jsbsim.airframe import c_stdout_silenced  # noqa: E402
from ftcbed.fdm.jsbsim.trim import trim_aircraft  # noqa: E402

LBF_N = 4.4482216152605


def _trim(spec, v, h):
    ac = acm.resolve_aircraft(spec)
    fdm = ac.new_fdm(1.0 / 120.0)
    with c_stdout_silenced():
        tp = trim_aircraft(fdm, v, h, 0.0, (ac.elevator.min_rad, ac.elevator.max_rad),
                           ac.alpha_max_rad)
    n = fdm.get_propulsion().get_num_engines()
    return ac, fdm, tp, n


def _engine_type(ac, i=0) -> str:
    text = acm._strip_comments((ac.root / "aircraft" / ac.name / f"{ac.name}.xml").read_text())
    import re
    name = re.findall(r'<engine\s+file="([^"]+)"', text)[i]
    for d in (ac.root / "aircraft" / ac.name / "Engines", acm.BUNDLED_ROOT / "engine"):
        f = d / f"{name}.xml"
        if f.is_file():
            return re.search(r"<(\w+_engine)\b", f.read_text()).group(1)
    raise AssertionError(name)


@pytest.mark.parametrize("spec, v, h, kind, method", [
    ("c172x", 45.0, 1000.0, "piston_engine", "jsbsim"),
    ("p51d", 110.0, 2000.0, "piston_engine", "time-march"),
    ("T37", 100.0, 2000.0, "turbine_engine", "jsbsim"),
    ("DHC6", 60.0, 1000.0, "turboprop_engine", "jsbsim"),
])
def test_engine_runs_at_the_trim(spec, v, h, kind, method):
    ac, fdm, tp, n = _trim(spec, v, h)
    assert _engine_type(ac) == kind
    assert tp.method == method
    for i in range(n):
        assert fdm[f"propulsion/engine[{i}]/set-running"] == 1.0, i
        assert fdm[f"propulsion/engine[{i}]/thrust-lbs"] * LBF_N > 100.0, i
    pm = fdm.get_property_manager()
    if pm.hasNode("propulsion/engine/engine-rpm"):
        assert fdm["propulsion/engine/engine-rpm"] > 300.0
    # the engines see ftcbed's throttle (the p51d's own autothrottle writes it too)
    assert fdm["fcs/throttle-pos-norm"] == pytest.approx(tp.throttle, abs=1e-9)


def test_electric_engine_runs_at_the_trim(tmp_path):
    d = tmp_path / "epa28"
    shutil.copytree(acm.BUNDLED_ROOT / "aircraft" / "pa28", d)
    main = d / "pa28.xml"
    text = main.read_text()
    assert '<engine file="engIO360C">' in text
    (d / "epa28.xml").write_text(text.replace('<engine file="engIO360C">',
                                              '<engine file="electric147kW">'))
    main.unlink()
    ac, fdm, tp, n = _trim(str(d), 45.0, 1000.0)
    assert _engine_type(ac) == "electric_engine"
    # JSBSim's FGElectric keeps no running flag (set-running reads 0): it runs when it
    # draws power
    assert fdm["propulsion/engine/thrust-lbs"] * LBF_N > 100.0
    assert fdm["propulsion/engine/power-hp"] > 10.0
