"""The Python API, for notebooks and scripts.

    import ftcbed
    rec = ftcbed.fly("scenarios/paper-calm.yaml", plant="ideal", set={"duration_s": 30})
    rec["gamma_rad"], rec.meta.exit_status, rec.to_pandas()
    cmp = ftcbed.compare("scenarios/paper-calm.yaml", plants=("jsbsim", "ideal"))
    cmp.records["jsbsim-proposed"], cmp.document["side_by_side"]

Both fly through ftcbed.flight.assemble + ftcbed.flight.simulate, exactly like the CLI; nothing is written
to disk unless `out=` is given (then the usual run / compare outputs).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping


def _as_scenario(path_or_scenario, set: Mapping | None, seed: int | None):
    """A Scenario from a path (with --set-style overrides) or a Scenario (overrides applied
    by reloading its dict through the strict loader)."""
    import yaml
    from ftcbed.scenario.schema import Scenario, load_scenario, scenario_from_text
    overrides = tuple(f"{k}={yaml.safe_dump(v, default_flow_style=True).strip()}"
                      .replace("\n...", "") for k, v in (set or {}).items())
    if isinstance(path_or_scenario, Scenario):
        if not overrides and seed is None:
            return path_or_scenario
        import json
        text = yaml.safe_dump(json.loads(json.dumps(path_or_scenario.to_dict(), default=str)))
        return scenario_from_text(text, f"<scenario {path_or_scenario.name}>", overrides, seed)
    return load_scenario(Path(path_or_scenario), overrides, seed=seed)


def fly(path_or_scenario, *, plant=None, controller=None, set: Mapping | None = None,
        seed: int | None = None, out: str | Path | None = None, figures: bool = False):
    """Fly one scenario and return its `ftcbed.flight.record.Record`.

    path_or_scenario: a scenario file or an ftcbed.scenario.schema.Scenario. plant: a plant name
    (or Plant object); controller: a controller name, 'module:Class' plug-in, or a
    Controller object; set: {dotted.key: value} overrides (as --set); seed: the seed;
    out: also write the run's output folder there (figures only if `figures`).
    Raises ftcbed.scenario.config.ConfigError for a bad scenario, PlantError for a plant that
    cannot trim, RegistryError for a plug-in that does not resolve.
    """
    from ftcbed.flight.assemble import assemble
    sc = _as_scenario(path_or_scenario, set, seed)
    flight = assemble(sc, plant, controller)
    rec = flight.fly()
    if out is not None:
        from ftcbed.outputs.write import write_run_outputs
        write_run_outputs(Path(out), flight.scenario, rec, figures=figures)
    return rec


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
    from ftcbed.flight.compare import comparison_document, fly_all
    from ftcbed.flight.metrics import compute_metrics
    sc = _as_scenario(path_or_scenario, set, seed)
    controllers = tuple(controllers or (sc.controller.name,))
    runs = fly_all(sc, tuple(plants), controllers)
    for r in runs:
        if out is not None:
            from ftcbed.outputs.write import write_run_outputs
            w = write_run_outputs(Path(out) / r.label, r.scenario, r.result, figures=False)
            r.metrics, r.folder = w["metrics"], r.label
        else:
            r.metrics = compute_metrics(r.result, r.result.meta, r.result.wall_time_s,
                                        r.result.meta.fixed_time_bound_s)
    doc = comparison_document(sc, runs)
    if out is not None:
        import json
        (Path(out) / "comparison.json").write_text(json.dumps(doc, indent=2, default=str) + "\n")
    return Comparison({r.label: r.result for r in runs}, doc)


def load(path: str | Path):
    """A saved record.npz as a Record."""
    from ftcbed.flight.record import Record
    return Record.load(path)


__all__ = ["fly", "compare", "load", "Comparison"]
