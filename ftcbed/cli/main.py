"""Command-line interface: `ftcbed run | compare | campaign | validate | plot | list | export
| aircraft | benchmark`, one module per command in ftcbed/cli/ (each `register(subparsers)` adds its
sub-parser and sets `func`, a thin handler over the public API).

Exit codes (`ftcbed.cli.exits.ExitCode`): 0 completed, 1 flight terminated (diverged,
ground impact, stall, overspeed: the outputs are still written), 2 bad input (a bad
scenario, a bad --set, a bad flag, an unusable output path), 3 outputs not written, 130 / 143
SIGINT / SIGTERM. Bad input is detected before anything is written, so it never writes into
or over an output folder. Errors are one line each, 'ftcbed: error: file:line: key: what is
wrong' (every error of a scenario file at once), never a traceback. A run past the cost
limits (ftcbed.scenario.schema.run_estimate) is bad input unless --force. docs/cli.md.
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
import textwrap
import threading

import ftcbed
from ftcbed.cli import aircraft, benchmark, campaign, compare, export, plot, run, validate
from ftcbed.cli import list as list_
from ftcbed.cli.common import BadInput, Formatter, Parser, para, print_error, short_path
from ftcbed.cli.exits import ExitCode, interrupted
from ftcbed.flight.interrupts import Interrupted  # os, signal, threading only: start-up budget

# the commands, in the order of `ftcbed --help`; each module has register(subparsers)
COMMANDS = (run, compare, campaign, validate, plot, list_, export, aircraft, benchmark)


def _exit_codes_text() -> str:
    """The 'exit codes:' block of `ftcbed --help`: every ExitCode with its meaning."""
    return "exit codes:\n" + "".join(
        textwrap.fill(c.meaning, 79, initial_indent=f"  {int(c):<3d}  ", subsequent_indent=" " * 7)
        + "\n" for c in ExitCode) + "\n"


_MAIN_EPILOG = _exit_codes_text() + """\
examples:
  ftcbed list
  ftcbed validate scenarios/*.yaml
  ftcbed run scenarios/paper-calm.yaml --plant ideal --out out/calm
  ftcbed run scenarios/paper-calm.yaml --set faults.0.magnitude=0.5 --set duration_s=30
  ftcbed compare scenarios/paper-calm.yaml --out out/calm-cmp
  ftcbed plot out/calm/record.npz
  ftcbed plot out/calm-cmp --style paper --format pdf,png
  ftcbed export out/calm/record.npz --tlog out/calm/flight.tlog --telemetry-rate 50

Scenario files: docs/scenarios.md. This interface: docs/cli.md."""



class _Version(argparse.Action):
    """--version: 'ftcbed X.Y.Z', read from the installed metadata only when asked."""

    def __init__(self, option_strings, dest, **kw):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kw)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"ftcbed {ftcbed.__version__}")      # stdout, as argparse's version action
        parser.exit()


def build_parser() -> Parser:
    """The `ftcbed` parser: the top-level flags and one sub-parser per module of COMMANDS."""
    p = Parser(prog="ftcbed", formatter_class=Formatter, description=para(
        "JSBSim-in-the-loop testbed for fault-tolerant flight control: fly a scenario "
        "(YAML) on JSBSim or on the paper's ideal model, compare plants and controllers "
        "in the same wind, plot records and export MAVLink logs."),
        epilog=_MAIN_EPILOG)
    p.add_argument("--version", action=_Version, help="show the version and exit")
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser,
                           metavar="COMMAND", title="commands")
    for command in COMMANDS:
        command.register(sub)
    p.subcommand_parsers = sub.choices
    return p


def main(argv: list[str] | None = None) -> ExitCode:
    # the signal handlers first, before the parser and any lazy import: a Ctrl-C at any
    # moment is then the one-line exit 130 below, never a traceback
    def on_term(signum, frame):
        raise Interrupted(signum)

    old_term = signal.signal(signal.SIGTERM, on_term) \
        if threading_main() else None
    # Ctrl-C as Interrupted too: a bare KeyboardInterrupt is then a plug-in's own (guard.py)
    old_int = signal.signal(signal.SIGINT, on_term) \
        if threading_main() and signal.getsignal(signal.SIGINT) is signal.default_int_handler \
        else None
    try:
        return _main(argv)
    except KeyboardInterrupt as e:
        return interrupted("SIGTERM" if getattr(e, "signum", None) == signal.SIGTERM
                           else "SIGINT")
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
        if old_int is not None:
            signal.signal(signal.SIGINT, old_int)


def _main(argv: list[str] | None) -> ExitCode:
    """Parse and run one command (main: under the signal handlers)."""
    parser = build_parser()
    try:
        args, extra = parser.parse_known_args(argv)
        if extra:                    # report it with the subcommand's usage
            sub = parser.subcommand_parsers.get(getattr(args, "command", None), parser)
            sub.error(f"unrecognized arguments: {' '.join(extra)}")
    except SystemExit as e:          # --help, --version (0) or a bad flag (2)
        return ExitCode(e.code) if isinstance(e.code, int) else ExitCode.BAD_INPUT
    try:
        from ftcbed.fdm import jit  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
        from ftcbed.fdm.cache_home import array_cache_enabled  # lazy: start-up budget (as above)
        try:
            jit.mode()
            array_cache_enabled()
        except ValueError as e:
            raise BadInput(str(e)) from None
        return args.func(args)
    except BadInput as e:
        print_error(e)
        return ExitCode.BAD_INPUT
    except BrokenPipeError:          # `ftcbed list | head`
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return ExitCode.OK
    except OSError as e:
        from ftcbed.outputs.write import OutputError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
        from ftcbed.flight.record import RecordWriteError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
        if isinstance(e, (OutputError, RecordWriteError)):
            print(f"ftcbed: error: {e}", file=sys.stderr)
        else:                            # any other OSError escaping: the output side's
            where = f"{short_path(e.filename)}: " if e.filename else ""
            print(f"ftcbed: error: {where}{e.strerror or e}", file=sys.stderr)
        return ExitCode.OUTPUT


def threading_main() -> bool:
    """Signal handlers can only be installed from the main thread."""
    return threading.current_thread() is threading.main_thread()


if __name__ == "__main__":
    sys.exit(main())
