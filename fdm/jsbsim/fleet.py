"""What can fly: the project's aircraft and JSBSim's bundled fixed-wings, with their
elevator travel and (optionally) whether ftcbed trims them (`ftcbed aircraft list`,
docs/aircraft.md)."""
from __future__ import annotations

import math
from pathlib import Path

from ftcbed.fdm.jsbsim.aircraft import (BUNDLED_ROOT, AircraftError, _strip_comments, bundled_names,
                                        project_names, resolve_aircraft)
from ftcbed.fdm.jsbsim.airframe import load_airframe
from ftcbed.fdm.jsbsim.identify import identify


def _fixed_wing(xml: Path) -> bool:
    """A cheap filter for JSBSim's bundled list: an fdm_config with an elevator command
    reaching fcs/elevator-pos-rad, an engine, and no rotor."""
    try:
        text = _strip_comments(xml.read_text(errors="replace"))
    except OSError:
        return False
    return "<fdm_config" in text and "<engine" in text and "<rotor" not in text \
        and "elevator-pos-rad" in text


def aircraft_list(check_trim: bool = False, airspeed_mps: float = 50.0,
                  altitude_m: float = 1000.0) -> list[dict]:
    """The project's aircraft and JSBSim's bundled fixed-wings: name, origin, engines,
    elevator travel and its unit (Aircraft.elevator_unit); with check_trim, whether ftcbed trims it at (airspeed, altitude)."""
    rows = []
    names = [(n, "project") for n in project_names()]
    for n in bundled_names():
        if _fixed_wing(BUNDLED_ROOT / "aircraft" / n / f"{n}.xml") and n not in project_names():
            names.append((n, "bundled"))
    for n, origin in names:
        row: dict = {"name": n, "origin": origin}
        try:
            ac = resolve_aircraft(n)
            row["engines"] = ac.n_engines
            row["elevator_unit"] = ac.elevator_unit     # "norm": a position, no angle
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
