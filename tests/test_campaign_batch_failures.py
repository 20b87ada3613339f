"""A batched campaign (ftcbed.campaign.batching) where something goes wrong: a group's worker
that dies fails only the run whose own flight fails (its other runs fly alone in the same
campaign: the table, the counts and the store are those of the single path); a campaign
interrupted while a group is midway counts the runs that group committed; a run whose
ideal model flies behind its aircraft's elevator servo goes the single path up front."""
from __future__ import annotations

import os
import re
import time
from pathlib import Path

from ftcbed.campaign import batching
from ftcbed.campaign.orchestrate import run_campaign
from ftcbed.campaign.store import Store
from ftcbed.campaign.sweep import load_campaign
from ftcbed.flight import assemble as flight_assemble
from ftcbed.flight import batch as flight_batch
from ftcbed.flight.record import Record

ROOT = Path(__file__).resolve().parent.parent
MINI = ROOT / "tests" / "data" / "mini.yaml"


def _campaign(tmp_path, sets="", seeds="1-3") -> Path:
    """3 ideal runs of the paper's law (one batch group), 1 s in light turbulence with an
    elevator fault at 0.5 s, no figures."""
    p = tmp_path / "c.yaml"
    p.write_text(
        f"scenario: {MINI}\n"
        "set: [duration_s=1.0, 'wind={model: physical, turbulence: {intensity: light}}',\n"
        "      outputs.figures=false," + sets +
        "      'faults=[{target: elevator, kind: effectiveness, start_s: 0.5, "
        "magnitude: 0.4}]']\n"
        f"seeds: {seeds}\nplants: [ideal]\ncontrollers: [proposed]\n")
    return p


def _records(out: Path) -> dict:
    """run id -> {column: bytes} of the record of each finished run in the store."""
    out_runs = {}
    for r in sorted((out / "runs").iterdir()):
        if (r / "run.json").exists():
            rec = Record.load(r / "record.npz")
            out_runs[r.name] = {k: rec[k].tobytes() for k in rec}
    return out_runs


def test_a_crash_of_one_run_in_a_group_fails_that_run_only(tmp_path, monkeypatch):
    """Seed 2 crashes its process (os._exit, as a native fault would) in the batch and
    alone: flown one by one only seed 2 fails; through the batch the group's worker dies,
    its runs fly alone in the same campaign, and the table is the single path's."""
    real_run, real_fly = flight_batch.IdealBatch.run, flight_assemble.Flight.fly
    real_prepare = flight_batch.IdealBatch.prepare

    def prepare(self, scenario, wind_field=None):
        self.has_seed_2 = getattr(self, "has_seed_2", False) or scenario.seed == 2
        return real_prepare(self, scenario, wind_field)

    def run(self, *a, **k):
        if self.has_seed_2:
            os._exit(3)
        return real_run(self, *a, **k)

    def fly(self, *a, **k):
        if self.scenario.seed == 2:
            os._exit(3)
        return real_fly(self, *a, **k)
    monkeypatch.setattr(flight_batch.IdealBatch, "prepare", prepare)
    monkeypatch.setattr(flight_batch.IdealBatch, "run", run)
    monkeypatch.setattr(flight_assemble.Flight, "fly", fly)
    camp = load_campaign(_campaign(tmp_path))
    one = run_campaign(camp, tmp_path / "single", batch=False)
    both = run_campaign(camp, tmp_path / "batch", batch=True)
    table = sorted((r["seed"], r["status"]) for r in one.rows)
    assert table == [(1, "completed"), (2, "worker_died"), (3, "completed")]
    assert sorted((r["seed"], r["status"]) for r in both.rows) == table
    assert (both.n_flown, both.n_failed) == (one.n_flown, one.n_failed) == (3, 1)
    assert [(p["path"], p["runs"]) for p in both.paths] == [("single", 3)], both.paths
    assert "worker_died" in both.paths[0]["why"]
    def no_pid(rows):                         # the error names the dead worker's pid
        return [dict(r, error=re.sub(r"pid \d+", "pid N", r["error"] or "")) for r in rows]
    assert no_pid(both.rows) == no_pid(one.rows)                  # the tables' rows
    recs = _records(tmp_path / "batch")
    assert len(recs) == 2 and recs == _records(tmp_path / "single")   # seeds 1 and 3
    assert not list((tmp_path / "batch" / "runs").glob(".tmp-*"))


def test_an_interrupted_group_counts_the_runs_it_committed(tmp_path, monkeypatch):
    """The group's worker commits 2 of its 3 runs and hangs; the campaign is stopped (as
    by Ctrl-C) once they are in the store: they are flown now (n_flown, on_run), the third
    is not flown; the same campaign again flies only that one."""
    real = batching.store_outcome
    n = {"committed": 0}

    def hangs_after_two(store, spec, tmp, out):
        if n["committed"] == 2:
            time.sleep(120)                   # killed by the interrupted campaign
        n["committed"] += 1
        return real(store, spec, tmp, out)
    monkeypatch.setattr(batching, "store_outcome", hangs_after_two)
    camp = load_campaign(_campaign(tmp_path))
    out = tmp_path / "o"

    def stop() -> bool:                       # Ctrl-C once two runs are in the store
        return sum(Store(out).is_finished(p.name) for p in (out / "runs").iterdir()
                   if not p.name.startswith(".")) >= 2
    t0 = time.monotonic()
    first = run_campaign(camp, out, stop=stop)
    assert time.monotonic() - t0 < 60         # the hung worker was killed, not waited for
    assert first.interrupted
    assert sorted(r["status"] for r in first.rows) == ["completed", "completed", "not_flown"]
    assert (first.n_skipped, first.n_flown, first.n_failed) == (0, 2, 0)
    assert first.n_with_result == first.n_skipped + first.n_flown
    monkeypatch.setattr(batching, "store_outcome", real)
    again = run_campaign(camp, out)
    assert (again.n_skipped, again.n_flown, again.n_failed) == (2, 1, 0)
    assert {r["status"] for r in again.rows} == {"completed"}


def test_a_run_behind_its_aircrafts_servo_goes_the_single_path_up_front(tmp_path):
    """The c172x's ideal model flies behind its elevator servo (ftcbed.plants.ideal_servo):
    the plan sends its runs alone, said why, and the batch's worker never sees them."""
    camp = load_campaign(_campaign(tmp_path, sets=" plant.aircraft=c172x,"
                                   " initial.airspeed_mps=45,", seeds="1-2"))
    groups, alone = batching.plan(camp.specs)
    assert not groups and len(alone) == 2
    assert all("elevator servo" in why for _, why in alone), alone
    res = run_campaign(camp, tmp_path / "c172x")    # the campaign's "single: 2 runs (...)"
    assert [(p["path"], p["runs"]) for p in res.paths] == [("single", 2)], res.paths
    assert "elevator servo" in res.paths[0]["why"]
    assert {r["status"] for r in res.rows} == {"completed"}
    aerosonde = load_campaign(_campaign(tmp_path, seeds="1-2"))
    assert [len(g) for _, g in batching.plan(aerosonde.specs)[0]] == [2]
    # the aircraft's servo overridden to none (no lag, no rate limit): batchable again
    no_servo = load_campaign(_campaign(tmp_path, sets=" plant.aircraft=c172x,"
                                       " initial.airspeed_mps=45,"
                                       " plant.actuators.elevator.tau_s=0,", seeds="1-2"))
    assert [len(g) for _, g in batching.plan(no_servo.specs)[0]] == [2]
