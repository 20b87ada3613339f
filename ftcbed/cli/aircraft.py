"""`ftcbed aircraft list | identify NAME | survey | linearize NAME`: what can fly, its
paper-model numbers, a survey of every aircraft, a linear model."""
from __future__ import annotations

import json
import math

from ftcbed.cli import aircraft_linearize, aircraft_survey
from ftcbed.cli.common import (
    BadInput, ExitCode, Formatter, Parser, json_default, para)

#: the flags that set `aircraft identify`'s trim condition (named when it cannot trim)
IDENTIFY_TRIM_FLAGS = "--airspeed-mps / --altitude-m / --gamma-deg"


def register(sub) -> None:
    """Add `aircraft` and its actions (list, identify, survey, linearize) to the sub-parsers."""
    ac = sub.add_parser("aircraft", formatter_class=Formatter,
                        help="the aircraft that can fly: list, identify (paper-model numbers), "
                             "survey, linearize",
                        epilog=para("exit: 0 done, 2 bad input (unknown aircraft, no trim...)"))
    acs = ac.add_subparsers(dest="aircraft_command", required=True, parser_class=Parser,
                            metavar="ACTION")
    al = acs.add_parser("list", formatter_class=Formatter,
                        help="the project's aircraft and JSBSim's bundled fixed-wings, "
                             "gliders included and marked, with their elevator travel "
                             "(with --trim: whether they trim at a condition)")
    al.add_argument("--trim", action="store_true",
                    help="also try to trim each one (slower)")
    al.add_argument("--airspeed-mps", type=float, default=50.0, metavar="V",
                    help="with --trim: true airspeed (default 50)")
    al.add_argument("--altitude-m", type=float, default=1000.0, metavar="H",
                    help="with --trim: altitude (default 1000)")
    ai = acs.add_parser("identify", formatter_class=Formatter,
                        help="the paper's model parameters of an aircraft (name or folder) at "
                             "a trim point, from JSBSim itself")
    ai.add_argument("name", metavar="NAME", help="aircraft name or folder path")
    ai.add_argument("--airspeed-mps", type=float, required=True, metavar="V")
    ai.add_argument("--altitude-m", type=float, required=True, metavar="H")
    ai.add_argument("--gamma-deg", type=float, default=0.0, metavar="G")
    ai.add_argument("--json", action="store_true", help="print JSON")
    ac.set_defaults(func=cmd_aircraft)
    aircraft_survey.register(acs)
    aircraft_linearize.register(acs)
    ac.description = _actions_description(acs)


def _actions_description(acs) -> str:
    """`ftcbed aircraft --help`'s description: one sentence per registered ACTION, from
    its own help (so an action added by a module is described without editing this)."""
    return para(" ".join(f"'{a.dest}': {a.help}." for a in acs._choices_actions)
                + " Each ACTION has its own --help (docs/aircraft.md).")


def cmd_aircraft(args) -> ExitCode:
    """`ftcbed aircraft list` and `ftcbed aircraft identify NAME` (docs/aircraft.md)."""
    from ftcbed.fdm.jsbsim.aircraft import AircraftError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.fdm.jsbsim.trim import TrimError, trim_condition  # lazy: start-up budget: loads jsbsim only when used
    if not args.airspeed_mps > 0 or not args.altitude_m > -500:   # list --trim, identify
        raise BadInput("--airspeed-mps must be > 0 and --altitude-m > -500")
    if args.aircraft_command == "list":
        from ftcbed.fdm.jsbsim.fcs import NORM_SURFACE_RAD_PER_UNIT  # lazy: start-up budget
        from ftcbed.fdm.jsbsim.fleet import aircraft_list  # lazy: start-up budget: loads jsbsim only when used
        rows = aircraft_list(check_trim=args.trim, airspeed_mps=args.airspeed_mps,
                             altitude_m=args.altitude_m)
        width = max(len(r["name"]) for r in rows)
        head = f"{'name':{width}s}  {'origin':8s}  {'engines':7s}  elevator travel deg"
        if args.trim:
            head += "  trim"
        print(head)
        for r in rows:
            if "error" in r and "elevator_min_rad" not in r:
                print(f"{r['name']:{width}s}  {r['origin']:8s}  {'-':7s}  cannot fly: {r['error']}")
                continue
            line = (f"{r['name']:{width}s}  {r['origin']:8s}  {r['engines']:<7d}  "
                    f"{math.degrees(r['elevator_min_rad']):+6.1f} .. "
                    f"{math.degrees(r['elevator_max_rad']):+5.1f}")
            if r.get("glider"):
                line += f"  glider ({r['glider']})"
            if r.get("elevator_unit") == "norm":
                line += f" (normalised position x {NORM_SURFACE_RAD_PER_UNIT:g} rad: no angle)"
            if args.trim:
                line += "  " + (r.get("trim") or f"no: {r.get('error', '?')}")
            print(line)
        return ExitCode.OK
    # identify
    from ftcbed.fdm.jsbsim.identify import COEFFICIENTS, identify  # lazy: start-up budget: loads jsbsim only when used
    try:
        ident = identify(args.name, args.airspeed_mps, args.altitude_m,
                         math.radians(args.gamma_deg))
    except TrimError as e:
        where = trim_condition(args.name, args.airspeed_mps, args.altitude_m,
                               math.radians(args.gamma_deg), IDENTIFY_TRIM_FLAGS)
        raise BadInput(f"aircraft identify: cannot trim {where}: {e}") from None
    except (AircraftError, RuntimeError) as e:
        msg = str(e)
        raise BadInput(msg if msg.startswith("aircraft ") else f"aircraft {args.name}: {msg}") \
            from None
    d = ident.as_dict()
    if args.json:
        print(json.dumps(d, indent=1, default=json_default))
        return ExitCode.OK
    t = d["trim"]
    from ftcbed.fdm.jsbsim.aircraft import elevator_unit_of  # lazy: start-up budget: loads jsbsim only when used
    from ftcbed.fdm.jsbsim.fcs import elevator_value_note  # lazy: start-up budget: loads jsbsim only when used
    print(f"{args.name} at {args.airspeed_mps:g} m/s, {args.altitude_m:g} m, gamma "
          f"{args.gamma_deg:g} deg: trim ({t['method']}) alpha "
          f"{math.degrees(t['alpha_rad']):.3f} deg, elevator {math.degrees(t['elevator_rad']):.3f} "
          f"deg{elevator_value_note(elevator_unit_of(args.name))}, throttle {t['throttle']:.4f}")
    for k, unit in (("mass_kg", "kg"), ("iyy_kgm2", "kg m^2"), ("wing_area_m2", "m^2"),
                    ("chord_m", "m"), ("span_m", "m"), ("thrust_max_n", "N (T/throttle at trim)")):
        print(f"  {k:24s} {d[k]:12.6g}  {unit}")
    for k in COEFFICIENTS:
        unit = "" if k in ("CL0", "CDp", "Cm0", "oswald") else "1/rad"
        print(f"  {k:24s} {d['coefficients'][k]:12.6g}  {unit}")
    if d["pitch_model"] == "closed-fbw":
        print("  Cm0..Cmde: the closed fly-by-wire loop's, from the pilot input (identified in "
              "flight); the bare airframe's: extras bare_*")
    print("  extras:")
    for k, v in sorted(d["extras"].items()):
        print(f"  {k:24s} {v:12.6g}")
    return ExitCode.OK
