"""A store that checks itself (issue 23): every finished run's files are verified (size
and sha256 recorded when written) before reuse, a damaged one is flown again and said so
on both executors, the table has one row per planned run, `campaign --verify` checks
without flying; the run hash covers a plug-in's own imports; the planned size is checked
before anything is built; a campaign does not write next to a user's files; Dask: a hung
run is cancelled at the timeout, an unreachable scheduler is exit 2 at once."""
from __future__ import annotations

import csv
import importlib.util
import os
import shutil
import time
from pathlib import Path

import pytest

from ftcbed.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
MINI = ROOT / "tests" / "data" / "mini.yaml"
HAS_DASK = importlib.util.find_spec("distributed") is not None
EXECUTORS = ["local", pytest.param("dask", marks=pytest.mark.skipif(
    not HAS_DASK, reason="the dask extra is not installed"))]


def _campaign(tmp_path, seeds="1-3", extra="") -> Path:
    p = tmp_path / "c.yaml"
    # light turbulence: each seed is its own flight (a calm case's seeds share one run)
    p.write_text(f"scenario: {MINI}\nset: [duration_s=1.0, 'wind={{model: physical, "
                 f"turbulence: {{intensity: light}}}}']\nseeds: {seeds}\nplants: [ideal]\n"
                 + extra)
    return p


def _rows(out):
    with open(out / "campaign.csv", newline="") as f:
        return list(csv.DictReader(f))


def _fly(c, out, executor="local", *more):
    args = ["campaign", str(c), "--out", str(out), "--jobs", "1"]
    if executor == "dask":
        args += ["--executor", "dask"]
    return main(args + list(more))


def _truncate(run):
    f = run / "record.npz"
    f.write_bytes(f.read_bytes()[: f.stat().st_size // 2])


def _empty(run):
    (run / "metrics.json").write_bytes(b"")


def _garbage(run):
    (run / "run.json").write_text("{not json")


def _list(run):
    (run / "run.json").write_text("[]")


def _empty_object(run):
    (run / "run.json").write_text("{}")


def _same_size_other_bytes(run):
    f = run / "metrics.json"
    b = bytearray(f.read_bytes())
    b[10] = ord("X") if b[10] != ord("X") else ord("Y")
    f.write_bytes(bytes(b))


def _replaced_by_file(run):
    import shutil
    shutil.rmtree(run)
    run.write_text("not a run\n")


DAMAGE = [_truncate, _empty, _garbage, _list, _empty_object, _same_size_other_bytes,
          _replaced_by_file]


@pytest.fixture(scope="module")
def first_flown(tmp_path_factory):
    """executor -> a folder holding c.yaml (3 seeds) and its store o/, flown once per
    executor and shared: each damage test copies it and damages its copy."""
    done: dict[str, Path] = {}

    def get(executor: str) -> Path:
        if executor not in done:
            d = tmp_path_factory.mktemp(f"first-{executor}")
            assert _fly(_campaign(d), d / "o", executor) == 0
            done[executor] = d
        return done[executor]
    return get


@pytest.mark.parametrize("executor", EXECUTORS)
@pytest.mark.parametrize("damage", DAMAGE, ids=lambda f: f.__name__.strip("_"))
def test_a_damaged_run_is_flown_again_and_said_so(tmp_path, capsys, executor, damage,
                                                  first_flown):
    shutil.copytree(first_flown(executor), tmp_path, symlinks=True, dirs_exist_ok=True)
    c = tmp_path / "c.yaml"
    out = tmp_path / "o"
    before = _rows(out)
    assert len(before) == 3
    capsys.readouterr()
    victim = out / "runs" / before[1]["run_id"]
    damage(victim)
    assert main(["campaign", "--verify", str(out)]) == 1
    said = capsys.readouterr().out
    assert before[1]["run_id"] in said and "2 of 3 stored runs check out" in said, said
    assert _fly(c, out, executor) == 0
    err = capsys.readouterr().err
    assert "1 run re-flown: record damaged" in err, err
    after = _rows(out)
    assert after == before                     # one row per run, the same numbers
    assert main(["campaign", "--verify", str(out)]) == 0


def test_every_planned_run_has_a_row(tmp_path):
    """A campaign stopped before flying anything still tabulates its whole plan."""
    from ftcbed.campaign.orchestrate import run_campaign
    from ftcbed.campaign.sweep import load_campaign
    camp = load_campaign(_campaign(tmp_path, seeds="1-4"))
    res = run_campaign(camp, tmp_path / "o", stop=lambda: True)
    rows = _rows(tmp_path / "o")
    assert len(rows) == len(res.rows) == 4 and {r["status"] for r in rows} == {"not_flown"}


def test_verify_refuses_a_folder_that_is_no_store(tmp_path, capsys):
    assert main(["campaign", "--verify", str(tmp_path)]) == 2
    assert "not a campaign store" in capsys.readouterr().err


def test_a_campaign_refuses_a_folder_of_the_users_files(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    assert _fly(_campaign(tmp_path), out) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "notes.txt" in err[0], err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


def test_the_planned_size_is_checked_before_anything_is_built(tmp_path, capsys, monkeypatch):
    c = _campaign(tmp_path, seeds="1-1000", extra=(
        "axes:\n  - {key: duration_s, linspace: {start: 1, stop: 2, num: 1000}}\n"
        "  - {key: reference.initial_deg, linspace: {start: 0, stop: 1, num: 1000}}\n"))
    t0 = time.monotonic()
    assert _fly(c, tmp_path / "o") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert time.monotonic() - t0 < 20 and len(err) == 1, err
    assert "1000000000 runs planned" in err[0] and "duration_s 1000" in err[0] \
        and "reference.initial_deg 1000" in err[0] and "seeds 1000" in err[0], err
    assert not (tmp_path / "o").exists()
    # --force goes past the limit (the limit lowered so that the campaign is small)
    import ftcbed.campaign.sweep as sweep
    monkeypatch.setattr(sweep, "MAX_RUNS", 2)
    assert _fly(_campaign(tmp_path, seeds="1-3"), tmp_path / "o2") == 2
    assert _fly(_campaign(tmp_path, seeds="1-3"), tmp_path / "o2", "local", "--force") == 0
    assert len(_rows(tmp_path / "o2")) == 3


def test_the_run_hash_covers_what_a_plugin_imports(tmp_path, monkeypatch):
    from ftcbed.campaign import store
    monkeypatch.syspath_prepend(str(tmp_path))
    (tmp_path / "h23_gains.py").write_text("KP = 1.0\n")
    (tmp_path / "h23_law.py").write_text("import json\nimport numpy\nfrom h23_gains import KP\n"
                                         "class Law:\n    pass\n")
    (tmp_path / "h23_pinned.py").write_text("import h23_gains\nclass Law:\n    version = '1'\n")
    names = [n for n, _ in store.plugin_sources("h23_law")]
    assert names == ["h23_gains", "h23_law"]          # not json (stdlib), not numpy (site)
    a = store.plugin_sha256("h23_law:Law")
    pinned = store.plugin_sha256("h23_pinned:Law")
    store.plugin_sha256.cache_clear()
    (tmp_path / "h23_gains.py").write_text("KP = 2.0\n")
    assert store.plugin_sha256("h23_law:Law") != a    # the helper changed: another run
    assert store.plugin_sha256("h23_pinned:Law") == pinned   # a declared version decides
    store.plugin_sha256.cache_clear()


def test_a_controller_error_run_says_what_and_where_in_the_table(tmp_path, monkeypatch):
    (tmp_path / "bad23_law.py").write_text(
        "from ftcbed.fdm.plant import Command\nfrom ftcbed.controller.base import Diagnostics\n"
        "class Law:\n    def __init__(self, setup, params=None):\n"
        "        self.period_s, self.name = setup.period_s, 'bad'\n"
        "    def reset(self):\n        pass\n"
        "    def update(self, t, o, ref):\n        if t > 0.3:\n"
        "            raise ZeroDivisionError('planted')\n        return Command(-0.05, 0.5)\n"
        "    diagnostics = Diagnostics()\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    c = _campaign(tmp_path, seeds="1", extra="controllers: ['bad23_law:Law']\n")
    assert _fly(c, tmp_path / "o") == 1
    (row,) = _rows(tmp_path / "o")
    assert row["label"] == "ideal-bad23_law.Law-s1"          # no ':' in the run's link
    assert (tmp_path / "o" / row["label"]).is_symlink()
    assert row["status"] == "controller_error" and "failed in update()" in row["error"] \
        and "bad23_law.py:10" in row["error"], row


@pytest.mark.skipif(not HAS_DASK, reason="the dask extra is not installed")
@pytest.mark.slow
def test_an_unreachable_scheduler_is_exit_2_at_once_nothing_written(tmp_path, capsys):
    t0 = time.monotonic()
    rc = _fly(_campaign(tmp_path), tmp_path / "o", "local", "--executor", "dask",
              "--scheduler", "tcp://127.0.0.1:1")
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and time.monotonic() - t0 < 10, (rc, err)
    assert len(err) == 1 and "cannot reach a Dask scheduler" in err[0], err
    assert not (tmp_path / "o").exists()


@pytest.mark.skipif(not HAS_DASK, reason="the dask extra is not installed")
@pytest.mark.slow
def test_the_timeout_holds_on_a_dask_worker(tmp_path, monkeypatch):
    """A law that hangs inside update() (it never returns to let the flight check its
    deadline): the task is cancelled, the worker restarted, and the next run flies."""
    (tmp_path / "hang23_law.py").write_text(
        "import time\nfrom ftcbed.fdm.plant import Command\n"
        "from ftcbed.controller.base import Diagnostics\n"
        "class Law:\n    def __init__(self, setup, params=None):\n"
        "        self.period_s, self.name = setup.period_s, 'hang'\n"
        "    def reset(self):\n        pass\n"
        "    def update(self, t, o, ref):\n"
        "        if t > 0.3 and o.t_s >= 0 and self.seed == 1:\n            time.sleep(3600)\n"
        "        return Command(-0.05, 0.5)\n"
        "    seed = 1\n    diagnostics = Diagnostics()\n")
    monkeypatch.setenv("PYTHONPATH", f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    monkeypatch.syspath_prepend(str(tmp_path))
    c = _campaign(tmp_path, seeds="1", extra="controllers: ['hang23_law:Law', pid]\n")
    t0 = time.monotonic()
    rc = _fly(c, tmp_path / "o", "dask", "--timeout-s", "8")
    rows = {r["controller"]: r for r in _rows(tmp_path / "o")}
    assert rc == 1 and time.monotonic() - t0 < 90
    assert rows["hang23_law:Law"]["status"] == "timeout", rows
    assert "worker was restarted" in rows["hang23_law:Law"]["error"]
    assert rows["pid"]["status"] == "completed"


def test_flat_metrics_keep_the_results_and_drop_the_settings_and_timing():
    """A campaign row holds what the run did: the window bounds (t_start_s, t_end_s), the
    settling band (settings of the metrics, the same for every run of a scenario) and the
    wall time / real-time factor / exit columns (the machine's, or columns of their own)
    are not metric columns; every window result is."""
    from ftcbed.campaign.store import flat_metrics
    from ftcbed.flight.metrics import WINDOW_KEYS
    m = {"windows": {"pre_fault": {"t_start_s": 0.0, "t_end_s": 20.0, "iae_deg_s": 1.5,
                                   "settling_band_deg": 0.1},
                     "event_0": {"t_start_s": 20.0, "t_end_s": 40.0, "e1_rms_deg": 0.3}},
         "wall_time_s": 3.0, "realtime_factor": 90.0, "exit_status": "completed",
         "exit_time_s": 40.0}
    out = flat_metrics(m)
    assert out["pre_fault.iae_deg_s"] == 1.5 and out["event_0.e1_rms_deg"] == 0.3
    bad = [k for k in out if k.endswith(("t_start_s", "t_end_s", "settling_band_deg"))
           or k in ("wall_time_s", "realtime_factor", "exit_status", "exit_time_s")]
    assert bad == []
    kept = {k.split(".", 1)[1] for k in out if k.startswith("pre_fault.")}
    assert kept == set(WINDOW_KEYS) - {"t_start_s", "t_end_s"}



def test_a_failed_runs_error_text_names_the_innermost_frame(tmp_path, monkeypatch):
    """The table's error text: the exception's type, message and where it was raised (the
    innermost frame: file name and line), not a frame it passed through."""
    import importlib
    from ftcbed.campaign.store import _error_text
    (tmp_path / "mut28_outer.py").write_text("import mut28_inner\n\ndef go():\n    mut28_inner.f()\n")
    (tmp_path / "mut28_inner.py").write_text("def f():\n    x = 1\n    raise KeyError('w')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    outer = importlib.import_module("mut28_outer")
    with pytest.raises(KeyError) as ei:
        outer.go()
    assert _error_text(ei.value) == "KeyError: 'w' (mut28_inner.py:3)"


def test_a_runs_failure_becomes_its_outcome(monkeypatch, tmp_path):
    """fly_outcome turns a run's timeout into status "timeout" and any other exception into
    status "error" with its text, no exit time and no metrics, and always a wall time;
    the campaign goes on (nothing is raised)."""
    from ftcbed.campaign import store

    def timeout(*_a):
        raise store.RunTimeout("over 5 s")

    def bug(*_a):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr(store, "fly_one", timeout)
    out = store.fly_outcome(None, tmp_path, 5.0)
    assert {k: out[k] for k in ("status", "exit_time_s", "error", "metrics")} == {
        "status": "timeout", "exit_time_s": None, "error": "over 5 s", "metrics": {}}
    monkeypatch.setattr(store, "fly_one", bug)
    out = store.fly_outcome(None, tmp_path, None)
    assert (out["status"], out["exit_time_s"], out["metrics"]) == ("error", None, {})
    assert out["error"].startswith("ZeroDivisionError: division by zero (test_campaign_store.py:")
    assert out["wall_time_s"] >= 0.0


def test_a_committed_run_lives_in_its_folder_and_reads_back(tmp_path):
    """A run committed from a worker's files is the folder runs/<run id> (Store.folder),
    holds those files byte for byte, checks out, and reads back as its document."""
    from ftcbed.campaign.store import Store
    st = Store(tmp_path / "store")
    st.lock()
    try:
        doc = {"run_id": "r28", "status": "completed"}
        st.commit_files("r28", {"metrics.json": b'{"a": 1}', "log.txt": b"x"}, doc)
        assert st.folder("r28") == tmp_path / "store" / "runs" / "r28"
        assert (st.folder("r28") / "metrics.json").read_bytes() == b'{"a": 1}'
        assert st.is_finished("r28") and st.read("r28")["status"] == "completed"
    finally:
        st.unlock()


def test_a_run_folder_that_is_a_symlink_or_a_file_is_not_a_run(tmp_path):
    """verify: a run folder that is a symlink (even to a good run) or a plain file is
    refused with its reason, and so is a folder whose run.json is another run's; a real
    folder with its own record checks out."""
    from ftcbed.campaign.store import Store
    st = Store(tmp_path / "store")
    st.lock()
    try:
        st.commit_files("good", {"a.txt": b"1"}, {"run_id": "good", "status": "completed"})
        (st.runs / "link").symlink_to(st.folder("good"), target_is_directory=True)
        (st.runs / "plain").write_text("x")
        assert Store(tmp_path / "store").verify("good") is None
        for rid in ("link", "plain"):
            assert Store(tmp_path / "store").verify(rid) == "the run folder is not a folder"
        assert Store(tmp_path / "store").verify("none") == "absent"
        st.commit_files("other", {"a.txt": b"1"}, {"run_id": "good", "status": "completed"})
        assert Store(tmp_path / "store").verify("other") == (
            "run.json is not a finished run's record of this run")
    finally:
        st.unlock()


def test_a_failure_record_is_written_whole_and_read_back(tmp_path):
    """record_failure writes failures/<run id>.json through a temporary file renamed into
    place (nothing else is left in the folder) and read() returns it for a run that has no
    finished folder."""
    from ftcbed.campaign.store import Store
    st = Store(tmp_path / "store")
    st.record_failure("r9", {"run_id": "r9", "status": "error", "error": "boom"})
    assert [p.name for p in st.failures.iterdir()] == ["r9.json"]
    assert st.read("r9") == {"run_id": "r9", "status": "error", "error": "boom"}
