"""`ftcbed aircraft linearize NAME`: the state-space model of JSBSim at the trim
(ftcbed.fdm.jsbsim.linearize)."""
from __future__ import annotations

import math

from pathlib import Path

from ftcbed.cli.common import ExitCode, BadInput, check_file_out


def register(aircraft_sub) -> None:
    """Add `linearize` to the `ftcbed aircraft` actions (its own func)."""
    p = aircraft_sub.add_parser(
        "linearize", help="the linear model (A, B, C, D) at a trim point",
        description="Central differences of JSBSim itself at the trim: longitudinal "
                    "x = (u_mps, w_mps, q_rad_s, theta_rad, h_m), u = (elevator_rad, throttle); "
                    "--full adds v, p, r, phi, psi and aileron, rudder (docs/aircraft.md).")
    p.add_argument("name", metavar="NAME", help="aircraft name or folder path")
    p.add_argument("--airspeed-mps", type=float, required=True, metavar="V")
    p.add_argument("--altitude-m", type=float, required=True, metavar="H")
    p.add_argument("--gamma-deg", type=float, default=0.0, metavar="G")
    p.add_argument("--full", action="store_true", help="the full (6-DOF) model")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--npz", metavar="PATH", help="also write A, B, C, D, x0, u0, names")
    p.set_defaults(func=cmd_linearize)


def cmd_linearize(args):
    import json  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.fdm.jsbsim.aircraft import AircraftError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.fdm.jsbsim.linearize import linearize, unit_of  # lazy: start-up budget: loads jsbsim only when used
    from ftcbed.fdm.jsbsim.trim import TrimError  # lazy: start-up budget: loads jsbsim only when used
    if not args.airspeed_mps > 0 or not args.altitude_m > -500:
        raise BadInput("--airspeed-mps must be > 0 and --altitude-m > -500")
    if args.npz:
        check_file_out(Path(args.npz), "--npz")
    try:
        m = linearize(args.name, args.airspeed_mps, args.altitude_m,
                      math.radians(args.gamma_deg), full=args.full)
    except (AircraftError, TrimError, RuntimeError) as e:
        msg = " ".join(str(e).split())
        raise BadInput(msg if msg.startswith("aircraft ") else f"aircraft {args.name}: {msg}") \
            from None
    if args.npz:
        try:
            m.save_npz(args.npz)
        except OSError as e:
            raise BadInput(f"--npz {args.npz}: {e.strerror or e}") from None
    if args.json:
        d = m.as_dict()
        d["modes"] = [{"wn_rad_s": x["wn_rad_s"], "zeta": x["zeta"]} for x in m.modes()]
        print(json.dumps(d, indent=1))
        return ExitCode.OK
    print(f"{m.aircraft} at {m.airspeed_mps:g} m/s, {m.altitude_m:g} m, gamma "
          f"{args.gamma_deg:g} deg (trim: {m.trim_method})")
    print("states: " + ", ".join(f"{s} [{unit_of(s)}]" for s in m.states))
    from ftcbed.fdm.jsbsim.aircraft import elevator_unit_of  # lazy: start-up budget: loads jsbsim only when used
    from ftcbed.fdm.jsbsim.fcs import elevator_value_note  # lazy: start-up budget: loads jsbsim only when used
    norm = elevator_value_note(elevator_unit_of(args.name))
    print("inputs: " + ", ".join(f"{u} [{unit_of(u)}]" + (norm if u.startswith("elevator") else "")
                                 for u in m.inputs))
    for label, mat in (("A", m.A), ("B", m.B)):
        print(f"{label} =")
        for r in mat:
            print("  " + " ".join(f"{v:+11.4e}" for v in r))
    for x in m.modes():
        print(f"mode: wn {x['wn_rad_s']:.4f} rad/s, zeta {x['zeta']:.4f}")
    return ExitCode.OK
