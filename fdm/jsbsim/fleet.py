"""What can fly: the project's aircraft and JSBSim's bundled fixed-wings, gliders included
and marked, with their elevator travel and (optionally) whether ftcbed trims them
(`ftcbed aircraft list`, docs/aircraft.md)."""
from __future__ import annotations

import math
from pathlib import Path

from ftcbed.fdm.jsbsim.aircraft import (BUNDLED_ROOT, EXCLUDED, AircraftError, _strip_comments,
                                        bundled_names, project_names, resolve_aircraft)
from ftcbed.fdm.jsbsim.airframe import load_airframe
from ftcbed.fdm.jsbsim.fgfdm import c_stdout_silenced
from ftcbed.fdm.jsbsim.identify import identify
from ftcbed.fdm.jsbsim.trim import flown_as_glider, rocket_glider


def _fixed_wing(xml: Path) -> bool:
    """A cheap filter for JSBSim's bundled list: an fdm_config with an elevator command
    reaching fcs/elevator-pos-rad and no rotor, with or without an engine (a glider); not
    one of EXCLUDED (the airships, the Pterosaur, the powered paraglider...)."""
    if xml.stem in EXCLUDED:
        return False
    try:
        text = _strip_comments(xml.read_text(errors="replace"))
    except OSError:
        return False
    return "<fdm_config" in text and "<rotor" not in text and "elevator-pos-rad" in text


def _glider(ac) -> str | None:
    """Why the aircraft is flown as a glider (ftcbed.fdm.jsbsim.trim.flown_as_glider), None
    when it is powered."""
    if ac.native:
        return None if ac.n_engines else "no engine"
    with c_stdout_silenced():
        fdm = ac.new_fdm(1.0 / 120.0)
        if not flown_as_glider(fdm):
            return None
        if ac.n_engines == 0:
            return "no engine"
        return "rockets only, not lit" if rocket_glider(fdm) else \
            "engines without usable thrust"


def listed_names() -> list[tuple[str, str]]:
    """(name, origin) of the aircraft aircraft_list lists: the project's, then JSBSim's
    bundled fixed-wings (_fixed_wing), in that order."""
    names = [(n, "project") for n in project_names()]
    for n in bundled_names():
        if _fixed_wing(BUNDLED_ROOT / "aircraft" / n / f"{n}.xml") and n not in project_names():
            names.append((n, "bundled"))
    return names


def aircraft_list(check_trim: bool = False, airspeed_mps: float = 50.0,
                  altitude_m: float = 1000.0) -> list[dict]:
    """The project's aircraft and JSBSim's bundled fixed-wings: name, origin, engines,
    elevator travel and its unit (Aircraft.elevator_unit), `glider` (why it is trimmed and
    flown as one: no engine, rockets only, engines without usable thrust; None when
    powered: ftcbed.fdm.jsbsim.trim.flown_as_glider); with check_trim, whether ftcbed trims
    it at (airspeed, altitude)."""
    rows = []
    for n, origin in listed_names():
        row: dict = {"name": n, "origin": origin}
        try:
            ac = resolve_aircraft(n)
            row["engines"] = ac.n_engines
            row["elevator_unit"] = ac.elevator_unit     # "norm": a position, no angle
            row["glider"] = _glider(ac)
            if ac.native:
                af = load_airframe(n)
                row["elevator_min_rad"], row["elevator_max_rad"] = af.elevator_min_rad, \
                    af.elevator_max_rad
            else:
                if ac.elevator is None:
                    raise AircraftError(f"aircraft {n!r}: no elevator map (a wrapped aircraft "
                                        "has one)")
                row["elevator_min_rad"], row["elevator_max_rad"] = ac.elevator.min_rad, \
                    ac.elevator.max_rad
            if check_trim:
                i = identify(n, airspeed_mps, altitude_m)
                row["trim"] = (f"alpha {math.degrees(i.trim.alpha_rad):.1f} deg, throttle "
                               f"{i.trim.throttle:.2f} ({i.trim.method})")
        except Exception as exc:       # one aircraft's failure is a row, not the end of the list
            row["error"] = " ".join(str(exc).split())     # in full: the reason is the point
        rows.append(row)
    return rows
