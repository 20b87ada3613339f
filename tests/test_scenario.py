"""The scenario schema and its strict loader: every mistake is 'file:line: key: what'.

Fast (no flight): loading, validation, the broken-scenario corpus through the loader
(the CLI test drives the same corpus through `ftcbed run`), overrides, the fault
schedule's kinds, and the round trip of a resolved scenario.
"""
from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path

import pytest
import yaml

from ftcbed.fdm.faults import FaultEvent, FaultSchedule
from ftcbed.scenario.config import ConfigError, apply_override, error_at, parse_yaml
from ftcbed.scenario.schema import Scenario, load_scenario, scenario_from_text

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))
BROKEN = sorted((ROOT / "tests" / "broken_scenarios").glob("*.yaml"))
EXPECT = re.compile(rb"^# expect: (\S+(?: level\))?) (\S+)\s*$")


def expectation(path: Path) -> tuple[str | None, int | None]:
    """(key, line) from the corpus file's first line '# expect: KEY LINE' ('-' = none)."""
    first = path.read_bytes().split(b"\n", 1)[0]
    m = EXPECT.match(first)
    assert m, f"{path.name}: first line must be '# expect: KEY LINE'"
    key, line = m.group(1).decode(), m.group(2).decode()
    return (None if key == "-" else key), (None if line == "-" else int(line))


def load_text(text: str, *overrides: str) -> Scenario:
    return scenario_from_text(text, "s.yaml", overrides)


MINIMAL = "name: t\nduration_s: 10.0\n"


# ------------------------------------------------------------------ the examples

def test_examples_exist():
    names = {p.name for p in SCENARIOS}
    for must in ("paper-calm.yaml", "paper-zero-start.yaml", "second-order-prefilter.yaml",
                 "stuck-elevator.yaml", "hardover-crash.yaml", "throttle-loss.yaml",
                 "intermittent.yaml", "doublet-ideal.yaml"):
        assert must in names


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_example_validates_and_has_description(path):
    s = load_scenario(path)
    assert s.description.strip(), f"{path.name} has no description"
    assert s.name == path.stem, "scenario name = file name (it names the output folder)"
    assert s.duration_s <= 60.0, "keep examples short: the test suite flies them all"


def test_paper_calm_keeps_the_papers_numbers():
    s = load_scenario(ROOT / "scenarios" / "paper-calm.yaml")
    assert (s.duration_s, s.sim_rate_hz, s.control_rate_hz) == (40.0, 1000.0, 100.0)
    assert s.initial.start == "trim" and s.initial.airspeed_mps == 25.0
    assert s.reference.prefilter == "first_order" and s.reference.prefilter_bandwidth_rad_s == 5.0
    assert math.degrees(s.reference.gamma_cmd_rad(19.99)) == pytest.approx(3.0)
    assert math.degrees(s.reference.gamma_cmd_rad(20.0)) == pytest.approx(5.0)
    st = FaultSchedule(s.faults).state_at(20.0)
    assert st.elevator_effectiveness == pytest.approx(0.7)
    assert st.elevator_bias_rad == pytest.approx(0.07)
    assert FaultSchedule(s.faults).state_at(19.999).elevator_effectiveness == 1.0
    assert s.controller.name == "proposed"


# ------------------------------------------------------------------ the broken corpus

#: paper-calm's resolved-scenario sha256 since before `plant.elevator_limits` could be left
#: out (f0d6839): the key of its records' meta and of the campaign run store
PAPER_CALM_SHA256 = "6f3898367ef0fac8c681c9c7c80ec2f3f6c23e85d8f11e95650b5cde45f37d5d"


def test_paper_calm_scenario_sha256_is_pinned():
    """A default added or changed in the schema shifts every scenario's sha256 (records,
    run-store keys): paper-calm's must stay the f0d6839 one while its flight is unchanged.
    Planted: PlantSpec.elevator_limits left None at load -> another sha256."""
    s = load_scenario(ROOT / "scenarios" / "paper-calm.yaml")
    assert s.plant.elevator_limits is False
    assert s.sha256() == PAPER_CALM_SHA256


@pytest.mark.parametrize("aircraft, clipped, v_mps", [("aerosonde", False, 25.0),
                                                     ("c310", True, 60.0)])
def test_elevator_limits_left_out_resolve_to_what_the_plant_does(aircraft, clipped, v_mps):
    """Left out: the ideal plant's own choice (fdm/ideal.py: clipped unless native), as a
    bool in the resolved scenario; given: kept."""
    head = f"name: t\nduration_s: 1.0\ninitial: {{airspeed_mps: {v_mps}}}\n"
    s = scenario_from_text(head + f"plant: {{name: ideal, aircraft: {aircraft}}}\n")
    assert s.plant.elevator_limits is clipped and s.to_dict()["plant"]["elevator_limits"] is clipped
    given = scenario_from_text(head + f"plant: {{name: ideal, aircraft: {aircraft}, "
                               f"elevator_limits: {str(not clipped).lower()}}}\n")
    assert given.plant.elevator_limits is (not clipped)


def test_corpus_is_large_enough():
    assert len(BROKEN) >= 30


@pytest.mark.parametrize("path", BROKEN, ids=lambda p: p.name)
def test_broken_scenario_names_key_and_line(path):
    key, line = expectation(path)
    with pytest.raises(ConfigError) as ei:
        load_scenario(path)
    e = ei.value
    text = str(e)
    where = f"{path}:{line}" if line is not None else str(path)
    assert e.where == where, text
    assert e.line == line
    if key is not None:
        assert e.key == key, text
        assert text.startswith(f"{where}: {key}: "), text
    assert e.message and "Traceback" not in text


# ------------------------------------------------------------------ loader details

def test_nested_post_init_errors_point_at_the_nested_key():
    text = MINIMAL + ("faults:\n"
                      "  - {target: elevator, kind: bias, start_s: 1.0, magnitude: 0.01}\n"
                      "  - {target: throttle, kind: bias, start_s: 1.0, magnitude: 0.1}\n"
                      "  - {target: elevator, kind: effectiveness, start_s: 1.0, magnitude: 0.9}\n"
                      "  - target: elevator\n"
                      "    kind: effectiveness\n"
                      "    start_s: 12.0\n"
                      "    magnitude: 0.5\n")
    with pytest.raises(ConfigError) as ei:
        load_text(text)
    # Scenario.__post_init__ says 'faults.3.start_s: ...': line of that key, not of 'faults'
    assert ei.value.key == "faults.3.start_s" and ei.value.line == 9


def test_error_at_convention():
    data, tree = parse_yaml("a:\n  - x: 1\n  - x: 2\n    y: 3\n", "f.yaml")
    assert str(error_at(tree, (), "a.1.y: bad")) == "f.yaml:4: a.1.y: bad"
    assert str(error_at(tree, (), "a.1: bad")) == "f.yaml:3: a.1: bad"
    assert str(error_at(tree, ("a", 0), "x: bad")) == "f.yaml:2: a.0.x: bad"
    # no field prefix: the mapping's own line and key
    assert str(error_at(tree, ("a", 1), "these two disagree")) == \
        "f.yaml:3: a.1: these two disagree"
    assert str(error_at(tree, (), "a sentence: with a colon")).startswith("f.yaml:1: (top level)")


def test_anchors_and_merge_keys_are_safe_load_semantics():
    text = MINIMAL + (
        "faults:\n"
        "  - &e {target: elevator, kind: effectiveness, start_s: 2.0, end_s: 4.0, magnitude: 0.8}\n"
        "  - <<: *e\n"
        "    start_s: 5.0\n"
        "    end_s: 6.0\n")
    s = load_text(text)
    assert [(f.start_s, f.end_s, f.magnitude) for f in s.faults] == [(2.0, 4.0, 0.8), (5.0, 6.0, 0.8)]
    assert s.faults == tuple(FaultEvent(**f) for f in yaml.safe_load(text)["faults"])


def test_merge_then_explicit_duplicate_is_still_an_error():
    text = MINIMAL + ("initial: &i {altitude_m: 500.0}\n"
                      "plant:\n  name: ideal\n  name: jsbsim\n")
    with pytest.raises(ConfigError) as ei:
        load_text(text)
    assert ei.value.key == "plant.name" and ei.value.line == 6


def test_yaml_errors_never_leak_pyyaml_exceptions():
    for text in ("a: [1, 2\n", "a: 'x\n", "a: b: c\n", "- a\nb: 1\n", "a: !!python/object:os.system x\n",
                 "&a [*a]\n", "a: !!binary 'zz'\n"):
        with pytest.raises(ConfigError):
            load_text(text)


def test_unknown_key_suggests_the_right_one():
    with pytest.raises(ConfigError, match=r"did you mean 'duration_s'"):
        load_text("name: t\nduraton_s: 10\n")
    with pytest.raises(ConfigError, match=r"did you mean 'hardover'"):
        load_text(MINIMAL + "faults:\n  - {target: elevator, kind: hard_over, start_s: 1.0, magnitude: 1}\n")


def test_ints_are_numbers_but_numbers_are_not_ints():
    assert load_text("name: t\nduration_s: 10\n").duration_s == 10.0
    with pytest.raises(ConfigError, match="seed: must be an integer"):
        load_text(MINIMAL + "seed: 2.0\n")
    with pytest.raises(ConfigError, match="number too large"):
        load_text("name: t\nduration_s: 1" + "0" * 400 + "\n")


def test_bias_in_degrees_is_caught_but_radians_pass():
    ok = load_text(MINIMAL + "faults:\n  - {target: elevator, kind: bias, start_s: 1.0, magnitude: 0.07}\n")
    assert ok.faults[0].magnitude == 0.07
    with pytest.raises(ConfigError, match=r"given in degrees\? 4 deg = 0.0698 rad"):
        load_text(MINIMAL + "faults:\n  - {target: elevator, kind: bias, start_s: 1.0, magnitude: 4}\n")


def test_defaults_of_a_minimal_scenario():
    s = load_text(MINIMAL)
    assert s.plant.name == "jsbsim" and s.wind.model == "none" and s.faults == ()
    assert s.steps_per_control == 10 and s.initial.start == "trim"
    env = s.envelope.to_envelope()
    assert env.alpha_stall_rad == pytest.approx(math.radians(25.0))
    assert env.rate_max_rad_s == pytest.approx(10.0)


# ------------------------------------------------------------------ overrides

def test_overrides_are_validated_like_the_file():
    s = load_text(MINIMAL + "faults:\n  - {target: elevator, kind: effectiveness, start_s: 1.0, magnitude: 0.7}\n",
                  "faults.0.magnitude=0.5", "initial.start=zero", "duration_s=12")
    assert s.faults[0].magnitude == 0.5 and s.initial.start == "zero" and s.duration_s == 12.0
    with pytest.raises(ConfigError) as ei:
        load_text(MINIMAL + "faults:\n  - {target: elevator, kind: effectiveness, start_s: 1.0, magnitude: 0.7}\n",
                  "faults.0.magnitude=1.5")
    assert (ei.value.where, ei.value.key) == ("--set", "faults.0.magnitude")
    assert str(ei.value).startswith("--set: faults.0.magnitude: ")


def test_override_appends_and_creates_sections():
    s = load_text(MINIMAL, "faults.0={target: elevator, kind: stuck, start_s: 2.0}",
                  "wind.model=physical", "wind.steady.speed_mps=3")
    assert s.faults[0].kind == "stuck" and s.wind.steady.speed_mps == 3.0


@pytest.mark.parametrize("assignment, key", [
    ("duration_s", "duration_s"), ("=1", "=1"), ("faults.3.kind=stuck", "faults.3"),
    ("initial..x=1", "initial..x"), ("initial.altitdue_m=300", "initial.altitdue_m"),
    ("name.x=1", "name.x"), ("duration_s=[1", "duration_s"), ("seed=abc", "seed"),
])
def test_bad_overrides(assignment, key):
    with pytest.raises(ConfigError) as ei:
        load_text(MINIMAL, assignment)
    assert ei.value.where == "--set" and ei.value.key == key, str(ei.value)


def test_apply_override_marks_the_origin():
    data, tree = parse_yaml("a:\n  b: 1\n  c: {d: 2}\n", "f.yaml")
    apply_override(data, tree, "a.c={d: 3, e: 4}")
    assert data == {"a": {"b": 1, "c": {"d": 3, "e": 4}}}
    assert tree.where(("a", "c", "d")) == "--set" and tree.where(("a", "b")) == "f.yaml:2"


# ------------------------------------------------------------------ faults

def ev(**kw):
    return FaultEvent(**kw)


def test_fault_kinds_and_their_state():
    sch = FaultSchedule((
        ev(target="elevator", kind="effectiveness", start_s=1.0, ramp_s=2.0, magnitude=0.5),
        ev(target="elevator", kind="bias", start_s=1.0, end_s=5.0, magnitude=0.1),
        ev(target="throttle", kind="zero", start_s=4.0, end_s=6.0),
        ev(target="throttle", kind="hardover", start_s=7.0, end_s=8.0, magnitude=1),
        ev(target="throttle", kind="hardover", start_s=8.0, end_s=9.0, magnitude=-1),
        ev(target="elevator", kind="rate_limit", start_s=6.0, magnitude=0.2),
    ))
    assert sch.state_at(0.5).elevator_effectiveness == 1.0
    assert sch.state_at(2.0).elevator_effectiveness == pytest.approx(0.75)   # half-way up the ramp
    assert sch.state_at(3.5).elevator_effectiveness == pytest.approx(0.5)
    assert sch.state_at(2.0).elevator_bias_rad == pytest.approx(0.1)
    assert sch.state_at(5.0).elevator_bias_rad == 0.0                         # end_s is exclusive
    s = sch.state_at(4.5)
    assert (s.throttle_effectiveness, s.throttle_bias) == (0.0, 0.0)           # engine out
    s = sch.state_at(7.5)
    assert (s.throttle_effectiveness, s.throttle_bias) == (0.0, 1.0)           # runaway to full
    s = sch.state_at(8.5)
    assert (s.throttle_effectiveness, s.throttle_bias) == (0.0, 0.0)           # to idle
    assert sch.state_at(6.5).elevator_rate_limit_scale == pytest.approx(0.2)


def test_intermittent_duty_cycle():
    e = ev(target="elevator", kind="intermittent", start_s=2.0, end_s=6.0, magnitude=0.3, period_s=2.0)
    assert e.duty == 0.5
    sch = FaultSchedule((e,))
    assert [sch.state_at(t).elevator_effectiveness for t in (1.9, 2.0, 2.9, 3.1, 4.5, 5.5, 6.0)] == \
        [1.0, 0.3, 0.3, 1.0, 0.3, 1.0, 1.0]


@pytest.mark.parametrize("kw, key", [
    (dict(kind="effectiveness", start_s=1.0, magnitude=0.0), "magnitude"),
    (dict(kind="effectiveness", start_s=1.0, magnitude=1.01), "magnitude"),
    (dict(kind="effectiveness", start_s=1.0), "magnitude"),
    (dict(kind="stuck", start_s=1.0, ramp_s=1.0), "ramp_s"),
    (dict(kind="bias", start_s=1.0, magnitude=0.6), "magnitude"),
    (dict(kind="bias", start_s=1.0, end_s=2.0, ramp_s=3.0, magnitude=0.1), "ramp_s"),
    (dict(kind="bias", start_s=1.0, magnitude=0.1, duty=0.2), "duty"),
    (dict(kind="intermittent", start_s=1.0, magnitude=0.5, period_s=1.0, duty=1.0), "duty"),
    (dict(kind="hardover", start_s=1.0, magnitude=0.0), "magnitude"),
])
def test_fault_event_validation(kw, key):
    with pytest.raises(ValueError) as ei:
        ev(target="elevator", **kw)
    assert str(ei.value).startswith(f"{key}: ")


def test_conflicts_only_when_overlapping():
    ok = MINIMAL + ("faults:\n"
                    "  - {target: elevator, kind: stuck, start_s: 1.0, end_s: 2.0}\n"
                    "  - {target: elevator, kind: hardover, start_s: 2.0, end_s: 3.0, magnitude: -1}\n"
                    "  - {target: throttle, kind: stuck, start_s: 1.0}\n"
                    "  - {target: elevator, kind: effectiveness, start_s: 3.0, magnitude: 0.7}\n"
                    "  - {target: elevator, kind: bias, start_s: 3.0, magnitude: 0.07}\n")
    assert len(load_text(ok).faults) == 5


# ------------------------------------------------------------------ round trip

def test_resolved_scenario_round_trips():
    """The scenario.yaml a run writes (dataclasses.asdict, every default spelled out)
    loads back to the same scenario (same hash)."""
    for path in SCENARIOS:
        s = load_scenario(path)
        text = yaml.safe_dump(json.loads(json.dumps(s.to_dict(), default=str)), sort_keys=False)
        again = scenario_from_text(text, f"resolved {path.name}")
        assert again == s and again.sha256() == s.sha256()


def test_scenario_is_frozen():
    s = load_text(MINIMAL)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.duration_s = 3.0


# ------------------------------------------------------------------ documentation

def _schema_fields(cls, prefix=""):
    import typing
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        yield prefix + f.name, f.name
        stack, subs = [hints[f.name]], []
        while stack:
            tp = stack.pop()
            if dataclasses.is_dataclass(tp):
                subs.append(tp)
            stack.extend(typing.get_args(tp))
        for sub in subs[:1]:
            yield from _schema_fields(sub, prefix + f.name + ".")


def test_every_schema_field_is_documented():
    doc = (ROOT / "docs" / "scenarios.md").read_text()
    missing = sorted({path for path, name in _schema_fields(Scenario) if f"`{name}`" not in doc})
    assert not missing, f"docs/scenarios.md does not mention: {missing}"
    from ftcbed.fdm.faults import FAULT_KINDS
    for kind in FAULT_KINDS:
        assert f"| `{kind}` |" in doc, kind


def _documented_defaults(section: str) -> dict:
    """key -> default of the table under '## `SECTION`' in docs/scenarios.md (numbers as
    float, `words` as str; a row 'a, b' with defaults 'x, y' gives one entry each)."""
    doc = (ROOT / "docs" / "scenarios.md").read_text()
    part = doc.split(f"## `{section}`", 1)[1].split("\n## ", 1)[0]
    out = {}
    for row in part.splitlines():
        cells = [c.strip() for c in row.strip().strip("|").split("|")]
        if len(cells) < 3 or not cells[0].startswith("`"):
            continue
        keys = re.findall(r"`([a-z_0-9]+)`", cells[0])
        vals = [v.strip().strip("`") for v in cells[2].split(",")]
        for k, v in zip(keys, vals):
            try:
                out[k] = float(v)
            except ValueError:
                out[k] = v
    return out


def test_initial_defaults_are_the_documented_ones():
    """A scenario without an `initial` section starts from docs/scenarios.md's defaults:
    every key of its table, value for value (heading 0 = north, 1000 m, 25 m/s, trim)."""
    want = _documented_defaults("initial")
    ic = load_text(MINIMAL).initial
    assert set(want) == {f.name for f in dataclasses.fields(ic)}
    for k, v in want.items():
        assert getattr(ic, k) == v, k


def test_empty_sections_and_lists_mean_defaults():
    s = load_text(MINIMAL + "faults:\ninitial:\nreference:\n  segments:\n")
    assert s.faults == () and s.reference.segments == () and s.initial.altitude_m == 1000.0
    with pytest.raises(ConfigError, match="faults.0: must be a mapping"):
        load_text(MINIMAL + "faults: [3]\n")
    with pytest.raises(ConfigError, match="expected a single document"):
        load_text(MINIMAL + "---\nname: two\n")


@pytest.mark.parametrize("value, hint", [(100.0, False), (0.5, True)])
def test_an_envelope_angle_out_of_range_names_its_range_and_hints_radians_only_below(value, hint):
    """envelope.gamma_max_deg must be in [5, 90] deg: 100 is refused with exactly that range
    and the value, nothing more; 0.5 (a radian-sized number) also gets the radians hint."""
    with pytest.raises(ConfigError) as exc:
        load_text(MINIMAL, f"envelope.gamma_max_deg={value}")
    msg = str(exc.value)
    tail = f"gamma_max_deg: must be in [5, 90], got {value}"
    assert msg.endswith(tail + (" (is it in radians?)" if hint else "")), msg


def test_a_doublets_second_half_is_checked_against_the_envelope():
    """From y_d = -20 deg a doublet of 30 deg gives +10 deg, then -50 deg for its second
    half (from 3 s): beyond the 45-deg command limit, refused with that value and time;
    with 20 deg (0 then -40 deg) it loads."""
    text = (MINIMAL + "reference:\n  initial_deg: -20\n  segments:\n"
            "    - {kind: doublet, start_s: 2.0, amplitude_deg: %s, duration_s: 1.0}\n")
    with pytest.raises(ConfigError, match=r"reaches -50 deg at t = 3 s"):
        load_text(text % 30)
    load_text(text % 20)


def test_a_fast_sines_peaks_are_found_by_the_envelope_check():
    """A 46-deg sine of period 0.1 s for 1 s peaks beyond the 45-deg command limit: the
    check samples 64 points a period, so its largest sample is at least 46 cos(pi/64) =
    45.9 deg and the scenario is refused; 44 deg loads. (Seven samples over the ten
    periods would see at most 46 sin(2 pi 2/7) = 44.9 deg and let it through.)"""
    text = (MINIMAL + "reference:\n  segments:\n"
            "    - {kind: sine, start_s: 0.0, amplitude_deg: %s, period_s: 0.1, end_s: 1.0}\n")
    with pytest.raises(ConfigError, match=r"commanded gamma reaches"):
        load_text(text % 46)
    load_text(text % 44)


def test_a_command_of_exactly_the_limit_is_not_beyond_it():
    """The command limit is min(45 deg, envelope.gamma_max_deg), inclusive: with
    gamma_max_deg = 40, a step to exactly 40 deg loads (40 deg survives the radian
    round trip exactly), 40.5 deg is refused."""
    text = (MINIMAL + "envelope: {gamma_max_deg: 40}\nreference:\n  segments:\n"
            "    - {kind: step, start_s: 1.0, value_deg: %s}\n")
    load_text(text % 40)
    with pytest.raises(ConfigError, match=r"beyond 40 deg"):
        load_text(text % 40.5)


def test_a_bad_seed_from_the_command_line_is_placed_at_seed():
    """A seed given as --seed (not in the file) that is out of range is reported at
    '--seed', where the user wrote it, not at a line of the scenario file."""
    with pytest.raises(ConfigError) as exc:
        scenario_from_text(MINIMAL, "<t>", (), -1)
    assert str(exc.value).startswith("--seed: seed: must be in [0, 2^32)"), str(exc.value)


def test_plugin_search_paths_take_the_folder_of_a_file_line_source(tmp_path):
    """A source 'FOLDER/sc.yaml:12' (a file and line, not itself a path): the plug-in is also
    looked for in FOLDER, then in the working directory."""
    from ftcbed.scenario.schema import plugin_search_paths
    paths = plugin_search_paths(f"{tmp_path / 'sc.yaml'}:12")
    assert paths[0] == str(tmp_path.resolve()) and paths[-1] == str(Path.cwd())


def test_one_travel_limit_of_the_elevator_servo_may_be_given_alone():
    """plant.actuators.elevator: min_deg alone (max_deg the aircraft's) loads as given; the
    order check applies only when both are set (-20 above -30 is refused)."""
    el = load_text(MINIMAL, "plant.actuators.elevator.min_deg=-20").plant.actuators.elevator
    assert el.min_deg == -20.0 and el.max_deg is None
    assert load_text(MINIMAL, "plant.actuators.elevator.max_deg=15").plant.actuators.elevator \
        .max_deg == 15.0
    with pytest.raises(ConfigError, match="min_deg: -20.0 is not below max_deg -30.0"):
        load_text(MINIMAL, "plant.actuators.elevator.min_deg=-20",
                  "plant.actuators.elevator.max_deg=-30")
