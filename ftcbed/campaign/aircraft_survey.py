"""The aircraft survey: every aircraft ftcbed can name, at a condition of its own, trimmed,
identified and flown (docs/aircraft.md, "Survey"; `ftcbed aircraft survey`).

For each aircraft (the project's and the pinned JSBSim's bundled ones; airships, rotorcraft,
spacecraft and other non-aeroplanes are listed as excluded with what they are):

1. the condition: ALTITUDE_M (a glider GLIDER_ALTITUDE_M) and the first airspeed of
   SPEED_FACTORS (the paper's aircraft: the paper's airspeed) x the aircraft's 1-g
   stall speed at that altitude (ftcbed.fdm.jsbsim.aircraft.aircraft_ranges, scaled by the
   density ratio) inside its envelope at which the trim (JSBSim's, least squares, flown in
   time) and the identification succeed and a steady CLIMB_DEG climb trims too (the calm
   case climbs); a glider (rockets only, not lit; engines without usable thrust) on its
   glide; a power-limited one (no CLIMB_DEG climb) at the first speed that trims level,
   its reference from the first of POWER_LIMITED_STARTS_DEG it can climb STEP_DEG above;
   one that trims level at no speed (the B17) on the first steady powered descent of
   POWERED_DESCENT_DEG, flown as a glider's;
2. the identified parameters' sanity: CLalpha > 0, Cmalpha < 0, Cmq < 0, Cmde < 0 (ftcbed's
   elevator command is the surface, positive trailing edge down, through the measured map);
3. the calm case with each law of LAWS: scenarios/paper-calm.yaml without its faults (40 s,
   gamma_d 3 -> 5 deg at 20 s) at that condition, examples/pitch_pi.py's gains placed on
   the identified model (`design: model`); it flies when it completes with the post-step
   max |e1| under FLY_E1_MAX_DEG; beside it the elevator saturation time and limit-cycle
   verdict of `ftcbed run`'s summary (compute_metrics). A stopped flight raises Interrupted.

Every failure keeps its full reason. The survey is run by hand, not by the unit tests.
"""
from __future__ import annotations

import json
import math
import os
import signal
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

import ftcbed
from ftcbed.fdm.jsbsim.aircraft import aircraft_ranges, resolve_aircraft
from ftcbed.fdm.jsbsim.aircraft import EXCLUDED, bundled_names, project_names
from ftcbed.flight.interrupts import Interrupted
from ftcbed.flight.metrics import compute_metrics, window_metrics
from ftcbed.resources import scenarios_dir
from ftcbed.scenario.config import load_yaml_file

ALTITUDE_M = 1000.0
#: a glider starts higher: a steep glider loses ~1000 m in the 40 s case (docs/aircraft.md,
#: "Gliders")
GLIDER_ALTITUDE_M = 3000.0
SPEED_FACTORS = (1.5, 1.8, 1.3, 2.2, 2.6, 1.2)
FLY_E1_MAX_DEG = 6.0
CLIMB_DEG = 5.0          # the calm case's steepest reference above the start (3 then 5 deg)
STEP_S = 20.0
STEP_DEG = 2.0           # the paper's step (3 -> 5 deg)
#: a power-limited aircraft (no steady CLIMB_DEG climb): the reference starts here instead
#: of 3 deg (the first whose climb STEP_DEG above trims), then the paper's step: a +2 deg
#: step it can hold, not a climb its engine cannot sustain
POWER_LIMITED_STARTS_DEG = (1.0, -1.0, -2.0)   # the last ends level: it trims
#: an aircraft that trims level at no speed: the steady powered descents tried (deg)
POWERED_DESCENT_DEG = (-3.0, -5.0, -8.0)
#: (label, controller spec, params): the paper's law and examples/pitch_pi.py's PI law with
#: its gains placed on the aircraft's identified model (the Aerosonde's fixed gains move an
#: airliner's nose 30 times less)
LAWS = (("paper", "proposed", None), ("pi", "pitch_pi:PitchPI", {"design": "model"}))
#: the paper's aircraft is surveyed at the paper's condition (scenarios/paper-calm.yaml)
PAPER_AIRCRAFT = "aerosonde"
_RHO0 = 1.225



@dataclass
class SurveyRow:
    """One aircraft's survey result (SI; the reason of every failure in full)."""

    name: str
    origin: str
    kind: str = "fixed-wing"                # or what an excluded model is
    glider: bool = False                   # no engine (or rockets only, not lit): glides
    rocket_glider: bool = False            # its engines are rockets, flown not lit
    gamma_deg: float = 0.0                 # the condition's flight-path angle
    climb: str | None = None               # why no speed trims climbing CLIMB_DEG, if none
    descent: str | None = None             # why no speed trims level: flown descending
    unpowered: str | None = None           # why its engines make no usable thrust (a glider)
    reference_deg: float | None = None     # power-limited: the reference before the step
    airspeed_mps: float | None = None
    altitude_m: float | None = None
    stall_speed_mps: float | None = None
    trim_method: str | None = None
    trim_residual: list | None = None      # udot m/s^2, wdot m/s^2, qdot rad/s^2
    alpha_deg: float | None = None
    elevator_deg: float | None = None
    # "norm": the elevator columns are a normalised position flown as 1 rad per unit
    # (Aircraft.elevator_unit): elevator_deg is then that position x 57.3, no angle
    elevator_unit: str = "rad"
    throttle: float | None = None
    coefficients: dict = field(default_factory=dict)
    sanity: list = field(default_factory=list)      # the sign checks that fail
    neutral_properties: list = field(default_factory=list)
    flights: dict = field(default_factory=dict)     # law -> {status, e1_max_deg, flies}
    error: str | None = None

    @property
    def flies(self) -> bool:
        return any(f.get("flies") for f in self.flights.values())


def _names() -> list[tuple[str, str]]:
    out = [(n, "project") for n in project_names()]
    out += [(n, "bundled") for n in bundled_names() if n not in project_names()]
    return out


def _density_ratio(h_m: float) -> float:
    """ISA troposphere density ratio at h (the stall speed's altitude scaling)."""
    t = 1.0 - 2.25577e-5 * h_m
    return t ** 4.2559


def _sanity(c: dict) -> list[str]:
    bad = []
    for k, sign in (("CLalpha", 1), ("Cmalpha", -1), ("Cmq", -1), ("Cmde", -1)):
        if not c[k] * sign > 0:
            bad.append(f"{k} {c[k]:+.3g} ({'> 0' if sign > 0 else '< 0'} expected)")
    return bad


def _examples_dir() -> Path | None:
    """The checkout's examples/ (pitch_pi.py), None in an installed wheel (not shipped)."""
    ex = Path(scenarios_dir()).parent / "examples"
    return ex if (ex / "pitch_pi.py").is_file() else None


def fly_calm(name: str, airspeed_mps: float, altitude_m: float, controller: str,
             gamma_deg: float = 0.0, params: dict | None = None,
             reference_deg: float | None = None) -> dict:
    """The survey's calm case of one aircraft with one law: {status, e1_max_deg, flies,
    reason} and, of a completed flight, the run window's saturated_s (s the elevator command
    is beyond the travel), limit_cycle (bool; None: too short to tell) and limit_cycle_hz
    (None without one), the numbers of `ftcbed run`'s summary and WARNING line. A glider starts on its glide (gamma_deg), an aircraft that cannot fly level on
    its powered descent, and the reference steps 2 deg steeper at 20 s (the paper's +2 deg
    would ask for a path it cannot sustain). reference_deg: a
    power-limited aircraft's reference before the paper's +2 deg step (instead of 3 deg)."""
    examples = _examples_dir()
    if controller.startswith("pitch_pi:") and examples is None:
        return {"status": "error", "e1_max_deg": None, "flies": False,
                "reason": "the example PI law (examples/pitch_pi.py) ships with the checkout, "
                          "not the wheel: run the survey from a checkout"}
    sets = {"plant.aircraft": name, "initial.airspeed_mps": airspeed_mps,
            "initial.altitude_m": altitude_m, "faults": [], "controller.name": controller}
    if params:
        sets["controller.params"] = dict(params)
    if reference_deg is not None:
        sets["reference.initial_deg"] = reference_deg
    if gamma_deg:       # a glider or a powered descent: its path, then 2 deg steeper
        sets.update({"initial.gamma_deg": gamma_deg, "reference.initial_deg": gamma_deg,
                     "reference.segments": [{"kind": "step", "start_s": STEP_S,
                                             "value_deg": -2.0}]})
    added = examples is not None and str(examples) not in sys.path
    if added:               # as `ftcbed run examples/pitch-pi.yaml` finds it; removed after
        sys.path.insert(0, str(examples))
    try:
        rec = ftcbed.fly(Path(scenarios_dir()) / "paper-calm.yaml", set=sets)
    except Exception as exc:        # one aircraft's failure is a row, not the end
        return {"status": "error", "e1_max_deg": None, "flies": False,
                "reason": f"{type(exc).__name__}: {' '.join(str(exc).split())}"}
    finally:
        if added:
            sys.path.remove(str(examples))
    if rec.meta.partial:            # Ctrl-C / SIGTERM stopped the flight: the survey stops
        raise Interrupted(signal.Signals[rec.meta.interrupted_by or "SIGINT"])
    status = rec.meta.exit_status
    out = {"status": status, "e1_max_deg": None, "flies": False, "reason": ""}
    if status != "completed":
        out["reason"] = f"{status} at {rec.meta.exit_time_s:.1f} s"
        return out
    win = window_metrics(rec, STEP_S, rec["t_s"][-1] + 1e-9)
    if win is None:                 # no sample after the step: nothing to judge
        out["reason"] = "no sample after the step"
        return out
    out.update(_saturation_and_limit_cycle(rec))
    e1 = win["e1_max_abs_deg"]
    out["e1_max_deg"] = float(e1)
    out["flies"] = bool(e1 < FLY_E1_MAX_DEG)
    if not out["flies"]:
        out["reason"] = f"post-step max |e1| {e1:.2f} deg >= {FLY_E1_MAX_DEG:g}"
    return out


def _saturation_and_limit_cycle(rec) -> dict:
    """{saturated_s, limit_cycle, limit_cycle_hz} of a record's run window, from the metrics
    `ftcbed run` writes (compute_metrics), NaN as None (JSON)."""
    run = compute_metrics(rec, rec.meta)["windows"]["run"]
    hz, sat = run["limit_cycle_freq_hz"], run["elevator_saturated_s"]
    return {"saturated_s": None if sat is None or not math.isfinite(sat) else float(sat),
            "limit_cycle": run["limit_cycle"],
            "limit_cycle_hz": float(hz) if run["limit_cycle"] and math.isfinite(hz) else None}


def survey_one(name: str, origin: str, laws=LAWS) -> SurveyRow:
    """Condition, trim, identification and the calm case for one aircraft."""
    from ftcbed.fdm.jsbsim.identify import COEFFICIENTS, identify  # lazy: start-up budget: loads jsbsim only when used
    row = SurveyRow(name, origin)
    if name in EXCLUDED:
        row.kind = EXCLUDED[name]
        return row
    try:
        ac = resolve_aircraft(name)
        row.neutral_properties = list(ac.neutral_properties)
        row.elevator_unit = ac.elevator_unit
        rg = aircraft_ranges(name)
    except Exception as exc:
        row.error = " ".join(str(exc).split())
        return row
    row.rocket_glider = ac.n_engines > 0 and _rocket_glider(ac)
    row.unpowered = ac.unpowered
    row.glider = ac.n_engines == 0 or row.rocket_glider or bool(ac.unpowered)
    h = GLIDER_ALTITUDE_M if row.glider else ALTITUDE_M
    vs = rg.airspeed_min_mps / math.sqrt(_density_ratio(h))
    row.stall_speed_mps, row.altitude_m = vs, h
    reasons, ident, fallback = [], None, None
    speeds = [round(k * vs, 1) for k in SPEED_FACTORS]
    if name == PAPER_AIRCRAFT:
        speeds = [_paper_airspeed_mps()]
    for v in speeds:
        if not rg.airspeed_min_mps < v < rg.airspeed_max_mps:
            continue
        try:
            gamma = _glide(ac, v, h) if row.glider else 0.0
            ident = identify(name, v, h, gamma)
        except Exception as exc:
            reasons.append(f"{v:g} m/s: {' '.join(str(exc).split())}")
            continue
        # the calm case climbs at up to CLIMB_DEG above the start: a steady climb must exist
        climb = None if row.glider else _climb_trims(ac, v, gamma + math.radians(CLIMB_DEG))
        if climb is None:
            row.airspeed_mps, row.gamma_deg = v, math.degrees(gamma)
            break
        reasons.append(f"{v:g} m/s: trims level but not climbing {CLIMB_DEG:g} deg ({climb})")
        fallback = fallback or (v, gamma, ident)
        ident = None
    if ident is None and fallback is not None:
        v, gamma, ident = fallback          # the flight shows what a power-limited one does
        row.airspeed_mps, row.gamma_deg = v, math.degrees(gamma)
        row.climb = "; ".join(reasons)
        # the paper's +2 deg step from a lower start, if the aircraft can climb that steeply
        for start in POWER_LIMITED_STARTS_DEG:
            why = _climb_trims(ac, v, math.radians(start + STEP_DEG))
            if why is None:
                row.reference_deg = start
                break
            row.climb += f"; not climbing {start + STEP_DEG:g} deg either ({why})"
    if ident is None and reasons and not row.glider:
        # no level flight at any speed: a steady powered descent, flown as a glider's
        level = "; ".join(reasons)
        for gdeg in POWERED_DESCENT_DEG:
            for v in speeds:
                if not rg.airspeed_min_mps < v < rg.airspeed_max_mps:
                    continue
                try:
                    ident = identify(name, v, h, math.radians(gdeg))
                except Exception as exc:
                    reasons.append(f"{v:g} m/s, gamma {gdeg:g} deg: {' '.join(str(exc).split())}")
                    continue
                row.airspeed_mps, row.gamma_deg, row.descent = v, gdeg, level
                break
            if ident is not None:
                break
    if ident is None:
        row.error = "no trim at " + "; ".join(reasons) if reasons else "no speed in its envelope"
        return row
    tp, af = ident.trim, ident.airframe
    row.trim_method, row.trim_residual = tp.method, list(tp.residual)
    row.alpha_deg, row.elevator_deg = math.degrees(tp.alpha_rad), math.degrees(tp.elevator_rad)
    row.throttle = tp.throttle
    row.coefficients = {k: getattr(af, k) for k in COEFFICIENTS}
    row.sanity = _sanity(row.coefficients)
    for label, spec, params in laws:      # v: the airspeed of the trim `ident` (row.airspeed_mps)
        row.flights[label] = fly_calm(name, v, h, spec, row.gamma_deg,
                                      params, row.reference_deg)
    return row


def _paper_airspeed_mps() -> float:
    """The paper's airspeed: scenarios/paper-calm.yaml's initial.airspeed_mps."""
    data, _ = load_yaml_file(Path(scenarios_dir()) / "paper-calm.yaml")
    return float(data["initial"]["airspeed_mps"])


def _climb_trims(ac, airspeed_mps: float, gamma_rad: float) -> str | None:
    """None when the aircraft trims at gamma_rad (the calm case's steepest climb), else why
    not (one line)."""
    from ftcbed.fdm.jsbsim.fgfdm import c_stdout_silenced  # lazy: start-up budget: loads jsbsim only when used
    from ftcbed.fdm.jsbsim.trim import trim_aircraft  # lazy: start-up budget: loads jsbsim only when used
    if ac.elevator is None:      # ftcbed's own aircraft: trimmed through its own FCS
        from ftcbed.fdm.jsbsim.identify import identify  # lazy: start-up budget: loads jsbsim only when used
        try:
            with c_stdout_silenced():
                identify(ac.name, airspeed_mps, ALTITUDE_M, gamma_rad)
        except Exception as exc:
            return " ".join(str(exc).split())
        return None
    fdm = ac.new_fdm(1.0 / 120.0)
    try:
        with c_stdout_silenced():
            trim_aircraft(fdm, airspeed_mps, ALTITUDE_M, gamma_rad,
                          (ac.elevator.min_rad, ac.elevator.max_rad), ac.alpha_max_rad)
    except Exception as exc:
        return " ".join(str(exc).split())
    return None


def _rocket_glider(ac) -> bool:
    """Rockets only: flown as a glider, not lit (ftcbed.fdm.jsbsim.trim.rocket_glider)."""
    from ftcbed.fdm.jsbsim.fgfdm import c_stdout_silenced  # lazy: start-up budget: loads jsbsim only when used
    from ftcbed.fdm.jsbsim.trim import rocket_glider  # lazy: start-up budget: loads jsbsim only when used
    if ac.elevator is None:
        return False
    with c_stdout_silenced():
        return rocket_glider(ac.new_fdm(1.0 / 120.0))


def _glide(ac, airspeed_mps: float, altitude_m: float) -> float:
    """A glider's steady glide angle (rad) at this airspeed and altitude."""
    from ftcbed.fdm.jsbsim.fgfdm import c_stdout_silenced  # lazy: start-up budget: loads jsbsim only when used
    from ftcbed.fdm.jsbsim.trim import LATITUDE_DEG, LONGITUDE_DEG, glide_angle  # lazy: start-up budget: loads jsbsim only when used
    fdm = ac.new_fdm(1.0 / 120.0)
    fdm["ic/lat-geod-deg"] = LATITUDE_DEG      # where the flight starts: gravity as it flies
    fdm["ic/long-gc-deg"] = LONGITUDE_DEG
    with c_stdout_silenced():
        return glide_angle(fdm, airspeed_mps, altitude_m,
                           (ac.elevator.min_rad, ac.elevator.max_rad), ac.alpha_max_rad)


def survey(names: list[str] | None = None, progress=None) -> list[SurveyRow]:
    """The survey over `names` (default: every aircraft), one row each."""
    rows = []
    for n, origin in _names():
        if names and n not in names:
            continue
        rows.append(survey_one(n, origin))
        if progress:
            progress(rows[-1])
    return rows


def summary(rows: list[SurveyRow]) -> dict:
    """Counts: fixed-wing aircraft, how many fly with at least one law, the excluded."""
    fw = [r for r in rows if r.kind == "fixed-wing"]
    flying = [r.name for r in fw if r.flies]
    return {"fixed_wing": len(fw), "fly": len(flying),
            "fly_share": len(flying) / len(fw) if fw else 0.0, "flying": flying,
            "excluded": {r.name: r.kind for r in rows if r.kind != "fixed-wing"}}


def to_json(rows: list[SurveyRow]) -> dict:
    import jsbsim  # lazy: start-up budget: loads jsbsim only when used
    return {"jsbsim": jsbsim.__version__, "altitude_m": ALTITUDE_M,
            "glider_altitude_m": GLIDER_ALTITUDE_M,
            "fly_e1_max_deg": FLY_E1_MAX_DEG, "summary": summary(rows),
            "rows": [asdict(r) | {"flies": r.flies} for r in rows]}


def _cell(f: dict | None) -> str:
    if not f:
        return "-"
    if f["flies"]:
        return f"flies ({f['e1_max_deg']:.2f}{_elevator_note(f)})"
    return f["reason"].replace("|", "/") + (f" ({_elevator_note(f)[2:]})"
                                            if f.get("status") == "completed" else "")


def _elevator_note(f: dict) -> str:
    """'; saturated 36 s, limit cycle 4.3 Hz' of a completed flight (fly_calm's saturated_s,
    limit_cycle, limit_cycle_hz); '; saturation, limit cycle not yet measured' for a row a
    survey without them stored."""
    if "saturated_s" not in f:
        return "; saturation, limit cycle not yet measured"
    sat = f["saturated_s"]
    lc = f["limit_cycle"]
    return (f"; saturated {'-' if sat is None else f'{sat:.2g}'} s, "
            + ("limit cycle " + (f"{f['limit_cycle_hz']:.1f} Hz" if f.get("limit_cycle_hz")
                                 else "") if lc else
               "no limit cycle" if lc is not None else "limit cycle: too short to tell"))


def _unmeasured_line(rows: list[SurveyRow]) -> list[str]:
    """The line (and a blank) naming the rows whose completed flights were stored without
    the saturation time and limit-cycle verdict (a survey before they were measured); none
    when every row has them."""
    old = [r.name for r in rows if any(f.get("status") == "completed" and "saturated_s" not in f
                                       for f in r.flights.values())]
    if not old:
        return []
    return [f"Saturation and limit cycle not yet measured for {len(old)} of "
            f"{sum(r.kind == 'fixed-wing' for r in rows)} rows (flown by a survey before they "
            f"were stored; `ftcbed aircraft survey NAME... --markdown docs/aircraft.md` "
            f"re-flies them): {', '.join(old)}.", ""]


def markdown(rows: list[SurveyRow]) -> str:
    """The survey table (one row per aircraft, the full reason of every failure)."""
    import jsbsim  # lazy: start-up budget: loads jsbsim only when used
    from ftcbed.fdm.jsbsim.fcs import NORM_SURFACE_RAD_PER_UNIT  # lazy: start-up budget
    s = summary(rows)
    lines = [f"JSBSim {jsbsim.__version__}; {ALTITUDE_M:g} m (gliders {GLIDER_ALTITUDE_M:g} m); "
             "the calm case flies when it "
             f"completes with post-step max |e1| < {FLY_E1_MAX_DEG:g} deg (in brackets, with "
             "the time the elevator command is beyond the travel and whether it limit-cycles, "
             "as `ftcbed run` states them: docs/metrics.md).",
             "",
             f"**{s['fly']} of {s['fixed_wing']} fixed-wing aircraft fly "
             f"({100 * s['fly_share']:.0f} %)** with at least one of the two laws."
             + (" Excluded (not fixed-wing): "
                + ", ".join(f"{k} ({v})" for k, v in s["excluded"].items()) + "."
                if s["excluded"] else ""), "",
             *_unmeasured_line(rows),
             "| aircraft | V m/s (stall) | trim | alpha / elevator deg, throttle | sanity "
             "| paper's law | PI law | reason |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r.kind != "fixed-wing":
            continue
        if r.trim_method is None:
            lines.append(f"| {r.name} | - ({r.stall_speed_mps or float('nan'):.1f}) | no | | | | "
                         f"| {(r.error or '').replace('|', '/')} |")
            continue
        san = "ok" if not r.sanity else "; ".join(r.sanity)
        neutral = (f" FlightGear-only properties created at 0: {', '.join(r.neutral_properties)}"
                   if r.neutral_properties else "")
        glide = (f", glide {r.gamma_deg:.2f} deg"
                 + (" (rockets not lit)" if r.rocket_glider else "")) if r.glider else \
            (f", descent {r.gamma_deg:g} deg" if r.descent else "")
        if r.climb:
            start = (f" Flown from a reference of {r.reference_deg:g} deg, stepping "
                     f"{STEP_DEG:g} deg at {STEP_S:g} s." if r.reference_deg is not None else "")
            neutral_climb = (f" No speed trims climbing {CLIMB_DEG:g} deg (power-limited): "
                             f"{r.climb}.{start}")
        elif r.unpowered:
            neutral_climb = f" {r.unpowered[0].upper()}{r.unpowered[1:]}."
        elif r.descent:
            neutral_climb = (" No speed trims level (its engines cannot hold level flight), "
                             f"flown on a steady powered descent: {r.descent}.")
        else:
            neutral_climb = ""
        if r.elevator_unit == "norm":
            neutral_climb += (" The elevator column is its normalised position, "
                              f"{NORM_SURFACE_RAD_PER_UNIT:g} rad per unit: it declares no angle.")
        lines.append(
            f"| {r.name} | {r.airspeed_mps:g} ({r.stall_speed_mps:.1f}){glide} | {r.trim_method} "
            f"| {r.alpha_deg:.2f} / {r.elevator_deg:.2f}, {r.throttle:.3f} | {san} "
            f"| {_cell(r.flights.get('paper'))} | {_cell(r.flights.get('pi'))} "
            f"|{neutral}{neutral_climb} |")
    return "\n".join(lines) + "\n"


BEGIN, END = "<!-- survey:begin (ftcbed aircraft survey --markdown docs/aircraft.md) -->", \
    "<!-- survey:end -->"


def check_markdown_target(path: Path) -> str:
    """The text of `path` if it holds a survey section (BEGIN ... END); ValueError naming
    what is wrong otherwise (checked before the survey flies, not after)."""
    try:
        text = path.read_text()
    except OSError as exc:
        raise ValueError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    a, b = text.find(BEGIN), text.find(END)
    if a < 0 or b < a:
        raise ValueError(f"{path}: no survey section ({BEGIN} ... {END})")
    return text


def rows_path(markdown_path: Path) -> Path:
    """The survey's rows beside its Markdown page (docs/aircraft.md -> docs/aircraft-survey.json):
    what a survey of some aircraft merges into."""
    return markdown_path.with_name(markdown_path.stem + "-survey.json")


def load_rows(path: Path) -> list[SurveyRow]:
    """The rows of a survey JSON document (to_json); ValueError naming the file if it is not
    one."""
    names = {f.name for f in SurveyRow.__dataclass_fields__.values()}
    try:
        doc = json.loads(path.read_text())
        return [SurveyRow(**{k: v for k, v in r.items() if k in names}) for r in doc["rows"]]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{path}: not a survey's rows ({exc})") from None


def merge_rows(old: list[SurveyRow], new: list[SurveyRow]) -> list[SurveyRow]:
    """`old` with each row of `new` in place of the row of the same name (new names sorted in
    at their place by name, the order survey() flies them)."""
    by = {r.name: r for r in new}
    merged = [by.pop(r.name, r) for r in old]
    return merged + list(by.values())


def write_markdown(path: Path, rows: list[SurveyRow], *, merge: bool = False) -> list[SurveyRow]:
    """Replace the survey section of `path` (between BEGIN and END) with the table, and the
    rows file beside it (rows_path) with the rows; with merge, `rows` (a survey of some
    aircraft) replace theirs among the stored rows and the table is made from all of them.
    Returns the rows the table shows."""
    text = check_markdown_target(path)
    store = rows_path(path)
    if merge and store.exists():
        rows = merge_rows(load_rows(store), rows)
    a, b = text.find(BEGIN), text.find(END)
    doc = json.dumps(to_json(rows), indent=1, default=float) + "\n"
    tmp = store.with_name(f".{store.name}.tmp")
    tmp.write_text(doc)
    os.replace(tmp, store)
    path.write_text(text[:a + len(BEGIN)] + "\n" + markdown(rows) + text[b:])
    return rows
