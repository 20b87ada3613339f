"""What the command line tells a user: the help's exit codes and actions come from their
definitions (ExitCode, the registered sub-parsers), the hints of a misnamed key, and the
one-line answers to inputs that are not what a command takes."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from ftcbed.cli.exits import ExitCode
from ftcbed.cli.main import build_parser, main

ROOT = Path(__file__).resolve().parent.parent
CALM = ROOT / "scenarios" / "paper-calm.yaml"


def test_main_help_lists_every_exit_code_of_the_enum(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    block = out[out.index("exit codes:"):out.index("examples:")]
    listed = [int(ln.split()[0]) for ln in block.splitlines()[1:] if ln.strip()
              and ln.split()[0].isdigit()]
    assert listed == [int(c) for c in ExitCode], block


def test_aircraft_help_describes_every_registered_action(capsys):
    assert main(["aircraft", "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    p = build_parser().subcommand_parsers["aircraft"]
    actions = next(a for a in p._actions if a.dest == "aircraft_command")._choices_actions
    names = [a.dest for a in actions]
    assert {"list", "identify", "survey", "linearize"} <= set(names)
    for a in actions:
        assert f"'{a.dest}': {' '.join(a.help.split())}" in out, a.dest


def test_campaign_help_says_seeds_are_required_with_a_scenario_file(capsys):
    assert main(["campaign", "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "required with a scenario FILE" in out
    assert main(["campaign", str(CALM), "--out", "unused"]) == 2
    assert "--seeds: required with a scenario file" in capsys.readouterr().err


@pytest.mark.parametrize("sets", [("faults.0.onset_s=5",),       # beside the file's start_s
                                  ("faults=[{target: elevator, kind: stuck, onset_s: 5.0}]",)])
def test_a_fault_onset_s_key_suggests_start_s_and_is_not_accepted(sets):
    """onset_s (gym faults=, campaign fault_suite) in a scenario fault: an unknown key whose
    error suggests start_s, also when start_s is given (no other rule suggests it then)."""
    from ftcbed.scenario.config import ConfigError
    from ftcbed.scenario.schema import load_scenario
    with pytest.raises(ConfigError, match=r"faults\.0\.onset_s: unknown key \(did you mean "
                                          r"'start_s'\?\)"):
        load_scenario(CALM, sets)


def _result(tmp_path, name, ctrl, rms):
    d = tmp_path / name
    d.mkdir()
    rows = [{"case": "c", "seed": s, "outcome": "survived", "post_fault.e1_rms_deg": rms + s}
            for s in (1, 2, 3)]
    (d / "benchmark.json").write_text(json.dumps(
        {"format": "ftcbed-benchmark-result/1", "suite": "x", "suite_sha256": "h",
         "tier": "quick", "controller": ctrl, "rows": rows}))
    return d


def test_benchmark_compare_of_a_result_with_itself_is_refused(tmp_path, capsys):
    a = _result(tmp_path, "a", "proposed", 1.0)
    assert main(["benchmark", "compare", str(a), str(a)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "the same benchmark result" in err[0], err
    b = _result(tmp_path, "b", "proposed", 0.5)      # one law, two results: named by path
    assert main(["benchmark", "compare", str(a), str(b)]) == 0
    out = capsys.readouterr().out
    assert f"only proposed ({a}) survived 0, only proposed ({b}) 0" in out, out


def test_a_one_run_comparison_table_says_run():
    from ftcbed.flight.compare import format_comparison
    doc = {"labels": ["ideal"], "scenario": "paper-case15", "wind_model": "none",
           "side_by_side": {}, "differences": []}
    assert format_comparison(doc).splitlines()[0] == "paper-case15: 1 run, same wind (none)"
    doc["labels"] = ["ideal", "jsbsim"]
    assert format_comparison(doc).splitlines()[0].startswith("paper-case15: 2 runs,")


def test_plot_of_a_benchmark_folder_points_to_benchmark_report(tmp_path, capsys):
    a = _result(tmp_path, "a", "proposed", 1.0)
    assert main(["plot", str(a)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"ftcbed benchmark report {a} --out DIR" in err[0], err
    rep = tmp_path / "rep"
    rep.mkdir()
    (rep / "benchmark.html").write_text("<html></html>")
    assert main(["plot", str(rep)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "a benchmark report" in err[0] and "ftcbed benchmark report" in err[0]
