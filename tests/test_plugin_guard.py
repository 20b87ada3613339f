"""A plug-in that misbehaves (issue 23): in any method, in any way, the flight ends with a
named status, its outputs and one line saying which method failed where; ftcbed's working
directory, numpy error state and stdout stay ftcbed's (ftcbed/flight/guard.py)."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from ftcbed.cli.main import main
from ftcbed.flight.record import Record

ROOT = Path(__file__).resolve().parent.parent
MINI = ROOT / "tests" / "data" / "mini.yaml"     # 4 s, ideal plant

LAW = '''
import math, os, sys
import numpy as np
from dataclasses import dataclass
from ftcbed.fdm.plant import Command
from ftcbed.controller.base import Diagnostics
{at_import}

@dataclass(frozen=True)
class Params:
    k: float = 1.0
    def __post_init__(self):
        {in_post_init}

class Law:
    Params = Params
    def __init__(self, setup, params=None):
        self.period_s, self.name = setup.period_s, "law"
        {in_init}
    def reset(self):
        {in_reset}
    def update(self, t, o, ref):
        if t > 0.5:
            {in_update}
        return Command(-0.05, 0.5)
    @property
    def diagnostics(self):
        if self.t_bad:
            {in_diagnostics}
        return Diagnostics(gamma_ref_rad=0.0)
    t_bad = False
'''

RAISES = {"ValueError": "raise ValueError('planted')", "RuntimeError": "raise RuntimeError('planted')",
          "SystemExit": "sys.exit(0)", "KeyboardInterrupt": "raise KeyboardInterrupt",
          "AttributeError": "raise AttributeError('planted')",
          # the law's own arithmetic on a healthy state is its failure, not a divergence
          "ZeroDivisionError": "1 / 0", "OverflowError": "math.exp(1000.0)"}
_n = [0]


def _law(tmp_path: Path, **code) -> str:
    """Write a plug-in law module with `code` in its methods; its 'module:Class' name."""
    _n[0] += 1
    name = f"guardlaw_{os.getpid()}_{_n[0]}"
    body = {k: "pass" for k in ("at_import", "in_post_init", "in_init", "in_reset",
                                "in_update", "in_diagnostics")}
    body.update(code)
    (tmp_path / f"{name}.py").write_text(LAW.format(**body))
    return f"{name}:Law"


def _run(tmp_path, capsys, *args):
    rc = main([str(a) for a in ("run", MINI, "--no-figures", *args)])
    cap = capsys.readouterr()
    return rc, cap.out, [line for line in cap.err.splitlines() if line.strip()]


@pytest.fixture(autouse=True)
def _plugin_path(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(tmp_path)


@pytest.mark.parametrize("method, where", [("reset()", "in_reset"), ("update()", "in_update"),
                                           ("diagnostics", "in_diagnostics")])
@pytest.mark.parametrize("kind", sorted(RAISES))
def test_a_law_failing_in_any_method_ends_named_with_outputs(tmp_path, capsys, method, where,
                                                             kind):
    code = {where: RAISES[kind]}
    if where == "in_diagnostics":      # fail after the first ticks
        code["in_update"] = "self.t_bad = True"
    law = _law(tmp_path, **code)
    rc, out, err = _run(tmp_path, capsys, "--controller", law, "--out", "o")
    assert rc == 1, (rc, err)
    errors = [e for e in err if e.startswith("ftcbed: error:")]
    assert len(errors) == 1 and f"controller {law} failed in {method}" in errors[0], err
    assert kind in errors[0] and f"{law.split(':')[0]}.py:" in errors[0], errors
    rec = Record.load(tmp_path / "o" / "record.npz")
    assert rec.meta.exit_status == "controller_error" and method in rec.meta.error
    assert (tmp_path / "o" / "metrics.json").is_file()
    if method != "reset()":
        assert rec.meta.exit_time_s >= 0.5     # what flew before is kept


@pytest.mark.parametrize("ret, status, text", [
    ("return 'up'", "controller_error", "must return an ftcbed.fdm.plant.Command, got str"),
    ("return (-0.05, 0.5)", "controller_error", "got tuple"),
    ("return Command('-0.05', 0.5)", "controller_error", "elevator_cmd_rad must be a real number"),
    ("return Command(-0.05, None)", "controller_error", "throttle_cmd must be a real number"),
    ("return Command(float('nan'), 0.5)", "diverged", "is not finite"),
    ("return Command(-0.05, math.inf)", "diverged", "is not finite"),
    ("return Command(-1e300, 0.5)", "controller_error", "beyond"),
])
def test_a_command_of_the_wrong_kind_is_named(tmp_path, capsys, ret, status, text):
    law = _law(tmp_path, in_update=ret)
    rc, out, err = _run(tmp_path, capsys, "--controller", law, "--out", "o")
    assert rc == 1
    assert any("failed in update() at t=0.51 s" in e and text in e for e in err), err
    rec = Record.load(tmp_path / "o" / "record.npz")
    # one time: the tick at which update() was called (its row not recorded), as the line says
    assert rec.meta.exit_status == status and rec.meta.exit_time_s == pytest.approx(0.51)


@pytest.mark.parametrize("diag, text", [
    ("return Diagnostics(d_hat=(1.0, 2.0))", "Diagnostics.d_hat must be 3 floats"),
    ("return Diagnostics(gamma_ref_rad='0')", "Diagnostics.gamma_ref_rad must be a float"),
    ("return Diagnostics(z=np.zeros((3, 3)))", "Diagnostics.z must be 3 floats"),
    ("return 42", None),                    # an object with no such fields: all optional
    ("return None", None),
])
def test_diagnostics_of_the_wrong_shape_are_named_missing_ones_are_not(tmp_path, capsys, diag,
                                                                        text):
    law = _law(tmp_path, in_update="self.t_bad = True", in_diagnostics=diag)
    rc, out, err = _run(tmp_path, capsys, "--controller", law, "--out", "o")
    rec = Record.load(tmp_path / "o" / "record.npz")
    if text is None:
        assert rc == 0 and rec.meta.exit_status == "completed", err
        assert np.isnan(rec["gamma_ref_rad"][-1])       # not reported: NaN, not a failure
    else:
        assert rc == 1 and rec.meta.exit_status == "controller_error"
        assert any("failed in diagnostics" in e and text in e for e in err), err


@pytest.mark.parametrize("kind", ["SystemExit", "KeyboardInterrupt", "RuntimeError"])
@pytest.mark.parametrize("where", ["at_import", "in_init", "in_post_init"])
def test_a_failure_while_building_is_exit_2_with_file_and_line(tmp_path, capsys, where, kind):
    law = _law(tmp_path, **{where: RAISES[kind]})
    mod = law.split(":")[0]
    sc = tmp_path / "s.yaml"
    sc.write_text(MINI.read_text() + f'controller: {{name: "{law}", params: {{k: 2.0}}}}\n')
    rc = main([str(a) for a in ("run", sc, "--no-figures", "--out", "o")])
    err = [e for e in capsys.readouterr().err.splitlines() if e.strip()]
    assert rc == 2 and len(err) == 1, err
    line = next(i for i, t in enumerate((tmp_path / f"{mod}.py").read_text().splitlines(), 1)
                if RAISES[kind] in t)
    if where == "in_post_init":
        assert f"{sc}:" in err[0] and "controller.params" in err[0] and kind in err[0] or \
            "sys.exit" in err[0], err
    else:
        assert f"{mod}.py:{line}" in err[0] and (kind in err[0] or "sys.exit" in err[0]), err
    assert not (tmp_path / "o").exists()


def test_the_process_state_stays_ftcbeds(tmp_path, capsys):
    law = _law(tmp_path, in_reset="os.chdir('/'); np.seterr(all='raise')",
               in_update="print('law says hi'); np.float64(1e308) * 10; os.chdir('/')")
    before = np.geterr()
    rc, out, err = _run(tmp_path, capsys, "--controller", law)   # the default --out
    assert rc == 0, err
    assert Path.cwd() == tmp_path and np.geterr() == before
    assert (tmp_path / "out" / "mini-ideal" / "record.npz").is_file()   # where it was asked
    assert "law says hi" not in out and "law says hi" in "\n".join(err)  # stdout: ftcbed's
    assert not any("RuntimeWarning" in e or "overflow" in e for e in err), err


PLANT = '''
from ftcbed.plants import ideal as _ideal
class P:
    def __init__(self, setup, params=None):
        self._p = _ideal(setup)
        self.name, self.dt_s, self.n = "p", self._p.dt_s, 0
        self.capabilities = ("paper56_terms",)
    def reset(self, ic, seed):
        {in_reset}
        return self._p.reset(ic, seed)
    def apply_faults(self, f):
        self._p.apply_faults(f)
    def advance(self, c, w):
        self._p.advance(c, w)
    def step(self, c, w):
        self.n += 1
        if self.n > 50:
            {in_step}
        return self._p.step(c, w)
    def trim_command(self):
        return self._p.trim_command()
'''


@pytest.mark.parametrize("where, code, text", [
    ("in_step", "raise RuntimeError('planted')", "RuntimeError: planted"),
    ("in_step", "raise SystemExit(3)", "sys.exit(3)"),
    ("in_step", "return 'obs'", "must return an ftcbed.fdm.plant.Observation"),
    ("in_reset", "raise KeyboardInterrupt", "KeyboardInterrupt"),
])
def test_a_plugin_plant_failure_is_plant_error(tmp_path, capsys, where, code, text):
    _n[0] += 1
    name = f"guardplant_{os.getpid()}_{_n[0]}"
    body = {"in_reset": "pass", "in_step": "pass", where: code}
    (tmp_path / f"{name}.py").write_text(PLANT.format(**body))
    rc, out, err = _run(tmp_path, capsys, "--plant", f"{name}:P", "--out", "o")
    assert rc == 1, err
    method = "step()" if where == "in_step" else "reset()"
    assert any(f"plant {name}:P failed in {method}" in e and text in e for e in err), err
    rec = Record.load(tmp_path / "o" / "record.npz")
    assert rec.meta.exit_status == "plant_error"


def test_the_ideal_models_math_on_a_huge_command_is_a_named_termination():
    """simulate() with an unguarded law whose command makes the ideal model's math raise."""
    from ftcbed.fdm.plant import Command
    from ftcbed.flight.assemble import assemble
    from ftcbed.flight.simulate import simulate
    from ftcbed.scenario.schema import load_scenario

    class Huge:
        name, period_s = "huge", 0.01

        def reset(self):
            pass

        def update(self, t, o, ref):
            return Command(-1.7e308 if t > 0.5 else -0.05, 0.5)

        from ftcbed.controller.base import NO_DIAGNOSTICS as diagnostics

    f = assemble(load_scenario(MINI), "ideal")
    rec = simulate(f.plant, Huge(), f.reference, f.wind_field, f.faults, f.initial,
                   sim_rate_hz=1000, control_rate_hz=100, duration_s=2.0)
    assert rec.meta.exit_status == "diverged", rec.meta.error
    assert rec.meta.exit_time_s == pytest.approx(0.51, abs=0.011)
    assert rec.meta.error is None or "at t=0.51 s" in rec.meta.error


@pytest.mark.parametrize("attr, value, text", [
    ("n_engines", '"two"', "n_engines: must be an int >= 1, got str 'two'"),
    ("n_engines", "0", "n_engines: must be an int >= 1, got int 0"),
    ("lateral_limits_rad", '{"aileron": ("left", "right")}',
     "lateral_limits_rad: aileron must be two finite numbers min < max (rad)"),
    ("lateral_limits_rad", '{"rudder": (0.3, -0.3)}',
     "lateral_limits_rad: rudder must be two finite numbers min < max"),
    ("lateral_limits_rad", '{"flap": (-0.3, 0.3)}', "lateral_limits_rad: unknown surface 'flap'"),
    ("lateral_limits_rad", '[(-0.3, 0.3)]', "lateral_limits_rad: must be a mapping"),
])
def test_a_plugin_plants_optional_attributes_are_checked_when_built(tmp_path, capsys, attr,
                                                                     value, text):
    """Checked once at build time (guard.check_plant_attributes): exit 2 and one line naming
    the plug-in and the attribute, nothing written (not a traceback after the flight)."""
    _n[0] += 1
    name = f"guardplant_{os.getpid()}_{_n[0]}"
    (tmp_path / f"{name}.py").write_text(PLANT.format(in_reset="pass", in_step="pass")
                                         + f"    {attr} = {value}\n")
    rc, out, err = _run(tmp_path, capsys, "--plant", f"{name}:P", "--out", "o")
    assert rc == 2 and len(err) == 1, err
    assert f"plant {name}:P failed in {text}" in err[0], err
    assert not (tmp_path / "o").exists()


def test_a_plugin_plants_valid_lateral_limits_reach_the_record(tmp_path, capsys):
    _n[0] += 1
    name = f"guardplant_{os.getpid()}_{_n[0]}"
    (tmp_path / f"{name}.py").write_text(PLANT.format(in_reset="pass", in_step="pass")
                                         + "    lateral_limits_rad = {'aileron': (-0.3, 0.25)}\n"
                                         + "    n_engines = 1\n")
    rc, out, err = _run(tmp_path, capsys, "--plant", f"{name}:P", "--out", "o")
    assert rc == 0, err
    assert Record.load(tmp_path / "o" / "record.npz").meta.lateral_limits_rad == \
        {"aileron": [-0.3, 0.25]}


def test_a_plugin_plant_whose_capabilities_is_a_property_is_asked_when_built(tmp_path, capsys):
    """A subclass of IdealPlant (capabilities: a property of the class): the registry entry
    declares none, the built plant's are what the record says."""
    _n[0] += 1
    name = f"guardplant_{os.getpid()}_{_n[0]}"
    (tmp_path / f"{name}.py").write_text(
        "from ftcbed.fdm.ideal import IdealPlant\n"
        "class P(IdealPlant):\n"
        "    def __init__(self, setup, params=None):\n"
        "        super().__init__(setup.aircraft, setup.sim_rate_hz)\n")
    rc, out, err = _run(tmp_path, capsys, "--plant", f"{name}:P", "--out", "o")
    assert rc == 0, err
    assert "paper56_terms" in Record.load(tmp_path / "o" / "record.npz").meta.plant_capabilities


def test_a_plugin_whose_capabilities_are_not_names_is_one_line(tmp_path, capsys):
    _n[0] += 1
    name = f"guardplant_{os.getpid()}_{_n[0]}"
    (tmp_path / f"{name}.py").write_text(PLANT.format(in_reset="pass", in_step="pass")
                                         .replace("class P:", "class P:\n    capabilities = 3"))
    rc, out, err = _run(tmp_path, capsys, "--plant", f"{name}:P", "--out", "o")
    assert rc == 2 and len(err) == 1 and "capabilities must be a set of names, got int" in err[0], err
