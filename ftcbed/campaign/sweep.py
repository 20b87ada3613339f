"""Campaign files and their expansion into run specs (docs/campaigns.md).

A campaign is one base scenario flown over a set of points. A campaign file (YAML,
strict: errors are 'file:line: key: what is wrong', as for scenarios):

    scenario: ../scenarios/paper-case15.yaml   # base scenario, relative to this file
    set: [duration_s=30]                       # overrides of the base (the --set syntax)
    seeds: 1-5                                 # '1-5', '1,4,7', 3 or a list [1, 2]
    plants: [jsbsim]                           # default: the scenario's plant.name
    controllers: [proposed, fractional]        # default: the scenario's controller.name
    combine: product                           # grid axes: product (default) or zip
    axes:                                      # any --set path
      - {key: faults.0.magnitude, linspace: {start: 0.2, stop: 1.0, num: 5}}
      - {key: initial.airspeed_mps, uniform: {low: 20.0, high: 30.0}}   # sampled
    sample: {method: lhs, n: 20, seed: 7}      # how the sampled axes are drawn
    timeout_s: 600                             # per run (wall clock)

Grid axes (values, linspace, logspace) are combined by `combine`; sampled axes (uniform,
loguniform) are drawn together, n points (random or a Latin hypercube) crossed with the
grid; every point is crossed with seeds x plants x controllers. `expand` returns the
RunSpecs in a fixed order, each carrying its fully resolved scenario as plain data (a
worker rebuilds it without the files; its content hash is the run store's key).
"""
from __future__ import annotations

import copy
import dataclasses
import itertools
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ftcbed.campaign.fault_suite import SuiteSpec, generate, without_faults
from ftcbed.scenario.config import (
    OVERRIDE_SOURCE, ConfigError, _Tree, error_at, from_data, load_yaml_file, _DOTTED)
from ftcbed.scenario.config import parse_yaml
from ftcbed.scenario.schema import resolved_scenario, scenario_data  # noqa: F401 (re-exported)
from ftcbed.scenario.schema import scenario_from_data

MAX_SEEDS = 100_000
MAX_RUNS = 1_000_000
MAX_AXIS_POINTS = 10_000
SEED_LIMIT = 2 ** 32


# ------------------------------------------------------------------ seeds

def parse_seeds(text) -> tuple[int, ...]:
    """'1-10', '1,4,7', '3' (or an int, or a list of ints) -> distinct seeds in
    [0, 2^32), at most MAX_SEEDS. Ranges are counted before any list is built, so
    '0-4294967295' is refused at once. ValueError with what is wrong."""
    if isinstance(text, bool):
        raise ValueError(f"expected seeds such as 1-10 or 1,2,5, got {text!r}")
    if isinstance(text, int):
        text = str(text)
    if isinstance(text, (list, tuple)):
        parts = []
        for s in text:
            if isinstance(s, bool) or not isinstance(s, int):
                raise ValueError(f"seeds must be integers, got {s!r}")
            parts.append((s, s))
    elif isinstance(text, str):
        parts = []
        for part in text.split(","):
            part = part.strip()
            try:
                if part.startswith("-"):
                    raise ValueError(f"seeds must be in [0, 2^32), got {part}")
                if "-" in part:
                    a, b = part.split("-", 1)
                    lo, hi = int(a), int(b)
                    if hi < lo:
                        raise ValueError(f"range {part!r} ends before it starts")
                else:
                    lo = hi = int(part)
            except ValueError as e:
                msg = str(e) if ("range" in str(e) or "2^32" in str(e)) else f"expected e.g. 1-10 or 1,2,5, got {text!r}"
                raise ValueError(msg) from None
            parts.append((lo, hi))
    else:
        raise ValueError(f"expected seeds such as 1-10 or 1,2,5, got {text!r}")
    if not parts:
        raise ValueError("no seeds")
    for lo, hi in parts:
        if lo < 0 or hi >= SEED_LIMIT:
            raise ValueError(f"seeds must be in [0, 2^32), got {lo if lo < 0 else hi}")
    n = sum(hi - lo + 1 for lo, hi in parts)
    if n > MAX_SEEDS:
        raise ValueError(f"{n} seeds: more than {MAX_SEEDS} (split the campaign)")
    srt = sorted(parts)
    for (_a0, a1), (b0, _b1) in zip(srt, srt[1:]):
        if b0 <= a1:
            raise ValueError(f"seed {b0} given twice")
    out: list[int] = []
    for lo, hi in parts:
        out.extend(range(lo, hi + 1))
    return tuple(out)


# ------------------------------------------------------------------ schema

@dataclass(frozen=True, slots=True)
class Range:
    """num points from start to stop, both included (logspace: geometric)."""

    start: float
    stop: float
    num: int

    def __post_init__(self):
        if not 1 <= self.num <= MAX_AXIS_POINTS:
            raise ValueError(f"num: must be in [1, {MAX_AXIS_POINTS}], got {self.num}")


@dataclass(frozen=True, slots=True)
class Bounds:
    low: float
    high: float

    def __post_init__(self):
        if not self.high > self.low:
            raise ValueError(f"high: must be above low ({self.low:g}), got {self.high:g}")


@dataclass(frozen=True, slots=True)
class Axis:
    """One swept scenario key: exactly one of values, linspace, logspace (grid) or
    uniform, loguniform (sampled, see `sample`)."""

    key: str
    values: tuple[Any, ...] | None = None
    linspace: Range | None = None
    logspace: Range | None = None
    uniform: Bounds | None = None
    loguniform: Bounds | None = None

    def __post_init__(self):
        if not _DOTTED.match(self.key):
            raise ValueError(f"key: {self.key!r} is not a dotted scenario key (the --set path, "
                             "e.g. faults.0.magnitude)")
        given = [n for n in ("values", "linspace", "logspace", "uniform", "loguniform")
                 if getattr(self, n) is not None]
        if len(given) != 1:
            raise ValueError(f"{given[1] if len(given) > 1 else 'key'}: give exactly one of "
                             "values, linspace, logspace, uniform, loguniform"
                             + (f" (got {', '.join(given)})" if given else ""))
        if self.values is not None and not 1 <= len(self.values) <= MAX_AXIS_POINTS:
            raise ValueError(f"values: 1 to {MAX_AXIS_POINTS} values, got {len(self.values)}")
        if self.values is not None:
            for i, v in enumerate(self.values):
                if isinstance(v, float) and not math.isfinite(v):
                    raise ValueError(f"values.{i}: must be finite")
        if self.logspace is not None and not (self.logspace.start > 0 and self.logspace.stop > 0):
            raise ValueError("logspace: start and stop must be > 0")
        if self.loguniform is not None and not self.loguniform.low > 0:
            raise ValueError("loguniform.low: must be > 0")

    @property
    def sampled(self) -> bool:
        return self.uniform is not None or self.loguniform is not None

    def grid_values(self) -> list:
        if self.values is not None:
            return list(self.values)
        r = self.linspace or self.logspace
        if r.num == 1:
            return [float(r.start)]
        if self.linspace is not None:
            vals = [r.start + (r.stop - r.start) * i / (r.num - 1) for i in range(r.num)]
        else:
            a, b = math.log(r.start), math.log(r.stop)
            vals = [math.exp(a + (b - a) * i / (r.num - 1)) for i in range(r.num)]
        vals[0], vals[-1] = float(r.start), float(r.stop)
        return [_decimal(v) for v in vals]

    def from_unit(self, u: float) -> float:
        """The sampled value at quantile u in [0, 1)."""
        if self.uniform is not None:
            return float(self.uniform.low + (self.uniform.high - self.uniform.low) * u)
        lo, hi = math.log(self.loguniform.low), math.log(self.loguniform.high)
        return float(math.exp(lo + (hi - lo) * u))


def _decimal(x: float) -> float:
    """x rounded to 12 significant digits: a grid point of decimal end points is the
    decimal it stands for (lin(-0.15, 0.15, 5) gives 0.075, not 0.07499999999999998)."""
    return float(f"{x:.12g}")


@dataclass(frozen=True, slots=True)
class Sample:
    method: Literal["random", "lhs"] = "lhs"
    n: int = 10
    seed: int = 0

    def __post_init__(self):
        if not 1 <= self.n <= MAX_AXIS_POINTS:
            raise ValueError(f"n: must be in [1, {MAX_AXIS_POINTS}], got {self.n}")
        if not 0 <= self.seed < SEED_LIMIT:
            raise ValueError(f"seed: must be in [0, 2^32), got {self.seed}")


@dataclass(frozen=True, slots=True)
class CampaignFile:
    scenario: str
    set: tuple[str, ...] = ()
    seeds: tuple[int, ...] | str | int | None = None
    plants: tuple[str, ...] = ()
    controllers: tuple[str, ...] = ()
    combine: Literal["product", "zip"] = "product"
    axes: tuple[Axis, ...] = ()
    sample: Sample | None = None
    timeout_s: float | None = None
    description: str = ""
    fault_suite: Any = None              # ftcbed.campaign.fault_suite.SuiteSpec (see there)

    def __post_init__(self):
        if self.fault_suite is not None:
            for i, a in enumerate(self.axes):
                if a.key == "faults" or a.key.startswith("faults."):
                    raise ValueError(f"axes.{i}.key: {a.key!r}: the fault_suite sweeps faults")
        if self.seeds is not None:
            try:
                parse_seeds(self.seeds)
            except ValueError as e:
                raise ValueError(f"seeds: {e}") from None
        for name in ("plants", "controllers"):
            v = getattr(self, name)
            for i, s in enumerate(v):
                if not s or v.index(s) != i:
                    raise ValueError(f"{name}.{i}: {'empty' if not s else repr(s) + ' given twice'}")
        keys = [a.key for a in self.axes]
        for i, k in enumerate(keys):
            if keys.index(k) != i:
                raise ValueError(f"axes.{i}.key: {k!r} is swept twice")
            if k == "seed":
                raise ValueError(f"axes.{i}.key: sweep seeds with 'seeds:', not an axis")
        grid = [a for a in self.axes if not a.sampled]
        if self.combine == "zip" and len({len(a.grid_values()) for a in grid}) > 1:
            raise ValueError("combine: zip needs grid axes of one length, got "
                             + ", ".join(f"{a.key}: {len(a.grid_values())}" for a in grid))
        if any(a.sampled for a in self.axes) and self.sample is None:
            i = next(i for i, a in enumerate(self.axes) if a.sampled)
            raise ValueError(f"axes.{i}: a uniform/loguniform axis needs a 'sample:' section "
                             "(method, n, seed)")
        if self.sample is not None and not any(a.sampled for a in self.axes):
            raise ValueError("sample: no axis is sampled (uniform or loguniform)")
        if self.timeout_s is not None and not self.timeout_s > 0:
            raise ValueError(f"timeout_s: must be > 0, got {self.timeout_s}")


# ------------------------------------------------------------------ the plan

def run_label(plant: str, controller: str) -> str:
    """The label (and sub-folder name) of one run: '<plant>-<controller>', with the ':' of a
    plug-in's 'module:Class' as '.' (folder names stay portable)."""
    return f"{plant}-{controller}".replace(":", ".")


@dataclass(frozen=True)
class RunSpec:
    """Everything that decides one run. `scenario` is the fully resolved scenario
    (plain data: Scenario.to_dict() through JSON), its seed, plant.name and
    controller.name already set."""

    index: int                 # position in the campaign's order
    point: tuple               # ((axis key, value), ...) in axis order
    seed: int
    plant: str
    controller: str
    scenario: dict
    point_index: int = 0       # position of `point` in the campaign's points

    def to_json(self) -> dict:
        return {"index": self.index, "point": [[k, v] for k, v in self.point],
                "seed": self.seed, "plant": self.plant, "controller": self.controller,
                "scenario": self.scenario, "point_index": self.point_index}

    @staticmethod
    def from_json(d: dict) -> "RunSpec":
        return RunSpec(d["index"], tuple((k, v) for k, v in d["point"]), d["seed"],
                       d["plant"], d["controller"], d["scenario"], d.get("point_index", 0))


@dataclass
class Campaign:
    """A loaded campaign: the base scenario, the expanded run specs and where each
    value came from (for error messages)."""

    base_path: Path
    overrides: tuple[str, ...]
    axes: tuple[Axis, ...]
    points: list[tuple]
    seeds: tuple[int, ...]
    plants: tuple[str, ...]
    controllers: tuple[str, ...]
    combine: str
    sample: Sample | None
    timeout_s: float | None
    source: str
    specs: list[RunSpec] = dataclasses.field(default_factory=list)
    suite: Any = None                    # the SuiteSpec when the faults axis is a fault suite

    @property
    def axis_keys(self) -> tuple[str, ...]:
        return tuple(a.key for a in self.axes)

    def describe(self) -> dict:
        return {"scenario": str(self.base_path), "set": list(self.overrides),
                "axes": [dataclasses.asdict(a) for a in self.axes], "combine": self.combine,
                "sample": dataclasses.asdict(self.sample) if self.sample else None,
                "seeds": _seed_text(self.seeds), "plants": list(self.plants),
                "controllers": list(self.controllers), "n_points": len(self.points),
                "n_runs": len(self.specs), "source": self.source}


def _seed_text(seeds) -> str:
    out, i = [], 0
    s = list(seeds)
    while i < len(s):
        j = i
        while j + 1 < len(s) and s[j + 1] == s[j] + 1:
            j += 1
        out.append(str(s[i]) if i == j else f"{s[i]}-{s[j]}")
        i = j + 1
    return ",".join(out)


def lhs_unit(n: int, d: int, seed: int):
    """n points of a d-dimensional Latin hypercube in [0, 1)^d: each axis is cut into n
    equal strata and every stratum holds exactly one point (numpy's PCG64 from seed)."""
    rng = np.random.default_rng(seed)
    u = np.empty((n, d))
    for j in range(d):
        u[:, j] = (rng.permutation(n) + rng.random(n)) / n
    return u


def random_unit(n: int, d: int, seed: int):
    return np.random.default_rng(seed).random((n, d))


def planned_size(axes: tuple[Axis, ...], combine: str, sample: Sample | None, n_seeds: int,
                 n_plants: int, n_controllers: int) -> tuple[int, list[str]]:
    """The number of runs a campaign plans, counted without building any, and its factors
    as text ('faults.0.magnitude 5', 'seeds 100', ...)."""
    grid = [a for a in axes if not a.sampled]
    sizes = [len(a.values) if a.values is not None else (a.linspace or a.logspace).num
             for a in grid]
    factors = []
    if grid and combine == "zip":
        n_grid = min(sizes)
        factors.append(f"zip({', '.join(a.key for a in grid)}) {n_grid}")
    else:
        n_grid = math.prod(sizes)
        factors += [f"{a.key} {k}" for a, k in zip(grid, sizes)]
    n_samp = sample.n if any(a.sampled for a in axes) and sample is not None else 1
    if n_samp > 1 or any(a.sampled for a in axes):
        factors.append(f"samples {n_samp}")
    factors += [f"seeds {n_seeds}", f"plants {n_plants}", f"controllers {n_controllers}"]
    return n_grid * n_samp * n_seeds * n_plants * n_controllers, factors


def check_planned_size(axes, combine, sample, n_seeds, n_plants, n_controllers, source,
                       max_runs=MAX_RUNS) -> int:
    """The planned number of runs; ConfigError naming the axes and the count past max_runs
    (None: no limit)."""
    n, factors = planned_size(axes, combine, sample, n_seeds, n_plants, n_controllers)
    if max_runs is not None and n > max_runs:
        raise ConfigError(source, "", f"{n} runs planned ({' x '.join(factors)}): more than "
                          f"{max_runs}; split the campaign, or pass --force to fly them all")
    return n


def sweep_points(axes: tuple[Axis, ...], combine: str, sample: Sample | None) -> list[tuple]:
    """The points ((key, value), ...) in axis order: grid axes combined by product or
    zip, crossed with the block of sampled points."""
    grid = [a for a in axes if not a.sampled]
    samp = [a for a in axes if a.sampled]
    if grid:
        cols = [a.grid_values() for a in grid]
        combos = list(zip(*cols)) if combine == "zip" else list(itertools.product(*cols))
    else:
        combos = [()]
    if samp:
        u = (lhs_unit if sample.method == "lhs" else random_unit)(sample.n, len(samp), sample.seed)
        block = [tuple(a.from_unit(float(u[i, j])) for j, a in enumerate(samp))
                 for i in range(sample.n)]
    else:
        block = [()]
    out = []
    for g in combos:
        for s in block:
            vals = dict(zip([a.key for a in grid], g))
            vals.update(zip([a.key for a in samp], s))
            out.append(tuple((a.key, vals[a.key]) for a in axes))
    return out


def yaml_value(v) -> str:
    """A value as YAML flow text that parses back to the same value (YAML 1.1 floats
    need a dot and a signed exponent: 1e-05 -> 1.0e-05)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if v is None:
        return "null"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"not a finite number: {v!r}")
        s = repr(v)
        if "e" in s:
            m, e = s.split("e")
            if "." not in m:
                m += ".0"
            if e[0] not in "+-":
                e = "+" + e
            return f"{m}e{e}"
        return s if "." in s else s + ".0"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(yaml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))}: {yaml_value(x)}" for k, x in v.items()) + "}"
    raise ValueError(f"cannot sweep a value of type {type(v).__name__}")


def run_scenario(scenario, plant: str, controller: str):
    """The scenario as flown by `plant` and `controller`: controller.name set the way
    `ftcbed.flight.assemble.scenario_for_controller` does (a plug-in's params dropped for another
    law), plant.name set; validated again (ValueError)."""
    from ftcbed.flight.assemble import scenario_for_controller  # lazy: start-up budget: loads jsbsim only when used
    sc = scenario_for_controller(scenario, controller)
    if sc.plant.name != plant:
        sc = dataclasses.replace(sc, plant=dataclasses.replace(sc.plant, name=plant))
    return sc


def scenario_from_spec(spec: RunSpec):
    """Rebuild the Scenario of a spec (in a worker)."""
    return scenario_from_data(copy.deepcopy(spec.scenario), _Tree(f"<run {spec.index}>"))


def expand(base_path: str | Path, *, overrides: tuple[str, ...] = (),
           axes: tuple[Axis, ...] = (), combine: str = "product", sample: Sample | None = None,
           seeds: tuple[int, ...] | None = None, plants: tuple[str, ...] = (),
           controllers: tuple[str, ...] = (), timeout_s: float | None = None,
           source: str = "flags", where=None, max_runs: int | None = MAX_RUNS,
           faults_replaced: bool = False) -> Campaign:
    """Resolve every run of the campaign (raises ConfigError on the first bad one).
    where(kind, index) -> (file:line, key) names the campaign-file entry of an axis
    ('axes', i), 'plants'/'controllers' (i) for error messages. max_runs: the planned
    number of runs is counted before anything is built and refused past it (None: no
    limit, --force). faults_replaced: every point sets `faults` (a fault suite's), so the
    base's own are left out (not checked against the overrides)."""
    base_path = Path(base_path)
    data, tree = load_yaml_file(base_path)
    if faults_replaced:
        data = without_faults(data)
    base = resolved_scenario(data, tree, overrides)     # the base itself must be valid
    plants = tuple(plants) or (base.plant.name,)
    controllers = tuple(controllers) or (base.controller.name,)
    seeds = tuple(seeds) if seeds is not None else (base.seed,)
    check_planned_size(axes, combine, sample, len(seeds), len(plants), len(controllers),
                       source, max_runs)
    points = sweep_points(axes, combine, sample)
    camp = Campaign(base_path, tuple(overrides), tuple(axes), points, seeds, plants, controllers,
                    combine, sample, timeout_s, source)

    def fail(e: ConfigError, kind, i, what):
        if where is None:
            raise ConfigError(e.where if e.where != "--set" else f"--{kind[:-1] if kind != 'axes' else 'axis'}",
                              e.key, f"{what}: {e.message}") from None
        w, k = where(kind, i)
        raise ConfigError(w, k, f"{what}: {e.key}: {e.message}" if e.key else f"{what}: {e.message}") from None

    # plant and controller names: checked once each on the base
    for kind, names in (("plants", plants), ("controllers", controllers)):
        for i, name in enumerate(names):
            try:
                if kind == "plants":
                    run_scenario(base, name, base.controller.name)
                else:
                    run_scenario(base, base.plant.name, name)
            except ValueError as e:
                err = e if isinstance(e, ConfigError) else ConfigError("--set", "", str(e))
                fail(err, kind, i, f"{kind[:-1]} {name!r}")
    idx = 0
    for ip, point in enumerate(points):
        pov = []
        for j, (k, v) in enumerate(point):
            try:
                pov.append(f"{k}={yaml_value(v)}")
            except ValueError as e:
                fail(ConfigError("--set", k, str(e)), "axes", j, f"{k}")
        try:
            sc_point = resolved_scenario(data, tree, tuple(overrides) + tuple(pov))
        except ConfigError as e:
            j = next((j for j, (k, _) in enumerate(point) if e.key == k or e.key.startswith(k + ".")
                      or k.startswith(e.key + ".")), 0)
            fail(e, "axes", j, ", ".join(f"{k}={yaml_value(v)}" for k, v in point))
        for plant in plants:
            for ctrl in controllers:
                try:
                    d1 = scenario_data(run_scenario(sc_point, plant, ctrl))
                except ValueError as e:
                    fail(ConfigError("--set", "", str(e)), "axes", 0,
                         f"{plant}/{ctrl} at " + ", ".join(f"{k}={yaml_value(v)}" for k, v in point))
                for seed in seeds:
                    d = copy.deepcopy(d1)
                    d["seed"] = seed
                    camp.specs.append(RunSpec(idx, point, seed, plant, ctrl, d, ip))
                    idx += 1
    # every seed must give a valid scenario (seed is range-checked by the schema)
    return camp


def is_campaign_file(path: str | Path) -> bool:
    """True when `path` is a campaign file: a top-level `scenario:` key (a scenario never has
    one). A file whose YAML does not parse is judged by its text."""
    try:
        data, _ = load_yaml_file(Path(path))
    except ConfigError:
        try:
            text = Path(path).read_text(errors="replace")
        except OSError:
            return False
        return re.search(r"^scenario\s*:", text, re.M) is not None
    return isinstance(data, dict) and "scenario" in data


def campaign_overrides(path: str | Path, sets) -> tuple[str, ...] | None:
    """The overrides of a campaign file run with `--set` flags: its own `set:` entries, then
    the flags' (None without flags: the file's own apply). ConfigError for a file that does
    not parse."""
    if not sets:
        return None
    data, _ = load_yaml_file(Path(path))
    own = data.get("set") if isinstance(data, dict) else None
    return tuple(own or ()) + tuple(sets)


def load_campaign(path: str | Path, quiet: tuple[str, ...] = (), max_runs: int | None = MAX_RUNS,
                  **flag_overrides) -> Campaign:
    """Load a campaign file; keyword arguments given (not None) replace its entries
    (seeds, plants, controllers, axes, combine, sample, timeout_s, overrides); `quiet`
    overrides come first (the CLI's outputs.* defaults for campaigns)."""
    path = Path(path)
    data, tree = load_yaml_file(path)
    if not isinstance(data, dict):
        raise ConfigError(tree.where(()), "(top level)", "a campaign file is a mapping "
                          "(scenario: ..., axes: ...), see docs/campaigns.md")
    suite = None
    if isinstance(data.get("fault_suite"), dict):      # typed here: a nested schema
        suite = from_data(SuiteSpec, data["fault_suite"], tree, ("fault_suite",))
    cf = from_data(CampaignFile, data, tree)
    base = Path(cf.scenario)
    if not base.is_absolute():
        base = path.parent / base
    if not base.is_file():
        raise ConfigError(tree.where(("scenario",)), "scenario", f"no such file {str(base)!r} "
                          "(relative paths start at the campaign file's folder)")
    kw = dict(overrides=cf.set, axes=cf.axes, combine=cf.combine, sample=cf.sample,
              seeds=parse_seeds(cf.seeds) if cf.seeds is not None else None,
              plants=cf.plants, controllers=cf.controllers, timeout_s=cf.timeout_s)
    from_flags = {k for k, v in flag_overrides.items() if v is not None}
    kw.update({k: v for k, v in flag_overrides.items() if v is not None})
    kw["overrides"] = tuple(quiet) + tuple(kw["overrides"])

    def where(kind, i):
        if kind in from_flags or (kind == "axes" and "axes" in from_flags):
            return {"axes": "--axis", "plants": "--plants", "controllers": "--controllers"}[kind], ""
        p = (kind, i) if kind in data and isinstance(data.get(kind), list) else (kind,)
        w = tree.where(p + (("key",) if kind == "axes" else ()))
        return w, ".".join(map(str, p))
    def at_set(e: ConfigError) -> ConfigError:
        """An error of a --set override: at the file's `set:` entry when it is the file's."""
        if "overrides" in from_flags or not (e.where == OVERRIDE_SOURCE
                                             or e.where.startswith(OVERRIDE_SOURCE + " ")):
            return e
        given = e.where[len(OVERRIDE_SOURCE):].strip()
        p = ("set", cf.set.index(given)) if given in cf.set else ("set",)
        what = f"{e.key}: {e.message}" if e.key else e.message
        return ConfigError(tree.where(p), "set", f"{given}: {what}" if given else what)
    if suite is not None:
        try:       # the suite replaces the base's faults: those are not checked
            base_data, base_tree = load_yaml_file(base)
            sc = resolved_scenario(without_faults(base_data), base_tree, tuple(kw["overrides"]))
        except ConfigError as e:
            raise at_set(e) from None
        try:
            cases = generate(suite, sc.duration_s)
        except ValueError as e:
            raise error_at(tree, ("fault_suite",), str(e)) from None
        kw["axes"] = (Axis("faults", values=tuple(cases)),) + tuple(kw["axes"])
    try:
        camp = expand(base, source=str(path), where=where, max_runs=max_runs,
                      faults_replaced=suite is not None, **kw)
        camp.suite = suite
        return camp
    except ConfigError as e:
        raise at_set(e) from None


# ------------------------------------------------------------------ flags

def parse_axis_flag(text: str) -> Axis:
    """--axis KEY=SPEC: SPEC is a YAML list '[0.2, 0.5]', 'a,b,c', 'lin(start,stop,num)',
    'log(start,stop,num)', 'uniform(low,high)' or 'loguniform(low,high)'."""

    if "=" not in text:
        raise ConfigError("--axis", text, "expected KEY=VALUES, e.g. --axis 'faults.0.magnitude=lin(0.2,1.0,5)'")
    key, _, spec = text.partition("=")
    key, spec = key.strip(), spec.strip()
    m = re.fullmatch(r"(lin|linspace|log|logspace|uniform|loguniform)\((.*)\)", spec)
    try:
        if m:
            args = [a.strip() for a in m.group(2).split(",")]
            fn = m.group(1)
            try:
                nums = [float(a) for a in args]
            except ValueError:
                raise ConfigError("--axis", key, f"{spec}: arguments must be numbers") from None
            if fn in ("lin", "linspace", "log", "logspace"):
                if len(nums) != 3 or nums[2] != int(nums[2]):
                    raise ConfigError("--axis", key, f"{spec}: expected {fn}(start,stop,num)")
                r = Range(nums[0], nums[1], int(nums[2]))
                return Axis(key, linspace=r) if fn.startswith("lin") else Axis(key, logspace=r)
            if len(nums) != 2:
                raise ConfigError("--axis", key, f"{spec}: expected {fn}(low,high)")
            b = Bounds(nums[0], nums[1])
            return Axis(key, uniform=b) if fn == "uniform" else Axis(key, loguniform=b)
        value, _ = parse_yaml(spec if spec.startswith("[") else f"[{spec}]", "--axis")
        if not isinstance(value, list) or not value:
            raise ConfigError("--axis", key, f"{spec!r}: expected a list of values")
        return Axis(key, values=tuple(value))
    except ValueError as e:
        if isinstance(e, ConfigError):
            raise
        raise ConfigError("--axis", key, str(e)) from None


def check_flag_combination(axes, combine, sample) -> None:
    """The CampaignFile rules for axes given by flags (ConfigError '--axis: ...')."""
    try:
        CampaignFile("-", axes=tuple(axes), combine=combine, sample=sample)
    except ValueError as e:
        raise error_at(_Tree("--axis"), (), str(e)) from None
