"""`ftcbed validate FILE...`: check scenario and campaign files without flying them."""
from __future__ import annotations

import sys
from pathlib import Path

from ftcbed.cli.common import (
    BadInput, ExitCode, FORCE_HELP, Formatter, SET_HELP, check_cost, check_glide, check_plant, load,
    para,
    prepare_controllers, print_error)


def register(sub) -> None:
    """Add `validate` to the sub-parsers."""
    v = sub.add_parser(
        "validate", formatter_class=Formatter,
        help="check scenario and campaign files without flying them",
        description=para("Load and check each scenario (schema, ranges, times, fault conflicts, "
                    "the plant's fault targets and command axes, "
                    "wind, controller) exactly as 'run' does, and each campaign file (a "
                    "top-level 'scenario:' key) as 'campaign' does, expanding every run, "
                    "without flying. Prints 'FILE: ok (...)' or "
                    "'file:line: key: what is wrong'."),
        epilog=para("exit: 0 all valid, 2 at least one invalid (all are checked)"))
    v.add_argument("scenarios", nargs="+", metavar="FILE",
                   help="scenario or campaign YAML files")
    v.add_argument("--seed", type=int, metavar="N", help="seed override to validate too")
    v.add_argument("--set", action="append", metavar="KEY=VALUE", help=SET_HELP)
    v.add_argument("--force", action="store_true", help=FORCE_HELP)
    v.set_defaults(func=cmd_validate)


def cmd_validate(args) -> ExitCode:
    from ftcbed.campaign.sweep import is_campaign_file  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    bad = 0
    for path in args.scenarios:
        try:
            if Path(path).is_file() and is_campaign_file(path):   # a FIFO is read once, by load
                _validate_campaign(path, args)
                continue
            s = load(path, args.set, args.seed)   # schema, ranges, plug-ins and their params
            if s.controller.is_plugin:             # a plug-in is built as run builds it
                prepare_controllers(s, (s.controller.name,), path)
            check_plant(s, s.plant.name, path, args.set, args.seed)   # as run checks it
            check_glide(s, path, args.set, args.seed)   # known without a trim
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


def _validate_campaign(path: str, args) -> None:
    """Expand a campaign file as `ftcbed campaign` does (every run's scenario checked, the
    planned size against MAX_RUNS unless --force); BadInput on the first error."""
    from ftcbed.campaign.sweep import MAX_RUNS, campaign_overrides, load_campaign  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.scenario.config import ConfigError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    if args.seed is not None:
        raise BadInput(f"{path}: --seed: a campaign file gives its seeds (seeds:)")
    try:
        camp = load_campaign(path, overrides=campaign_overrides(path, args.set),
                             max_runs=None if args.force else MAX_RUNS)
    except ConfigError as e:
        raise BadInput(str(e)) from None
    except ValueError as e:
        raise BadInput(f"{path}: campaign: {e}") from None
    from ftcbed.cli.campaign import check_flyable  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    check_flyable(camp)                               # as campaign checks it
    names = ", ".join(a.key for a in camp.axes) or "no axes"
    print(f"{path}: ok (campaign over {camp.base_path.name}: {len(camp.specs)} runs; "
          f"axes {names}; {len(camp.seeds)} seed{'s' if len(camp.seeds) != 1 else ''}, "
          f"plants {','.join(camp.plants)}, controllers {','.join(camp.controllers)})")
