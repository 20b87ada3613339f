"""The open testbed: one loop, one builder, the declared record, registries, plug-ins and the
conformance checkers (issue 10).

The example plug-in law (examples/pitch_pi.py) flies through a scenario file, the CLI,
compare and campaign; plug-in mistakes are exit 2 with one line; the checkers catch each
defect of deliberately broken implementations and pass every registered one.
"""
from __future__ import annotations

import ast
import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ftcbed.controller.base import Command, Diagnostics
from ftcbed.cli.main import main
from ftcbed.scenario.config import ConfigError
from ftcbed.flight.record import COLUMNS, Record, RunMeta, markdown_table, meta_markdown_table
from ftcbed.scenario.schema import load_scenario
from ftcbed.flight.simulate import SimulationError
from ftcbed.testing import ConformanceError, check_controller, check_plant, controller_problems, \
    plant_problems

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "pitch-pi.yaml"
CALM = ROOT / "scenarios" / "paper-calm.yaml"
MINI = ROOT / "tests" / "data" / "mini.yaml"     # 4 s, ideal plant, no fault


def _cli(*args) -> int:
    return main([str(a) for a in args])


# ------------------------------------------------------------------ the example plug-in
@pytest.fixture(scope="module")
def pi_ideal():
    import ftcbed
    return ftcbed.fly(EXAMPLE, plant="ideal", set={"duration_s": 25})


def test_example_flies_from_its_scenario_file(pi_ideal):
    """The plug-in flies paper-calm's step and fault on the ideal plant and the outputs name
    it. Measured post-fault max|e1| 2.79 deg on JSBSim (40 s); here 25 s on the ideal
    plant: the gamma step is tracked to within 3.5 deg and the flight completes."""
    rec = pi_ideal
    assert rec.meta.controller == "pitch_pi:PitchPI"
    assert rec.meta.controller_params == {"kp": 4.0, "ki_per_s": 2.0, "kq_s": 0.5,
                                          "bandwidth_rad_s": 5.0, "design": "fixed"}
    assert rec.meta.fixed_time_bound_s is None and rec.exit_status.ok
    e1 = np.degrees(rec["gamma_rad"] - rec["gamma_ref_rad"])
    assert np.max(np.abs(e1[rec["t_s"] >= 20.0])) < 3.5
    # gamma converges to the 5-deg command: within 0.3 deg over the last second
    assert abs(np.degrees(rec["gamma_rad"][-100:]).mean() - 5.0) < 0.3
    # a law without an observer: its d_hat column is NaN, not zeros
    assert np.all(np.isnan(rec["d_hat"]))


def test_example_through_the_cli(tmp_path, capsys):
    assert _cli("run", EXAMPLE, "--plant", "ideal", "--set", "duration_s=22", "--out",
                tmp_path / "run", "--no-figures") == 0
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["controller"] == "pitch_pi:PitchPI" and m["fixed_time_bound_s"] is None
    assert "(pitch_pi:PitchPI)" in capsys.readouterr().out
    # --controller is --set controller.name=...
    assert _cli("run", EXAMPLE, "--plant", "ideal", "--controller", "pid", "--set",
                "controller.params=null", "--set", "duration_s=21", "--out", tmp_path / "pid",
                "--no-figures") == 0
    assert json.loads((tmp_path / "pid" / "metrics.json").read_text())["controller"] == "pid"


def test_example_through_compare_and_campaign(tmp_path):
    assert _cli("compare", EXAMPLE, "--plants", "ideal", "--controllers",
                "pitch_pi:PitchPI,proposed", "--set", "duration_s=22", "--out", tmp_path / "c",
                "--no-figures") == 0
    doc = json.loads((tmp_path / "c" / "comparison.json").read_text())
    assert doc["labels"] == ["ideal-pitch_pi.PitchPI", "ideal-proposed"]
    assert doc["side_by_side"]["exit_status"] == {"ideal-pitch_pi.PitchPI": "completed",
                                                  "ideal-proposed": "completed"}
    # the two laws differ: their post-fault errors are not the same number
    pf = doc["side_by_side"]["post_fault.e1_max_abs_deg"]
    assert pf["ideal-pitch_pi.PitchPI"] != pf["ideal-proposed"]
    assert _cli("campaign", EXAMPLE, "--plants", "ideal", "--seeds", "1-2", "--jobs", "1",
                "--set", "duration_s=21", "--out", tmp_path / "k") == 0
    rows = (tmp_path / "k" / "campaign.csv").read_text().splitlines()
    assert len(rows) == 3 and all("pitch_pi:PitchPI" in r for r in rows[1:])


@pytest.mark.parametrize("text, message", [
    ('name: "no_such_module:Law"', "cannot import 'no_such_module'"),
    ('name: "pitch_pi:NoSuchLaw"', "has no 'NoSuchLaw'"),
    ('name: "pitch_pi:Command"', "does not meet the controller protocol"),
    ('name: "pitch_pi:PitchPI"\n  params: {kp: 1.0, kpp: 2.0}', "params.kpp: unknown key"),
    ('name: "pitch_pi:PitchPI"\n  params: {kp: fast}', "params.kp: must be a number"),
    ('name: "pitch_pi:PitchPI"\n  params: {kp: -1.0}', "params.kp: must be >= 0"),
])
def test_plugin_mistakes_exit_2_with_one_line(tmp_path, capsys, text, message):
    src = EXAMPLE.read_text().replace('name: "pitch_pi:PitchPI"\n  params: {kp: 4.0, ki_per_s: '
                                      '2.0, kq_s: 0.5}', text)
    sc = tmp_path / "bad.yaml"
    sc.write_text(src)
    (tmp_path / "pitch_pi.py").write_text((ROOT / "examples" / "pitch_pi.py").read_text())
    assert _cli("run", sc, "--plant", "ideal", "--out", tmp_path / "out", "--no-figures") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not (tmp_path / "out").exists()


def test_plugin_params_error_names_the_line(tmp_path):
    (tmp_path / "pitch_pi.py").write_text((ROOT / "examples" / "pitch_pi.py").read_text())
    p = tmp_path / "s.yaml"
    p.write_text(EXAMPLE.read_text().replace("kq_s: 0.5}", "kq_s: 0.5, ki: 1.0}"))
    with pytest.raises(ConfigError) as e:
        load_scenario(p)
    line = next(i for i, t in enumerate(p.read_text().splitlines(), 1) if "ki: 1.0" in t)
    assert e.value.line == line and "controller.params.ki" in str(e.value)


# ------------------------------------------------------------------ one loop
def test_simulate_refuses_a_controller_built_for_another_period():
    from ftcbed.flight.assemble import assemble
    flight = assemble(load_scenario(MINI))
    flight.controller.dt_s = 0.02          # a law built for 50 Hz in a 100 Hz loop
    with pytest.raises(SimulationError, match="0.02 s period"):
        flight.fly()


def test_one_loop_in_the_product():
    """No module of fdm/, controller/, ftcbed/ or bench/ other than ftcbed/flight/simulate.py steps a
    plant: `.step(` / `.advance(` calls on a plant appear only in the loop (and in the
    actuator wrapper, which forwards them, and the conformance checker, which tests them)."""
    allowed = {"ftcbed/flight/simulate.py", "fdm/actuator.py", "ftcbed/testing.py"}
    offenders = []
    for folder in ("fdm", "controller", "ftcbed", "bench"):
        for f in sorted((ROOT / folder).rglob("*.py")):
            rel = f.relative_to(ROOT).as_posix()
            if rel in allowed:
                continue
            for node in ast.walk(ast.parse(f.read_text())):
                if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and \
                        node.func.attr in ("step", "advance", "advance_steps") and \
                        "plant" in ast.unparse(node.func.value):
                    offenders.append(f"{rel}:{node.lineno}")
    assert not offenders, offenders


def test_one_tick_in_the_loop():
    """The tick is written once: inside ftcbed/flight/simulate.py the plant is stepped, its
    faults applied and the envelope checked only in FlightStepper._ticks, which both
    drivers (simulate, and ftcbed.gym's environments) go through; simulate itself only
    calls the stepper; no other module of the product applies faults to a plant or checks
    an envelope on a state."""
    tree = ast.parse((ROOT / "ftcbed/flight/simulate.py").read_text())
    where = {}
    for fn in ast.walk(tree):
        if isinstance(fn, ast.FunctionDef):
            for node in ast.walk(fn):     # plant.step, ... called or bound to a local name
                if isinstance(node, ast.Attribute) and "plant" in ast.unparse(node.value) and \
                        node.attr in ("step", "advance", "advance_steps", "apply_faults"):
                    where.setdefault(node.attr, set()).add(fn.name)
    for attr in ("step", "advance", "apply_faults"):
        assert where.get(attr) == {"_ticks"}, (attr, where)
    sim = next(f for f in tree.body if isinstance(f, ast.FunctionDef) and f.name == "simulate")
    names = {n.id for n in ast.walk(sim) if isinstance(n, ast.Name)} | \
        {n.attr for n in ast.walk(sim) if isinstance(n, ast.Attribute)}
    assert "FlightStepper" in names and not names & {"apply_faults", "advance", "check",
                                                      "sample", "measure", "put"}, names
    offenders = []
    for folder in ("fdm", "controller", "ftcbed", "bench"):
        for f in sorted((ROOT / folder).rglob("*.py")):
            rel = f.relative_to(ROOT).as_posix()
            if rel in {"ftcbed/flight/simulate.py", "fdm/actuator.py", "ftcbed/testing.py"}:
                continue
            for node in ast.walk(ast.parse(f.read_text())):
                if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and (
                        (node.func.attr == "apply_faults"
                         and "plant" in ast.unparse(node.func.value))
                        or (node.func.attr == "check"
                            and "envelope" in ast.unparse(node.func.value))):
                    offenders.append(f"{rel}:{node.lineno}")
    assert not offenders, offenders


# ------------------------------------------------------------------ the declared record
def test_record_columns_are_the_declaration(pi_ideal, tmp_path):
    assert list(pi_ideal) == [c.name for c in COLUMNS]
    for c in COLUMNS:
        a = pi_ideal[c.name]
        assert a.shape == ((pi_ideal.n_rows,) if c.width == 1 else (pi_ideal.n_rows, c.width)), c
    p = pi_ideal.save(tmp_path / "record.npz")
    back = Record.load(p)
    assert list(back) == list(pi_ideal)
    for k in pi_ideal:
        np.testing.assert_array_equal(back[k], pi_ideal[k])
    assert back.meta.to_dict() == json.loads(json.dumps(pi_ideal.meta.to_dict(), default=str))
    assert (p.stat().st_mode & 0o777) == 0o644


def test_docs_record_table_is_generated_from_the_declaration():
    doc = (ROOT / "docs" / "record.md").read_text()
    start, end = "<!-- columns:start -->", "<!-- columns:end -->"
    table = doc[doc.index(start) + len(start):doc.index(end)].strip()
    assert table == markdown_table(), "regenerate with: python -m ftcbed.record"


def _doc_between(start: str, end: str) -> str:
    doc = (ROOT / "docs" / "record.md").read_text()
    return doc[doc.index(start) + len(start):doc.index(end)].strip()


def test_docs_meta_table_is_generated_from_runmeta_and_lists_every_field():
    table = _doc_between("<!-- meta:start -->", "<!-- meta:end -->")
    assert table == meta_markdown_table(), "regenerate with: python -m ftcbed.flight.record --meta"
    names = [f.name for f in dataclasses.fields(RunMeta) if f.name != "extra"]
    keys = [row.split("|")[1].strip().strip("`") for row in table.splitlines()[2:]]
    assert keys == names                      # every field, once, in declaration order
    assert all(f.metadata["meaning"] for f in dataclasses.fields(RunMeta) if f.name != "extra")


def test_every_meta_key_of_a_flown_record_is_documented_and_plain_numpy_reads_it(tmp_path):
    """docs/record.md's numpy snippet on a record written by `ftcbed run`: the meta is a
    0-d str array holding JSON; each of its keys (the RunMeta fields and the extra key
    `aircraft`) is named in the meta section of docs/record.md."""
    out = tmp_path / "r"
    assert _cli("run", MINI, "--out", out, "--no-figures") == 0
    z = np.load(out / "record.npz")
    assert z["meta"].shape == () and z["meta"].dtype.kind == "U"
    meta = json.loads(str(z["meta"]))
    assert meta["exit_status"] == "completed" and "aircraft" in meta
    assert set(meta) == set(Record.load(out / "record.npz").meta)
    doc = (ROOT / "docs" / "record.md").read_text()
    section = doc[doc.index("## Meta (`record.meta`"):]
    missing = [k for k in meta if f"`{k}`" not in section]
    assert not missing, f"meta keys not in docs/record.md: {missing}"


def test_meta_keeps_full_fault_events_and_the_law_that_flew():
    import ftcbed
    rec = ftcbed.fly(MINI, plant="ideal", set={
        "duration_s": 3, "faults": [{"target": "elevator", "kind": "intermittent",
                                     "start_s": 1.0, "magnitude": 0.5, "period_s": 0.4,
                                     "duty": 0.25},
                                    {"target": "throttle", "kind": "effectiveness",
                                     "start_s": 1.0, "ramp_s": 1.5, "magnitude": 0.8}]})
    ev = rec.meta.fault_events
    assert ev[0]["period_s"] == 0.4 and ev[0]["duty"] == 0.25 and ev[1]["ramp_s"] == 1.5
    assert rec.meta.controller == "proposed"
    assert rec.meta.controller_params["gains"]["k11"] == 0.1
    assert rec.meta.fixed_time_bound_s == pytest.approx(2 / (math.sqrt(2) * 0.1) + 250)
    # the ramp is recorded as it happens: 0.8 reached at 2.5 s, halfway at 1.75 s
    t, eff = rec["t_s"], rec["fault_throttle_effectiveness"]
    assert eff[np.argmin(abs(t - 1.75))] == pytest.approx(0.9, abs=2e-3)


def test_to_pandas_when_pandas_is_installed(pi_ideal):
    pd = pytest.importorskip("pandas")
    df = pi_ideal.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == pi_ideal.n_rows
    np.testing.assert_array_equal(df["d_true.d1"].to_numpy(), pi_ideal["d_true"][:, 0])


def test_diagnostics_fields_are_optional():
    d = Diagnostics()
    assert all(math.isnan(x) for x in (d.gamma_ref_rad, d.x2d_rad, *d.d_hat, *d.p_hat, *d.z, *d.y))


# ------------------------------------------------------------------ registries
def test_schema_names_come_from_the_registries():
    from ftcbed.fdm.faults import FAULT_KINDS
    from ftcbed.controllers import CONTROLLERS
    from ftcbed.plants import PLANTS
    assert CONTROLLERS.builtin_names() == ("proposed", "fractional", "pid")
    assert PLANTS.builtin_names() == ("jsbsim", "ideal")
    assert "native_turbulence" in PLANTS.get("jsbsim").capabilities
    assert "paper56_terms" in PLANTS.get("ideal").capabilities
    assert "fixed_time_bound" in CONTROLLERS.get("proposed").capabilities
    assert set(FAULT_KINDS) >= {"effectiveness", "bias", "stuck", "hardover", "zero",
                                "rate_limit", "intermittent"}
    with pytest.raises(ConfigError, match="controller.name: unknown 'propsed'.*did you mean 'proposed'"):
        load_scenario(CALM, ("controller.name=propsed",))
    with pytest.raises(ConfigError, match="plant.name: unknown plant 'jsb'"):
        load_scenario(CALM, ("plant.name=jsb",))


def test_a_registered_fault_kind_flies_without_editing_ftcbed():
    """A new kind is one register_fault_kind call: here 'reversed_bias' (a bias of the
    opposite sign, for the test) acts through the existing FaultState fields."""
    from dataclasses import replace as rep
    from ftcbed.fdm.faults import FAULT_KINDS, FaultKind, register_fault_kind
    kind = FaultKind("test_reversed_bias", frozenset({"elevator"}), "rad",
                     lambda st, e, t, r: rep(st, elevator_bias_rad=-e.magnitude))
    register_fault_kind(kind)
    try:
        import ftcbed
        rec = ftcbed.fly(MINI, plant="ideal", set={"duration_s": 2, "faults": [
            {"target": "elevator", "kind": "test_reversed_bias", "start_s": 1.0,
             "magnitude": 0.05}]})
        t, b = rec["t_s"], rec["fault_elevator_bias_rad"]
        assert b[t < 1.0].max() == 0.0 and b[t > 1.0].min() == -0.05
    finally:
        del FAULT_KINDS["test_reversed_bias"]


def test_an_installed_packages_entry_point_names_a_controller(tmp_path, monkeypatch):
    """A package that declares [project.entry-points."ftcbed.controllers"] mylaw = ... is
    found by name (here a dist-info folder on sys.path, as pip would install it)."""
    dist = tmp_path / "mylaws-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: mylaws\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[ftcbed.controllers]\nmylaw = pitch_pi:PitchPI\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.syspath_prepend(str(ROOT / "examples"))
    from ftcbed.controllers import CONTROLLERS
    assert "mylaw" in CONTROLLERS.names()
    sc = load_scenario(MINI, ("controller.name=mylaw",))
    from ftcbed.flight.assemble import controller_for
    ctrl = controller_for(sc)
    assert type(ctrl._inner).__name__ == "PitchPI"   # behind the guard
    with pytest.raises(ConfigError, match="unknown 'mylaww'"):
        load_scenario(MINI, ("controller.name=mylaww",))


def test_capabilities_decide_notes_not_names():
    """A rate_limit fault needs actuator dynamics: the ideal plant says it has none; the
    ideal plant behind the elevator actuator (ftcbed.fdm.actuator) has them and says nothing."""
    from ftcbed.fdm.actuator import ElevatorActuator
    from ftcbed.fdm.ideal import IdealPlant
    from ftcbed.flight.assemble import assemble
    sc = load_scenario(MINI, ("faults=[{target: elevator, kind: rate_limit, start_s: 1.0, "
                              "magnitude: 0.2}]",))
    assert any("rate_limit fault has no effect" in n for n in assemble(sc, "ideal").notes)
    wrapped = ElevatorActuator(IdealPlant(sim_rate_hz=sc.sim_rate_hz), 0.05, 1.0, -0.4, 0.4)
    assert assemble(sc, wrapped).notes == ()


# ------------------------------------------------------------------ conformance
def _setup(period_s=0.01):
    from ftcbed.flight.assemble import controller_setup
    return dataclasses.replace(controller_setup(load_scenario(CALM)), period_s=period_s)


@pytest.mark.parametrize("name", ["proposed", "fractional", "pid", "pitch_pi:PitchPI"])
def test_every_registered_controller_conforms(name):
    from ftcbed.flight.assemble import controller_for
    sc = load_scenario(EXAMPLE if ":" in name else CALM)
    ctrl = controller_for(sc, name)
    check_controller(ctrl, period_s=0.01)


@pytest.mark.parametrize("which", ["ideal", "jsbsim", "ideal+actuator"])
def test_every_plant_conforms(which):
    from ftcbed.fdm.actuator import ElevatorActuator
    from ftcbed.fdm.jsbsim.airframe import load_airframe
    from ftcbed.fdm.ideal import IdealPlant
    from ftcbed.fdm.jsbsim.plant import JSBSimPlant
    af = load_airframe()
    plant = {"ideal": lambda: IdealPlant(sim_rate_hz=1000.0),
             "jsbsim": lambda: JSBSimPlant(sim_rate_hz=1000.0),
             "ideal+actuator": lambda: ElevatorActuator(IdealPlant(sim_rate_hz=1000.0),
                                                        af.elevator_tau_s,
                                                        af.elevator_rate_max_rad_s,
                                                        af.elevator_min_rad,
                                                        af.elevator_max_rad)}[which]()
    check_plant(plant)


class _Good:
    name = "good"

    def __init__(self, period_s=0.01):
        self.period_s = period_s
        self.reset()

    def reset(self):
        self.i = 0.0

    def update(self, t, o, ref):
        self.i += (ref.gamma_cmd_rad - o.gamma_rad) * self.period_s
        return Command(-0.12 - 0.5 * self.i, 0.4)

    @property
    def diagnostics(self):
        return Diagnostics()


class _NoReset(_Good):
    def reset(self):
        if not hasattr(self, "i"):
            self.i = 0.0


class _Degrees(_Good):
    def update(self, t, o, ref):
        c = super().update(t, o, ref)
        return Command(math.degrees(c.elevator_cmd_rad), c.throttle_cmd)


class _NaN(_Good):
    def update(self, t, o, ref):
        return Command(math.nan if t > 0.5 else -0.1, 0.4)


class _BadDiag(_Good):
    @property
    def diagnostics(self):
        return Diagnostics(d_hat=(0.0, 0.0))


class _NoUpdate:
    name, period_s = "x", 0.01

    def reset(self):
        pass

    diagnostics = Diagnostics()


@pytest.mark.parametrize("ctrl, finding", [
    (_NoReset(), "reset determinism"), (_Degrees(), "degrees"), (_NaN(), "non-finite"),
    (_BadDiag(), "diagnostics.d_hat"), (_NoUpdate(), "no attribute 'update'"),
    (_Good(0.02), "period contract"),
])
def test_checker_catches_each_controller_defect(ctrl, finding):
    assert controller_problems(_Good(), period_s=0.01) == []
    bad = controller_problems(ctrl, period_s=0.01)
    assert any(finding in b for b in bad), bad
    with pytest.raises(ConformanceError):
        check_controller(ctrl, period_s=0.01)


def _ideal():
    from ftcbed.fdm.ideal import IdealPlant
    return IdealPlant(sim_rate_hz=200.0)


class _AdvanceSkips:
    """advance() does nothing: not the same as step()."""

    def __init__(self):
        self.p = _ideal()
        self.name, self.dt_s = "skip", self.p.dt_s

    def reset(self, ic, seed):
        return self.p.reset(ic, seed)

    def apply_faults(self, f):
        self.p.apply_faults(f)

    def step(self, c, w):
        return self.p.step(c, w)

    def advance(self, c, w):
        pass

    def trim_command(self):
        return self.p.trim_command()


class _Noisy(_AdvanceSkips):
    """reset draws from an unseeded generator."""

    def advance(self, c, w):
        self.p.advance(c, w)

    def reset(self, ic, seed):
        import random
        o = self.p.reset(ic, seed)
        self.p.x = (self.p.x[0] + random.random() * 1e-6,) + tuple(self.p.x[1:])
        return o


class _StepsShort(_Noisy):
    """advance_steps(c, w, n) takes one sub-step too few."""

    def reset(self, ic, seed):
        return self.p.reset(ic, seed)

    def advance_steps(self, c, w, n):
        self.p.advance_steps(c, w, n - 1)


class _Knots(_Noisy):
    """reports airspeed in knots."""

    def reset(self, ic, seed):
        o = self.p.reset(ic, seed)
        return dataclasses.replace(o, airspeed_mps=o.airspeed_mps / 0.514444)


class _NaNPlant(_Noisy):
    def reset(self, ic, seed):
        return dataclasses.replace(self.p.reset(ic, seed), alpha_rad=math.nan)


@pytest.mark.parametrize("plant, finding", [
    (_AdvanceSkips(), "advance == step"), (_Noisy(), "reset determinism"),
    (_Knots(), "units at trim: airspeed"), (_NaNPlant(), "non-finite observation"),
    (_StepsShort(), "advance_steps == advance"),
])
def test_checker_catches_each_plant_defect(plant, finding):
    assert plant_problems(_ideal()) == []
    bad = plant_problems(plant)
    assert any(finding in b for b in bad), bad


# ------------------------------------------------------------------ import hygiene
# (the rooms and the import graph are checked in tests/test_architecture.py)
def test_controller_package_loads_without_jsbsim_or_orchestration():
    code = ("import sys, ftcbed.controller.proposed, ftcbed.controller.fractional, "
            "ftcbed.controller.pid, ftcbed.controller.sign_observer; "
            "bad = [m for m in sys.modules if m.split('.')[0] in ('jsbsim', 'scipy', 'matplotlib') "
            "or (m.startswith('ftcbed.') and m.split('.')[1] not in "
            "('controller', 'fdm', 'resources'))]; print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


# ------------------------------------------------------------------ plug-in mistakes a user makes
class _NoRef(_Good):
    """A law that reports no reference (default Diagnostics)."""


def test_a_law_without_a_reference_is_scored_against_the_scenarios_reference():
    """A law that reports no x1c (gamma_ref_rad NaN) is scored against the scenario's own
    reference through its prefilter like every law (issue 26): finite e1 metrics, never the
    0.000 that NaN read as 'inside the band' once gave; its own e1_law_* are null."""
    import math
    import ftcbed
    from ftcbed.flight.metrics import compute_metrics
    rec = ftcbed.fly(MINI, controller=_NoRef(0.01))
    m = compute_metrics(rec, rec.meta)
    win = m["windows"]["run"]
    for k in ("e1_max_abs_deg", "iae_deg_s", "ise_deg2_s", "itae_deg_s2"):
        assert win[k] is not None and math.isfinite(win[k]) and win[k] > 0.0, (k, win[k])
    assert win["e1_law_max_abs_deg"] is None and win["e1_law_rms_deg"] is None


class _Raises(_Good):
    def update(self, t, o, ref):
        if t > 0.5:
            raise KeyError("my bug")
        return super().update(t, o, ref)


class _Tuple(_Good):
    def update(self, t, o, ref):
        return (-0.1, 0.4)


@pytest.mark.parametrize("ctrl, text", [(_Raises(), "KeyError: 'my bug'"),
                                        (_Tuple(), "must return an ftcbed.fdm.plant.Command")])
def test_a_law_that_raises_ends_the_flight_as_controller_error(ctrl, text):
    import ftcbed
    rec = ftcbed.fly(MINI, controller=ctrl)
    assert rec.meta.exit_status == "controller_error" and text in rec.meta.error
    assert "test_open_testbed.py" in rec.meta.error or "Command" in rec.meta.error


def test_plugin_built_for_another_period_is_exit_2(tmp_path, capsys):
    (tmp_path / "law.py").write_text(
        "from dataclasses import dataclass\n"
        "from ftcbed.controller.base import Diagnostics\nfrom ftcbed.fdm.plant import Command\n"
        "class Law:\n    name = 'law'\n"
        "    def __init__(self, setup, params):\n        self.period_s = 0.02\n"
        "    def reset(self):\n        pass\n"
        "    def update(self, t, o, r):\n        return Command(-0.1, 0.4)\n"
        "    diagnostics = Diagnostics()\n")
    sc = tmp_path / "s.yaml"
    sc.write_text(MINI.read_text().replace("plant: {name: ideal}",
                                           "plant: {name: ideal}\ncontroller: {name: 'law:Law'}"))
    for cmd in (["run", sc, "--out", tmp_path / "o", "--no-figures"], ["validate", sc]):
        assert _cli(*cmd) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "built for a 0.02 s period" in err[0], err


def test_controller_flag_flies_that_law_with_its_defaults(tmp_path, capsys):
    """--controller NAME on a plug-in scenario: the file's plug-in params are not handed to
    the other law (before: a spurious 'params: the built-in law' error)."""
    assert _cli("run", EXAMPLE, "--plant", "ideal", "--controller", "proposed", "--set",
                "duration_s=20.5", "--out", tmp_path / "o", "--no-figures") == 0
    assert _cli("run", EXAMPLE, "--plant", "ideal", "--controller", "propsed", "--out",
                tmp_path / "p", "--no-figures") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "did you mean 'proposed'" in err[0], err


def test_a_module_shadowed_by_ftcbeds_own_package_is_named(tmp_path):
    from ftcbed.registry import CONTROLLERS, RegistryError
    with pytest.raises(RegistryError, match="ftcbed's own package"):
        CONTROLLERS.get("controller:MyLaw")
    # and the checkout's folder is not left loaded under that second name
    assert "controller" not in sys.modules


def test_wind_components_are_a_registry_with_capabilities():
    """JSBSim's own turbulence needs a plant with native turbulence: the ideal plant gets a
    note saying so (from the component's `needs`, not from the plant's name); a component
    registered by a user is found the same way."""
    from ftcbed.fdm.wind import WIND_COMPONENTS, WindComponent, components_of, register_wind_component
    from ftcbed.flight.assemble import plant_notes
    from ftcbed.plants import PLANTS
    sc = load_scenario(ROOT / "scenarios" / "jsbsim-turbulence.yaml")
    names = [c.name for c in components_of(sc.wind)]
    assert any(n.startswith("turbulence.jsbsim_") for n in names)
    assert any("needs a plant with native turbulence" in n
               for n in plant_notes(sc, PLANTS.get("ideal").capabilities, "ideal"))
    assert not any("needs a plant" in n
                   for n in plant_notes(sc, PLANTS.get("jsbsim").capabilities, "jsbsim"))
    register_wind_component(WindComponent("test_lidar_gust", lambda w: True,
                                          needs=frozenset({"test_lidar"}), description="x"))
    try:
        assert any("test_lidar_gust" in n for n in plant_notes(sc, frozenset(), "p"))
    finally:
        del WIND_COMPONENTS["test_lidar_gust"]


def test_a_wind_of_your_own_adds_to_the_scenarios():
    """ftcbed.fdm.wind.SumWind: the scenario's wind plus a steady 2 m/s updraft of the user's: the
    recorded wind is the sum, and the ideal plant's alpha rises by atan(2/25) at once."""
    from ftcbed.fdm.plant import WindSample
    from ftcbed.fdm.wind import SumWind
    from ftcbed.flight.assemble import assemble, scenario_wind_field

    class Updraft:
        def sample(self, t_s, altitude_m=None):
            return WindSample((0.0, 0.0, -2.0 if t_s >= 1.0 else 0.0))

        def series(self, t_s):
            t = np.asarray(t_s, float)
            w = np.zeros((t.size, 3))
            w[t >= 1.0, 2] = -2.0
            return {"t_s": t, "wind_ned_mps": w, "gust_pqr_rad_s": np.zeros((t.size, 3)),
                    "paper_delta": np.zeros((t.size, 3))}

    sc = load_scenario(MINI, ("reference.segments=[]",))
    field = SumWind(scenario_wind_field(sc), Updraft())
    rec = assemble(sc, "ideal", wind_field=field).fly()
    t = rec["t_s"]
    assert rec["wind_ned_mps"][t > 1.0, 2].max() == -2.0
    i = int(np.argmin(abs(t - 1.01)))
    d_alpha = rec["alpha_rad"][i] - rec["alpha_rad"][i - 2]
    assert d_alpha == pytest.approx(math.atan(2.0 / 25.0), rel=0.05)
