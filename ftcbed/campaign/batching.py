"""Campaign runs flown through the batched ideal model (ftcbed.flight.batch), a group per
worker, instead of one run per worker.

    groups, alone = plan(specs)          # [(key, [spec, ...])], [(spec, why)]
    docs = batch_task([s.to_json() for s in group], root, timeout_s)   # in a worker

A run is batchable when it flies the ideal plant and the paper's law (`proposed`) and
ftcbed.flight.batch can fly its case (`case_refusal`: no sensors, no shear, step faults,
at most MAX_CHANGES changes). Batchable runs are grouped by everything of their scenario
but the seed, the wind, the faults, the name, the description and the outputs (the
batch's aircraft share the plant, the law, the reference, the envelope, the initial
condition, the rates and the duration), at most BATCH_MAX runs and BATCH_BYTES of arrays a
group (a run whose own arrays exceed it flies alone). A group is flown
in one compiled call (`IdealBatch.run(full=True)`); then each run's Record is made from its
rows (`IdealBatch.record`: the stepper's columns from the record's one declaration, bit for
bit the single flight's) and its outputs written and committed to the store one run after
another, as `ftcbed.campaign.store.local_task` does: a group whose worker dies midway
leaves its finished runs stored, and the campaign flies the others one by one
(ftcbed.campaign.orchestrate.fly_runs); one interrupted leaves them to the next campaign. A run whose ideal model
flies behind its aircraft's elevator servo (`servo_refusal`) flies alone, said up front.
A group the batch refuses when built (a plant that cannot be built or trimmed) or that
fails flies its runs one by one (`local_task`); a run whose end the batch cannot
record as the loop does flies alone. With a per-run timeout every run flies alone (the
batch cannot stop one run at its deadline; the executor would kill the whole group).
"""
from __future__ import annotations

import json
import shutil
import time
import traceback
from pathlib import Path

from ftcbed.campaign.store import Store, local_task, outcome_of, run_id, store_outcome
from ftcbed.campaign.sweep import RunSpec, scenario_from_spec

BATCH_MAX = 64       # runs per group (one worker, one compiled call)
BATCH_BYTES = 256 * 2**20   # a group's arrays in RAM (the rows kept whole, the wind per step)
#: scenario keys the aircraft of a batch may differ in (each run's own, `IdealBatch.start`)
PER_RUN_KEYS = ("seed", "wind", "faults", "name", "description", "outputs")


def refusal(spec: RunSpec) -> str | None:
    """Why `spec` cannot fly in a batch (one line), None if it can."""
    from ftcbed.flight.batch import case_refusal  # lazy: start-up budget: compiled kernels
    if spec.plant != "ideal":
        return f"plant {spec.plant}: the batch flies the ideal model"
    if spec.controller != "proposed":
        return f"controller {spec.controller}: the batch flies the paper's law (proposed)"
    scenario = scenario_from_spec(spec)
    return servo_refusal(scenario) or case_refusal(scenario)


def servo_refusal(scenario) -> str | None:
    """Why the batch cannot fly the ideal model of the scenario's aircraft: it flies behind
    the aircraft's elevator servo (ftcbed.plants.ideal_servo decides, as the ideal plant's
    factory does); None when it does not, or when the aircraft cannot be resolved (the
    worker then says why, on the single path)."""
    from ftcbed.plants import ideal_servo  # lazy: start-up budget: loads the aircraft catalogue
    p = scenario.plant
    try:
        servo = ideal_servo(p.aircraft, p.actuators.to_fdm() if p.actuators is not None
                            else None, p.elevator_limits)
    except (ValueError, RuntimeError, OSError):   # AircraftError and the like: the worker says why
        return None
    if servo is None:
        return None
    return (f"plant.aircraft {p.aircraft}: its ideal model flies behind the aircraft's "
            f"elevator servo (lag {servo[0]:.3g} s), the batch flies the paper's model "
            "without one")


def run_bytes(spec: RunSpec) -> int:
    """What one run holds in a batch's RAM: its rows kept whole (FULL floats a tick) and its
    wind at every plant step (the WND values, the series' 3 x 3 and the times)."""
    from ftcbed.flight.batch import FULL  # lazy: start-up budget: compiled kernels
    sc = spec.scenario
    ticks = int(round(sc["duration_s"] * sc["control_rate_hz"]))
    steps = int(round(sc["duration_s"] * sc["sim_rate_hz"]))
    return 8 * ((ticks + 1) * FULL + steps * (6 + 9 + 1))


def group_key(spec: RunSpec) -> str:
    """What the runs of one batch share: the scenario without PER_RUN_KEYS (canonical JSON)."""
    sc = {k: v for k, v in spec.scenario.items() if k not in PER_RUN_KEYS}
    return json.dumps(sc, sort_keys=True, default=str)


def plan(specs, jobs: int = 1) -> tuple[list, list]:
    """(groups, alone): groups [(key, [spec, ...])] of batchable specs (in their order, at
    most BATCH_MAX each, and each set of equal keys cut into at least `jobs` groups when
    it has that many runs, so that every worker has one), alone [(spec, why)] the specs
    that fly one by one."""
    groups: dict[str, list] = {}
    alone = []
    for s in specs:
        why = refusal(s)
        if why is None and run_bytes(s) > BATCH_BYTES:
            why = (f"a long run: its batch arrays would hold {run_bytes(s) / 2**20:.0f} MiB "
                   f"(at most {BATCH_BYTES // 2**20} MiB a group)")
        if why is None:
            groups.setdefault(group_key(s), []).append(s)
        else:
            alone.append((s, why))
    out = []
    for key, g in groups.items():
        size = max(1, min(BATCH_MAX, -(-len(g) // max(1, jobs)),
                          BATCH_BYTES // run_bytes(g[0])))
        for lo in range(0, len(g), size):
            out.append((key, g[lo:lo + size]))
    return out, alone


def _why(e: BaseException) -> str:
    tb = traceback.extract_tb(e.__traceback__)
    where = f" ({Path(tb[-1].filename).name}:{tb[-1].lineno})" if tb else ""
    return f"{type(e).__name__}: {e}{where}"


def batch_task(spec_jsons: list, root: str, timeout_s: float | None) -> dict:
    """A worker on the store's machine: fly a group of batchable runs (see the module
    docstring) and commit each. Returns {path: 'batch' or 'single', why: None or what made
    the group fly one by one, alone: runs flown alone, docs: [run document, ...]}."""
    from ftcbed.flight.assemble import assemble  # lazy: start-up budget: loads the plants
    from ftcbed.flight.batch import IdealBatch  # lazy: start-up budget: compiled kernels
    from ftcbed.outputs.write import write_run_outputs  # lazy: start-up budget
    specs = [RunSpec.from_json(j) for j in spec_jsons]
    store = Store(root)
    t_start = time.perf_counter()
    try:
        scenarios = [scenario_from_spec(s) for s in specs]
        flights = [assemble(sc, s.plant) for sc, s in zip(scenarios, specs)]
        batch = IdealBatch(scenarios[0], len(specs))
        for i, f in enumerate(flights):
            batch.start(i, batch.prepare(scenarios[i], f.wind_field))
        full = batch.run(full=True)
    except Exception as e:     # the batch refuses the group, or a run cannot be built
        return {"path": "single", "why": _why(e), "alone": len(specs),
                "docs": [local_task(j, root, timeout_s) for j in spec_jsons]}
    share = (time.perf_counter() - t_start) / len(specs)   # each run's part of the batch
    docs, n_alone = [], 0
    for i, (spec, sc, flight) in enumerate(zip(specs, scenarios, flights)):
        t0 = time.perf_counter() - share
        tmp = store.temp_folder(run_id(spec))
        try:
            rec = batch.record(i, full, flight, spool_dir=tmp.parent)
            if rec is not None:
                rec.outputs = write_run_outputs(tmp, sc, rec, figures=sc.outputs.figures)
        except Exception:          # this run flies alone (and fails there as it would)
            rec = None
        if rec is None:            # or an end the batch cannot record as the loop does
            shutil.rmtree(tmp, ignore_errors=True)
            docs.append(local_task(spec.to_json(), root, timeout_s))
            n_alone += 1
            continue
        docs.append(store_outcome(store, spec, tmp, outcome_of(rec, t0)))
    return {"path": "batch", "why": None, "alone": n_alone, "docs": docs}
