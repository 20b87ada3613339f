"""`ftcbed plot PATH`: redraw the figures of a stored run, comparison or campaign."""
from __future__ import annotations

from pathlib import Path

from ftcbed.cli.common import (
    BadInput, ExitCode, Formatter, check_out, figure_args, figure_options, figures_available,
    load_record, para, path_flag)
from ftcbed.cli.common import input_path


def register(sub) -> None:
    """Add `plot` to the sub-parsers."""
    pl = sub.add_parser("plot", formatter_class=Formatter,
                        help="redraw figures from stored records (run, compare, campaign)",
                        description=para(
                            "Redraw figures without flying: the fig_* figures of a record.npz "
                            "(or of a run folder), the compare_* overlays of a compare folder "
                            "(its comparison.json and the sub-folders' record.npz), or the "
                            "figures of a campaign folder (campaign.csv)."))
    pl.add_argument("record", metavar="PATH",
                    help="record.npz, or a run, compare or campaign output folder")
    pl.add_argument("--out", metavar="DIR", help="output folder (default: next to the input)")
    figure_args(pl)
    pl.set_defaults(func=cmd_plot)


def _benchmark_result_file() -> str:
    """The file that makes a folder a benchmark result (ftcbed.benchmark.score)."""
    from ftcbed.benchmark.score import RESULT_FILE  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    return RESULT_FILE


def cmd_plot(args) -> ExitCode:
    """PATH is a record.npz (run figures), a run folder (its record.npz), a compare folder
    (comparison.json: compare figures from the sub-folders' records, nothing is flown) or a
    campaign folder (campaign.csv: ftcbed.campaign.figures.plot_campaign)."""
    path = Path(args.record)
    opts = figure_options(args)
    input_path(path)
    if not path.exists():
        raise BadInput(f"{path}: no such file or folder")
    if path.is_dir():
        if (path / "comparison.json").is_file():
            kind = "compare"
        elif (path / "campaign.csv").is_file():
            kind = "campaign"
        elif (path / "record.npz").is_file():
            kind, path = "run", path / "record.npz"
        elif (path / _benchmark_result_file()).is_file():
            raise BadInput(f"{path}: a benchmark result: its figures are drawn by "
                           f"`ftcbed benchmark report {path} --out DIR`")
        elif (path / "benchmark.html").is_file():   # ftcbed.benchmark.report's page
            raise BadInput(f"{path}: a benchmark report (ftcbed benchmark report wrote its "
                           f"figures): redraw it with `ftcbed benchmark report RESULT... --out "
                           f"{path}`")
        else:
            raise BadInput(f"{path}: neither a record.npz nor a run, compare (comparison.json) "
                           f"or campaign (campaign.csv) folder")
    else:
        kind = "run"
    if kind == "campaign":
        out = check_out(Path(path_flag(args.out, "--out") or path))
        from ftcbed.campaign.figures import plot_campaign  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
        from ftcbed.outputs.write import files_into  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
        try:
            with files_into(out) as tmp:
                files = [out / p.name for p in plot_campaign(path, tmp, **opts)]
        except ValueError as e:
            raise BadInput(f"{path}: {e}") from None
        print(f"wrote {len(files)} campaign figures in {out}/: " + ", ".join(p.name for p in files))
        return ExitCode.OK
    if not figures_available(True):
        raise BadInput("plot: ftcbed.outputs.figures is not available")
    if kind == "compare":
        from ftcbed.outputs.figures import load_compare_folder, plot_compare  # lazy: start-up budget: loads matplotlib only when used
        try:
            runs = load_compare_folder(path)
        except ValueError as e:
            raise BadInput(str(e)) from None
        out = check_out(Path(path_flag(args.out, "--out") or path))
        from ftcbed.outputs.write import files_into  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
        with files_into(out) as tmp:
            files = [out / p.name for p in plot_compare(runs, tmp, prefix="compare", **opts)]
        print(f"wrote {len(files)} compare figures of {len(runs)} runs in {out}/: "
              + ", ".join(p.name for p in files))
        return ExitCode.OK
    arrays, meta = load_record(path)
    out = check_out(Path(path_flag(args.out, "--out") or path.parent))
    from ftcbed.outputs.figures import plot_run  # lazy: start-up budget: loads matplotlib only when used
    from ftcbed.outputs.write import files_into  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    with files_into(out) as tmp:     # all figures or none: no partial PNG on a full disk
        files = [out / p.name for p in plot_run(arrays, meta, tmp, **opts)]
    print(f"wrote {len(files)} figures in {out}/: " + ", ".join(p.name for p in files))
    return ExitCode.OK
