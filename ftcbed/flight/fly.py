"""`fly`: the one public way to fly a scenario (`ftcbed.fly`).

    rec = fly("scenarios/paper-calm.yaml", plant="ideal", set={"duration_s": 30})
    rec = fly(scenario, out="out/calm", figures=True)        # + the run's output folder

It is `ftcbed.flight.assemble.assemble` (the one builder) + `Flight.fly`
(`ftcbed.flight.simulate.simulate`, the one loop) + optionally
`ftcbed.outputs.write.write_run_outputs`. `ftcbed run`, `ftcbed compare`, campaigns and the
Python API fly through it.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Callable, Iterable, Mapping

import yaml

from ftcbed.flight.assemble import assemble
from ftcbed.flight.interrupts import AfterFlightSignals
from ftcbed.flight.record import Record
from ftcbed.outputs.write import write_run_outputs
from ftcbed.scenario.schema import Scenario, load_scenario, scenario_from_text


def scenario_of(path_or_scenario, set: Mapping | None = None, seed: int | None = None):
    """A Scenario from a path (with {dotted.key: value} overrides, as --set) or a Scenario
    (overrides applied by reloading its dict through the strict loader)."""
    overrides = tuple(f"{k}={yaml.safe_dump(v, default_flow_style=True).strip()}"
                      .replace("\n...", "") for k, v in (set or {}).items())
    if isinstance(path_or_scenario, Scenario):
        if not overrides and seed is None:
            return path_or_scenario
        text = yaml.safe_dump(json.loads(json.dumps(path_or_scenario.to_dict(), default=str)))
        return scenario_from_text(text, f"<scenario {path_or_scenario.name}>", overrides, seed)
    return load_scenario(Path(path_or_scenario), overrides, seed=seed)


def fly(path_or_scenario, *, plant=None, controller=None, set: Mapping | None = None,
        seed: int | None = None, wind_field=None, envelope=None,
        sinks: Iterable[Callable] = (), progress: Callable[[float, float], None] | None = None,
        spool_dir: str | Path | None = None, notes: Callable[[str], None] | None = None,
        out: str | Path | None = None, figures: bool = False,
        figure_options: dict | None = None) -> Record:
    """Fly one scenario and return its `ftcbed.flight.record.Record`.

    path_or_scenario: a scenario file or an ftcbed.scenario.schema.Scenario. plant: a plant
    name (or Plant object); controller: a controller name, 'module:Class' plug-in, or a
    Controller object; set: {dotted.key: value} overrides (as --set); seed: the seed.
    wind_field: an ftcbed.fdm.wind.WindField flown instead of the scenario's realisation
    (one flight at a time: a field realises its grid as it is sampled; a copy.deepcopy per
    thread, docs/wind.md);
    envelope: an ftcbed.flight.simulate.Envelope instead of the scenario's.
    sinks: callables given each record row; progress(t_s, duration_s) now and then;
    spool_dir: record the columns to disk in that folder; notes(text): told what the plant
    cannot model of the scenario, before the flight.
    out: also write the run's output folder there (figures only if `figures`, drawn with
    `figure_options`); the record's `outputs` is then {'metrics', 'files'}.
    Raises ftcbed.scenario.config.ConfigError for a bad scenario, PlantError for a plant that
    cannot be built or trimmed, RegistryError for a plug-in that does not resolve,
    ftcbed.outputs.write.OutputError for outputs that cannot be written.
    """
    sc = scenario_of(path_or_scenario, set, seed)
    flight = assemble(sc, plant, controller, wind_field=wind_field)
    if envelope is not None:
        flight.envelope = envelope
    if notes is not None:
        for note in flight.notes:
            notes(note)
    if out is None:
        return flight.fly(sinks=tuple(sinks), progress=progress, spool_dir=spool_dir)
    with AfterFlightSignals() as after:    # a signal once the flight is over: written first
        rec = flight.fly(sinks=tuple(sinks), progress=progress, spool_dir=spool_dir,
                         after_loop=after.arm)
        rec.outputs = write_run_outputs(Path(out), flight.scenario, rec, figures=figures,
                                        figure_options=figure_options)
    return rec
