"""Benchmark suites: versioned files in the package and their expansion into run specs.

A suite (ftcbed/benchmark/suites/<name>.yaml, strict: an unknown key is an error naming
its file:line) fixes a base scenario, airframes (each a list of --set overrides of the
base), fault kinds with their severities, onset times, winds, sensor sets, seeds and
tiers (named subsets: quick, standard, full). Its content hash (sha256 of the file's
bytes) is in every result, and the hash of every packaged suite is locked in
suites/SHA256SUMS: a packaged file that no longer matches its lock is refused (a suite
never changes under its name; a change is a new version, a new name).

A case is one (airframe, fault, severity, onset, wind, sensors); its scenario is the
base with the airframe's overrides, that one fault event, that wind and those sensors.
A case without randomness (wind model none and no sensors) gives the same flight for
every seed: it is flown once, with the tier's first seed, and the report says so.
`expand(suite, tier, controller)` writes nothing and returns the cases with their
RunSpecs (ftcbed.campaign.sweep.expand of each case's scenario: the campaign engine's
specs, content-hashed by ftcbed.campaign.store).
"""
from __future__ import annotations

import copy
import hashlib
import json
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ftcbed.campaign.sweep import RunSpec, expand as expand_campaign, parse_seeds
from ftcbed.fdm.faults import FAULT_KINDS
from ftcbed.scenario.config import ConfigError, _Tree, apply_override, from_data, parse_yaml

SUITES_DIR = Path(__file__).resolve().parent / "suites"
LOCK_FILE = SUITES_DIR / "SHA256SUMS"
TIERS = ("quick", "standard", "full")
#: what the builder adds under a suite's `base`, by the suite file's sha256: the settings a
#: published suite was defined with where an ftcbed default changed after it (a suite never
#: changes under its name, nor do its cases when a default does). ftc-uav-v1 was defined with
#: no load-factor limit (before the per-aircraft limits); a suite's own base key wins.
PINNED_BASE: dict[str, dict] = {
    "5577ccc2d023c4defe03b296aad8431d204e220e8fc9d73dda399bc4d62ba6ca":      # ftc-uav-v1
        {"envelope": {"load_factor_limits": False}},
}


def pinned_base(s: "Suite") -> dict:
    """The suite's base with the builder's pins for its hash (PINNED_BASE) under it."""
    base = copy.deepcopy(s.file.base)
    _merge_under(base, PINNED_BASE.get(s.sha256, {}))
    return base


def _merge_under(dst: dict, pins: dict) -> None:
    for k, v in pins.items():
        if isinstance(v, dict) and isinstance(dst.get(k), dict):
            _merge_under(dst[k], v)
        elif k not in dst:
            dst[k] = copy.deepcopy(v)


@dataclass(frozen=True)
class Airframe:
    """An airframe: `set`, --set overrides of the base (plant.aircraft, the trim airspeed,
    actuators)."""

    id: str
    set: tuple[str, ...] = ()


@dataclass(frozen=True)
class Severity:
    """One severity of a fault kind: magnitude in the kind's unit (None: the kind takes
    none)."""

    id: str
    magnitude: float | None = None


@dataclass(frozen=True)
class FaultKind:
    """A fault kind on one actuator (ftcbed.fdm.faults.FAULT_KINDS) and its severities."""

    id: str
    target: str
    kind: str
    severities: tuple[Severity, ...]

    def __post_init__(self):
        if self.kind not in FAULT_KINDS:
            raise ValueError(f"kind: unknown {self.kind!r} ({', '.join(FAULT_KINDS)})")
        if not self.severities:
            raise ValueError("severities: at least one")


@dataclass(frozen=True)
class WindCase:
    """A wind: the scenario's `wind:` section."""

    id: str
    wind: Any


@dataclass(frozen=True)
class SensorCase:
    """A sensor set: the scenario's `sensors:` section (null: the true state)."""

    id: str
    sensors: Any = None


@dataclass(frozen=True)
class Tier:
    """A subset of the suite. faults: 'all' or {fault id: [severity ids]}; seeds as a
    campaign's ('1-20', a list). cost: what it takes, in words (docs/benchmark.md)."""

    cost: str
    airframes: tuple[str, ...]
    faults: Any
    onsets_s: tuple[float, ...]
    winds: tuple[str, ...]
    sensors: tuple[str, ...]
    seeds: Any


@dataclass(frozen=True)
class SuiteFile:
    name: str
    version: int
    description: str
    scope: str
    base: Any
    airframes: tuple[Airframe, ...]
    faults: tuple[FaultKind, ...]
    onsets_s: tuple[float, ...]
    winds: tuple[WindCase, ...]
    sensors: tuple[SensorCase, ...]
    tiers: Any = None


@dataclass(frozen=True)
class Suite:
    """A loaded suite: its file's content, path and sha256, its tiers."""

    file: SuiteFile
    path: Path
    sha256: str
    tiers: dict

    @property
    def name(self) -> str:
        return self.file.name


@dataclass(frozen=True)
class Case:
    """One case: ids of its parts, its scenario (plain data) and the seeds it is flown
    with (one when it is deterministic)."""

    id: str
    airframe: str
    fault: str
    severity: str
    onset_s: float
    wind: str
    sensors: str
    deterministic: bool
    seeds: tuple[int, ...]
    scenario: dict

    @property
    def category(self) -> tuple[str, str, str, str]:
        """(fault, severity, wind, sensors): a scorecard row (per airframe)."""
        return (self.fault, self.severity, self.wind, self.sensors)


def sha256_file(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def locked_hashes() -> dict[str, str]:
    """name -> sha256 of the packaged suites (suites/SHA256SUMS: '<sha256>  <name>.yaml')."""
    out = {}
    for line in LOCK_FILE.read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            h, fname = line.split()
            out[fname.removesuffix(".yaml")] = h
    return out


def suite_names() -> list[str]:
    return sorted(p.stem for p in SUITES_DIR.glob("*.yaml"))


def resolve(name_or_path: str) -> Path:
    """A packaged suite's name (ftc-uav-v1) or a suite file's path."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") and p.exists():
        return p
    q = SUITES_DIR / f"{name_or_path}.yaml"
    if q.exists():
        return q
    raise ConfigError(str(name_or_path), "", f"no such suite (packaged: {', '.join(suite_names())})")


def load_suite(name_or_path: str) -> Suite:
    """Load and check a suite (ConfigError naming file:line). A packaged suite must match
    its lock."""
    path = resolve(name_or_path)
    text = path.read_text()
    data, tree = parse_yaml(text, str(path))
    f = from_data(SuiteFile, data, tree)
    digest = hashlib.sha256(text.encode()).hexdigest()
    if path.resolve().parent == SUITES_DIR:
        lock = locked_hashes().get(path.stem)
        if lock != digest:
            raise ConfigError(str(path), "", f"sha256 {digest[:12]} is not the locked "
                              f"{(lock or 'none')[:12]} (suites/SHA256SUMS): a suite never "
                              "changes under its name; publish a new version instead")
    if f.name != path.stem:
        raise ConfigError(tree.where(("name",)), "name", f"{f.name!r} is not the file's name "
                          f"{path.stem!r}")
    tiers = {}
    for tname, tdata in (f.tiers or {}).items():
        if tname not in TIERS:
            raise ConfigError(tree.where(("tiers", tname)), f"tiers.{tname}",
                              f"unknown tier (allowed: {', '.join(TIERS)})")
        tiers[tname] = from_data(Tier, tdata, tree, ("tiers", tname))
    s = Suite(f, path, digest, tiers)
    for tname in tiers:
        cases(s, tname, tree)            # every id a tier names exists
    return s


def _by_id(items, ids, what, where):
    table = {i.id: i for i in items}
    out = []
    for x in ids:
        if x not in table:
            raise ConfigError(where, what, f"unknown {what[:-1]} {x!r} (known: {', '.join(table)})")
        out.append(table[x])
    return out


def _fault_choices(s: Suite, tier: Tier, where: str) -> list[tuple[FaultKind, Severity]]:
    f = s.file
    if tier.faults == "all":
        return [(k, sev) for k in f.faults for sev in k.severities]
    if not isinstance(tier.faults, dict):
        raise ConfigError(where, "faults", "'all' or {fault id: [severity ids]}")
    out = []
    for fid, sids in tier.faults.items():
        (k,) = _by_id(f.faults, [fid], "faults", where)
        for sev in _by_id(k.severities, list(sids), "severities", where):
            out.append((k, sev))
    return out


def cases(s: Suite, tier_name: str, tree: _Tree | None = None) -> list[Case]:
    """The tier's cases in a fixed order (airframe, fault, severity, onset, wind, sensors)."""
    if tier_name not in s.tiers:
        raise ConfigError(str(s.path), "tiers", f"no tier {tier_name!r} (has: {', '.join(s.tiers)})")
    t = s.tiers[tier_name]
    where = tree.where(("tiers", tier_name)) if tree else f"{s.path}: tiers.{tier_name}"
    try:
        seeds = parse_seeds(t.seeds)
    except ValueError as e:
        raise ConfigError(where, "seeds", str(e)) from None
    airframes = _by_id(s.file.airframes, t.airframes, "airframes", where)
    winds = _by_id(s.file.winds, t.winds, "winds", where)
    sensors = _by_id(s.file.sensors, t.sensors, "sensors", where)
    for o in t.onsets_s:
        if o not in s.file.onsets_s:
            raise ConfigError(where, "onsets_s", f"{o:g} is not one of the suite's onsets_s")
    out = []
    for af in airframes:
        for k, sev in _fault_choices(s, t, where):
            for onset in t.onsets_s:
                for w in winds:
                    for se in sensors:
                        det = (w.wind or {}).get("model", "none") == "none" and not se.sensors
                        ev = {"target": k.target, "kind": k.kind, "start_s": onset}
                        if sev.magnitude is not None:
                            ev["magnitude"] = sev.magnitude
                        sc = pinned_base(s)
                        tr = _Tree(f"{s.path}: airframes.{af.id}")
                        for a in af.set:
                            apply_override(sc, tr, a)
                        cid = f"{af.id}/{k.id}/{sev.id}/t{onset:g}/{w.id}/{se.id}"
                        sc.update(name=cid.replace("/", "_"), description=s.file.description,
                                  faults=[ev], wind=copy.deepcopy(w.wind))
                        if se.sensors:
                            sc["sensors"] = copy.deepcopy(se.sensors)
                        out.append(Case(cid, af.id, k.id, sev.id, onset, w.id, se.id, det,
                                        seeds[:1] if det else seeds, sc))
    return out


@dataclass
class Plan:
    """A tier expanded for one controller: cases and their RunSpecs (case id per spec)."""

    suite: Suite
    tier: str
    controller: str
    cases: list[Case]
    specs: list = field(default_factory=list)
    case_of: dict = field(default_factory=dict)      # spec index -> Case


def expand(s: Suite, tier: str, controller: str, plant: str = "jsbsim",
           work_dir: Path | None = None) -> Plan:
    """The RunSpecs of a tier for one controller (ftcbed.campaign.sweep.expand of each case's
    scenario, written to work_dir/cases/ as explicit scenario files: an artefact that can
    be flown and cited without the suite). Every case is expanded (a bad tier or controller
    raises) before work_dir/cases/ is created: a failed expansion writes nothing."""

    plan = Plan(s, tier, controller, cases(s, tier))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "cases"
        folder.mkdir()
        for c in plan.cases:
            p = folder / _case_file(c)
            p.write_text(yaml.safe_dump(c.scenario, sort_keys=False))
            camp = expand_campaign(p, seeds=c.seeds, plants=(plant,), controllers=(controller,),
                                   source=f"{s.name}:{c.id}")
            for sp in camp.specs:
                spec = RunSpec(len(plan.specs), (("case", c.id),), sp.seed, sp.plant,
                               sp.controller, sp.scenario, len(plan.case_of))
                plan.case_of[spec.index] = c
                plan.specs.append(spec)
    if work_dir is not None:
        write_cases(plan, work_dir)
    return plan


def write_cases(plan: Plan, work_dir: Path) -> None:
    """Write the plan's cases to work_dir/cases/ as explicit scenario files."""
    folder = Path(work_dir) / "cases"
    folder.mkdir(parents=True, exist_ok=True)
    for c in plan.cases:
        (folder / _case_file(c)).write_text(yaml.safe_dump(c.scenario, sort_keys=False))


def _case_file(c: Case) -> str:
    return c.id.replace("/", "__") + ".yaml"


def describe(s: Suite) -> dict:
    """What `ftcbed benchmark show` prints: the suite's parts, its hash, per tier the
    number of cases and flights per law."""
    f = s.file
    tiers = {}
    for name, t in s.tiers.items():
        cs = cases(s, name)
        tiers[name] = {"cases": len(cs), "flights_per_law": sum(len(c.seeds) for c in cs),
                       "deterministic_cases": sum(c.deterministic for c in cs), "cost": t.cost}
    return {"name": f.name, "version": f.version, "sha256": s.sha256, "scope": f.scope,
            "description": f.description.strip(),
            "airframes": [a.id for a in f.airframes],
            "faults": {k.id: f"{k.target} {k.kind}: " + ", ".join(
                sev.id + ("" if sev.magnitude is None else f" {sev.magnitude:g}")
                for sev in k.severities) for k in f.faults},
            "onsets_s": list(f.onsets_s), "winds": [w.id for w in f.winds],
            "sensors": [x.id for x in f.sensors], "tiers": tiers,
            "pinned_by_builder": PINNED_BASE.get(s.sha256, {})}


def canonical_json(x) -> bytes:
    return json.dumps(x, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()
