"""`ftcbed run SCENARIO`: fly one scenario through `ftcbed.fly` and write its outputs."""
from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import cast

from ftcbed.cli.common import (
    BadInput, ExitCode, FORCE_HELP, Formatter, Progress, check_cost, check_out_folder, check_plant,
    figure_args,
    figure_options, figures_available, load, para, path_flag, plan_kernels, plant_names, prepare,
    scenario_args, FlagSet)


def register(sub) -> None:
    """Add `run` to the sub-parsers."""
    r = sub.add_parser(
        "run", formatter_class=Formatter,
        help="fly one scenario; write record, metrics, figures, .tlog",
        description=para("Fly one scenario and write OUT/record.npz, metrics.json, "
                    "scenario.yaml (the resolved scenario), telemetry.tlog and fig_*.png; "
                    "print a metrics table."),
        epilog=para("exit: 0 completed, 1 flight terminated (outputs written up to the end), "
               "2 bad input (nothing written)"))
    scenario_args(r)
    r.add_argument("--plant", metavar="NAME",
                   help="plant: jsbsim, ideal or a plug-in module:Class (default: the "
                        "scenario's plant.name)")
    r.add_argument("--controller", metavar="NAME",
                   help="controller: proposed, fractional, pid or a plug-in module:Class "
                        "(same as --set controller.name=NAME)")
    r.add_argument("--out", metavar="DIR", help="output folder (default out/<name>-<plant>)")
    r.add_argument("--mavlink", metavar="URL",
                   help="also stream live MAVLink during the run, e.g. udpout:127.0.0.1:14550")
    r.add_argument("--speedup", type=float, metavar="X",
                   help="pace of the live stream: X times real time (default 1)")
    r.add_argument("--telemetry-rate", type=float, metavar="HZ",
                   help="NAMED_VALUE_FLOAT rate in the .tlog and live stream, 0 = none "
                        "(= --set outputs.telemetry.named_value_rate_hz=HZ; default 10)")
    r.add_argument("--no-figures", action="store_true", help="skip the figures")
    figure_args(r)
    r.add_argument("--force", action="store_true", help=FORCE_HELP)
    r.add_argument("--progress", action="store_true",
                   help="show the progress line at once, even when stderr is not a terminal")
    r.set_defaults(func=cmd_run)


SPEEDUP_MIN, SPEEDUP_MAX = 0.01, 1e6   # --speedup: 100 x slower .. as fast as it goes


def _sets(args) -> tuple[str, ...]:
    """--set overrides plus --controller NAME: that law with its own defaults, i.e.
    controller.name=NAME and the file's plug-in params dropped (unless --set gives some)."""
    sets = tuple(args.set or ())
    if getattr(args, "controller", None):
        sets += (FlagSet(f"controller.name={args.controller}", "--controller"),)
        if not any(a.split("=", 1)[0].strip().startswith("controller.params") for a in sets):
            sets += ("controller.params=null",)
    return sets


def _telemetry_rate_sets(args) -> tuple[str, ...]:
    """_sets(args) plus --telemetry-rate HZ as outputs.telemetry.named_value_rate_hz."""
    sets = _sets(args)
    rate = getattr(args, "telemetry_rate", None)
    if rate is None:
        return sets
    from ftcbed.outputs.telemetry import TelemetryConfig  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    try:
        TelemetryConfig(named_value_rate_hz=rate)
    except ValueError as e:
        raise BadInput(f"--telemetry-rate {rate:g}: {e}") from None
    return sets + (f"outputs.telemetry.named_value_rate_hz={rate!r}",)


def cmd_run(args) -> ExitCode:
    """Check everything that can be bad input, then fly through `ftcbed.fly` (which writes
    the outputs) and print the metrics table."""
    from ftcbed.fdm.plant import PlantError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.flight.fly import fly  # lazy: start-up budget: loads jsbsim only when used
    from ftcbed.outputs.summary import format_summary  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.registry import RegistryError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import

    scenario = load(args.scenario, _telemetry_rate_sets(args), args.seed)
    plan_kernels(check_cost(scenario, args.scenario, args.force))
    plant = args.plant or scenario.plant.name
    if args.plant:
        plant_names(args.plant, flag="--plant")
    check_plant(scenario, plant, args.scenario, _telemetry_rate_sets(args), args.seed,
                flag=f"--plant {args.plant}" if args.plant else None)
    out = Path(path_flag(args.out, "--out")) if args.out is not None \
        else Path("out") / f"{scenario.name}-{plant}"
    _check_run_out(out)
    if args.speedup is not None and not (SPEEDUP_MIN <= args.speedup <= SPEEDUP_MAX):
        raise BadInput(f"--speedup {args.speedup:g}: must be in [{SPEEDUP_MIN:g}, "
                       f"{SPEEDUP_MAX:g}] (times real time)")
    if args.speedup is not None and not args.mavlink:
        raise BadInput("--speedup paces the live MAVLink stream: it needs --mavlink URL")
    wind, _ = prepare(scenario, source=args.scenario)
    figures = figures_available(not args.no_figures and scenario.outputs.figures)
    # the figure flags are checked where figures are drawn: matplotlib only then
    fig_opts = figure_options(args) if figures else {}
    spool = _spool_dir(out)   # recorded to disk beside the output folder (RAM holds a block)
    live = None
    if args.mavlink:
        from ftcbed.outputs.telemetry import LiveMavlinkSink  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
        from ftcbed.registry import CONTROLLERS  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
        try:
            live = LiveMavlinkSink(args.mavlink, scenario.outputs.telemetry, args.speedup or 1.0,
                                   fault_events=scenario.faults,
                                   reports=CONTROLLERS.get(scenario.controller.name).diagnostics)
        except RegistryError as e:
            raise BadInput(f"{args.scenario}: {e}") from None
        except (ValueError, OSError) as e:
            raise BadInput(f"--mavlink {args.mavlink}: {e}") from None
    prog = Progress(args.progress)
    try:
        result = fly(scenario, plant=plant, wind_field=wind,
                     sinks=(live.send_tick,) if live is not None else (),
                     progress=prog.callback(), spool_dir=spool,
                     notes=lambda note: print(f"ftcbed: note: {note}", file=sys.stderr),
                     out=out, figures=figures, figure_options=fig_opts)
    except (PlantError, RegistryError) as e:
        if live is not None:
            live.close()
        raise BadInput(f"{args.scenario}: plant {plant}: {e}") from None
    finally:
        prog.clear()
    if live is not None:  # the ground station sees the exit, as in the .tlog
        live.close(result.exit_status.value, result.meta.exit_time_s)
    written = cast(dict, result.outputs)   # fly(out=...) wrote them (or raised)
    if result.meta.error:
        print(f"ftcbed: error: {result.meta.error}", file=sys.stderr)
    from ftcbed.fdm.jsbsim.aircraft import record_elevator_note  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    print(format_summary(written["metrics"], scenario.name, plant, scenario.duration_s,
                         record_elevator_note(result.meta)))
    print(f"outputs in {out}/: " + ", ".join(sorted(p.name for p in written["files"])
                                              + (["PARTIAL"] if result.meta.partial else [])))
    if result.meta.partial:
        return _interrupted_exit(result, out)
    return ExitCode.OK if result.exit_status.ok else ExitCode.TERMINATED


def _interrupted_exit(result, out) -> ExitCode:
    by = result.meta.interrupted_by or "SIGINT"
    print(f"ftcbed: interrupted ({by}) at t = {result.meta.exit_time_s:g} s: the outputs of "
          f"what flew are in {out}/ (marked partial: {out}/PARTIAL)", file=sys.stderr)
    return ExitCode.SIGTERM if by == "SIGTERM" else ExitCode.SIGINT


def _check_run_out(path: Path, flag: str = "--out") -> Path:
    """A run's output folder: writable, and new, empty or a run folder (it is replaced as a
    unit)."""
    return check_out_folder(path, "run", flag)


def _spool_dir(out: Path) -> Path:
    """Where a run with output folder `out` records its flight: the folder `out` will be
    written into (created; the same file system). OutputError if it cannot be created."""
    from ftcbed.outputs.write import OutputError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    parent = Path(os.path.abspath(out)).parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"could not write the outputs to {out}/: {e.strerror}") from None
    return parent
