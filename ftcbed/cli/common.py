"""What the commands of `ftcbed` share: the exit codes (of ftcbed.cli.exits), the user-error exception, the parser
classes, the common flags and the checks made before anything is written (docs/cli.md)."""
from __future__ import annotations

import argparse
import importlib.util
import os
import sys
import textwrap
import time
from pathlib import Path

from ftcbed.cli.exits import ExitCode  # ExitCode is imported from here by the commands


class BadInput(Exception):
    """A user mistake: printed as 'ftcbed: error: ...' with exit code 2."""


class Parser(argparse.ArgumentParser):
    subcommand_parsers: dict  # name -> its sub-parser (build_parser sets it on the top parser)

    def error(self, message):  # argparse exits 2 already; keep its format short
        self.print_usage(sys.stderr)
        self.exit(ExitCode.BAD_INPUT, f"{self.prog}: error: {message}\n")


class Formatter(argparse.RawDescriptionHelpFormatter):
    def __init__(self, prog):
        super().__init__(prog, max_help_position=30)


def para(text: str) -> str:
    return textwrap.fill(" ".join(text.split()), 79)


def load(path, sets=(), seed=None):
    """The scenario, or BadInput holding every error of the file (one per line)."""
    from ftcbed.scenario.config import ConfigError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.scenario.schema import load_scenario  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    input_path(path)
    try:
        return load_scenario(path, tuple(sets or ()), seed=seed)
    except ConfigError as e:
        text = str(e)
        for s in sets or ():             # an override a flag made: the error names the flag
            if isinstance(s, FlagSet):
                text = text.replace(f"--set: {s.partition('=')[0]}: ", f"{s.flag}: ")
        raise BadInput(text) from None


def check_plant(scenario, plant_name, path, sets=(), seed=None, flag=None) -> None:
    """BadInput, 'file:line: faults.0.target: the ideal plant is longitudinal: ...', when the
    plant `plant_name` cannot take the scenario's faults or its law's commands
    (ftcbed.flight.preflight.check_plant_axes: from the registry and the resolved aircraft,
    without flying). The line is the offending key's in the file `path` read with `sets`
    and `seed` as `load` read it ('--set' for one the command line gave); `flag` (e.g.
    '--plant ideal') names a plant the command line chose."""
    from ftcbed.fdm.plant import PlantError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.flight.preflight import check_plant_axes  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.registry import RegistryError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    try:
        check_plant_axes(scenario, plant_name)
    except RegistryError as e:
        raise BadInput(f"{path}: plant {plant_name}: {e}") from None
    except PlantError as e:
        raise BadInput("\n".join(line + (f" ({flag})" if flag else "")
                                 for line in _at_key(str(e), path, sets, seed).splitlines())) \
            from None


def check_glide(scenario, path, sets=(), seed=None) -> None:
    """BadInput 'file:line: initial.gamma_deg: ...' when the scenario trims an aircraft with
    no powered flight level or climbing (ftcbed.flight.preflight.check_powered_flight)."""
    from ftcbed.fdm.jsbsim.aircraft import AircraftError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.fdm.plant import PlantError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.flight.preflight import check_powered_flight  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    try:
        check_powered_flight(scenario)
    except PlantError as e:
        raise BadInput(_at_key(str(e), path, sets, seed)) from None
    except AircraftError:
        return                      # the aircraft's own error is check_plant's and run's


def _at_key(msg: str, path, sets=(), seed=None) -> str:
    """'file:line: key: ...' for a message 'key: ...' about scenario file `path` read with
    `sets` and `seed` ('--set: key: ...' when the command line gave the key); a message of
    several such lines gives one line each, sorted by line."""
    from ftcbed.resources import scenario_file  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.scenario.config import ConfigError, apply_override, error_at, load_yaml_file  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    try:
        data, tree = load_yaml_file(scenario_file(path))
        for s in sets or ():
            apply_override(data, tree, s)
    except ConfigError:            # it loaded a moment ago: no line to give then
        return "\n".join(f"{path}: {m}" for m in msg.splitlines())
    if seed is not None:
        tree.lines[("seed",)] = "--seed"
    return str(ConfigError.of([error_at(tree, (), m) for m in msg.splitlines()]))


class FlagSet(str):
    """A --set override that a flag (`flag`, e.g. --controller) stands for."""

    flag: str

    def __new__(cls, text: str, flag: str):
        obj = super().__new__(cls, text)
        obj.flag = flag
        return obj


def check_cost(scenario, source, force: bool, runs: int = 1):
    """The run's estimate (ftcbed.scenario.schema.run_estimate); BadInput, one line with the
    estimate, past MAX_RECORD_BYTES (the records of `runs` runs held at once) or
    MAX_PLANT_STEPS, unless --force."""
    from ftcbed.scenario.schema import run_estimate  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    est = run_estimate(scenario)
    over = est.beyond_limits(runs)
    if over and not force:
        raise BadInput(f"{source}: too large a run: {'; '.join(over)} (estimate: {est.text()}); "
                       "lower duration_s, control_rate_hz or sim_rate_hz, or pass --force")
    return est


def plan_kernels(est, runs: int = 1) -> None:
    """Tell ftcbed.fdm.jit how many control ticks this command flies (FTCBED_JIT=auto compiles the
    kernels only when that pays for Numba's start-up; the numbers are the same either way)."""
    from ftcbed.fdm import jit  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    jit.plan(runs * est.rows)
    if jit.enabled() and jit.cache_is_cold():
        print(f"ftcbed: compiling the kernels for this source tree (once: 5-12 s of CPU; "
              f"cached in {jit.cache_folder()})", file=sys.stderr)


def print_error(e: Exception) -> None:
    for line in str(e).splitlines() or [""]:
        print(f"ftcbed: error: {line}", file=sys.stderr)


def path_flag(value, flag: str):
    """An optional path flag: None stays None, an empty or blank one is BadInput."""
    if value is not None and not str(value).strip():
        raise BadInput(f"{flag} {value!r}: empty path")
    return value


def prepare(scenario, controllers=None, source=None):
    """Everything a run needs that can fail on bad input, built before any output is
    written: the wind field and the controllers. Returns (wind_field, {name: controller})."""
    from ftcbed.flight.assemble import scenario_wind_field  # lazy: start-up budget: loads jsbsim only when used
    try:
        wf = scenario_wind_field(scenario)
    except ValueError as e:
        raise BadInput(f"{source or scenario.name}: {e}") from None
    return wf, prepare_controllers(scenario, controllers or (scenario.controller.name,), source)


def prepare_controllers(scenario, names, source=None) -> dict:
    """Build each controller once (as the flight will), so that a law that cannot be built,
    does not meet the protocol or was built for another period is exit 2 before flying."""
    from ftcbed.fdm.plant import PlantError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.flight.assemble import controller_for  # lazy: start-up budget: loads jsbsim only when used
    from ftcbed.registry import RegistryError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    ctrls = {}
    for name in names:
        try:
            ctrls[name] = controller_for(scenario, name)
        except PlantError as e:          # the plant's (a trim that fails), not the law's
            raise BadInput(f"{source or scenario.name}: {e}") from None
        except (ValueError, RuntimeError, RegistryError) as e:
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


def plant_names(text, default=("jsbsim", "ideal"), flag="--plants"):
    from ftcbed.plants import PLANTS  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    return _names(text, PLANTS, flag, default)


def controller_names(text, scenario):
    from ftcbed.controllers import CONTROLLERS  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    return _names(text, CONTROLLERS, "--controllers", (scenario.controller.name,))


def check_out(path: Path, flag: str = "--out") -> Path:
    """The output folder must be a folder we can write (existing or creatable); a path the
    system refuses (name too long, ...) is OutputError (exit 3) before anything flies."""
    path = Path(path)
    try:
        return _check_out_path(path, flag)
    except OSError as e:
        from ftcbed.outputs.write import OutputError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
        if isinstance(e, OutputError):
            raise
        raise OutputError(f"{flag} {short_path(path)}: {e.strerror or e}") from None


def check_out_folder(path: Path, kind: str, flag: str = "--out") -> Path:
    """check_out, and the folder must be new, empty or a folder of `kind` (a name of
    ftcbed.outputs.folders.KINDS: the command's own output): BadInput (exit 2, one line)
    otherwise, before anything flies or is written."""
    from ftcbed.outputs.folders import ensure_output_folder  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    path = check_out(path, flag)
    try:
        ensure_output_folder(path, kind)
    except ValueError as e:
        raise BadInput(f"{flag} {e}") from None
    return path


def short_path(path) -> str:
    """A path for a one-line message (a name over the system's limit is cut)."""
    text = str(path)
    return text if len(text) <= 120 else text[:60] + "..." + text[-40:]


def _check_out_path(path: Path, flag: str) -> Path:
    if len(os.fsencode(path.name)) > 255 or len(os.fsencode(os.path.abspath(path))) >= 4096:
        import errno  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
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


def check_file_out(path: Path, flag: str) -> Path:
    """An output file: never a folder, a device, a FIFO or a socket (ftcbed never writes
    through or replaces anything but a regular file or a symlink it replaces). Its folder
    must exist (BadInput otherwise: an output file's folder is not created, unlike --out's)."""
    import stat  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise BadInput(f"{flag} {path}: {folder} is not an existing folder")
    check_out(folder, flag)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return path
    except OSError as e:
        from ftcbed.outputs.write import OutputError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
        raise OutputError(f"{flag} {short_path(path)}: {e.strerror or e}") from None
    if stat.S_ISDIR(st.st_mode):
        raise BadInput(f"{flag} {path}: is a folder")
    if not (stat.S_ISREG(st.st_mode) or stat.S_ISLNK(st.st_mode)):
        kind = ("a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else
                "a FIFO" if stat.S_ISFIFO(st.st_mode) else "a socket"
                if stat.S_ISSOCK(st.st_mode) else "not a regular file")
        raise BadInput(f"{flag} {path}: is {kind}, not a regular file: ftcbed does not write "
                       "to it or replace it (even with --force)")
    return path


def figures_available(wanted: bool) -> bool:
    if not wanted:
        return False
    if importlib.util.find_spec("ftcbed.outputs.figures") is None:
        print("ftcbed: note: ftcbed.outputs.figures is not available: no figures", file=sys.stderr)
        return False
    return True


def figure_options(args) -> dict:
    """--format/--dpi/--style -> keyword arguments of ftcbed.outputs.figures.plot_run/plot_compare."""
    fmt = getattr(args, "format", None) or "png"
    style = getattr(args, "style", None) or "screen"
    try:
        from ftcbed.outputs.figures import make_look  # lazy: start-up budget: loads matplotlib only when used
    except ImportError:  # figures unavailable: figures_available says so
        return {"formats": (fmt,), "dpi": args.dpi, "style": style}
    try:
        look = make_look(fmt, getattr(args, "dpi", None), style)
    except ValueError as e:
        flag = "--dpi" if "dpi" in str(e) else "--style" if "style" in str(e) else "--format"
        raise BadInput(f"{flag}: {e}") from None
    return {"formats": look.formats, "dpi": look.dpi, "style": look.style}


def fig_patterns(opts: dict, *stems) -> tuple[str, ...]:
    return tuple(f"{s}*.{f}" for s in stems for f in opts.get("formats", ("png",)))


class Progress:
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


def note_stale(out: Path, since: float, patterns) -> None:
    """Say so when the folder still holds outputs of an earlier run that this one did not
    rewrite (they are left alone)."""
    old = sorted({p.name for pat in patterns for p in out.glob(pat)
                  if p.is_file() and p.stat().st_mtime < since - 1.0})
    if old:
        print(f"ftcbed: note: {out}/ still holds files of an earlier run, not rewritten: "
              + ", ".join(old), file=sys.stderr)


def json_default(o):
    import numpy as np  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def load_record(path):
    """(columns, meta) of a record file, its columns read from the file when asked for
    (ftcbed.flight.record.Record.open: a long record is never all in RAM)."""
    from ftcbed.flight.record import RecordError, load_record  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    input_path(path)
    try:
        return load_record(path, lazy=True)
    except RecordError as e:
        raise BadInput(str(e)) from None


def input_path(path) -> None:
    """BadInput (exit 2, one line) for an input path the system refuses (a name over its
    limit, a loop of symlinks, no permission); a missing one is left to the reader."""
    try:
        os.stat(path)
    except FileNotFoundError:
        return
    except OSError as e:
        raise BadInput(f"{short_path(path)}: {e.strerror or e}") from None


SET_HELP = ("override a scenario field before validation, e.g. --set duration_s=20, "
             "--set faults.0.magnitude=0.5, --set initial.start=zero; VALUE is YAML "
             "(repeatable; checked like the file, errors say '--set')")


FORCE_HELP = ("go past the limits on a run's estimated record memory (2 GiB) and plant "
               "steps (2e7); see docs/cli.md, Limits")


def scenario_args(sp):
    sp.add_argument("scenario", metavar="SCENARIO",
                    help="scenario YAML file (see 'ftcbed list', docs/scenarios.md)")
    sp.add_argument("--seed", type=int, metavar="N",
                    help="override the scenario's seed (wind realisation)")
    sp.add_argument("--set", action="append", metavar="KEY=VALUE", help=SET_HELP)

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

