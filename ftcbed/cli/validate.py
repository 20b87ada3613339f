"""`ftcbed validate SCENARIO...`: check scenario files without flying them."""
from __future__ import annotations

import sys

from ftcbed.cli.common import (
    BadInput, ExitCode, FORCE_HELP, Formatter, SET_HELP, check_cost, load, para,
    prepare_controllers, print_error)


def register(sub) -> None:
    """Add `validate` to the sub-parsers."""
    v = sub.add_parser(
        "validate", formatter_class=Formatter,
        help="check scenario files without flying them",
        description=para("Load and check each scenario (schema, ranges, times, fault conflicts, "
                    "wind, controller) exactly as 'run' does, without flying. Prints "
                    "'FILE: ok (...)' or 'file:line: key: what is wrong'."),
        epilog=para("exit: 0 all valid, 2 at least one invalid (all are checked)"))
    v.add_argument("scenarios", nargs="+", metavar="SCENARIO", help="scenario YAML files")
    v.add_argument("--seed", type=int, metavar="N", help="seed override to validate too")
    v.add_argument("--set", action="append", metavar="KEY=VALUE", help=SET_HELP)
    v.add_argument("--force", action="store_true", help=FORCE_HELP)
    v.set_defaults(func=cmd_validate)


def cmd_validate(args) -> ExitCode:
    bad = 0
    for path in args.scenarios:
        try:
            s = load(path, args.set, args.seed)   # schema, ranges, plug-ins and their params
            if s.controller.is_plugin:             # a plug-in is built as run builds it
                prepare_controllers(s, (s.controller.name,), path)
            est = check_cost(s, path, args.force)
            nf = len(s.faults)
            print(f"{path}: ok ({s.name}: {s.duration_s:g} s on {s.plant.name}, "
                  f"{nf} fault event{'s' if nf != 1 else ''}, wind {s.wind.model}; "
                  f"{est.text()})")
        except BadInput as e:
            print_error(e)
            bad += 1
    if bad and len(args.scenarios) > 1:
        print(f"ftcbed: {bad} of {len(args.scenarios)} scenarios are invalid", file=sys.stderr)
    return ExitCode.BAD_INPUT if bad else ExitCode.OK
