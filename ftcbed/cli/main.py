"""Command-line interface: `ftcbed run | compare | campaign | validate | plot | list | export`.

Exit codes: 0 completed, 1 flight terminated (diverged, ground impact, stall,
overspeed: the outputs are still written), 2 bad input (a bad scenario, a bad --set,
a bad flag, an unusable output path). Bad input is detected before anything is
written, so it never writes into or over an output folder. Errors are one line each,
'ftcbed: error: file:line: key: what is wrong' (every error of a scenario file at once),
never a traceback. A run past the cost limits (record memory, plant steps: see
ftcbed.scenario.schema.run_estimate) is bad input unless --force. Documented in docs/cli.md.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

EXIT_OK, EXIT_TERMINATED, EXIT_BAD_INPUT, EXIT_OUTPUT = 0, 1, 2, 3
EXIT_SIGINT, EXIT_SIGTERM = 130, 143
SPEEDUP_MIN, SPEEDUP_MAX = 0.01, 1e6   # --speedup: 100 x slower .. as fast as it goes


class BadInput(Exception):
    """A user mistake: printed as 'ftcbed: error: ...' with exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse exits 2 already; keep its format short
        self.print_usage(sys.stderr)
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


class _Formatter(argparse.RawDescriptionHelpFormatter):
    def __init__(self, prog):
        super().__init__(prog, max_help_position=30)


def _para(text: str) -> str:
    import textwrap
    return textwrap.fill(" ".join(text.split()), 79)


def _scenario_dir() -> Path:
    here = Path("scenarios")
    if here.is_dir():
        return here
    from ftcbed.resources import scenarios_dir
    return scenarios_dir()


# ------------------------------------------------------------------ checks before writing

def _load(path, sets=(), seed=None):
    """The scenario, or BadInput holding every error of the file (one per line)."""
    from ftcbed.scenario.config import ConfigError
    from ftcbed.scenario.schema import load_scenario
    try:
        return load_scenario(path, tuple(sets or ()), seed=seed)
    except ConfigError as e:
        text = str(e)
        for s in sets or ():             # an override a flag made: the error names the flag
            if isinstance(s, _FlagSet):
                text = text.replace(f"--set: {s.partition('=')[0]}: ", f"{s.flag}: ")
        raise BadInput(text) from None


class _FlagSet(str):
    """A --set override that a flag (`flag`, e.g. --controller) stands for."""

    def __new__(cls, text: str, flag: str):
        obj = super().__new__(cls, text)
        obj.flag = flag
        return obj


def _check_cost(scenario, source, force: bool, runs: int = 1):
    """The run's estimate (ftcbed.scenario.schema.run_estimate); BadInput, one line with the
    estimate, past MAX_RECORD_BYTES (the records of `runs` runs held at once) or
    MAX_PLANT_STEPS, unless --force."""
    from ftcbed.scenario.schema import run_estimate
    est = run_estimate(scenario)
    over = est.beyond_limits(runs)
    if over and not force:
        raise BadInput(f"{source}: too large a run: {'; '.join(over)} (estimate: {est.text()}); "
                       "lower duration_s, control_rate_hz or sim_rate_hz, or pass --force")
    return est


def _plan_kernels(est, runs: int = 1) -> None:
    """Tell ftcbed.fdm.jit how many control ticks this command flies (FTCBED_JIT=auto compiles the
    kernels only when that pays for Numba's start-up; the numbers are the same either way)."""
    from ftcbed.fdm import jit
    jit.plan(runs * est.rows)
    if jit.enabled() and jit.cache_is_cold():
        print(f"ftcbed: compiling the kernels for this source tree (once: 5-12 s of CPU; "
              f"cached in {jit.cache_folder()})", file=sys.stderr)


def _print_error(e: Exception) -> None:
    for line in str(e).splitlines() or [""]:
        print(f"ftcbed: error: {line}", file=sys.stderr)


def _path_flag(value, flag: str):
    """An optional path flag: None stays None, an empty or blank one is BadInput."""
    if value is not None and not str(value).strip():
        raise BadInput(f"{flag} {value!r}: empty path")
    return value


def _prepare(scenario, controllers=None, source=None):
    """Everything a run needs that can fail on bad input, built before any output is
    written: the wind field and the controllers. Returns (wind_field, {name: controller})."""
    from ftcbed.flight.assemble import scenario_wind_field
    try:
        wf = scenario_wind_field(scenario)
    except ValueError as e:
        raise BadInput(f"{source or scenario.name}: {e}") from None
    return wf, _prepare_controllers(scenario, controllers or (scenario.controller.name,), source)


def _prepare_controllers(scenario, names, source=None) -> dict:
    """Build each controller once (as the flight will), so that a law that cannot be built,
    does not meet the protocol or was built for another period is exit 2 before flying."""
    from ftcbed.fdm.plant import PlantError
    from ftcbed.flight.assemble import controller_for
    from ftcbed.registry import RegistryError
    ctrls = {}
    for name in names:
        try:
            ctrls[name] = controller_for(scenario, name)
        except (ValueError, PlantError, RuntimeError, RegistryError) as e:
            raise BadInput(f"{source or scenario.name}: controller {name}: {e}") from None
    return ctrls


def _names(text: str | None, registry, flag: str, default: tuple) -> tuple[str, ...]:
    """A comma-separated list of registry names or 'module:Class' plug-ins."""
    if not text:
        return default
    items = tuple(s.strip() for s in text.split(","))
    if not items or any(not s for s in items):
        raise BadInput(f"{flag} {text!r}: expected a comma-separated list, e.g. "
                       f"{','.join(registry.builtin_names()[:2])}")
    for s in items:
        if not registry.is_known_form(s) and s not in registry.names():
            raise BadInput(f"{flag}: unknown {s!r} (choose from "
                           f"{', '.join(registry.names())}, or a plug-in module:Class)")
    dup = [s for s in items if items.count(s) > 1]
    if dup:
        raise BadInput(f"{flag}: {dup[0]!r} given twice")
    return items


def _plant_names(text, default=("jsbsim", "ideal"), flag="--plants"):
    from ftcbed.plants import PLANTS
    return _names(text, PLANTS, flag, default)


def _controller_names(text, scenario):
    from ftcbed.controllers import CONTROLLERS
    return _names(text, CONTROLLERS, "--controllers", (scenario.controller.name,))


def _interrupted_exit(result, out) -> int:
    by = result.meta.interrupted_by or "SIGINT"
    print(f"ftcbed: interrupted ({by}) at t = {result.meta.exit_time_s:g} s: the outputs of "
          f"what flew are in {out}/ (marked partial: {out}/PARTIAL)", file=sys.stderr)
    return EXIT_SIGTERM if by == "SIGTERM" else EXIT_SIGINT


def _check_run_out(path: Path, flag: str = "--out") -> Path:
    """A run's output folder: writable, and new, empty or an ftcbed output folder (it is
    replaced as a unit)."""
    from ftcbed.outputs.write import ensure_replaceable
    path = _check_out(path, flag)
    try:
        ensure_replaceable(path)
    except ValueError as e:
        raise BadInput(f"{flag} {e}") from None
    return path


def _check_out(path: Path, flag: str = "--out") -> Path:
    """The output folder must be a folder we can write (existing or creatable); a path the
    system refuses (name too long, ...) is OutputError (exit 3) before anything flies."""
    path = Path(path)
    try:
        return _check_out_path(path, flag)
    except OSError as e:
        from ftcbed.outputs.write import OutputError
        if isinstance(e, OutputError):
            raise
        raise OutputError(f"{flag} {_short_path(path)}: {e.strerror or e}") from None


def _short_path(path) -> str:
    """A path for a one-line message (a name over the system's limit is cut)."""
    text = str(path)
    return text if len(text) <= 120 else text[:60] + "..." + text[-40:]


def _check_out_path(path: Path, flag: str) -> Path:
    if len(path.name.encode()) > 255 or len(os.fsencode(os.path.abspath(path))) >= 4096:
        import errno
        raise OSError(errno.ENAMETOOLONG, os.strerror(errno.ENAMETOOLONG), str(path))
    if path.exists():
        if not path.is_dir():
            raise BadInput(f"{flag} {path}: exists and is not a folder")
        if not os.access(path, os.W_OK | os.X_OK):
            raise BadInput(f"{flag} {path}: folder is not writable")
        return path
    anc = path.parent
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    if not anc.is_dir():
        raise BadInput(f"{flag} {path}: {anc} is a file, not a folder")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise BadInput(f"{flag} {path}: cannot create it ({anc} is not writable)")
    return path


def _check_file_out(path: Path, flag: str) -> Path:
    """An output file: never a folder, a device, a FIFO or a socket (ftcbed never writes
    through or replaces anything but a regular file or a symlink it replaces)."""
    import stat
    path = Path(path)
    _check_out(path.parent if str(path.parent) else Path("."), flag)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return path
    except OSError as e:
        from ftcbed.outputs.write import OutputError
        raise OutputError(f"{flag} {_short_path(path)}: {e.strerror or e}") from None
    if stat.S_ISDIR(st.st_mode):
        raise BadInput(f"{flag} {path}: is a folder")
    if not (stat.S_ISREG(st.st_mode) or stat.S_ISLNK(st.st_mode)):
        kind = ("a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else
                "a FIFO" if stat.S_ISFIFO(st.st_mode) else "a socket"
                if stat.S_ISSOCK(st.st_mode) else "not a regular file")
        raise BadInput(f"{flag} {path}: is {kind}, not a regular file: ftcbed does not write "
                       "to it or replace it (even with --force)")
    return path


def _figures_available(wanted: bool) -> bool:
    if not wanted:
        return False
    import importlib.util
    if importlib.util.find_spec("ftcbed.outputs.figures") is None:
        print("ftcbed: note: ftcbed.outputs.figures is not available: no figures", file=sys.stderr)
        return False
    return True


def _figure_options(args) -> dict:
    """--format/--dpi/--style -> keyword arguments of ftcbed.outputs.figures.plot_run/plot_compare."""
    fmt = getattr(args, "format", None) or "png"
    style = getattr(args, "style", None) or "screen"
    try:
        from ftcbed.outputs.figures import make_look
    except ImportError:  # figures unavailable: _figures_available says so
        return {"formats": (fmt,), "dpi": args.dpi, "style": style}
    try:
        look = make_look(fmt, getattr(args, "dpi", None), style)
    except ValueError as e:
        flag = "--dpi" if "dpi" in str(e) else "--style" if "style" in str(e) else "--format"
        raise BadInput(f"{flag}: {e}") from None
    return {"formats": look.formats, "dpi": look.dpi, "style": look.style}


def _fig_patterns(opts: dict, *stems) -> tuple[str, ...]:
    return tuple(f"{s}*.{f}" for s in stems for f in opts.get("formats", ("png",)))


# ------------------------------------------------------------------ progress line

class _Progress:
    """Progress of a run on stderr. On a terminal: one line 't = 12.0 / 40.0 s' rewritten
    in place, once the run has taken `delay_s` of wall time. With --progress: from the
    start, and (not a terminal, e.g. a log file) a plain line every 10 %."""

    def __init__(self, forced: bool, delay_s: float = 3.0):
        self.tty = sys.stderr.isatty()
        self.enabled = forced or self.tty
        self.delay = 0.0 if forced else delay_s
        self.shown = False
        self.start = time.perf_counter()
        self._last_decile = -1

    def callback(self, label: str = ""):
        if not self.enabled:
            return None
        prefix = f"{label}: " if label else ""
        self._last_decile = -1

        def show(t_s, duration_s):
            if time.perf_counter() - self.start < self.delay:
                return
            frac = t_s / duration_s if duration_s else 1.0
            text = f"  {prefix}t = {t_s:6.1f} / {duration_s:.1f} s ({100 * frac:3.0f} %)"
            if self.tty:
                print(f"\r{text}   ", end="", file=sys.stderr, flush=True)
                self.shown = True
            elif int(10 * frac) > self._last_decile:
                self._last_decile = int(10 * frac)
                print(text, file=sys.stderr, flush=True)
        return show

    def clear(self):
        if self.shown:
            print("\r" + " " * 70 + "\r", end="", file=sys.stderr, flush=True)
            self.shown = False


# ------------------------------------------------------------------ commands

def _sets(args) -> tuple[str, ...]:
    """--set overrides plus --controller NAME: that law with its own defaults, i.e.
    controller.name=NAME and the file's plug-in params dropped (unless --set gives some)."""
    sets = tuple(args.set or ())
    if getattr(args, "controller", None):
        sets += (_FlagSet(f"controller.name={args.controller}", "--controller"),)
        if not any(a.split("=", 1)[0].strip().startswith("controller.params") for a in sets):
            sets += ("controller.params=null",)
    return sets


def cmd_run(args) -> int:
    from ftcbed.fdm.plant import PlantError
    from ftcbed.flight.assemble import assemble
    from ftcbed.outputs.write import write_run_outputs
    from ftcbed.registry import RegistryError
    from ftcbed.outputs.summary import format_summary

    scenario = _load(args.scenario, _telemetry_rate_sets(args), args.seed)
    _plan_kernels(_check_cost(scenario, args.scenario, args.force))
    plant = args.plant or scenario.plant.name
    if args.plant:
        _plant_names(args.plant, flag="--plant")
    out = Path(_path_flag(args.out, "--out")) if args.out is not None \
        else Path("out") / f"{scenario.name}-{plant}"
    _check_run_out(out)
    if args.speedup is not None and not (SPEEDUP_MIN <= args.speedup <= SPEEDUP_MAX):
        raise BadInput(f"--speedup {args.speedup:g}: must be in [{SPEEDUP_MIN:g}, "
                       f"{SPEEDUP_MAX:g}] (times real time)")
    if args.speedup is not None and not args.mavlink:
        raise BadInput("--speedup paces the live MAVLink stream: it needs --mavlink URL")
    wind, _ = _prepare(scenario, source=args.scenario)
    fig_opts = _figure_options(args)
    figures = _figures_available(not args.no_figures and scenario.outputs.figures)
    try:
        flight = assemble(scenario, plant, wind_field=wind)
    except (PlantError, RegistryError) as e:
        raise BadInput(f"{args.scenario}: plant {plant}: {e}") from None
    sinks = []
    live = None
    if args.mavlink:
        from ftcbed.outputs.telemetry import LiveMavlinkSink
        try:
            live = LiveMavlinkSink(args.mavlink, scenario.outputs.telemetry, args.speedup or 1.0,
                                   fault_events=scenario.faults)
        except (ValueError, OSError) as e:
            raise BadInput(f"--mavlink {args.mavlink}: {e}") from None
        sinks.append(live.send_tick)
    for note in flight.notes:
        print(f"ftcbed: note: {note}", file=sys.stderr)
    prog = _Progress(args.progress)
    try:
        # recorded to disk beside the output folder (anonymous files: RAM holds a block)
        result = flight.fly(sinks=sinks, progress=prog.callback(), spool_dir=_spool_dir(out))
    except PlantError as e:
        if live is not None:
            live.close()
        raise BadInput(f"{args.scenario}: plant {plant}: {e}") from None
    finally:
        prog.clear()
    if live is not None:  # the ground station sees the exit, as in the .tlog
        live.close(result.exit_status.value, result.meta.exit_time_s)
    written = write_run_outputs(out, flight.scenario, result, figures=figures,
                                figure_options=fig_opts)
    if result.meta.error:
        print(f"ftcbed: error: {result.meta.error}", file=sys.stderr)
    print(format_summary(written["metrics"], scenario.name, plant, scenario.duration_s))
    print(f"outputs in {out}/: " + ", ".join(sorted(p.name for p in written["files"])
                                              + (["PARTIAL"] if result.meta.partial else [])))
    if result.meta.partial:
        return _interrupted_exit(result, out)
    return EXIT_OK if result.exit_status.ok else EXIT_TERMINATED


def _spool_dir(out: Path) -> Path:
    """Where a run with output folder `out` records its flight: the folder `out` will be
    written into (created; the same file system). OutputError if it cannot be created."""
    from ftcbed.outputs.write import OutputError
    parent = Path(os.path.abspath(out)).parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"could not write the outputs to {out}/: {e.strerror}") from None
    return parent


def cmd_compare(args) -> int:
    from ftcbed.fdm.plant import PlantError
    from ftcbed.flight.compare import comparison_document, fly_all, format_comparison
    from ftcbed.outputs.write import write_run_outputs
    from ftcbed.registry import RegistryError
    import json

    scenario = _load(args.scenario, args.set, args.seed)
    plants = _plant_names(args.plants)
    controllers = _controller_names(args.controllers, scenario)
    if len(plants) * len(controllers) < 2:
        raise BadInput("compare needs at least two runs: give two plants (--plants "
                       "jsbsim,ideal) or two controllers (--controllers a,b)")
    runs = len(plants) * len(controllers)
    _plan_kernels(_check_cost(scenario, args.scenario, args.force, runs=runs), runs)
    out = _check_out(Path(_path_flag(args.out, "--out")))
    from ftcbed.outputs.write import ensure_compare_folder
    try:
        ensure_compare_folder(out)
    except ValueError as e:
        raise BadInput(f"--out {e}") from None
    wind, _ = _prepare(scenario, controllers, source=args.scenario)
    fig_opts = _figure_options(args)
    from ftcbed.flight.assemble import plant_notes
    from ftcbed.plants import PLANTS
    for p in plants:
        try:
            caps = PLANTS.get(p).capabilities
        except RegistryError as e:
            raise BadInput(f"--plants: {p}: {e}") from None
        for note in plant_notes(scenario, caps, p):
            print(f"ftcbed: note: {note}", file=sys.stderr)
    figures = _figures_available(not args.no_figures and scenario.outputs.figures)
    if args.jobs is not None and args.jobs < 1:
        raise BadInput("--jobs: must be >= 1")
    t_write = time.time()
    if args.jobs is not None and args.jobs > 1:
        # through the campaign executor and store: each run written as it completes
        from ftcbed.flight.compare import fly_all_parallel
        from ftcbed.campaign.store import StoreBusy
        t0 = time.perf_counter()

        def said(label, status):
            print(f"  {label}: {status} ({time.perf_counter() - t0:.1f} s)", file=sys.stderr)
        try:
            runs = fly_all_parallel(scenario, plants, controllers, out, jobs=args.jobs,
                                    on_run=said)
        except StoreBusy as e:
            raise BadInput(str(e)) from None
        except (RuntimeError, PlantError, RegistryError) as e:
            raise BadInput(f"{args.scenario}: {e}") from None
        if figures:
            from ftcbed.outputs.figures import plot_run
            for r in runs:
                r.files = list(r.files) + plot_run(r.result.arrays, r.result.meta,
                                                   out / r.label, **fig_opts)
    else:
        prog = _Progress(args.progress)
        try:
            runs = fly_all(scenario, plants, controllers, wind_field=wind,
                           envelope=scenario.envelope.to_envelope(), progress=prog.callback)
        except (PlantError, RegistryError) as e:
            raise BadInput(f"{args.scenario}: {e}") from None
        finally:
            prog.clear()
    if args.jobs is None or args.jobs <= 1:
        # every run flew: now write, as a unit (a temporary folder swapped in for --out)
        from ftcbed.outputs.write import OutputError, output_folder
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
        _note_stale(out, t_write, _fig_patterns(fig_opts, "compare_"))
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
        return EXIT_SIGTERM if by == "SIGTERM" else EXIT_SIGINT
    return EXIT_OK if all(r.result.exit_status.ok for r in runs) else EXIT_TERMINATED


def _write_comparison(folder: Path, scenario, runs, figures: bool, fig_opts: dict):
    """comparison.json and the compare_* figures of `runs` into `folder`: (doc, files)."""
    import json
    from ftcbed.flight.compare import comparison_document
    doc = comparison_document(scenario, runs)
    files = []
    if figures:
        from ftcbed.outputs.figures import plot_compare
        files = plot_compare([(r.label, r.result.arrays, r.result.meta) for r in runs], folder,
                             prefix="compare", **fig_opts)
        doc["figures"] = [p.name for p in files]
    (folder / "comparison.json").write_text(json.dumps(doc, indent=2, default=_json_default)
                                            + "\n")
    return doc, files


def _remove_stale_runs(out: Path, labels: set) -> None:
    """Remove run folders an earlier compare left in `out` that this one did not write (so
    the folder never mixes two comparisons); only folders holding nothing but run outputs."""
    import shutil
    from ftcbed.outputs.write import MARKER, foreign_entries
    for p in out.iterdir():
        if p.is_dir() and not p.is_symlink() and p.name not in labels and \
                p.name not in ("runs", "failures") and (p / MARKER).exists() and \
                not foreign_entries(p):
            shutil.rmtree(p, ignore_errors=True)
            print(f"ftcbed: note: removed {p}/, a run of an earlier comparison", file=sys.stderr)


def _seeds(text: str) -> tuple[int, ...]:
    """'1-10' or '1,4,7' or '3' -> seeds (each in [0, 2^32)); ranges are counted before
    any list is built (ftcbed.campaign.sweep.parse_seeds)."""
    from ftcbed.campaign.sweep import parse_seeds
    try:
        return parse_seeds(text)
    except ValueError as e:
        raise BadInput(f"--seeds {text!r}: {e}") from None


def _is_campaign_file(path: str) -> bool:
    """A campaign file has a top-level `scenario:` key (a scenario never has one)."""
    from ftcbed.scenario.config import ConfigError, load_yaml_file
    try:
        data, _ = load_yaml_file(path)
    except ConfigError:                  # broken YAML: say what the file looks like
        import re
        try:
            text = Path(path).read_text(errors="replace")
        except OSError:
            return False
        return re.search(r"^scenario\s*:", text, re.M) is not None
    return isinstance(data, dict) and "scenario" in data


def _campaign_from_args(args):
    """The Campaign of `ftcbed campaign` (a campaign file, or a scenario and flags)."""
    from ftcbed.scenario.config import ConfigError
    from ftcbed.campaign.sweep import (MAX_RUNS, Sample, check_flag_combination, expand,
                                       load_campaign, parse_axis_flag)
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
        if not Path(args.scenario).is_file():
            raise BadInput(f"{args.scenario}: no such file")
        if _is_campaign_file(args.scenario):
            over = None
            if args.set:
                from ftcbed.scenario.config import load_yaml_file
                data, _ = load_yaml_file(args.scenario)
                over = tuple(data.get("set") or ()) + tuple(args.set)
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


def cmd_campaign(args) -> int:
    import signal
    from ftcbed.campaign.orchestrate import format_campaign, run_campaign
    from ftcbed.campaign.store import StoreBusy, code_version

    from ftcbed.cli import campaign_store
    if args.verify is not None:
        return campaign_store.verify(args.verify)
    if args.scenario is None:
        raise BadInput("campaign: give a campaign or scenario FILE (or --verify DIR)")
    out = Path(_path_flag(args.out, "--out")) if args.out is not None \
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
        import importlib.util
        if importlib.util.find_spec("distributed") is None:
            raise BadInput("--executor dask: the Dask extra is not installed "
                           "(pip install 'ftcbed[dask]')")
        if args.scheduler:               # reached before anything is written, or exit 2
            from ftcbed.campaign.executor import SchedulerUnreachable, check_scheduler
            try:
                check_scheduler(args.scheduler)
            except SchedulerUnreachable as e:
                raise BadInput(str(e)) from None
    if not camp.specs:
        raise BadInput("campaign: no runs")
    # the first run's wind field and every controller are built before anything flies
    from ftcbed.campaign.sweep import scenario_from_spec
    first = scenario_from_spec(camp.specs[0])
    jobs = args.jobs or os.cpu_count() or 1
    est = _check_cost(first, camp.source, args.force, runs=min(jobs, len(camp.specs)))
    # before any controller is built (building one loads the kernels); local workers
    # inherit the choice (fork)
    _plan_kernels(est, len(camp.specs))
    _prepare(first, camp.controllers, source=camp.source)
    _check_out(out)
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
                           stop=lambda: state["sig"] is not None)
    except StoreBusy as e:
        raise BadInput(str(e)) from None
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    print(format_campaign(camp, res.groups))
    if campaign_store.damaged_line(res.damaged):
        print(f"ftcbed: note: {campaign_store.damaged_line(res.damaged)}", file=sys.stderr)
    print(f"{res.n_skipped} runs were in the store, {res.n_flown} flown now "
          f"({res.n_failed} failed); tables in {out}/: campaign.csv, campaign_summary.csv, "
          f"campaign.json" + (", campaign.parquet" if "campaign.parquet" in res.doc.get("files", ())
                              else ""))
    if state["sig"] is not None:
        name = signal.Signals(state["sig"]).name
        print(f"ftcbed: campaign stopped by {name}: {len(res.rows)} of {len(camp.specs)} runs "
              "have a result; the same command flies only the rest", file=sys.stderr)
        return 128 + state["sig"]
    ok = all(r["status"] == "completed" for r in res.rows)
    return EXIT_OK if ok else EXIT_TERMINATED


def _note_stale(out: Path, since: float, patterns) -> None:
    """Say so when the folder still holds outputs of an earlier run that this one did not
    rewrite (they are left alone)."""
    old = sorted({p.name for pat in patterns for p in out.glob(pat)
                  if p.is_file() and p.stat().st_mtime < since - 1.0})
    if old:
        print(f"ftcbed: note: {out}/ still holds files of an earlier run, not rewritten: "
              + ", ".join(old), file=sys.stderr)


def _json_default(o):
    import numpy as np
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def cmd_validate(args) -> int:
    bad = 0
    for path in args.scenarios:
        try:
            s = _load(path, args.set, args.seed)   # schema, ranges, plug-ins and their params
            if s.controller.is_plugin:             # a plug-in is built as run builds it
                _prepare_controllers(s, (s.controller.name,), path)
            est = _check_cost(s, path, args.force)
            nf = len(s.faults)
            print(f"{path}: ok ({s.name}: {s.duration_s:g} s on {s.plant.name}, "
                  f"{nf} fault event{'s' if nf != 1 else ''}, wind {s.wind.model}; "
                  f"{est.text()})")
        except BadInput as e:
            _print_error(e)
            bad += 1
    if bad and len(args.scenarios) > 1:
        print(f"ftcbed: {bad} of {len(args.scenarios)} scenarios are invalid", file=sys.stderr)
    return EXIT_BAD_INPUT if bad else EXIT_OK


def cmd_list(args) -> int:
    from ftcbed.scenario.config import ConfigError
    from ftcbed.scenario.schema import load_scenario
    folder = Path(args.dir) if args.dir else _scenario_dir()
    if not folder.is_dir():
        raise BadInput(f"--dir {folder}: no such folder")
    files = sorted(folder.glob("*.yaml")) + sorted(folder.glob("*.yml"))
    if not files:
        raise BadInput(f"no scenarios (*.yaml) in {folder}")
    width = max(len(f.name) for f in files)
    import shutil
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
    return EXIT_OK


def cmd_aircraft(args) -> int:
    """`ftcbed aircraft list` and `ftcbed aircraft identify NAME` (docs/aircraft.md)."""
    import math
    from ftcbed.fdm.jsbsim.aircraft import AircraftError
    from ftcbed.fdm.jsbsim.trim import TrimError
    if args.aircraft_command == "list":
        from ftcbed.fdm.jsbsim.aircraft import aircraft_list
        rows = aircraft_list(check_trim=args.trim, airspeed_mps=args.airspeed_mps,
                             altitude_m=args.altitude_m)
        width = max(len(r["name"]) for r in rows)
        head = f"{'name':{width}s}  {'origin':8s}  {'engines':7s}  elevator travel deg"
        if args.trim:
            head += "  trim"
        print(head)
        for r in rows:
            if "error" in r and "elevator_min_rad" not in r:
                print(f"{r['name']:{width}s}  {r['origin']:8s}  {'-':7s}  cannot fly: {r['error']}")
                continue
            line = (f"{r['name']:{width}s}  {r['origin']:8s}  {r['engines']:<7d}  "
                    f"{math.degrees(r['elevator_min_rad']):+6.1f} .. "
                    f"{math.degrees(r['elevator_max_rad']):+5.1f}")
            if args.trim:
                line += "  " + (r.get("trim") or f"no: {r.get('error', '?')}")
            print(line)
        return EXIT_OK
    # identify
    if not args.airspeed_mps > 0 or not args.altitude_m > -500:
        raise BadInput("--airspeed-mps must be > 0 and --altitude-m > -500")
    from ftcbed.fdm.jsbsim.identify import COEFFICIENTS, identify
    try:
        ident = identify(args.name, args.airspeed_mps, args.altitude_m,
                         math.radians(args.gamma_deg))
    except (AircraftError, TrimError, RuntimeError) as e:
        msg = str(e)
        raise BadInput(msg if msg.startswith("aircraft ") else f"aircraft {args.name}: {msg}") \
            from None
    d = ident.as_dict()
    if args.json:
        import json
        print(json.dumps(d, indent=1, default=_json_default))
        return EXIT_OK
    t = d["trim"]
    print(f"{args.name} at {args.airspeed_mps:g} m/s, {args.altitude_m:g} m, gamma "
          f"{args.gamma_deg:g} deg: trim ({t['method']}) alpha "
          f"{math.degrees(t['alpha_rad']):.3f} deg, elevator {math.degrees(t['elevator_rad']):.3f} "
          f"deg, throttle {t['throttle']:.4f}")
    for k, unit in (("mass_kg", "kg"), ("iyy_kgm2", "kg m^2"), ("wing_area_m2", "m^2"),
                    ("chord_m", "m"), ("span_m", "m"), ("thrust_max_n", "N (T/throttle at trim)")):
        print(f"  {k:24s} {d[k]:12.6g}  {unit}")
    for k in COEFFICIENTS:
        unit = "" if k in ("CL0", "CDp", "Cm0", "oswald") else "1/rad"
        print(f"  {k:24s} {d['coefficients'][k]:12.6g}  {unit}")
    print("  extras:")
    for k, v in sorted(d["extras"].items()):
        print(f"  {k:24s} {v:12.6g}")
    return EXIT_OK


def _load_record(path):
    """(columns, meta) of a record file, its columns read from the file when asked for
    (ftcbed.flight.record.Record.open: a long record is never all in RAM)."""
    from ftcbed.flight.record import RecordError, load_record
    _input_path(path)
    try:
        return load_record(path, lazy=True)
    except RecordError as e:
        raise BadInput(str(e)) from None


def _input_path(path) -> None:
    """BadInput (exit 2, one line) for an input path the system refuses (a name over its
    limit, a loop of symlinks, no permission); a missing one is left to the reader."""
    try:
        os.stat(path)
    except FileNotFoundError:
        return
    except OSError as e:
        raise BadInput(f"{_short_path(path)}: {e.strerror or e}") from None


def cmd_plot(args) -> int:
    """PATH is a record.npz (run figures), a run folder (its record.npz), a compare folder
    (comparison.json: compare figures from the sub-folders' records, nothing is flown) or a
    campaign folder (campaign.csv: ftcbed.campaign.figures.plot_campaign)."""
    path = Path(args.record)
    opts = _figure_options(args)
    _input_path(path)
    if not path.exists():
        raise BadInput(f"{path}: no such file or folder")
    if path.is_dir():
        if (path / "comparison.json").is_file():
            kind = "compare"
        elif (path / "campaign.csv").is_file():
            kind = "campaign"
        elif (path / "record.npz").is_file():
            kind, path = "run", path / "record.npz"
        else:
            raise BadInput(f"{path}: neither a record.npz nor a run, compare (comparison.json) "
                           f"or campaign (campaign.csv) folder")
    else:
        kind = "run"
    if kind == "campaign":
        import importlib.util
        if importlib.util.find_spec("ftcbed.campaign.figures") is None:
            raise BadInput(f"{path}: campaign figures need ftcbed.campaign.figures")
        out = _check_out(Path(_path_flag(args.out, "--out") or path))
        from ftcbed.campaign.figures import plot_campaign
        from ftcbed.outputs.write import files_into
        try:
            with files_into(out) as tmp:
                files = [out / p.name for p in plot_campaign(path, tmp, **opts)]
        except ValueError as e:
            raise BadInput(f"{path}: {e}") from None
        print(f"wrote {len(files)} campaign figures in {out}/: " + ", ".join(p.name for p in files))
        return EXIT_OK
    if not _figures_available(True):
        raise BadInput("plot: ftcbed.outputs.figures is not available")
    if kind == "compare":
        from ftcbed.outputs.figures import load_compare_folder, plot_compare
        try:
            runs = load_compare_folder(path)
        except ValueError as e:
            raise BadInput(str(e)) from None
        out = _check_out(Path(_path_flag(args.out, "--out") or path))
        from ftcbed.outputs.write import files_into
        with files_into(out) as tmp:
            files = [out / p.name for p in plot_compare(runs, tmp, prefix="compare", **opts)]
        print(f"wrote {len(files)} compare figures of {len(runs)} runs in {out}/: "
              + ", ".join(p.name for p in files))
        return EXIT_OK
    arrays, meta = _load_record(path)
    out = _check_out(Path(_path_flag(args.out, "--out") or path.parent))
    from ftcbed.outputs.figures import plot_run
    from ftcbed.outputs.write import files_into
    with files_into(out) as tmp:     # all figures or none: no partial PNG on a full disk
        files = [out / p.name for p in plot_run(arrays, meta, tmp, **opts)]
    print(f"wrote {len(files)} figures in {out}/: " + ", ".join(p.name for p in files))
    return EXIT_OK


def _telemetry_rate_sets(args) -> tuple[str, ...]:
    """_sets(args) plus --telemetry-rate HZ as outputs.telemetry.named_value_rate_hz."""
    sets = _sets(args)
    rate = getattr(args, "telemetry_rate", None)
    if rate is None:
        return sets
    from ftcbed.outputs.telemetry import TelemetryConfig
    try:
        TelemetryConfig(named_value_rate_hz=rate)
    except ValueError as e:
        raise BadInput(f"--telemetry-rate {rate:g}: {e}") from None
    return sets + (f"outputs.telemetry.named_value_rate_hz={rate!r}",)


def cmd_export(args) -> int:
    from ftcbed.outputs.telemetry import TelemetryConfig, write_tlog
    arrays, meta = _load_record(args.record)
    flags = {"rate_hz": "--rate-hz", "named_value_rate_hz": "--telemetry-rate"}
    overrides = {k: v for k, v in (("rate_hz", args.rate_hz),
                                   ("named_value_rate_hz", args.telemetry_rate)) if v is not None}
    try:
        cfg = TelemetryConfig.from_meta(meta, **overrides)
    except (ValueError, TypeError) as e:
        key = str(e).split(":", 1)[0]
        where = flags[key] if key in overrides else f"{args.record}: meta telemetry"
        raise BadInput(f"{where}: {e}") from None
    out = _check_file_out(Path(args.tlog), "--tlog")
    if out.exists() or out.is_symlink():
        try:
            same = os.path.samefile(out, args.record)
        except OSError:
            same = False
        if same:
            raise BadInput(f"--tlog {out}: is the input record {args.record}; "
                           "give another file")
        if not args.force:
            raise BadInput(f"--tlog {out}: exists (use --force to replace it)")
    import tempfile
    tmp = None
    try:                                 # a temporary file beside it, renamed over it
        fd, tmp = tempfile.mkstemp(prefix=f".{out.name[:200]}.", suffix=".tmp",
                                   dir=out.parent if str(out.parent) else ".")
        os.close(fd)
        counts = write_tlog(arrays, meta, Path(tmp), cfg)
        os.chmod(tmp, 0o644)
        os.replace(tmp, out)             # a symlink at --tlog is replaced, not written through
        tmp = None
    except ValueError as e:              # a record the writer cannot read (t_s, shapes)
        raise BadInput(f"{args.record}: {e}") from None
    except (OSError, MemoryError) as e:  # exit 3: the outputs could not be written
        from ftcbed.outputs.write import OutputError
        why = getattr(e, "strerror", None) or str(e) or type(e).__name__
        raise OutputError(f"--tlog {_short_path(out)}: could not write it ({why}); "
                          "nothing was written") from None
    finally:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
    print(f"wrote {out}: {sum(counts.values())} messages "
          f"({', '.join(f'{k} {v}' for k, v in sorted(counts.items()))})")
    return EXIT_OK


# ------------------------------------------------------------------ parser

_MAIN_EPILOG = """\
exit codes:
  0  the flight(s) completed
  1  a flight was terminated (diverged, ground impact, stall, overspeed);
     its outputs are still written, up to the termination
  2  bad input: scenario, --set, flag or output path (nothing is written)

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

_SET_HELP = ("override a scenario field before validation, e.g. --set duration_s=20, "
             "--set faults.0.magnitude=0.5, --set initial.start=zero; VALUE is YAML "
             "(repeatable; checked like the file, errors say '--set')")


_FORCE_HELP = ("go past the limits on a run's estimated record memory (2 GiB) and plant "
               "steps (2e7); see docs/cli.md, Limits")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="ftcbed", formatter_class=_Formatter, description=_para(
        "JSBSim-in-the-loop testbed for fault-tolerant flight control: fly a scenario "
        "(YAML) on JSBSim or on the paper's ideal model, compare plants and controllers "
        "in the same wind, plot records and export MAVLink logs."),
        epilog=_MAIN_EPILOG)
    try:
        from importlib.metadata import version
        ver = version("ftcbed")
    except Exception:
        ver = "(not installed)"
    p.add_argument("--version", action="version", version=f"ftcbed {ver}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser,
                           metavar="COMMAND", title="commands")

    def scenario_args(sp):
        sp.add_argument("scenario", metavar="SCENARIO",
                        help="scenario YAML file (see 'ftcbed list', docs/scenarios.md)")
        sp.add_argument("--seed", type=int, metavar="N",
                        help="override the scenario's seed (wind realisation)")
        sp.add_argument("--set", action="append", metavar="KEY=VALUE", help=_SET_HELP)

    def figure_args(sp):
        """--format, --dpi, --style of every command that draws figures."""
        sp.add_argument("--format", metavar="LIST",
                        help="figure formats, comma-separated: png, pdf, svg (default png)")
        sp.add_argument("--dpi", type=float, metavar="N",
                        help="raster resolution (default 110 screen, 300 paper)")
        sp.add_argument("--style", choices=("screen", "paper"),
                        help="screen (default: 10 in wide, header, legends at the right) or "
                             "paper (3.5 in single column, 8 pt, legend below, facts in the "
                             "file metadata)")

    def matrix_args(sp, plants_default="jsbsim,ideal"):
        """--plants and --controllers of the commands that fly several runs."""
        sp.add_argument("--plants", default=plants_default, metavar="LIST",
                        help="comma-separated plants (default jsbsim,ideal"
                             + ("; a campaign file's plants:" if plants_default is None else "")
                             + ")")
        sp.add_argument("--controllers", metavar="LIST",
                        help="comma-separated controllers (default: the scenario's "
                             "controller.name; built-in: proposed, fractional, pid; or "
                             "plug-ins module:Class)")

    r = sub.add_parser(
        "run", formatter_class=_Formatter,
        help="fly one scenario; write record, metrics, figures, .tlog",
        description=_para("Fly one scenario and write OUT/record.npz, metrics.json, "
                    "scenario.yaml (the resolved scenario), telemetry.tlog and fig_*.png; "
                    "print a metrics table."),
        epilog=_para("exit: 0 completed, 1 flight terminated (outputs written up to the end), "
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
    r.add_argument("--force", action="store_true", help=_FORCE_HELP)
    r.add_argument("--progress", action="store_true",
                   help="show the progress line at once, even when stderr is not a terminal")
    r.set_defaults(func=cmd_run)

    c = sub.add_parser(
        "compare", formatter_class=_Formatter,
        help="fly one scenario on several plants/controllers in the same wind",
        description=_para("Fly the scenario once per (plant, controller) pair, all in the same "
                    "wind realisation, and write OUT/comparison.json (metrics side by side, "
                    "per-signal max and RMS differences on a common time grid), "
                    "OUT/<plant>-<controller>/ (the usual run outputs) and OUT/compare_*.png "
                    "overlays; print a table."),
        epilog=_para("exit: 0 all runs completed, 1 a run was terminated, 2 bad input "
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
    c.add_argument("--force", action="store_true", help=_FORCE_HELP)
    c.add_argument("--progress", action="store_true",
                   help="show the progress line at once, even when stderr is not a terminal")
    c.set_defaults(func=cmd_compare)

    cp = sub.add_parser(
        "campaign", formatter_class=_Formatter,
        help="fly a sweep: axes x seeds x plants x controllers, resumable, in parallel",
        description=_para("Fly a campaign: a campaign file (docs/campaigns.md), or a scenario "
                    "with --seeds and --axis flags. Every run is keyed by a content hash and "
                    "stored in OUT/runs/<run_id>/ as it finishes; runs already in the store are "
                    "not flown again (--redo flies them again), so after Ctrl-C, SIGTERM or a crash "
                    "the same command flies only what is missing. Writes OUT/campaign.csv "
                    "(one row per run; .parquet with pyarrow), OUT/campaign_summary.csv "
                    "(survival with a Wilson interval, statistics and bootstrap intervals per "
                    "group) and OUT/campaign.json."),
        epilog=_para("exit: 0 all runs completed, 1 a run was terminated or failed, 2 bad input "
               "(nothing flown), 130 / 143 stopped by SIGINT / SIGTERM (tables written for "
               "what finished)"))
    cp.add_argument("scenario", metavar="FILE", nargs="?",
                    help="campaign file, or a scenario YAML file")
    cp.add_argument("--verify", metavar="DIR", help="check the run store in DIR without "
                    "flying (exit 0 sound, 1 damaged runs, 2 not a store)")
    cp.add_argument("--seeds", metavar="LIST", help="e.g. 1-10 or 1,2,5 (replaces the file's)")
    cp.add_argument("--set", action="append", metavar="KEY=VALUE", help=_SET_HELP)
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
    cp.add_argument("--figures", action="store_true", help="also write each run's figures")
    cp.add_argument("--tlog", action="store_true", help="also write each run's telemetry.tlog")
    cp.add_argument("--progress", action="store_true",
                    help="show the progress line even when stderr is not a terminal")
    cp.set_defaults(func=cmd_campaign)

    v = sub.add_parser(
        "validate", formatter_class=_Formatter,
        help="check scenario files without flying them",
        description=_para("Load and check each scenario (schema, ranges, times, fault conflicts, "
                    "wind, controller) exactly as 'run' does, without flying. Prints "
                    "'FILE: ok (...)' or 'file:line: key: what is wrong'."),
        epilog=_para("exit: 0 all valid, 2 at least one invalid (all are checked)"))
    v.add_argument("scenarios", nargs="+", metavar="SCENARIO", help="scenario YAML files")
    v.add_argument("--seed", type=int, metavar="N", help="seed override to validate too")
    v.add_argument("--set", action="append", metavar="KEY=VALUE", help=_SET_HELP)
    v.add_argument("--force", action="store_true", help=_FORCE_HELP)
    v.set_defaults(func=cmd_validate)

    pl = sub.add_parser("plot", formatter_class=_Formatter,
                        help="redraw figures from stored records (run, compare, campaign)",
                        description=_para(
                            "Redraw figures without flying: the fig_* figures of a record.npz "
                            "(or of a run folder), the compare_* overlays of a compare folder "
                            "(its comparison.json and the sub-folders' record.npz), or the "
                            "figures of a campaign folder (campaign.csv)."))
    pl.add_argument("record", metavar="PATH",
                    help="record.npz, or a run, compare or campaign output folder")
    pl.add_argument("--out", metavar="DIR", help="output folder (default: next to the input)")
    figure_args(pl)
    pl.set_defaults(func=cmd_plot)

    ls = sub.add_parser("list", formatter_class=_Formatter,
                        help="list the scenarios with their descriptions",
                        description="List scenario files: name, duration, plant, description.")
    ls.add_argument("--dir", metavar="DIR",
                    help="folder (default ./scenarios if it exists, else the repository's)")
    ls.add_argument("--long", action="store_true", help="full descriptions")
    ls.set_defaults(func=cmd_list)

    e = sub.add_parser("export", formatter_class=_Formatter,
                       help="convert a record.npz into a MAVLink .tlog",
                       description=_para("Write a MAVLink 2 telemetry log (.tlog) of a run "
                                         "record (QGroundControl, MAVExplorer, UAV Log Viewer)."))
    e.add_argument("record", metavar="RECORD.npz", help="record written by 'ftcbed run'")
    e.add_argument("--tlog", required=True, metavar="OUT.tlog", help="output .tlog path")
    e.add_argument("--rate-hz", type=float, metavar="HZ",
                   help="fast-message rate (default: the run's, 50 Hz)")
    e.add_argument("--telemetry-rate", type=float, metavar="HZ",
                   help="NAMED_VALUE_FLOAT rate, 0 = none (default: the run's, 10 Hz)")
    e.add_argument("--force", action="store_true", help="replace an existing OUT.tlog")
    e.set_defaults(func=cmd_export)
    ac = sub.add_parser("aircraft", formatter_class=_Formatter,
                        help="list the aircraft that can fly; identify one's paper-model numbers",
                        description=_para("'list': the project's aircraft and JSBSim's bundled "
                                          "fixed-wings, with their elevator travel (and, with "
                                          "--trim, whether they trim at a condition). "
                                          "'identify NAME': the paper's model parameters of an "
                                          "aircraft (name or folder) at a trim point, from "
                                          "JSBSim itself (docs/aircraft.md)."),
                        epilog=_para("exit: 0 done, 2 bad input (unknown aircraft, no trim...)"))
    acs = ac.add_subparsers(dest="aircraft_command", required=True, parser_class=_Parser,
                            metavar="ACTION")
    al = acs.add_parser("list", formatter_class=_Formatter, help="what can fly")
    al.add_argument("--trim", action="store_true",
                    help="also try to trim each one (slower: about 0.1 s an aircraft)")
    al.add_argument("--airspeed-mps", type=float, default=50.0, metavar="V",
                    help="with --trim: true airspeed (default 50)")
    al.add_argument("--altitude-m", type=float, default=1000.0, metavar="H",
                    help="with --trim: altitude (default 1000)")
    ai = acs.add_parser("identify", formatter_class=_Formatter,
                        help="the paper's model parameters at a trim point")
    ai.add_argument("name", metavar="NAME", help="aircraft name or folder path")
    ai.add_argument("--airspeed-mps", type=float, required=True, metavar="V")
    ai.add_argument("--altitude-m", type=float, required=True, metavar="H")
    ai.add_argument("--gamma-deg", type=float, default=0.0, metavar="G")
    ai.add_argument("--json", action="store_true", help="print JSON")
    ac.set_defaults(func=cmd_aircraft)
    p.subcommand_parsers = {"aircraft": ac, "run": r, "compare": c, "validate": v, "plot": pl, "list": ls,
                            "export": e}
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args, extra = parser.parse_known_args(argv)
        if extra:                    # report it with the subcommand's usage
            sub = parser.subcommand_parsers.get(getattr(args, "command", None), parser)
            sub.error(f"unrecognized arguments: {' '.join(extra)}")
    except SystemExit as e:          # --help, --version (0) or a bad flag (2)
        return e.code if isinstance(e.code, int) else EXIT_BAD_INPUT
    from ftcbed.flight.simulate import Interrupted
    import signal

    def on_term(signum, frame):
        raise Interrupted(signum)

    old_term = signal.signal(signal.SIGTERM, on_term) \
        if threading_main() else None
    # Ctrl-C as Interrupted too: a bare KeyboardInterrupt is then a plug-in's own (guard.py)
    old_int = signal.signal(signal.SIGINT, on_term) \
        if threading_main() and signal.getsignal(signal.SIGINT) is signal.default_int_handler \
        else None
    try:
        from ftcbed.fdm import jit
        try:
            jit.mode()
        except ValueError as e:
            raise BadInput(str(e)) from None
        return args.func(args)
    except BadInput as e:
        _print_error(e)
        return EXIT_BAD_INPUT
    except BrokenPipeError:          # `ftcbed list | head`
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return EXIT_OK
    except OSError as e:
        from ftcbed.outputs.write import OutputError
        from ftcbed.flight.record import RecordWriteError
        if isinstance(e, (OutputError, RecordWriteError)):
            print(f"ftcbed: error: {e}", file=sys.stderr)
        else:                            # any other OSError escaping: the output side's
            where = f"{_short_path(e.filename)}: " if e.filename else ""
            print(f"ftcbed: error: {where}{e.strerror or e}", file=sys.stderr)
        return EXIT_OUTPUT
    except KeyboardInterrupt as e:
        by = "SIGTERM" if getattr(e, "signum", None) == signal.SIGTERM else "SIGINT"
        print(f"\nftcbed: interrupted ({by}): nothing more was written (an output folder is "
              "either the earlier one or a complete new one)", file=sys.stderr)
        return EXIT_SIGTERM if by == "SIGTERM" else EXIT_SIGINT
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
        if old_int is not None:
            signal.signal(signal.SIGINT, old_int)


def threading_main() -> bool:
    """Signal handlers can only be installed from the main thread."""
    import threading
    return threading.current_thread() is threading.main_thread()


if __name__ == "__main__":
    sys.exit(main())
