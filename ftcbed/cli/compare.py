"""`ftcbed compare SCENARIO`: fly several plants / controllers in the same wind."""
from __future__ import annotations

import json
import os
import shutil
import sys
import time
from pathlib import Path

from ftcbed.cli.common import (
    BadInput, ExitCode, FORCE_HELP, Formatter, Progress, check_cost, check_out_folder, controller_names,
    fig_patterns, figure_args, figure_options, figures_available, json_default, load, matrix_args,
    note_stale, para, path_flag, plan_kernels, plant_names, prepare, scenario_args)


def register(sub) -> None:
    """Add `compare` to the sub-parsers."""
    c = sub.add_parser(
        "compare", formatter_class=Formatter,
        help="fly one scenario on several plants/controllers in the same wind",
        description=para("Fly the scenario once per (plant, controller) pair, all in the same "
                    "wind realisation, and write OUT/comparison.json (metrics side by side, "
                    "per-signal max and RMS differences on a common time grid), "
                    "OUT/<plant>-<controller>/ (the usual run outputs) and OUT/compare_*.png "
                    "overlays; print a table."),
        epilog=para("exit: 0 all runs completed, 1 a run was terminated, 2 bad input "
               "(nothing written)"))
    scenario_args(c)
    c.add_argument("--out", required=True, metavar="DIR", help="output folder")
    matrix_args(c)
    c.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="fly the runs in N parallel processes through the campaign run store "
                        "(OUT/runs/, linked as OUT/<plant>-<controller>), each written as it "
                        "completes (default: one after the other in this process)")
    c.add_argument("--no-figures", action="store_true", help="skip the figures")
    figure_args(c)
    c.add_argument("--force", action="store_true", help=FORCE_HELP)
    c.add_argument("--progress", action="store_true",
                   help="show the progress line at once, even when stderr is not a terminal")
    c.set_defaults(func=cmd_compare)


def cmd_compare(args) -> ExitCode:
    from ftcbed.fdm.plant import PlantError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.flight.compare import fly_all, format_comparison  # lazy: start-up budget: loads jsbsim only when used
    from ftcbed.outputs.write import write_run_outputs  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.registry import RegistryError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import

    scenario = load(args.scenario, args.set, args.seed)
    plants = plant_names(args.plants)
    controllers = controller_names(args.controllers, scenario)
    if len(plants) * len(controllers) < 2:
        raise BadInput("compare needs at least two runs: give two plants (--plants "
                       "jsbsim,ideal) or two controllers (--controllers a,b)")
    n_runs = len(plants) * len(controllers)
    plan_kernels(check_cost(scenario, args.scenario, args.force, runs=n_runs), n_runs)
    out = check_out_folder(Path(path_flag(args.out, "--out")), "comparison")
    wind, _ = prepare(scenario, controllers, source=args.scenario)
    from ftcbed.flight.assemble import plant_notes  # lazy: start-up budget: loads jsbsim only when used
    from ftcbed.plants import PLANTS  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    for p in plants:
        try:
            caps = PLANTS.get(p).capabilities
        except RegistryError as e:
            raise BadInput(f"--plants: {p}: {e}") from None
        for note in plant_notes(scenario, caps, p):
            print(f"ftcbed: note: {note}", file=sys.stderr)
    figures = figures_available(not args.no_figures and scenario.outputs.figures)
    # the figure flags are checked where figures are drawn: matplotlib only then
    fig_opts = figure_options(args) if figures else {}
    if args.jobs is not None and args.jobs < 1:
        raise BadInput("--jobs: must be >= 1")
    t_write = time.time()
    if args.jobs is not None and args.jobs > 1:
        # through the campaign executor and store: each run written as it completes
        from ftcbed.flight.compare import fly_all_parallel  # lazy: start-up budget: loads jsbsim only when used
        from ftcbed.campaign.store import StoreBusy  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
        t0 = time.perf_counter()

        def said(label, status):
            print(f"  {label}: {status} ({time.perf_counter() - t0:.1f} s)", file=sys.stderr)
        # what this command makes: the folder (and its missing parents), or an empty one's contents
        made = (_first_missing(out), False) if not out.exists() else \
            None if any(out.iterdir()) else (out, True)
        try:
            runs = fly_all_parallel(scenario, plants, controllers, out, jobs=args.jobs,
                                    on_run=said)
        except KeyboardInterrupt as e:
            return _interrupted_parallel(out, made, e)
        except StoreBusy as e:
            raise BadInput(str(e)) from None
        except (RuntimeError, PlantError, RegistryError) as e:
            raise BadInput(f"{args.scenario}: {e}") from None
        if figures:
            from ftcbed.outputs.figures import plot_run  # lazy: start-up budget: loads matplotlib only when used
            for r in runs:
                r.files = list(r.files) + plot_run(r.result.arrays, r.result.meta,
                                                   out / r.label, **fig_opts)
    else:
        prog = Progress(args.progress)
        try:
            runs = fly_all(scenario, plants, controllers, wind_field=wind,
                           envelope=scenario.envelope.to_envelope(), progress=prog.callback)
        except (PlantError, RegistryError) as e:
            raise BadInput(f"{args.scenario}: {e}") from None
        finally:
            prog.clear()
    if args.jobs is None or args.jobs <= 1:
        # every run flew: now write, as a unit (a temporary folder swapped in for --out)
        from ftcbed.outputs.write import OutputError, output_folder  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
        try:
            with output_folder(out) as tmp:
                for r in runs:
                    written = write_run_outputs(tmp / r.label, r.scenario, r.result,
                                                figures=figures, figure_options=fig_opts)
                    r.metrics, r.folder, r.files = written["metrics"], r.label, written["files"]
                doc, files = _write_comparison(tmp, scenario, runs, figures, fig_opts)
        except OSError as e:
            why = e.strerror or str(e) or type(e).__name__
            raise OutputError(f"could not write the outputs to {out}/: {why} (nothing was "
                              "changed there)") from None
    else:
        doc, files = _write_comparison(out, scenario, runs, figures, fig_opts)
        note_stale(out, t_write, fig_patterns(fig_opts, "compare_"))
        _remove_stale_runs(out, {r.label for r in runs})
    print(format_comparison(doc))
    print(f"outputs in {out}/: comparison.json, " + ", ".join(
        [r.label + "/" for r in runs] + sorted(p.name for p in files)))
    cut = [r for r in runs if r.result.meta.partial]
    if cut:
        by = cut[0].result.meta.interrupted_by or "SIGINT"
        print(f"ftcbed: interrupted ({by}) during {cut[0].label}: the runs that flew are in "
              f"{out}/ ({cut[0].label} marked partial); the others were not flown",
              file=sys.stderr)
        return ExitCode.SIGTERM if by == "SIGTERM" else ExitCode.SIGINT
    return ExitCode.OK if all(r.result.exit_status.ok for r in runs) else ExitCode.TERMINATED


def _first_missing(path: Path) -> Path:
    """The outermost of `path` and its parents that does not exist (what creating `path`
    makes)."""
    path = Path(os.path.abspath(path))
    while not path.parent.exists():
        path = path.parent
    return path


def _interrupted_parallel(out: Path, made: tuple[Path, bool] | None,
                          e: KeyboardInterrupt) -> ExitCode:
    """compare --jobs stopped by a signal while flying: what this command made is removed
    again (`made`: (the outermost folder it created, False), or (`out`, True) when that was
    an empty folder, then emptied); an earlier comparison's folder keeps the runs that
    finished (runs/, reused by the next compare) and loses the temporaries of those that
    did not. One line on stderr; the exit code."""
    import signal  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    by = "SIGTERM" if getattr(e, "signum", None) == signal.SIGTERM else "SIGINT"
    if made is not None:
        folder, was_empty = made
        if was_empty:                    # left empty, as it was
            for p in folder.iterdir():
                shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()
        else:
            shutil.rmtree(folder, ignore_errors=True)
        what = f"nothing was written ({out}/ is as it was before)"
    else:
        from ftcbed.campaign.store import Store, StoreBusy  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
        store = Store(out)
        try:                             # the workers are gone: their temporaries go too
            store.lock()
            store.unlock()
        except StoreBusy:                # another command has taken the store since
            pass
        what = (f"{out}/ is the earlier comparison, with any run that finished now added "
                "to runs/ (the same command reuses it)")
    print(f"\nftcbed: interrupted ({by}): {what}", file=sys.stderr)
    return ExitCode.SIGTERM if by == "SIGTERM" else ExitCode.SIGINT


def _write_comparison(folder: Path, scenario, runs, figures: bool, fig_opts: dict):
    """comparison.json and the compare_* figures of `runs` into `folder`: (doc, files)."""
    from ftcbed.flight.compare import comparison_document  # lazy: start-up budget: loads jsbsim only when used
    doc = comparison_document(scenario, runs)
    files = []
    if figures:
        from ftcbed.outputs.figures import plot_compare  # lazy: start-up budget: loads matplotlib only when used
        files = plot_compare([(r.label, r.result.arrays, r.result.meta) for r in runs], folder,
                             prefix="compare", **fig_opts)
        doc["figures"] = [p.name for p in files]
    (folder / "comparison.json").write_text(json.dumps(doc, indent=2, default=json_default)
                                            + "\n")
    return doc, files


def _remove_stale_runs(out: Path, labels: set) -> None:
    """Remove run folders an earlier compare left in `out` that this one did not write (so
    the folder never mixes two comparisons); only folders holding nothing but run outputs."""
    from ftcbed.outputs.write import MARKER, foreign_entries  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    for p in out.iterdir():
        if p.is_dir() and not p.is_symlink() and p.name not in labels and \
                p.name not in ("runs", "failures") and (p / MARKER).exists() and \
                not foreign_entries(p):
            shutil.rmtree(p, ignore_errors=True)
            print(f"ftcbed: note: removed {p}/, a run of an earlier comparison", file=sys.stderr)
