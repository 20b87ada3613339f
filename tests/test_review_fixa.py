"""Defects of a new-user review (one test each): validate checks the plant's axes as run does,
a campaign whose runs cannot fly, the stop message's count, every mistake at once, a
--set's mistake blamed on the --set."""
from __future__ import annotations

from pathlib import Path

import pytest

from ftcbed.cli.main import main
from ftcbed.scenario.config import ConfigError
from ftcbed.scenario.schema import load_scenario, scenario_from_text

ROOT = Path(__file__).resolve().parent.parent
CALM = ROOT / "scenarios" / "paper-calm.yaml"


def _err(capsys) -> list[str]:
    return [e for e in capsys.readouterr().err.splitlines() if e.strip()]


def test_4_a_bad_seed_and_a_bad_section_value_are_both_reported():
    with pytest.raises(ConfigError) as e:
        scenario_from_text("name: t\nduration_s: 10\nseed: -3\n"
                           "initial: {airspeed_mps: \"25\"}\n", "m.yaml")
    assert [x.text.split(":")[:3] for x in e.value.errors] == [
        ["m.yaml", "3", " seed"], ["m.yaml", "4", " initial.airspeed_mps"]]


def test_4_a_rejected_field_gives_no_cascade_from_its_default():
    # the plant is rejected: the default (aerosonde) envelope must not judge 120 m/s, and a
    # check naming two fields (control_rate_hz with sim_rate_hz) is left for later
    with pytest.raises(ConfigError) as e:
        scenario_from_text("name: t\nduration_s: 10\nseed: -3\nsim_rate_hz: 10\n"
                           "initial: {airspeed_mps: 120.0}\nplant: {name: 3}\n", "m.yaml")
    keys = [x.key for x in e.value.errors]
    assert keys == ["seed", "sim_rate_hz", "plant.name"], keys


def test_5_a_cross_field_mistake_of_a_set_names_the_set(capsys):
    with pytest.raises(ConfigError) as e:
        load_scenario(CALM, ("sim_rate_hz=333",))
    assert e.value.where == "--set sim_rate_hz=333" and e.value.key == "control_rate_hz"
    assert main(["validate", str(CALM), "--set", "sim_rate_hz=333"]) == 2
    assert _err(capsys)[0].startswith("ftcbed: error: --set sim_rate_hz=333: control_rate_hz: ")
    # the file's own mistake still names its line
    with pytest.raises(ConfigError) as e:
        load_scenario(CALM, ("control_rate_hz=333",))
    assert e.value.where == "--set" and e.value.key == "control_rate_hz"


C172 = ("name: c172-ail\nduration_s: 30.0\ninitial: {altitude_m: 1000.0, airspeed_mps: 45.0}\n"
        "reference: {initial_deg: 0.0}\nplant: {name: jsbsim, aircraft: c172x}\nfaults:\n"
        "  - {target: aileron, kind: stuck, start_s: 5.0}\n"
        "  - {target: rudder, kind: hardover, magnitude: 1, start_s: 10.0}\n"
        "  - {target: \"engine[0]\", kind: effectiveness, magnitude: 0.5, start_s: 15.0}\n")


@pytest.mark.parametrize("sets, line", [
    (["plant.name=ideal"], "{f}:7: faults.0.target: the ideal plant is longitudinal: it has no "
                           "aileron"),
    (["faults.2.target=engine[1]"], "--set: faults.2.target: the c172x has no engine[1] "),
    (["faults.0.target=aileron_left", "plant.aircraft=aerosonde"],
     "--set: faults.0.target: the aerosonde has no aileron_left "),
])
def test_1_validate_refuses_what_the_plant_refuses_naming_the_key(tmp_path, capsys, sets, line):
    f = tmp_path / "c172-ail.yaml"
    f.write_text(C172)
    assert main(["validate", str(f)]) == 0
    capsys.readouterr()
    args = [a for s in sets for a in ("--set", s)]
    assert main(["validate", str(f), *args]) == 2
    err = _err(capsys)
    assert len(err) == 1 and err[0].startswith("ftcbed: error: " + line.format(f=f)), err
    # run refuses it the same way, before writing anything
    out = tmp_path / "out"
    assert main(["run", str(f), *args, "--out", str(out), "--no-figures"]) == 2
    assert _err(capsys) == err and not out.exists()


@pytest.mark.parametrize("aircraft", ["aerosonde", "c172x"])
def test_1_the_axes_known_before_building_are_the_built_plants(aircraft):
    from ftcbed.fdm.jsbsim.plant import JSBSimPlant
    from ftcbed.plants import PLANTS, PlantSetup
    caps, targets = PLANTS.get("jsbsim").load().axes(PlantSetup(aircraft, 120.0))
    plant = JSBSimPlant(aircraft, 120.0)
    assert (caps, targets) == (plant.capabilities, plant.fault_targets)


def test_1_validate_checks_the_axes_without_jsbsim(tmp_path):
    """`validate` makes run's plant checks from the resolved aircraft (its model file and
    its wrapper's cache entry): JSBSim is never imported, no FDM built (issue 22: start-up),
    and the refusal is the same line."""
    import subprocess
    import sys

    from ftcbed.fdm.jsbsim.aircraft import resolve_aircraft
    resolve_aircraft("c172x")          # the wrapper in its cache, as after a first use
    f = tmp_path / "c172-ail.yaml"
    f.write_text(C172)
    code = ("import sys; from ftcbed.cli.main import main; code = main(sys.argv[1:]); "
            "print(code, sorted(m for m in sys.modules if m.split('.')[0] == 'jsbsim' or "
            "m in ('ftcbed.flight.assemble', 'ftcbed.fdm.jsbsim.plant', "
            "'ftcbed.fdm.jsbsim.airframe')))")
    for sets, want in (((), "0"), (("faults.2.target=engine[1]",), "2")):
        args = [a for s in sets for a in ("--set", s)]
        r = subprocess.run([sys.executable, "-c", code, "validate", str(f),
                            str(ROOT / "scenarios" / "paper-case15.yaml"), *args],
                           cwd=ROOT, capture_output=True, text=True, timeout=300)
        assert r.stdout.splitlines()[-1] == f"{want} []", r.stdout + r.stderr
    assert r.stderr.startswith("ftcbed: error: --set: faults.2.target: the c172x has no "
                               "engine[1] "), r.stderr


LAW_PLUGIN = '''
from ftcbed.controller.base import Diagnostics
from ftcbed.fdm.plant import Command


class EngineLaw:
    capabilities = frozenset({"engine_commands"})

    def __init__(self, setup, params=None):
        self.period_s, self.name = setup.period_s, "englaw"

    def reset(self):
        pass

    def update(self, t, o, ref):
        return Command(-0.05, 0.5)

    @property
    def diagnostics(self):
        return Diagnostics()
'''


@pytest.mark.parametrize("controller, what, cap", [
    ("{name: proposed, lateral: {name: hold}}", "aileron and rudder", "lateral_commands"),
    ("{name: \"englaw:EngineLaw\"}", "per-engine throttle", "engine_commands"),
])
def test_1_validate_refuses_a_law_whose_commands_the_plant_does_not_take(
        tmp_path, capsys, controller, what, cap):
    """A law with a lateral law (FullAxis) or a plug-in declaring engine commands, on the
    ideal plant: validate says so at the controller key's line, as run refuses it."""
    (tmp_path / "englaw.py").write_text(LAW_PLUGIN)
    f = tmp_path / "law.yaml"
    f.write_text("name: law\nduration_s: 1.0\nplant: {name: ideal}\n"
                 f"controller: {controller}\n")
    assert main(["validate", str(f), "--set", "plant.name=jsbsim"]) == 0
    capsys.readouterr()
    assert main(["validate", str(f)]) == 2
    msg = (f"controller: the law commands the {what}, which the ideal plant does not take "
           f"({cap}; the ideal model is longitudinal)")
    assert _err(capsys) == [f"ftcbed: error: {f}:4: {msg}"]
    out = tmp_path / "out"
    assert main(["run", str(f), "--out", str(out), "--no-figures"]) == 2
    err = _err(capsys)
    assert len(err) == 1 and err[0].endswith(msg) and not out.exists(), err


MINI = ROOT / "tests" / "data" / "mini.yaml"


def _aileron_campaign(tmp_path, plants="[ideal]"):
    p = tmp_path / "c.yaml"
    p.write_text(f"scenario: {MINI}\nset: [duration_s=1.0, "
                 "'faults=[{target: aileron, kind: stuck, start_s: 0.5}]']\n"
                 f"seeds: 1-2\nplants: {plants}\n")
    return p


def test_2_a_campaign_no_run_of_which_can_fly_is_bad_input(tmp_path, capsys):
    c = _aileron_campaign(tmp_path)
    out = tmp_path / "o"
    assert main(["campaign", str(c), "--out", str(out), "--jobs", "1"]) == 2
    err = _err(capsys)
    assert len(err) == 1 and "no run can fly" in err[0] and \
        "faults.0.target: the ideal plant is longitudinal: it has no aileron" in err[0], err
    assert not out.exists()
    assert main(["validate", str(c)]) == 2
    assert "no run can fly" in _err(capsys)[0]


def test_2_runs_ending_in_plant_error_count_as_failed(tmp_path):
    from ftcbed.campaign.orchestrate import is_failure, run_campaign
    from ftcbed.campaign.sweep import load_campaign
    camp = load_campaign(_aileron_campaign(tmp_path))
    res = run_campaign(camp, tmp_path / "o")        # the API flies it: each is plant_error
    assert {r["status"] for r in res.rows} == {"plant_error"}
    assert res.n_flown == 1 and res.n_failed == 1    # the seeds share one calm flight
    assert is_failure("controller_error") and is_failure("timeout")
    assert not is_failure("completed") and not is_failure("diverged")


def test_3_the_stop_message_counts_the_runs_that_have_a_result(tmp_path, capsys, monkeypatch):
    import os
    import signal
    from ftcbed.campaign import orchestrate
    real = orchestrate.run_campaign

    def signalled(*args, **kw):     # SIGTERM before anything flies: no run has a result
        os.kill(os.getpid(), signal.SIGTERM)
        return real(*args, **kw)
    monkeypatch.setattr(orchestrate, "run_campaign", signalled)
    c = tmp_path / "c.yaml"
    c.write_text(f"scenario: {MINI}\nset: [duration_s=1.0, 'wind={{model: physical, "
                 "turbulence: {intensity: light}}']\nseeds: 1-3\nplants: [ideal]\n")
    assert main(["campaign", str(c), "--out", str(tmp_path / "o"), "--jobs", "1"]) == 143
    err = capsys.readouterr().err
    assert "campaign stopped by SIGTERM: 0 of 3 runs have a result" in err, err


def _start_grandchild(path, hang):
    import subprocess
    import time
    g = subprocess.Popen(["sleep", "60"])
    Path(path).write_text(str(g.pid))
    if hang:
        time.sleep(60)
    return g.pid


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


@pytest.mark.parametrize("hang", [False, True])
def test_3_nothing_a_worker_started_outlives_its_task_or_a_stop(tmp_path, hang):
    import time
    from ftcbed.campaign.executor import LocalExecutor
    mark = tmp_path / "pid"
    ex = LocalExecutor(jobs=1)
    got = []
    t0 = time.monotonic()
    # hang: the worker is still running when stop() turns true; else it returns, leaving
    # its own child behind
    done = ex.run([("a", _start_grandchild, (str(mark), hang))], lambda k, o: got.append(o),
                  stop=lambda: hang and mark.exists())
    assert done is (not hang) and time.monotonic() - t0 < 30
    pid = int(mark.read_text())
    deadline = time.monotonic() + 5
    while _alive(pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(pid), f"the worker's child {pid} outlived it"
    assert ex.children == [] and (hang or got[0].status == "ok")
