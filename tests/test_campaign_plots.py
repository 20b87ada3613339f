"""Campaign figures from the stored table (ftcbed/campaign/figures.py), and `compare --jobs`
through the same executor and store."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ftcbed.campaign.figures import CampaignPlotError, _axes, _cells, load_table, plot_campaign
from ftcbed.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
CALM = ROOT / "scenarios" / "paper-calm.yaml"


@pytest.mark.slow
def test_plot_campaign_from_the_table_only(tmp_path):
    """A 2 x 2 envelope (effectiveness x bias) of 2 controllers; one cell crashes
    (effectiveness 0.05 with a 0.3 rad bias stalls both laws on the ideal model in 3 s).
    The figures are drawn after the run folders are deleted (no re-flying): envelope
    maps (survival, metric), metric-vs-axis per axis, distributions; PNG and SVG."""
    c = tmp_path / "c.yaml"
    c.write_text(f"scenario: {CALM}\nset: [duration_s=3, 'faults.0.start_s=1', 'faults.1.start_s=1',"
                 " 'reference.segments=[]']\nseeds: 1\nplants: [ideal]\n"
                 "controllers: [proposed, pid]\naxes:\n"
                 "  - {key: faults.0.magnitude, values: [0.05, 1.0]}\n"
                 "  - {key: faults.1.magnitude, values: [0.0, 0.3]}\n")
    out = tmp_path / "o"
    main(["campaign", str(c), "--out", str(out)])
    rows, doc = load_table(out)
    crashed = [r["status"] for r in rows if r["faults.0.magnitude"] == 0.05
               and r["faults.1.magnitude"] == 0.3]
    assert len(crashed) == 2 and "completed" not in crashed
    assert _axes(rows, doc) == ["faults.0.magnitude", "faults.1.magnitude"]
    import shutil
    shutil.rmtree(out / "runs")
    paths = plot_campaign(out, tmp_path / "figs", formats=("png", "svg"), dpi=60)
    names = sorted(p.name for p in paths)
    for stem in ("campaign_envelope_survival", "campaign_envelope_post_fault_e1_max_abs_deg",
                 "campaign_vs_faults_0_magnitude", "campaign_vs_faults_1_magnitude",
                 "campaign_distributions"):
        assert f"{stem}.png" in names and f"{stem}.svg" in names
    assert all(p.stat().st_size > 1000 for p in paths)
    with pytest.raises(CampaignPlotError):
        plot_campaign(tmp_path / "figs")


def test_compare_jobs_equals_the_sequential_compare(tmp_path, capsys):
    """compare --jobs 2 (workers, store, each run written as it completes) gives the same
    comparison.json numbers as the sequential compare: the metrics side by side (timing
    aside) and the signal differences (exactly)."""
    args = ["compare", str(CALM), "--plants", "ideal", "--controllers", "proposed,pid",
            "--set", "duration_s=3", "--set", "faults.0.start_s=1", "--set", "faults.1.start_s=1",
            "--set", "reference.segments=[]", "--no-figures"]
    assert main(args + ["--out", str(tmp_path / "a")]) == 0
    assert main(args + ["--out", str(tmp_path / "b"), "--jobs", "2"]) == 0
    err = capsys.readouterr().err
    assert "ideal-proposed: completed" in err and "ideal-pid: completed" in err
    a = json.loads((tmp_path / "a" / "comparison.json").read_text())
    b = json.loads((tmp_path / "b" / "comparison.json").read_text())
    timing = ("realtime_factor", "wall_time_s")          # the machine's, not the run's

    def numbers(doc):
        return {k: v for k, v in doc["side_by_side"].items() if k not in timing}
    assert numbers(a) == numbers(b) and a["differences"] == b["differences"]
    # --no-figures holds for the workers too (they drew every run's PNGs, unasked, in 3x
    # the flights' CPU of paper-case14)
    assert not sorted((tmp_path / "b").rglob("*.png")), sorted((tmp_path / "b").rglob("*.png"))
    # again into the same folder: the store's files are ftcbed's, the runs are not flown again
    assert main(args + ["--out", str(tmp_path / "b"), "--jobs", "2"]) == 0
    assert "ideal-pid: completed" not in capsys.readouterr().err
    rec = np.load(tmp_path / "b" / "ideal-pid" / "record.npz")
    assert rec["t_s"][-1] == pytest.approx(3.0)


def test_compare_jobs_starts_the_jsbsim_runs_first(tmp_path, monkeypatch):
    """compare --jobs hands the executor the JSBSim runs (the long ones) before the ideal
    runs, whatever the order asked for, and returns the runs in the asked order."""
    import ftcbed.flight.compare as cmp
    from ftcbed.scenario.schema import load_scenario
    seen = []
    monkeypatch.setattr(cmp, "fly_runs", lambda todo, *a, **k: seen.extend(
        (s.plant, s.controller) for s in todo))
    sc = load_scenario(CALM, ("duration_s=3", "faults.0.start_s=1", "faults.1.start_s=1",
                              "reference.segments=[]"))
    with pytest.raises(RuntimeError):                # nothing flew: every run is missing
        cmp.fly_all_parallel(sc, ("ideal", "jsbsim"), ("proposed", "pid"), tmp_path, jobs=2)
    assert seen == [("jsbsim", "proposed"), ("jsbsim", "pid"), ("ideal", "proposed"),
                    ("ideal", "pid")]


def test_compare_jobs_orders_the_runs_by_the_plants_declared_cost(tmp_path, monkeypatch):
    """The order is the registry's cost_per_sim_s, costliest first, a plug-in's declared
    cost honoured (one above jsbsim's 1.0 starts before it, one below ideal's after it)."""
    import ftcbed.flight.compare as cmp
    from ftcbed.scenario.schema import load_scenario
    (tmp_path / "costplants_order.py").write_text(
        "class Costly:\n    cost_per_sim_s = 3.0\n    def __init__(self, setup, params):\n"
        "        pass\n\n\nclass Cheap:\n    cost_per_sim_s = 0.01\n"
        "    def __init__(self, setup, params):\n        pass\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    seen = []
    monkeypatch.setattr(cmp, "fly_runs", lambda todo, *a, **k: seen.extend(
        s.plant for s in todo))
    sc = load_scenario(CALM, ("duration_s=3", "faults.0.start_s=1", "faults.1.start_s=1",
                              "reference.segments=[]"))
    asked = ("costplants_order:Cheap", "ideal", "jsbsim", "costplants_order:Costly")
    with pytest.raises(RuntimeError):                # nothing flew: every run is missing
        cmp.fly_all_parallel(sc, asked, ("pid",), tmp_path / "o", jobs=2)
    assert seen == list(reversed(asked))


def test_cells_hold_the_rows_a_filter_of_the_table_finds_in_table_order():
    """The one-pass index of the campaign figures (_cells) against a filter of the whole
    table per cell: the same rows, in table order, for every key (a 12 000-run campaign
    took 65 s of figures filtering the table once per cell)."""
    rng = np.random.default_rng(5)
    rows = [{"plant": str(rng.choice(["ideal", "jsbsim"])), "controller": str(rng.choice(["pid", "proposed"])),
             "a": float(rng.choice([0.1, 0.5, 1.0])), "b": float(rng.choice([0.0, -0.0, 0.3])), "i": i}
            for i in range(500)]
    for keys in ((), ("a",), ("a", "b")):
        cells = _cells(rows, *keys)
        assert sum(len(c) for c in cells.values()) == len(rows)
        for key, cell in cells.items():
            want = [r for r in rows if (r["plant"], r["controller"]) == key[:2]
                    and all(r[k] == v for k, v in zip(keys, key[2:]))]
            assert cell == want, key
