"""Fault suites: seeded random fault schedules, in the spirit of NASA GUAM's failure sets.

A suite is n cases; each case is one to a few fault events drawn from the kinds of
`ftcbed.fdm.faults.FAULT_KINDS`: the kind (and its actuator) by weight, the onset uniform in
`onset_s`, the magnitude uniform in the kind's range (direction kinds: a random sign),
optionally a duration uniform in `duration_s`. Events of a case that cannot hold together
on one actuator (`check_conflicts`) are drawn again. One numpy PCG64 generator seeded with
`seed`: the same spec gives the same suite, bit for bit. `write_suite` writes each case as
an explicit scenario file, an artefact that flies without this generator.

In a campaign file (docs/campaigns.md) the campaign sweeps `faults` over the n cases:

    fault_suite:
      n: 50
      seed: 3
      onset_s: [5.0, 15.0]
      events: [1, 2]                   # events per case, uniform in this range
      kinds:                           # default: DEFAULT_KINDS
        - {kind: effectiveness, magnitude: [0.3, 0.98]}
        - {kind: runaway, magnitude: [0.05, 0.5], weight: 0.5}

As a command: python -m ftcbed.campaign.fault_suite BASE.yaml --n 20 --seed 1 --onset 5,15 --out DIR
"""
from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import yaml

from ftcbed.fdm.faults import FAULT_KINDS, FaultEvent, check_conflicts
from ftcbed.scenario.config import ConfigError, _Tree, load_yaml_file
from ftcbed.scenario.schema import resolved_scenario, scenario_data, scenario_from_data

MAX_CASES = 100_000


@dataclass(frozen=True, slots=True)
class KindDraw:
    """One kind the suite draws: on `target`, magnitude uniform in [lo, hi] (a
    direction kind, hardover, takes none: its sign is drawn), relative weight."""

    kind: str
    target: Literal["elevator", "throttle"] = "elevator"
    magnitude: tuple[float, float] | None = None
    weight: float = 1.0
    signed: bool = False          # draw a random sign for the magnitude (runaway, bias)
    period_s: tuple[float, float] | None = None    # intermittent
    duty: tuple[float, float] | None = None        # intermittent

    def __post_init__(self):
        info = FAULT_KINDS.get(self.kind)
        if info is None:
            raise ValueError(f"kind: unknown {self.kind!r} ({', '.join(FAULT_KINDS)})")
        if self.target not in info.targets:
            raise ValueError(f"target: {self.kind} acts on {'/'.join(sorted(info.targets))}")
        if not self.weight > 0:
            raise ValueError(f"weight: must be > 0, got {self.weight}")
        needs = info.magnitude is not None and self.kind != "hardover"
        if needs and self.magnitude is None:
            raise ValueError(f"magnitude: {self.kind} needs a range [low, high] "
                             f"({info.magnitude})")
        if not needs and self.magnitude is not None:
            raise ValueError(f"magnitude: {self.kind} takes none"
                             + (" (its direction is drawn)" if self.kind == "hardover" else ""))
        if self.magnitude is not None and not self.magnitude[1] >= self.magnitude[0]:
            raise ValueError("magnitude: [low, high] with high >= low")
        if self.kind == "intermittent":
            if self.period_s is None:
                object.__setattr__(self, "period_s", (0.5, 4.0))
            if self.duty is None:
                object.__setattr__(self, "duty", (0.2, 0.8))
        elif self.period_s is not None or self.duty is not None:
            raise ValueError("period_s: only for intermittent")
        if self.magnitude is not None:
            self._check_range(info)

    def _check_range(self, info) -> None:
        """ValueError 'magnitude: ...' unless both ends of the range (and their negatives
        when signed) are magnitudes the kind takes on this target (FaultEvent's check): a
        draw outside the kind's domain would otherwise be thrown away and drawn again."""
        lo, hi = self.magnitude
        ends = (lo, hi) + ((-lo, -hi) if self.signed else ())
        extra = {}
        if self.period_s is not None and self.duty is not None:     # intermittent
            extra = {"period_s": self.period_s[0], "duty": self.duty[0]}
        for m in ends:
            try:
                FaultEvent(self.target, self.kind, 0.0, magnitude=float(m), **extra)
            except ValueError as e:
                why = str(e).removeprefix("magnitude: ")
                raise ValueError(f"magnitude: the range [{lo:g}, {hi:g}]"
                                 f"{' (signed)' if self.signed else ''} is outside the "
                                 f"{self.target} {self.kind} fault's domain "
                                 f"({info.magnitude}): at {m:g}: {why}") from None


def _k(kind, target="elevator", mag=None, weight=1.0, signed=False):
    return KindDraw(kind, target, mag, weight, signed)


# GUAM's surface failure types, mapped onto ftcbed's kinds, with magnitudes in ranges
# (remaining effectiveness 0.3-0.98 as in the issue; biases up to +-0.1 rad, runaway
# 0.05-0.5 rad/s, limits down to 20 % of the travel)
DEFAULT_KINDS: tuple[KindDraw, ...] = (
    _k("effectiveness", mag=(0.3, 0.98), weight=3.0),
    _k("bias", mag=(0.02, 0.1), signed=True, weight=2.0),
    _k("stuck"),
    _k("hardover", weight=0.5),
    _k("zero", weight=0.5),
    _k("rate_limit", mag=(0.1, 0.9)),
    _k("reversal", mag=(0.3, 1.0), weight=0.5),
    _k("runaway", mag=(0.05, 0.5), signed=True, weight=0.5),
    _k("position_limit", mag=(0.2, 0.8)),
    KindDraw("intermittent", "elevator", (0.3, 0.9), 0.5),
    _k("effectiveness", "throttle", (0.3, 0.98)),
    _k("stuck", "throttle", weight=0.5),
)


@dataclass(frozen=True, slots=True)
class SuiteSpec:
    n: int
    onset_s: tuple[float, float]
    seed: int = 0
    events: tuple[int, int] = (1, 1)
    duration_s: tuple[float, float] | None = None
    kinds: tuple[KindDraw, ...] = field(default=DEFAULT_KINDS)

    def __post_init__(self):
        if not 1 <= self.n <= MAX_CASES:
            raise ValueError(f"n: must be in [1, {MAX_CASES}], got {self.n}")
        if not 0 <= self.seed < 2 ** 32:
            raise ValueError(f"seed: must be in [0, 2^32), got {self.seed}")
        lo, hi = self.onset_s
        if not 0.0 <= lo <= hi:
            raise ValueError(f"onset_s: [low, high] with 0 <= low <= high, got [{lo:g}, {hi:g}]")
        if not 1 <= self.events[0] <= self.events[1] <= 8:
            raise ValueError(f"events: [low, high] with 1 <= low <= high <= 8, got "
                             f"{list(self.events)}")
        if self.duration_s is not None and not 0.0 < self.duration_s[0] <= self.duration_s[1]:
            raise ValueError("duration_s: [low, high] with 0 < low <= high")
        if not self.kinds:
            raise ValueError("kinds: at least one kind")


def _event(rng, draw: KindDraw, spec: SuiteSpec, run_duration_s: float) -> dict:
    onset = float(rng.uniform(spec.onset_s[0], spec.onset_s[1]))
    ev = {"target": draw.target, "kind": draw.kind, "start_s": round(onset, 3)}
    if draw.kind == "hardover":
        ev["magnitude"] = 1.0 if rng.random() < 0.5 else -1.0
    elif draw.magnitude is not None:
        m = float(rng.uniform(draw.magnitude[0], draw.magnitude[1]))
        if draw.signed and rng.random() < 0.5:
            m = -m
        ev["magnitude"] = round(m, 4)
    if draw.kind == "intermittent":
        ev["period_s"] = round(float(rng.uniform(*draw.period_s)), 3)
        ev["duty"] = round(float(rng.uniform(*draw.duty)), 3)
    if spec.duration_s is not None:
        end = onset + float(rng.uniform(*spec.duration_s))
        if end < run_duration_s:
            ev["end_s"] = round(end, 3)
    return ev


def generate(spec: SuiteSpec, run_duration_s: float) -> list[list[dict]]:
    """The suite's cases: n lists of fault-event dicts (scenario `faults:` entries)."""
    check_onsets(spec, run_duration_s)
    rng = np.random.default_rng(spec.seed)
    return [draw_case(rng, spec, run_duration_s) for _ in range(spec.n)]


def check_onsets(spec: SuiteSpec, run_duration_s: float) -> None:
    """ValueError 'onset_s: ...' unless every onset of spec falls before the run's end."""
    if spec.onset_s[1] >= run_duration_s:
        raise ValueError(f"onset_s: faults must start before the run ends "
                         f"(duration_s = {run_duration_s:g} s), got up to {spec.onset_s[1]:g} s")


def draw_case(rng, spec: SuiteSpec, run_duration_s: float) -> list[dict]:
    """One case of the suite drawn from the numpy Generator rng (spec.n and spec.seed
    unused): 1 to a few compatible fault-event dicts, sorted by onset. The suite's cases are
    successive draws from one generator; ftcbed.gym draws one per episode from the
    episode's seed."""

    w = np.array([k.weight for k in spec.kinds], dtype=float)
    w /= w.sum()
    k = int(rng.integers(spec.events[0], spec.events[1] + 1))
    for _attempt in range(1000):
        evs = [_event(rng, spec.kinds[int(rng.choice(len(spec.kinds), p=w))], spec,
                      run_duration_s) for _ in range(k)]
        evs.sort(key=lambda e: (e["start_s"], e["target"], e["kind"]))
        try:
            check_conflicts(tuple(FaultEvent(**e) for e in evs))
        except ValueError:
            continue
        return evs
    raise ValueError(f"events: could not draw {k} compatible faults in 1000 tries "
                     "(too many events for the kinds given?)")


def without_faults(data):
    """A base scenario's parsed data without its faults (a copy; data itself if it is not a
    mapping): the suite's cases replace them, so they are not checked against the
    campaign's overrides (a shorter duration_s than their start)."""
    return {**data, "faults": []} if isinstance(data, dict) else data


def suite_scenarios(base_path, spec: SuiteSpec, overrides: tuple[str, ...] = ()) -> list[dict]:
    """The base scenario (resolved, its own faults left out) once per case, as plain data."""

    data, tree = load_yaml_file(base_path)
    base = resolved_scenario(without_faults(data), tree, overrides)
    cases = generate(spec, base.duration_s)
    out = []
    d0 = scenario_data(base)
    for i, faults in enumerate(cases):
        d = copy.deepcopy(d0)
        d["name"] = f"{base.name}-suite{spec.seed}-{i:03d}"[:80]
        d["description"] = (f"Fault suite case {i} of {spec.n} (ftcbed.campaign.fault_suite, seed "
                            f"{spec.seed}, onset {spec.onset_s[0]:g}-{spec.onset_s[1]:g} s) on "
                            f"{base.name}.")
        d["faults"] = faults
        scenario_from_data(copy.deepcopy(d), _Tree(f"suite case {i}"))   # valid as written
        out.append(d)
    return out


def write_suite(base_path, spec: SuiteSpec, out_dir, overrides: tuple[str, ...] = ()) -> list[Path]:
    """Write each case as an explicit scenario file out_dir/case-NNN.yaml (and
    suite.json: the spec and the cases); return the scenario paths."""

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scenarios = suite_scenarios(base_path, spec, overrides)
    paths = []
    for i, d in enumerate(scenarios):
        p = out / f"case-{i:03d}.yaml"
        p.write_text(yaml.safe_dump(d, sort_keys=False))
        paths.append(p)
    (out / "suite.json").write_text(json.dumps(
        {"base": str(base_path), "overrides": list(overrides), "spec": dataclasses.asdict(spec),
         "cases": [d["faults"] for d in scenarios]}, indent=1) + "\n")
    return paths


def main(argv=None) -> int:

    ap = argparse.ArgumentParser(prog="python -m ftcbed.campaign.fault_suite",
                                 description="Write a seeded random fault suite as scenario files.")
    ap.add_argument("base", help="base scenario YAML")
    ap.add_argument("--n", type=int, required=True, help="number of cases")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--onset", required=True, metavar="LO,HI", help="onset window, s")
    ap.add_argument("--events", default="1,1", metavar="LO,HI", help="events per case")
    ap.add_argument("--out", required=True, help="output folder")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    a = ap.parse_args(argv)
    try:
        lo, hi = (float(x) for x in a.onset.split(","))
        e0, e1 = (int(x) for x in a.events.split(","))
        spec = SuiteSpec(a.n, (lo, hi), a.seed, (e0, e1))
        paths = write_suite(a.base, spec, a.out, tuple(a.set))
    except (ValueError, ConfigError) as e:
        print(f"ftcbed.campaign.fault_suite: error: {e}", file=sys.stderr)
        return 2
    print(f"wrote {len(paths)} scenarios in {a.out}/ (case-000.yaml ... and suite.json)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
