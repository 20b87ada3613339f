"""Output paths the user gives (docs/cli.md, Exit codes): every input of `benchmark run`
(tier, controller, out) is checked before anything is created; every command with --out
refuses an existing non-folder with exit 2; an output file in a folder that does not exist
is exit 2 for every command, before any work (an --out folder is created, as documented)."""
from __future__ import annotations

from pathlib import Path

import pytest

from ftcbed.cli.common import ExitCode
from ftcbed.cli.main import main

ROOT = Path(__file__).resolve().parents[1]
CALM = str(ROOT / "scenarios" / "paper-calm.yaml")


def one_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ftcbed: error: "), err
    assert "Traceback" not in err[0]
    return err[0]


@pytest.mark.parametrize("extra, needle", [
    (["--controller", "proposed", "--tier", "quik"],
     "--tier quik: no such tier of ftc-uav-v1 (quick, standard, full); did you mean 'quick'?"),
    (["--controller", "nosuch"], "unknown 'nosuch'"),
    (["--controller", "no_such_module_fixb:Law"], "no_such_module_fixb"),
    (["--controller", "c_bad_init:Law"], "gains must be given"),
])
def test_benchmark_run_checks_every_input_before_writing(tmp_path, capsys, monkeypatch,
                                                          extra, needle):
    (tmp_path / "c_bad_init.py").write_text(
        "class Law:\n"
        "    def __init__(self, setup, params):\n"
        "        raise ValueError('gains must be given')\n")
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "bx"
    rc = main(["benchmark", "run", "ftc-uav-v1", *extra, "--out", str(out)])
    assert rc == ExitCode.BAD_INPUT
    assert needle in one_error(capsys)
    assert not out.exists()


@pytest.fixture(scope="module")
def record(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("rec") / "run"
    assert main(["run", CALM, "--plant", "ideal", "--no-figures",
                 "--out", str(out)]) == ExitCode.OK
    return out / "record.npz"


@pytest.mark.parametrize("argv", [
    ["benchmark", "run", "ftc-uav-v1", "--controller", "proposed"],
    ["benchmark", "report", "RESULT"],
    ["run", CALM, "--plant", "ideal"],
    ["compare", CALM, "--plants", "ideal", "--controllers", "proposed,pid"],
    ["plot", "RECORD"],
])
def test_out_an_existing_file_is_exit_2(tmp_path, capsys, argv, record):
    f = tmp_path / "taken.md"
    f.write_text("keep me\n")
    argv = [str(record) if a == "RECORD" else
            str(tmp_path) if a == "RESULT" else a for a in argv]
    rc = main([*argv, "--out", str(f)])
    assert rc == ExitCode.BAD_INPUT
    assert f"--out {f}: exists and is not a folder" in one_error(capsys)
    assert f.read_text() == "keep me\n"


def test_an_output_file_in_a_missing_folder_is_exit_2_everywhere(tmp_path, capsys, record):
    gone = tmp_path / "no" / "such"
    cases = [
        (["export", str(record), "--tlog", str(gone / "r.tlog")], "--tlog"),
        (["aircraft", "linearize", "c172x", "--airspeed-mps", "45", "--altitude-m", "1000",
          "--npz", str(gone / "x.npz")], "--npz"),
        (["aircraft", "survey", "c172x", "--markdown", str(gone / "x.md")], "--markdown"),
        (["benchmark", "report", str(tmp_path), "--out", str(tmp_path / "rep"),
          "--screenshot", str(gone / "x.png")], "--screenshot"),
    ]
    for argv, flag in cases:
        rc = main(argv)
        assert rc == ExitCode.BAD_INPUT, argv
        line = one_error(capsys)
        assert flag in line and str(gone) in line, line
    assert not (tmp_path / "no").exists() and not (tmp_path / "rep").exists()
    # an --out folder's missing parents are created (the documented quick start)
    assert main(["run", CALM, "--plant", "ideal", "--no-figures",
                 "--out", str(gone / "run")]) == ExitCode.OK
    assert (gone / "run" / "record.npz").is_file()
