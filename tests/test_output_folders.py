"""Each command writes only into a new, empty or its own kind of --out folder
(ftcbed/outputs/folders.py), says what another ftcbed folder is, an interrupted
`compare --jobs` leaves nothing it made, and the run store's temporaries follow one naming
rule that its clean-up and `campaign --verify` both use. Each test fails on the code before
the fix (the planted bug is named per test)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ftcbed.campaign.store import Store
from ftcbed.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
MINI = ROOT / "tests" / "data" / "mini.yaml"
SUITE = "ftc-uav-v1"


def _run(*args) -> int:
    return main([str(a) for a in args])


def _folder(path: Path, names) -> Path:
    """A folder holding `names` ('x/' a sub-folder) as a command would have left it."""
    path.mkdir()
    for n in names:
        if n.endswith("/"):
            (path / n).mkdir()
        else:
            (path / n).write_text("x")
    return path


RUN_FOLDER = (".ftcbed-run", "record.npz", "metrics.json", "scenario.yaml")
CAMPAIGN_FOLDER = (".lock", "runs/", "failures/", "campaign.csv", "campaign.json")
BENCH_FOLDER = (".lock", "runs/", "failures/", "cases/", "benchmark.json")
REPORT_FOLDER = ("leaderboard.csv", "scorecard.csv", "benchmark.html")


def _listing(path: Path) -> list[str]:
    return sorted(os.listdir(path))


@pytest.mark.parametrize("names, says", [
    (("thesis.tex",), "holds files that ftcbed did not write (thesis.tex)"),
    (RUN_FOLDER, "is a run folder, not a benchmark run folder"),
    (CAMPAIGN_FOLDER, "is a campaign folder, not a benchmark run folder"),
    (BENCH_FOLDER[:-1] + ("thesis.tex",), "did not write (thesis.tex)"),
])
def test_benchmark_run_refuses_a_folder_that_is_not_its_own(tmp_path, capsys, monkeypatch,
                                                            names, says):
    """Planted bug: benchmark run checking its --out with check_out only (as before): it
    went on and wrote benchmark.json, cases/ and runs/ into the folder."""
    import ftcbed.benchmark.score as score

    def flies(*a, **k):
        (Path(a[3]) / "benchmark.json").write_text("{}")    # what it would write
        raise AssertionError("it went on to fly into the folder")
    monkeypatch.setattr(score, "run_benchmark", flies)
    out = _folder(tmp_path / "o", names)
    before = _listing(out)
    assert _run("benchmark", "run", SUITE, "--controller", "pid", "--out", out) == 2
    err = capsys.readouterr().err
    assert says in err and err.count("\n") == 1, err
    assert _listing(out) == before


@pytest.mark.parametrize("names, says", [
    (("notes.txt",) + REPORT_FOLDER, "did not write (notes.txt)"),
    (RUN_FOLDER, "is a run folder, not a benchmark report folder"),
    (BENCH_FOLDER, "is a benchmark run folder, not a benchmark report folder"),
])
def test_benchmark_report_refuses_a_folder_that_is_not_a_report(tmp_path, capsys, names, says):
    """Planted bug: as above, for benchmark report (it wrote the tables beside notes.txt)."""
    out = _folder(tmp_path / "o", names)
    before = _listing(out)
    assert _run("benchmark", "report", tmp_path / "no-result", "--out", out) == 2
    err = capsys.readouterr().err
    assert says in err and err.count("\n") == 1, err
    assert _listing(out) == before


@pytest.mark.parametrize("kind, names", [
    ("benchmark run", BENCH_FOLDER), ("benchmark run", (".lock", "runs/", "failures/")),
    ("benchmark report", REPORT_FOLDER + ("benchmark_survival.png",)),
    ("run", RUN_FOLDER), ("campaign", CAMPAIGN_FOLDER), ("comparison", ("comparison.json",)),
])
def test_each_command_accepts_its_own_kind_of_folder(tmp_path, kind, names):
    """Planted bug: BENCHMARK_RUN without 'cases' among its folders: a benchmark run could
    not be resumed in its own folder."""
    from ftcbed.outputs.folders import ensure_output_folder
    ensure_output_folder(_folder(tmp_path / "o", names), kind)


@pytest.mark.parametrize("cmd, names, says", [
    (("run", MINI, "--no-figures"), CAMPAIGN_FOLDER, "is a campaign folder, not a run folder"),
    (("compare", MINI, "--plants", "ideal", "--controllers", "proposed,pid", "--no-figures"),
     RUN_FOLDER, "is a run folder, not a comparison folder"),
    (("campaign", MINI, "--seeds", "1-2", "--plants", "ideal"), RUN_FOLDER,
     "is a run folder, not a campaign folder"),
])
def test_another_ftcbed_folder_is_named_not_called_foreign(tmp_path, capsys, cmd, names, says):
    """Planted bug: the old refusal, 'holds files that are not an ftcbed run's (.lock,
    campaign.csv ...)', about ftcbed's own files."""
    out = _folder(tmp_path / "o", names)
    assert _run(*cmd, "--out", out) == 2
    err = capsys.readouterr().err
    assert says in err and "not an ftcbed" not in err, err
    assert _listing(out) == sorted(n.rstrip("/") for n in names)


@pytest.mark.slow
def test_an_interrupted_parallel_compare_leaves_no_folder_it_made(tmp_path):
    """Planted bug: no KeyboardInterrupt handling in compare --jobs (the generic 'nothing
    more was written' line): NEW kept .lock, failures/ and runs/.tmp-... folders."""
    out = tmp_path / "parent" / "new"
    p = subprocess.Popen([sys.executable, "-m", "ftcbed.cli", "compare", str(MINI), "--set",
                          "duration_s=3600", "--plants", "ideal", "--controllers",
                          "proposed,pid", "--out", str(out), "--jobs", "2", "--no-figures"],
                         env=dict(os.environ, FTCBED_JIT="0"), cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not list((out / "runs").glob(".tmp-*")):
        time.sleep(0.2)                         # flying: the workers' folders are made
    assert list((out / "runs").glob(".tmp-*")), "the runs never started"
    time.sleep(1.0)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 143, err
    assert "interrupted (SIGTERM): nothing was written" in err and "Traceback" not in err
    assert not (tmp_path / "parent").exists()     # what it made, parents too, is gone


def _store_with_leftovers(root: Path) -> Store:
    """A store holding one of each temporary its writers leave when killed."""
    store = Store(root)
    store.runs.mkdir(parents=True)
    store.failures.mkdir()
    single = store.runs / ".tmp-0123456789abcdef-77-0"           # Store.temp_folder
    batch = store.runs / "..tmp-0123456789abcdef-77-0.k2j3h4.tmp"  # write_run_outputs beside it
    for d in (single, batch):
        d.mkdir()
        (d / "record.npz").write_bytes(b"\0" * 1000)
    (store.runs / ".tmp-0123456789abcdef-77-1.npz.tmp").write_bytes(b"\0")   # a file
    return store


def test_lock_removes_every_temporary_of_the_store(tmp_path):
    """Planted bug: clean_temporary globbing '.tmp-*' (as before): the batched path's
    '..tmp-<id>-<pid>-0.<random>.tmp' stayed through every resume."""
    store = _store_with_leftovers(tmp_path / "c")
    store.lock()
    try:
        assert os.listdir(store.runs) == []
    finally:
        store.unlock()


def test_verify_names_the_temporaries_left(tmp_path, capsys):
    """Planted bug: verify not listing the store's temporaries (as before: it said only
    '0 of 0 stored runs check out')."""
    store = _store_with_leftovers(tmp_path / "c")
    assert _run("campaign", "--verify", store.root) == 0
    out = capsys.readouterr().out
    assert "3 temporaries of unfinished runs left" in out and "..tmp-0123" in out, out
    assert len(os.listdir(store.runs)) == 3          # --verify removes nothing


def test_an_interrupted_parallel_compare_keeps_an_earlier_comparison_without_temporaries(
        tmp_path, capsys):
    """Planted bug: the earlier comparison's folder left as it was, with the killed
    workers' runs/.tmp-... folders (the line then says what is not so)."""
    from ftcbed.cli.compare import _interrupted_parallel
    from ftcbed.flight.interrupts import Interrupted
    out = _folder(tmp_path / "c", (".lock", "comparison.json", "failures/", "runs/"))
    (out / "runs" / "ab64c0a219373cca").mkdir()
    (out / "runs" / ".tmp-1ccbe2020d6b6e6e-25526-0").mkdir()
    assert _interrupted_parallel(out, None, Interrupted(signal.SIGINT)) == 130
    assert "is the earlier comparison" in capsys.readouterr().err
    assert _listing(out / "runs") == ["ab64c0a219373cca"]
    assert _listing(out) == [".lock", "comparison.json", "failures", "runs"]
