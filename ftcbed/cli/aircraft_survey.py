"""`ftcbed aircraft survey`: every aircraft at a condition of its own, trimmed, identified and
flown with the paper's law and the example PI law (ftcbed.campaign.aircraft_survey)."""
from __future__ import annotations

import sys

from ftcbed.cli.common import ExitCode, BadInput


def register(aircraft_sub) -> None:
    """Add `survey` to the `ftcbed aircraft` actions (its own func)."""
    p = aircraft_sub.add_parser(
        "survey", help="trim, identify and fly every aircraft at its own condition",
        description="For each aircraft (project and JSBSim's bundled ones; non-aeroplanes "
                    "excluded with what they are): a speed between its stall and its limits "
                    "at 1000 m, the trim (method, residuals), the identified parameters' signs, "
                    "and the 40 s calm case with the paper's law and examples/pitch_pi.py's PI "
                    "law. CPU-heavy: it flies two calm cases an aircraft (docs/aircraft.md, Survey).")
    p.add_argument("names", nargs="*", metavar="NAME", help="only these aircraft")
    p.add_argument("--json", action="store_true", help="print the JSON document")
    p.add_argument("--markdown", metavar="PATH",
                   help="rewrite the survey section of PATH (docs/aircraft.md) with the table "
                        "and its rows file beside it (docs/aircraft-survey.json); with NAMEs, "
                        "their rows replace theirs among the stored rows")
    p.set_defaults(func=cmd_survey)


def cmd_survey(args):
    import json  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from pathlib import Path  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.campaign import aircraft_survey as sv  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    known = {n for n, _ in sv._names()}
    unknown = [n for n in args.names if n not in known]
    if unknown:
        raise BadInput(f"aircraft survey: unknown aircraft {', '.join(unknown)} "
                       "('ftcbed aircraft list')")

    def progress(r):
        state = "excluded: " + r.kind if r.kind != "fixed-wing" else \
            ("flies" if r.flies else "does not fly")
        print(f"{r.name}: {state}", file=sys.stderr, flush=True)

    if args.markdown:
        try:
            sv.check_markdown_target(Path(args.markdown))
        except ValueError as exc:
            raise BadInput(f"aircraft survey: --markdown {exc}") from None
    rows = sv.survey(args.names or None, progress)
    if args.json:
        print(json.dumps(sv.to_json(rows), indent=1, default=float))
    else:
        print(sv.markdown(rows), end="")
    if args.markdown:
        try:
            sv.write_markdown(Path(args.markdown), rows, merge=bool(args.names))
        except (OSError, ValueError) as exc:
            print(f"ftcbed: error: aircraft survey: --markdown: {exc}", file=sys.stderr)
            return ExitCode.OUTPUT
    return ExitCode.OK
