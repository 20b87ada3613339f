"""bench/: a results file that keeps parts of earlier runs says, per part, when and at what
load it was measured (bench/measured.py); its top-level header only describes this run."""
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parent.parent / "bench"


@pytest.fixture()
def bench_gym(monkeypatch):
    monkeypatch.syspath_prepend(str(BENCH))
    import bench_gym
    import measured
    return bench_gym, measured


def test_a_part_carries_its_own_stamp(bench_gym):
    """measured.part: the part's own UTC interval (start <= end), 1/5/15-min loads at its
    start and end, the checkout's commit, the machine."""
    from ftcbed.provenance import git_commit
    _, measured = bench_gym
    r = measured.part(lambda x: {"x": x}, 3)
    m = r["measured"]
    assert r["x"] == 3 and m["utc_start"] <= m["utc_end"] and m["utc_end"].endswith("Z")
    assert len(m["load_average_start"]) == len(m["load_average_end"]) == 3
    assert m["git_commit"] == git_commit() and m["machine"]["cores"] >= 1


def test_a_kept_part_keeps_the_stamp_it_was_measured_at(bench_gym):
    """Re-measuring the batch part only: the kept async part keeps its own stamp (its load,
    not this run's); the file's old single `machine` header (the last run's load stated for
    every part) is dropped; a kept part without a stamp says None; this_run names the
    parts this run measured."""
    mod, _ = bench_gym
    old_async = {"speedup": 0.84, "measured": {"load_average_start": [1.0, 1.0, 1.0]}}
    kept = {"machine": {"load_average_start": 8.7}, "async_scaling": old_async,
            "single_env": [{"plant": "ideal"}], "vector_scaling": {"rows": []}}
    new = {"batch": [{"threads": 2, "measured": {"load_average_start": [9.0, 9.0, 9.0]}}],
           "this_run": {"load_average_start": [9.0, 9.0, 9.0], "parts": ["batch"]}}
    out = mod.merged(kept, new)
    assert "machine" not in out
    assert out["async_scaling"]["measured"]["load_average_start"] == [1.0, 1.0, 1.0]
    assert out["single_env"][0]["measured"] is None
    assert out["vector_scaling"]["measured"] is None
    assert out["batch"][0]["measured"]["load_average_start"] == [9.0, 9.0, 9.0]
    assert out["this_run"]["parts"] == ["batch"]
    for key in mod.PART_KEYS.values():
        rows = out[key] if isinstance(out[key], list) else [out[key]]
        assert all("measured" in r for r in rows), key


def test_measure_stamps_every_part_it_measures(bench_gym, monkeypatch):
    """bench_gym.measure: every row of batch and single_env, the async and vector parts
    carry their own stamp, each interval inside this_run's; this_run names the parts measured."""
    mod, _ = bench_gym
    monkeypatch.setattr(mod, "batch_rate", lambda n, t, rep, ticks, m: {
        "threads": t, "mode": m, "aircraft_steps_per_s_wall": 1.0 * t,
        "aircraft_steps_per_cpu_s": 2.0})
    monkeypatch.setattr(mod, "single_env", lambda p, rep: {"plant": p})
    monkeypatch.setattr(mod, "async_scaling", lambda rep: {"speedup": 1.0})
    monkeypatch.setattr(mod, "vector_scaling", lambda rep: {"rows": []})
    res = mod.measure(1, 4, mod.PARTS)
    run = res["this_run"]
    assert run["parts"] == ["batch", "single_env", "async_scaling", "vector_scaling"]
    rows = res["batch"] + res["single_env"] + [res["async_scaling"], res["vector_scaling"]]
    assert len(rows) == 8
    for r in rows:
        m = r["measured"]
        assert run["utc_start"] <= m["utc_start"] <= m["utc_end"] <= run["utc_end"], r
    assert "machine" not in res and res["aircraft_steps_per_s"] == 2.0
