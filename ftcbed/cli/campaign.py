"""`ftcbed campaign FILE`: fly a sweep into a resumable run store (docs/campaigns.md)."""
from __future__ import annotations

import importlib.util
import math
import os
import signal
import sys
from pathlib import Path

from ftcbed.cli.common import (
    BadInput, ExitCode, Formatter, SET_HELP, check_cost, check_out, matrix_args, para, path_flag,
    plan_kernels, prepare)
from ftcbed.resources import scenario_file


def register(sub) -> None:
    """Add `campaign` to the sub-parsers."""
    cp = sub.add_parser(
        "campaign", formatter_class=Formatter,
        help="fly a sweep: axes x seeds x plants x controllers, resumable, in parallel",
        description=para("Fly a campaign: a campaign file (docs/campaigns.md), or a scenario "
                    "with --seeds and --axis flags. Every run is keyed by a content hash and "
                    "stored in OUT/runs/<run_id>/ as it finishes; runs already in the store are "
                    "not flown again (--redo flies them again), so after Ctrl-C, SIGTERM or a crash "
                    "the same command flies only what is missing. Writes OUT/campaign.csv "
                    "(one row per run; .parquet with pyarrow), OUT/campaign_summary.csv "
                    "(survival with a Wilson interval, statistics and bootstrap intervals per "
                    "group) and OUT/campaign.json."),
        epilog=para("exit: 0 all runs completed, 1 a run was terminated or failed, 2 bad input "
               "(nothing flown), 130 / 143 stopped by SIGINT / SIGTERM (tables written for "
               "what finished)"))
    cp.add_argument("scenario", metavar="FILE", nargs="?",
                    help="campaign file, or a scenario YAML file")
    cp.add_argument("--verify", metavar="DIR", help="check the run store in DIR without "
                    "flying (exit 0 sound, 1 damaged runs, 2 not a store)")
    cp.add_argument("--seeds", metavar="LIST",
                    help="e.g. 1-10 or 1,2,5: required with a scenario FILE; with a "
                         "campaign file, replaces its seeds:")
    cp.add_argument("--set", action="append", metavar="KEY=VALUE", help=SET_HELP)
    cp.add_argument("--axis", action="append", metavar="KEY=VALUES",
                    help="sweep a scenario key: KEY=0.2,0.5,1.0 | KEY=lin(start,stop,num) | "
                         "KEY=log(start,stop,num) | KEY=uniform(low,high) | "
                         "KEY=loguniform(low,high) (repeatable; replaces the file's axes)")
    cp.add_argument("--zip", action="store_true",
                    help="zip the grid axes (equal lengths) instead of their product")
    cp.add_argument("--sample", choices=("random", "lhs"),
                    help="draw the uniform/loguniform axes: random or Latin hypercube")
    cp.add_argument("--samples", type=int, default=10, metavar="N", help="points drawn (default 10)")
    cp.add_argument("--sample-seed", type=int, default=0, metavar="S",
                    help="seed of the sampled points (default 0)")
    cp.add_argument("--out", metavar="DIR", help="output folder and run store "
                                                 "(default out/<file name>)")
    matrix_args(cp, plants_default=None)
    cp.add_argument("--executor", choices=("local", "dask"), default="local",
                    help="local processes (default) or Dask distributed")
    cp.add_argument("--scheduler", metavar="ADDR",
                    help="Dask scheduler, e.g. tcp://10.0.0.5:8786 (default: a LocalCluster)")
    cp.add_argument("--jobs", type=int, default=None, metavar="N",
                    help="runs in parallel (default: the number of cores; Dask: LocalCluster "
                         "workers)")
    cp.add_argument("--timeout-s", type=float, metavar="S",
                    help="per-run wall-clock limit: a run past it is recorded as 'timeout'")
    cp.add_argument("--redo", action="store_true",
                    help="fly every run again, also those already in the store")
    cp.add_argument("--force", action="store_true",
                    help="--redo, and go past the run-size limits (a campaign's --force "
                         "redoes: nothing is taken from the store)")
    cp.add_argument("--no-batch", action="store_true",
                    help="fly every run in its own worker (default: the batchable ideal runs "
                         "fly a group per worker through the batched model, the same records; "
                         "docs/campaigns.md)")
    cp.add_argument("--figures", action="store_true", help="also write each run's figures")
    cp.add_argument("--tlog", action="store_true", help="also write each run's telemetry.tlog")
    cp.add_argument("--progress", action="store_true",
                    help="show the progress line even when stderr is not a terminal")
    cp.set_defaults(func=cmd_campaign)


def _seeds(text: str) -> tuple[int, ...]:
    """'1-10' or '1,4,7' or '3' -> seeds (each in [0, 2^32)); ranges are counted before
    any list is built (ftcbed.campaign.sweep.parse_seeds)."""
    from ftcbed.campaign.sweep import parse_seeds  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    try:
        return parse_seeds(text)
    except ValueError as e:
        raise BadInput(f"--seeds {text!r}: {e}") from None


def _campaign_from_args(args):
    """The Campaign of `ftcbed campaign` (a campaign file, or a scenario and flags)."""
    from ftcbed.scenario.config import ConfigError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.campaign.sweep import (MAX_RUNS, Sample, check_flag_combination, expand,
                                       campaign_overrides, is_campaign_file, load_campaign,
                                       parse_axis_flag)  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    seeds = _seeds(args.seeds) if args.seeds is not None else None
    plants = tuple(s.strip() for s in args.plants.split(",")) if args.plants else None
    ctrls = tuple(s.strip() for s in args.controllers.split(",")) if args.controllers else None
    for flag, items in (("--plants", plants), ("--controllers", ctrls)):
        if items is not None and (not all(items) or len(set(items)) != len(items)):
            raise BadInput(f"{flag}: expected distinct comma-separated names")
    if args.timeout_s is not None and not (args.timeout_s > 0 and math.isfinite(args.timeout_s)):
        raise BadInput(f"--timeout-s {args.timeout_s}: must be a number > 0")
    quiet = []
    if not args.tlog:
        quiet.append("outputs.telemetry.enabled=false")
    quiet.append(f"outputs.figures={'true' if args.figures else 'false'}")
    try:
        axes = tuple(parse_axis_flag(a) for a in args.axis or ()) or None
        sample = None
        if args.sample is not None:
            sample = Sample(args.sample, args.samples, args.sample_seed)
        combine = "zip" if args.zip else None
        args.scenario = str(scenario_file(args.scenario))   # a bare name: the packaged one
        if not Path(args.scenario).is_file():
            raise BadInput(f"{args.scenario}: no such file")
        if is_campaign_file(args.scenario):
            over = campaign_overrides(args.scenario, args.set)
            camp = load_campaign(args.scenario, seeds=seeds, plants=plants, controllers=ctrls,
                                 axes=axes, combine=combine, sample=sample,
                                 timeout_s=args.timeout_s, overrides=over, quiet=tuple(quiet),
                                 max_runs=None if args.force else MAX_RUNS)
        else:
            if axes:
                check_flag_combination(axes, combine or "product", sample)
            elif sample is not None:
                raise BadInput("--sample: no --axis is sampled (uniform(...) or loguniform(...))")
            if seeds is None:
                raise BadInput("--seeds: required with a scenario file (a campaign file may "
                               "give seeds:)")
            plants = plants or ("jsbsim", "ideal")
            camp = expand(args.scenario, overrides=tuple(quiet) + tuple(args.set or ()),
                          axes=axes or (), combine=combine or "product", sample=sample,
                          seeds=seeds, plants=plants or (), controllers=ctrls or (),
                          timeout_s=args.timeout_s, source="flags",
                          max_runs=None if args.force else MAX_RUNS)
    except ConfigError as e:
        raise BadInput(str(e)) from None
    except ValueError as e:
        raise BadInput(f"campaign: {e}") from None
    return camp


def check_flyable(camp) -> None:
    """BadInput (one line) when the plant of every run refuses it (a fault target or a
    law's command axis it does not have: ftcbed.campaign.orchestrate.plant_refusals)."""
    from ftcbed.campaign.orchestrate import plant_refusals  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    refused = plant_refusals(camp.specs)
    if camp.specs and len(refused) == len(camp.specs):
        first = camp.specs[0]
        raise BadInput(f"{camp.source}: no run can fly: the plant refuses each of the "
                       f"{len(camp.specs)} runs, e.g. run {first.index} (plant {first.plant}): "
                       f"{refused[first.index]}")


def cmd_campaign(args) -> ExitCode:
    from ftcbed.campaign.orchestrate import format_campaign, run_campaign  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.campaign.store import StoreBusy, code_version  # lazy: start-up budget: `ftcbed --help` imports this module, not this import

    from ftcbed.cli import campaign_store  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    if args.verify is not None:
        return ExitCode(campaign_store.verify(args.verify))
    if args.scenario is None:
        raise BadInput("campaign: give a campaign or scenario FILE (or --verify DIR)")
    out = Path(path_flag(args.out, "--out")) if args.out is not None \
        else Path("out") / Path(args.scenario).stem
    why = campaign_store.check_campaign_out(out)
    if why:
        raise BadInput(f"--out {why}")
    camp = _campaign_from_args(args)
    if args.jobs is not None and args.jobs < 1:
        raise BadInput("--jobs: must be >= 1")
    if args.scheduler and args.executor != "dask":
        raise BadInput("--scheduler needs --executor dask")
    if args.executor == "dask":
        if importlib.util.find_spec("distributed") is None:
            raise BadInput("--executor dask: the Dask extra is not installed "
                           "(pip install 'ftcbed[dask]')")
        if args.scheduler:               # reached before anything is written, or exit 2
            from ftcbed.campaign.executor import SchedulerUnreachable, check_scheduler  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
            try:
                check_scheduler(args.scheduler)
            except SchedulerUnreachable as e:
                raise BadInput(str(e)) from None
    if not camp.specs:
        raise BadInput("campaign: no runs")
    # the first run's wind field and every controller are built before anything flies
    from ftcbed.campaign.sweep import scenario_from_spec  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    first = scenario_from_spec(camp.specs[0])
    jobs = args.jobs or os.cpu_count() or 1
    est = check_cost(first, camp.source, args.force, runs=min(jobs, len(camp.specs)))
    # before any controller is built (building one loads the kernels); local workers
    # inherit the choice (fork)
    plan_kernels(est, len(camp.specs))
    prepare(first, camp.controllers, source=camp.source)
    check_flyable(camp)
    check_out(out)
    n_pts = len(camp.points)
    print(f"campaign: {len(camp.specs)} runs ({n_pts} point{'s' if n_pts != 1 else ''} x "
          f"{len(camp.seeds)} seeds x {len(camp.plants)} plants x {len(camp.controllers)} "
          f"controllers) into {out}/, executor {args.executor}"
          + (f" {args.scheduler}" if args.scheduler else f", {jobs} jobs")
          + f", code {code_version()['sources_sha256'][:12]}", file=sys.stderr)
    state = {"sig": None}

    def on_signal(signum, frame):        # only a flag: the executor polls it
        if state["sig"] is None:
            state["sig"] = signum
    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        res = run_campaign(camp, out, executor=args.executor, jobs=jobs, scheduler=args.scheduler,
                           timeout_s=args.timeout_s, force=args.redo or args.force,
                           progress=args.progress or sys.stderr.isatty(),
                           stop=lambda: state["sig"] is not None, batch=not args.no_batch)
    except StoreBusy as e:
        raise BadInput(str(e)) from None
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    print(format_campaign(camp, res.groups))
    for p in res.paths:                  # which path each group of runs took
        print(f"ftcbed: {p['path']}: {p['runs']} run{'s' if p['runs'] != 1 else ''}"
              + (f" ({p['why']})" if p["why"] else ""), file=sys.stderr)
    if campaign_store.damaged_line(res.damaged):
        print(f"ftcbed: note: {campaign_store.damaged_line(res.damaged)}", file=sys.stderr)
    print(f"{res.n_skipped} runs were in the store, {res.n_flown} flown now "
          f"({res.n_failed} failed); tables in {out}/: campaign.csv, campaign_summary.csv, "
          f"campaign.json" + (", campaign.parquet" if "campaign.parquet" in res.doc.get("files", ())
                              else ""))
    if state["sig"] is not None:
        name = signal.Signals(state["sig"]).name
        print(f"ftcbed: campaign stopped by {name}: {res.n_with_result} of {len(camp.specs)} runs "
              "have a result; the same command flies only the rest", file=sys.stderr)
        return ExitCode(128 + state["sig"])
    ok = all(r["status"] == "completed" for r in res.rows)
    return ExitCode.OK if ok else ExitCode.TERMINATED
