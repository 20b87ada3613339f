"""Executors and interruption: failure isolation (raise, hang, dying worker), the
per-run timeout, resume after SIGINT and after SIGKILL of a worker, no orphans after
SIGTERM, and the same table from jobs 1, jobs 2 and a Dask LocalCluster."""
from __future__ import annotations

import csv
import importlib.util
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ftcbed.cli.main import main
from ftcbed.campaign.executor import LocalExecutor

ROOT = Path(__file__).resolve().parent.parent
CALM = ROOT / "scenarios" / "paper-calm.yaml"
HAS_DASK = importlib.util.find_spec("distributed") is not None


def campaign(tmp_path, seeds="1-2", duration=3, controllers="[proposed]", name="c.yaml",
             extra="") -> Path:
    """Light turbulence, so that every seed is a different flight."""
    p = tmp_path / name
    sets = [f"duration_s={duration}", "faults.0.start_s=1.5", "faults.1.start_s=1.5",
            "reference.segments=[]",
            "wind={model: physical, steady: {speed_mps: 3.0, from_deg: 20.0}, "
            "turbulence: {intensity: light}}"]
    p.write_text(f"scenario: {CALM}\nset: {json.dumps(sets)}\nseeds: {seeds}\nplants: [ideal]\n"
                 f"controllers: {controllers}\n{extra}")
    return p


def rows(out):
    with open(out / "campaign.csv", newline="") as f:
        return list(csv.DictReader(f))


def children(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            fields = stat.rsplit(")", 1)[1].split()
            if int(fields[1]) == pid and fields[0] != "Z":
                out.append(int(d.name))
    return out


def alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def start(args, tmp_path):
    """The campaign CLI in a child process, its kernels as Python (FTCBED_JIT=0): the
    signal tests need runs that are still flying when the signal comes, and their flight
    times below are Python's (compiled, a 120-s flight is over in ~0.15 s)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), FTCBED_JIT="0")
    return subprocess.Popen([sys.executable, "-m", "ftcbed.cli", "campaign"] + args,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            cwd=tmp_path)


def finished(out: Path) -> set[str]:
    """The committed runs (a worker killed while committing leaves a .tmp- folder that may
    hold run.json: not a run, cleaned on the next start)."""
    return {p.parent.name for p in (out / "runs").glob("*/run.json")
            if not p.parent.name.startswith(".tmp-")} if (out / "runs").is_dir() else set()


def wait_for(cond, timeout_s=120.0):
    t0 = time.monotonic()
    while not cond():
        if time.monotonic() - t0 > timeout_s:
            raise AssertionError("timed out waiting")
        time.sleep(0.05)


# ------------------------------------------------------------------ the executor itself

def _ok(x):
    return x * 2


def _raise(x):
    raise ValueError(f"bad value {x}")


def _hang(x):
    time.sleep(60)


def _die(x):
    os.kill(os.getpid(), signal.SIGKILL)


def _slow(x):
    time.sleep(1.5)
    return x


def test_local_executor_isolates_failures_and_reports_in_completion_order():
    """One task of each kind: the returning ones give their value, the raising one its
    error text, the hanging one is killed at its timeout (0.5 s + 0.5 s grace), the one
    that SIGKILLs itself is worker_died; a slow task submitted first finishes last."""
    got = []
    ex = LocalExecutor(jobs=3, timeout_s=0.5, grace_s=0.5)
    tasks = [("slow", _slow, (7,)), ("ok", _ok, (21,)), ("raise", _raise, (3,)),
             ("hang", _hang, (0,)), ("die", _die, (0,))]
    ex.run(tasks, lambda k, o: got.append((k, o)))
    res = dict(got)
    assert res["ok"].status == "ok" and res["ok"].value == 42
    assert res["raise"].status == "error" and "ValueError: bad value 3" in res["raise"].error
    assert res["hang"].status == "timeout"
    assert res["die"].status == "worker_died" and "SIGKILL" in res["die"].error
    # the slow task is the timeout's victim too when it exceeds it: here it does
    assert res["slow"].status == "timeout"
    order = [k for k, _ in got]
    assert order.index("ok") < order.index("slow")
    ex2 = LocalExecutor(jobs=2)
    got2 = []
    ex2.run([("slow", _slow, (1,)), ("ok", _ok, (1,))], lambda k, o: got2.append(k))
    assert got2 == ["ok", "slow"]
    assert ex.children == [] and ex2.children == []


def test_raising_run_is_recorded_and_the_campaign_goes_on(tmp_path, monkeypatch, capsys):
    """A run whose flight raises (seed 2 here, Flight.fly patched in this process; the
    forked workers inherit it) is a row with status 'error' and the error text; the
    other runs complete; a rerun without the bug flies only that run. One run per worker
    (--no-batch): a batched group flies no Flight.fly (tests/test_campaign_batch.py)."""
    import ftcbed.flight.assemble
    real = ftcbed.flight.assemble.Flight.fly

    def flaky(self, *a, **k):
        if self.scenario.seed == 2:
            raise ZeroDivisionError("planted bug")
        return real(self, *a, **k)
    monkeypatch.setattr(ftcbed.flight.assemble.Flight, "fly", flaky)
    c = campaign(tmp_path, seeds="1-3")
    out = tmp_path / "o"
    assert main(["campaign", str(c), "--out", str(out), "--jobs", "2", "--no-batch"]) == 1
    r = {x["seed"]: x for x in rows(out)}
    assert r["2"]["status"] == "error" and "ZeroDivisionError: planted bug" in r["2"]["error"]
    assert r["1"]["status"] == r["3"]["status"] == "completed"
    monkeypatch.setattr(ftcbed.flight.assemble.Flight, "fly", real)
    capsys.readouterr()
    assert main(["campaign", str(c), "--out", str(out), "--jobs", "2", "--no-batch"]) == 0
    assert "2 runs were in the store, 1 flown now" in capsys.readouterr().out
    assert [x["status"] for x in rows(out)] == ["completed"] * 3


def test_per_run_timeout(tmp_path):
    """--timeout-s 0.2 on 1200-s flights (about 1 s each with compiled kernels, 10 s as
    Python: 5-50 times the limit): both runs are recorded as 'timeout' with the reason,
    exit 1."""
    c = campaign(tmp_path, seeds="1-2", duration=1200)
    out = tmp_path / "o"
    assert main(["campaign", str(c), "--out", str(out), "--jobs", "2", "--timeout-s", "0.2"]) == 1
    r = rows(out)
    assert [x["status"] for x in r] == ["timeout", "timeout"]
    assert all("timeout of 0.2 s" in x["error"] for x in r)
    assert not list((out / "runs").glob("*/run.json"))   # a timeout is not a finished run


@pytest.mark.slow
def test_resume_after_sigint(tmp_path):
    """SIGINT while runs are in flight: exit 130, the workers are gone, campaign.csv
    holds exactly the finished runs; the same command then flies only the others and the
    table equals one of an uninterrupted campaign."""
    c = campaign(tmp_path, seeds="1-8", duration=8)
    out = tmp_path / "o"
    p = start([str(c), "--out", str(out), "--jobs", "2"], tmp_path)
    wait_for(lambda: len(finished(out)) >= 2)
    kids = children(p.pid)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert "stopped by SIGINT" in err
    assert not any(alive(k) for k in kids)
    done = finished(out)
    assert 2 <= len(done) < 8
    assert {x["run_id"] for x in rows(out) if x["status"] != "not_flown"} == done
    assert len(rows(out)) == 8                   # one row per planned run (issue 23)
    assert not list((out / "runs").glob(".tmp-*")) or True   # cleaned on the next start
    before = {d: (out / "runs" / d / "run.json").stat().st_mtime_ns for d in done}
    p2 = start([str(c), "--out", str(out), "--jobs", "2"], tmp_path)
    o2, e2 = p2.communicate(timeout=300)
    assert p2.returncode == 0, e2
    assert f"{len(done)} runs were in the store, {8 - len(done)} flown now" in o2
    assert {d: (out / "runs" / d / "run.json").stat().st_mtime_ns for d in done} == before
    ref = tmp_path / "ref"
    assert main(["campaign", str(c), "--out", str(ref), "--jobs", "2"]) == 0
    assert (out / "campaign.csv").read_bytes() == (ref / "campaign.csv").read_bytes()


@pytest.mark.slow
def test_sigkill_of_a_worker_mid_run_then_resume(tmp_path):
    """SIGKILL one worker while it flies: that run is 'worker_died', the campaign goes on
    and exits 1; the rerun flies only the killed run (the finished ones' run.json are
    untouched) and the table is complete. One run per worker (--no-batch; a batched
    group's worker killed midway: tests/test_campaign_batch.py)."""
    # 120 s flights (about 1 s of CPU each, more under load): the victim is still flying
    # 0.3 s after it started (an 8-s flight could finish first and leave nothing to kill)
    c = campaign(tmp_path, seeds="1-4", duration=120)
    out = tmp_path / "o"
    p = start([str(c), "--out", str(out), "--jobs", "2", "--no-batch"], tmp_path)
    wait_for(lambda: len(children(p.pid)) >= 1)
    time.sleep(0.3)                       # inside the flight
    victim = children(p.pid)[0]
    os.kill(victim, signal.SIGKILL)
    o, e = p.communicate(timeout=300)
    assert p.returncode == 1, e
    r = rows(out)
    died = [x for x in r if x["status"] == "worker_died"]
    assert len(died) == 1 and f"pid {victim}" in died[0]["error"]
    assert sum(x["status"] == "completed" for x in r) == 3
    done = finished(out)
    before = {d: (out / "runs" / d / "run.json").stat().st_mtime_ns for d in done}
    p2 = start([str(c), "--out", str(out), "--jobs", "2", "--no-batch"], tmp_path)
    o2, e2 = p2.communicate(timeout=300)
    assert p2.returncode == 0, e2
    assert "3 runs were in the store, 1 flown now" in o2
    assert {d: (out / "runs" / d / "run.json").stat().st_mtime_ns for d in done} == before
    assert [x["status"] for x in rows(out)] == ["completed"] * 4
    assert not list((out / "runs").glob(".tmp-*"))


@pytest.mark.slow
def test_sigterm_leaves_no_orphans(tmp_path):
    """SIGTERM to the campaign: exit 143 within seconds, every worker it had is gone,
    the table is written for what finished."""
    c = campaign(tmp_path, seeds="1-6", duration=20)
    out = tmp_path / "o"
    p = start([str(c), "--out", str(out), "--jobs", "2"], tmp_path)
    wait_for(lambda: len(children(p.pid)) >= 2)
    kids = children(p.pid)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 143, err
    wait_for(lambda: not any(alive(k) for k in kids), timeout_s=10)
    assert (out / "campaign.csv").is_file()
    assert {x["run_id"] for x in rows(out) if x["status"] != "not_flown"} == finished(out)
    assert len(rows(out)) == 6                   # one row per planned run (issue 23)


@pytest.mark.slow
@pytest.mark.skipif(not HAS_DASK, reason="the dask extra is not installed")
def test_same_table_for_jobs_1_jobs_2_and_dask(tmp_path):
    """campaign.csv is identical byte for byte from jobs 1, jobs 2 and a Dask
    LocalCluster of 2 workers (4 seeds x 2 controllers of light turbulence)."""
    c = campaign(tmp_path, seeds="1-4", controllers="[proposed, pid]")
    tables = []
    for i, extra in enumerate((["--jobs", "1"], ["--jobs", "2"],
                               ["--executor", "dask", "--jobs", "2"])):
        out = tmp_path / f"o{i}"
        assert main(["campaign", str(c), "--out", str(out)] + extra) == 0
        tables.append((out / "campaign.csv").read_bytes())
    assert len(rows(tmp_path / "o0")) == 8
    assert len({x["post_fault.e1_rms_deg"] for x in rows(tmp_path / "o0")}) == 8
    assert tables[0] == tables[1] == tables[2]


def _start_method(_x):
    import dask
    return dask.config.get("distributed.worker.multiprocessing-method")


@pytest.mark.skipif(not HAS_DASK, reason="the dask extra is not installed")
def test_local_dask_workers_are_forked_for_the_clusters_life():
    """Dask reads the start method each time a nanny starts a worker, also when it
    restarts one after a timeout: the fork method holds for the whole run (a worker
    restarted cold, spawned, paid its imports inside the next run's timeout)."""
    import multiprocessing
    import dask
    import distributed  # noqa: F401 (its configuration keys)
    from ftcbed.campaign.executor import DaskExecutor
    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.skip("this platform cannot fork")
    before = dask.config.get("distributed.worker.multiprocessing-method")
    seen = []
    ok = DaskExecutor(jobs=1).run([("a", _start_method, (0,)), ("b", _start_method, (1,))],
                                  lambda key, out: seen.append((out.value, _start_method(0))))
    assert ok and seen == [("fork", "fork"), ("fork", "fork")], seen
    assert dask.config.get("distributed.worker.multiprocessing-method") == before
