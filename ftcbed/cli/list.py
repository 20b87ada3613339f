"""`ftcbed list`: the scenario files with their descriptions."""
from __future__ import annotations

import shutil
from pathlib import Path

from ftcbed.cli.common import (
    BadInput, ExitCode, Formatter)
from ftcbed.resources import scenarios_dir


def register(sub) -> None:
    """Add `list` to the sub-parsers."""
    ls = sub.add_parser("list", formatter_class=Formatter,
                        help="list the scenarios with their descriptions",
                        description="List scenario files: name, duration, plant, description.")
    ls.add_argument("--dir", metavar="DIR",
                    help="folder (default ./scenarios if it exists, else the repository's)")
    ls.add_argument("--long", action="store_true", help="full descriptions")
    ls.set_defaults(func=cmd_list)


def _scenario_dir() -> Path:
    here = Path("scenarios")
    if here.is_dir():
        return here
    return scenarios_dir()


def cmd_list(args) -> ExitCode:
    from ftcbed.scenario.config import ConfigError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.scenario.schema import load_scenario  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    folder = Path(args.dir) if args.dir else _scenario_dir()
    if not folder.is_dir():
        raise BadInput(f"--dir {folder}: no such folder")
    files = sorted(folder.glob("*.yaml")) + sorted(folder.glob("*.yml"))
    if not files:
        raise BadInput(f"no scenarios (*.yaml) in {folder}")
    width = max(len(f.name) for f in files)
    room = max(40, shutil.get_terminal_size((120, 24)).columns - width - 18)
    for f in files:
        try:
            s = load_scenario(f)
            text = " ".join(s.description.split())
            if not args.long and len(text) > room:
                text = text[:room - 3].rstrip() + "..."
            print(f"{f.name:{width}s}  {s.duration_s:5g} s  {s.plant.name:6s}  {text}")
        except ConfigError as e:          # the first error (and how many more: validate)
            more = f" (+{len(e.errors) - 1} more: ftcbed validate)" if len(e.errors) > 1 else ""
            print(f"{f.name:{width}s}  INVALID: {e.errors[0].text}{more}")
    return ExitCode.OK
