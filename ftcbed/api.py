"""The Python API, for notebooks and scripts.

    import ftcbed
    rec = ftcbed.fly("scenarios/paper-calm.yaml", plant="ideal", set={"duration_s": 30})
    rec["gamma_rad"], rec.meta.exit_status, rec.to_pandas()
    cmp = ftcbed.compare("scenarios/paper-calm.yaml", plants=("jsbsim", "ideal"))
    cmp.records["jsbsim-proposed"], cmp.document["side_by_side"]

`fly` is ftcbed.flight.fly.fly, the one public way to fly (the CLI, compare and campaigns
call it); nothing is written to disk unless `out=` is given (then the usual run / compare
outputs).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

from ftcbed.flight.compare import comparison_document, fly_all
from ftcbed.flight.fly import fly, scenario_of
from ftcbed.flight.metrics import compute_metrics
from ftcbed.flight.record import Record
from ftcbed.outputs.write import write_run_outputs


@dataclass
class Comparison:
    """records: label ('<plant>-<controller>') -> Record; document: comparison.json's
    content (metrics side by side, signal differences)."""

    records: dict
    document: dict


def compare(path_or_scenario, *, plants=("jsbsim", "ideal"), controllers=None,
            set: Mapping | None = None, seed: int | None = None,
            out: str | Path | None = None) -> Comparison:
    """Fly a scenario on several plants / controllers in the same wind (as `ftcbed
    compare`) and return the records and the comparison document."""
    sc = scenario_of(path_or_scenario, set, seed)
    controllers = tuple(controllers or (sc.controller.name,))
    runs = fly_all(sc, tuple(plants), controllers)
    for r in runs:
        if out is not None:
            w = write_run_outputs(Path(out) / r.label, r.scenario, r.result, figures=False)
            r.metrics, r.folder = w["metrics"], r.label
        else:
            r.metrics = compute_metrics(r.result, r.result.meta, r.result.wall_time_s,
                                        r.result.meta.fixed_time_bound_s)
    doc = comparison_document(sc, runs)
    if out is not None:
        (Path(out) / "comparison.json").write_text(json.dumps(doc, indent=2, default=str) + "\n")
    return Comparison({r.label: r.result for r in runs}, doc)


def load(path: str | Path):
    """A saved record.npz as a Record."""
    return Record.load(path)


__all__ = ["fly", "compare", "load", "Comparison"]
