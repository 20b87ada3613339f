"""Mutation testing of the physics, wind, observer, filter and metrics modules.

    .venv/bin/python tests/mutation/run_mutation.py MODULE [--rev REV] [--tests SET]
                                                    [--json FILE]

MODULE is a key of MODULES below. The mutants are mutmut's (mutmut 2.5, its operators:
numbers, operators, comparisons, keywords, names, strings, arguments, decorators; pip
install -e '.[mutation]'), one at a time; each is tested with the module's fast tests
(`pytest -x`, the tests that target the module first, so a kill is quick).

Why not `mutmut run`: it starts a new Python per mutant, and on this shared two-core
machine importing numpy/scipy/jsbsim alone takes 5-10 s under load; here one parent
process imports those libraries once and forks a child per mutant, in which the
project's modules (never imported by the parent) are imported fresh from the mutated
file. (mutmut 2's own runner also counts a collection error, pytest exit code 2, as a
surviving mutant; here any non-zero exit is a kill.) Bytecode caching is off, so a
mutant is never hidden by a stale .pyc.

The run happens in a scratch copy of the repository (the working tree, or
`git archive REV` with --rev), never in the working tree itself. Mutated: only the
functions in the module's scope (None: the whole file); lines that only build an
error message (starting with raise or a string) are left out: messages are checked by
the input-error tests, not the physics tests selected here.

--sample N tests a seeded random subset of N mutants (the same subset before and after
when the module's source is the same). Prints killed / survived / timeout, the score (killed + timeout) / tested, and each
survivor by its key (mutant_key: the function around it, the whole statement before and
after; with how many mutants of the file share that key). Results and the verdicts:
docs/testing.md.
"""
from __future__ import annotations

import argparse
import ast
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# path, scope (functions/methods mutated; None = the whole file), test sets: "after" is the
# targeted fast subset of today's tests (the cheap, most targeted tests first: `-x` stops at
# the first failure, so a kill costs little and a survivor costs the whole subset);
# "before", where there is one, the set of an earlier revision (--rev).
# the Python-mode check that each kernel is declared one (a dropped @kernel runs the same as
# Python; compiled, it does not compile): first in every kernel module's subset
_DECLARED = "tests/test_jit.py::test_the_kernels_are_declared_kernels_in_either_mode"
# the laws' test subsets, shared by the law modules' keys
_LAW_SUBSETS = [
        [_DECLARED, "tests/test_backstepping_design.py", "tests/test_airspeed_hold.py",
         "tests/test_filters.py::test_the_slopes_are_the_derivatives_of_sat_and_h",
         "tests/test_prefilter.py", "tests/test_sensors.py::test_actuator_model_rate_limit_and_lag"],
        ["tests/test_baselines.py", "-m", "not slow", "-k", "not closed_loop_paper_calm_ideal"],
        ["tests/test_closed_loop_ideal.py::test_continuous_reference_near_independent_reconstruction",
         "tests/test_closed_loop_ideal.py::test_digital_100hz_within_10pct_of_continuous"]]

MODULES = {
    "ideal": ("fdm/ideal.py", ["air_relative", "dynamics", "trim", "_rk4"], {
        "before": ["tests/test_fly.py::test_advance_equals_step",
                   "tests/test_input_checks.py::test_ideal_throttle_stuck_holds_the_thrust",
                   "tests/test_closed_loop_ideal.py::test_forward_euler_filters_chatter_in_the_loop",
                   "tests/test_closed_loop_ideal.py::test_same_scenario_twice_bit_identical",
                   "tests/test_closed_loop_ideal.py::test_first_order_spike_lasts_about_10ms"],
        "after": ["tests/test_ideal_reference.py", "tests/test_wind_headings.py",
                  "tests/test_fly.py::test_advance_equals_step",
                  "tests/test_input_checks.py::test_ideal_throttle_stuck_holds_the_thrust",
                  "tests/test_closed_loop_ideal.py::test_forward_euler_filters_chatter_in_the_loop",
                  "tests/test_closed_loop_ideal.py::test_same_scenario_twice_bit_identical",
                  "tests/test_closed_loop_ideal.py::test_first_order_spike_lasts_about_10ms"],
    }),
    "wind": ("fdm/wind.py", ["SteadyWind.ned_mps", "paper56_as_physical",
                             "SyntheticWind.sample"], {
        "before": ["tests/test_wind.py", "-m", "not slow"],
        "after": ["tests/test_wind_headings.py", "tests/test_wind_sample.py", "tests/test_wind.py",
                  "-m", "not slow"],
    }),
    # the formulas are kernels (each in its part's module), mutated as Python (FTCBED_JIT=0)
    "observer": ("controller/observer.py", ["observer_output", "bound_rate", "observer_heun",
                                          "observer_correct", "observer_commit"], {
        "before": ["tests/test_observer.py", "-k", "not closed_loop"],
        "after": [[_DECLARED], ["tests/test_observer.py", "-k", "not closed_loop"],
                  ["tests/test_backstepping_design.py", "-k", "observer"]],
    }),
    # the filter's equations, its gains and its tick step (filter_update, filter_params): the
    # whole file since issue 28 (the five-function scope "filter5" is the older measurement)
    "filter": ("controller/fixed_time_filter.py", None, {
        "after": [_DECLARED, "tests/test_filters.py", "tests/test_filter_root.py"],
    }),
    "filter5": ("controller/fixed_time_filter.py", ["filter_h", "filter_dh", "filter_slope_at_zero",
                                          "implicit_euler_error", "filter_step"], {
        "before": ["tests/test_filters.py"],
        "after": ["tests/test_filters.py"],
    }),
    "metrics": ("ftcbed/flight/metrics.py", None, {
        "before": ["tests/test_campaign.py::test_campaign_rows_and_statistics"],
        "after": [["tests/test_metrics.py"],
                  ["tests/test_properties.py", "-k", "iae or settling or window"]],
    }),
    # --- issue 28: the modules that hold the physics, laws, faults, sensors, store, metrics
    #     and telemetry; the kernels' modules mutated as Python (FTCBED_JIT=0, as all are)
    # the laws' equations and ticks (in controller/kernels.py until 1340760, measured there as
    # "laws"; now each in its concept module)
    "proposed": ("controller/proposed.py", None, {"after": _LAW_SUBSETS + [
        ["tests/test_law_records.py"]]}),
    "fractional": ("controller/fractional.py", None, {"after": _LAW_SUBSETS}),
    # the tick's steps both laws share (observer input, observer channels, commit, diagnostics)
    "backstepping": ("controller/backstepping.py", None, {"after": [
        [_DECLARED],
        ["tests/test_backstepping_design.py", "tests/test_observer.py", "-k", "not closed_loop"],
        ["tests/test_sensors.py", "-k", "actuator_model or applied_surface or command_input"],
        ["tests/test_baselines.py", "-m", "not slow", "-k", "not closed_loop_paper_calm_ideal"],
        ["tests/test_law_records.py"],
        ["tests/test_closed_loop_ideal.py::test_continuous_reference_near_independent_reconstruction",
         "tests/test_closed_loop_ideal.py::test_digital_100hz_within_10pct_of_continuous"]]}),
    # sat and its slope: called by the observer, the proposed law's virtual controls and the
    # filter's h (the tests of each, the unit checks first)
    "smooth_sign": ("controller/smooth_sign.py", None, {"after": [
        [_DECLARED, "tests/test_filters.py", "tests/test_backstepping_design.py"],
        ["tests/test_observer.py", "-k", "not closed_loop"],
        ["tests/test_closed_loop_ideal.py::test_continuous_reference_near_independent_reconstruction"]]}),
    # the servo model inside the controller (observer_input: actuator_model)
    "actuator_model": ("controller/actuator_model.py", None, {"after": [
        [_DECLARED],
        ["tests/test_sensors.py", "-k", "actuator_model or applied_surface or command_input"],
        ["tests/test_backstepping_design.py", "-k", "actuator_model or observer_sees"]]}),
    "airspeed_hold": ("controller/airspeed_hold.py", None, {"after": [
        [_DECLARED, "tests/test_airspeed_hold.py"], ["tests/test_baselines.py", "-k", "pid"]]}),
    "prefilter": ("controller/prefilter.py", None, {"after": [
        _DECLARED, "tests/test_prefilter.py",
        "tests/test_closed_loop_ideal.py::test_continuous_reference_near_independent_reconstruction"]}),
    "pid": ("controller/pid.py", None, {"after": ["tests/test_baselines.py", "-k", "pid"]}),
    "paper_model": ("fdm/paper_model.py", None, {"after": [
        "tests/test_paper_model.py",
        "tests/test_closed_loop_ideal.py::test_continuous_reference_near_independent_reconstruction",
        "tests/test_jsbsim_plant.py::test_d_true_recovery_in_calm_air",
        "tests/test_backstepping_design.py::test_the_tick_feeds_f2_as_minus_the_models_gamma_rate"]}),
    "actuator": ("fdm/actuator.py", None, {"after": [
        ["tests/test_actuator.py", "tests/test_open_testbed.py::test_capabilities_decide_notes_not_names",
         "tests/test_open_testbed.py::test_every_plant_conforms[ideal+actuator]"]]}),
    "faults": ("fdm/faults.py", None, {"after": [
        ["tests/test_fault_schedule.py", "tests/test_ideal_kernel.py::test_surface_fault_model",
         "tests/test_ideal_kernel.py::test_thrust_fault_model"],
        ["tests/test_scenario.py", "-k", "fault or intermittent or conflicts or bias"],
        ["tests/test_fault_signs.py", "-k", "ideal"],
        ["tests/test_properties.py", "-k", "schedule"],
        ["tests/test_surface_faults.py::test_surface_fold_by_target_and_order"]]}),
    "sensors": ("fdm/sensors.py", None, {"after": [
        "tests/test_sensors.py", "-k", "not scenarios and not exit_2 and not actuator_model "
        "and not applied_surface and not command_input"]}),
    "dryden": ("fdm/dryden.py", None, {"after": [
        ["tests/test_wind.py", "-m", "not slow", "-k",
         "parameters or sigma_q or discretisation or psd or sigma_within or stationary or seed "
         "or plant_step or gust_sign or fades_in"],
        ["tests/test_first_order_recursion.py", "-k", "not import_scipy"],
        ["tests/test_wind_segments.py", "-k", "whole_grid"]]}),
    "trim": ("fdm/jsbsim/trim.py", None, {"after": [
        "tests/test_jsbsim_plant.py::test_trim_matches_the_analytic_trim",
        "tests/test_jsbsim_plant.py::test_open_loop_from_trim_holds_altitude",
        "tests/test_aircraft_trim_march.py", "tests/test_aircraft_engines.py",
        # ftcbed's own solver and its TrimError (the others trim where JSBSim's trim works)
        "tests/test_aircraft_identify.py::test_own_solver_matches_jsbsim_trim",
        "tests/test_aircraft_identify.py::test_no_trim_names_residuals_and_bound",
        "tests/test_aircraft_identify.py::test_no_trim_above_a_throttle_floor_names_the_lower_limit",
        "tests/test_aircraft_identify.py::test_a_jsbsim_trim_off_in_udot_alone_is_not_taken",
        "tests/test_aircraft_identify.py::"
        "test_own_solver_starts_at_zero_elevator_when_the_travel_holds_it",
        "tests/test_aircraft_identify.py::test_a_jsbsim_trim_on_a_travel_limit_is_taken",
        "tests/test_aircraft_glider.py",
        # the fly-by-wire integrator's trim (fbw_preset_trim, settle_throttle)
        "tests/test_aircraft_fbw_integrator.py"]}),
    # the generated FCS: the file test first (a changed XML fails it at once), then the
    # chains flown on JSBSim
    "fcs": ("fdm/jsbsim/fcs.py", None, {"after": [
        ["tests/test_surface_faults.py::test_native_fcs_file_is_the_generated_one",
         "tests/test_lateral_hold_one_source.py", "tests/test_aircraft_fbw.py"],
        ["tests/test_surface_faults.py", "tests/test_fault_signs.py", "-k", "jsbsim or not ideal"],
        ["tests/test_jsbsim_lateral.py::test_fcs_hold_is_the_declared_law_one_step_late"],
        ["tests/test_aircraft_norm_surface.py"]]}),
    # the channel main added after the `fcs` run (the T38's normalised-only elevator)
    "fcs_norm": ("fdm/jsbsim/fcs.py", ["norm_surface_channel"], {"after": [
        "tests/test_aircraft_norm_surface.py"]}),
    "store": ("ftcbed/campaign/store.py", None, {"after": [
        ["tests/test_content_hashes.py", "tests/test_properties.py::"
         "test_store_key_is_stable_under_reordering_of_equivalent_yaml"],
        ["tests/test_campaign_store.py", "-k", "verify_refuses or users_files or planned_size "
         "or covers_what or flat_metrics"],
        ["tests/test_provenance.py"]]}),
    "telemetry": ("ftcbed/outputs/telemetry.py", None, {"after": [
        "tests/test_telemetry.py", "-k", "not live and not stream and not mavlogdump",
        ]}),
    "schema": ("ftcbed/scenario/schema.py", None, {"after": [
        "tests/test_scenario.py", "tests/test_config_limits.py", "-k",
        "not fresh_process and not fifo and not dev_zero"]}),
}

# imported once by the parent (the children inherit them); never a project module
PRELOAD = ("numpy", "scipy.integrate", "scipy.signal", "scipy.linalg", "jsbsim", "yaml",
           "matplotlib", "pymavlink.mavutil", "pytest")


def scratch_copy(dest: Path, rev: str | None) -> None:
    if rev:
        arch = subprocess.run(["git", "archive", rev], cwd=ROOT, check=True,
                              capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(dest)], input=arch, check=True)
    else:
        files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT,
                               check=True, capture_output=True, text=True).stdout.split()
        for f in files:
            src = ROOT / f
            if src.is_file():
                (dest / f).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(src, dest / f)


def spans(source: str, names) -> list[tuple[int, int]] | None:
    if not names:
        return None
    out, found = [], set()

    def walk(node, prefix):
        for ch in ast.iter_child_nodes(node):
            if isinstance(ch, (ast.FunctionDef, ast.ClassDef)):
                q = f"{prefix}{ch.name}"
                if q in names:
                    out.append((ch.lineno, ch.end_lineno))
                    found.add(q)
                walk(ch, q + ".")
    walk(ast.parse(source), "")
    if set(names) - found:
        raise SystemExit(f"scope: no function {sorted(set(names) - found)} in the file")
    return out


def list_mutants(path: str, source: str, scope):
    from mutmut import Context, list_mutations
    sp = spans(source, scope)
    keep = []
    for mid in list_mutations(Context(source=source, filename=path)):
        line = mid.line.strip()
        n = mid.line_number + 1
        if line.startswith(("raise ", 'f"', '"', "f'", "'")):
            continue
        if sp is not None and not any(a <= n <= b for a, b in sp):
            continue
        keep.append(mid)
    return keep


def mutated(path: str, source: str, mid) -> str:
    from mutmut import Context, mutate
    return mutate(Context(source=source, mutation_id=mid, filename=path))[0]


def _statement_span(tree: ast.AST, first: int, last: int) -> tuple[int, int, str]:
    """The 1-based lines (a, b) of the innermost statement holding source lines first..last
    (a compound statement's header only, decorators included, when the change lies in it),
    and the qualified name of the function or class around it ("<module>": none; a change
    in a def line or a decorator: that function)."""
    best, qual, ctx = None, "<module>", None

    def walk(node, prefix):
        nonlocal best, qual, ctx
        for ch in ast.iter_child_nodes(node):
            if not isinstance(ch, ast.stmt):
                continue
            a = min([ch.lineno] + [d.lineno for d in getattr(ch, "decorator_list", [])])
            b = ch.end_lineno
            if not (a <= first and last <= b):
                continue
            body = getattr(ch, "body", None)
            head_end = body[0].lineno - 1 if body and isinstance(body, list) else b
            if isinstance(ch, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                name = f"{prefix}{ch.name}"
                if last <= head_end:   # the def/class line or a decorator: that function
                    best, qual = (a, head_end), name
                    return
                qual, ctx = name, None
                walk(ch, name + ".")
                return
            if last <= head_end:
                best = (a, head_end)
                return
            best, ctx = (a, b), (a, head_end)
            walk(ch, prefix)
            if best != (a, b):
                return
            ctx = None
            return
    walk(tree, "")
    if best is None:
        best = (first, last)
    return best[0], best[1], qual, ctx


def mutant_key(source: str, new: str) -> dict:
    """What a mutant changes: `function` (qualified name of the function or class around the
    change, "<module>" at module level), `before` and `after` (every line of the changed
    statement, dedented: the header only of a compound statement whose header changed), and
    `context` (the header of the compound statement around it, e.g. `if r == 0.0:`; None
    directly in a function body), `line` (the statement's first line, 1-based)."""
    import textwrap
    old_l, new_l = source.split("\n"), new.split("\n")
    p = 0
    while p < min(len(old_l), len(new_l)) and old_l[p] == new_l[p]:
        p += 1
    s = 0
    while (s < min(len(old_l), len(new_l)) - p and old_l[-1 - s] == new_l[-1 - s]):
        s += 1
    first, last = p + 1, max(p + 1, len(old_l) - s)
    while first < last and not old_l[first - 1].strip():   # a blank line removed with it
        first += 1
    a, b, qual, ctx = _statement_span(ast.parse(source), first, last)
    d = len(new_l) - len(old_l)
    a = min(a, p + 1)
    before = textwrap.dedent("\n".join(old_l[a - 1:b])).strip("\n")
    after = textwrap.dedent("\n".join(new_l[a - 1:b + d])).strip("\n")
    context = (textwrap.dedent("\n".join(old_l[ctx[0] - 1:ctx[1]])).strip("\n")
               if ctx else None)
    return {"function": qual, "before": before, "after": after, "context": context, "line": a}


def key_counts(path: str, source: str, keys: list[dict]) -> list[tuple[int, int]]:
    """For each key in `keys`: how many mutants of the whole file (not only the sample) share
    its (function, before, after), and which of them it is (1-based, in line order: the
    `occurrence` a verdict names when the key alone is ambiguous)."""
    from mutmut import Context, list_mutations
    texts = {k["before"] for k in keys}
    lines: dict = {}
    for mid in list_mutations(Context(source=source, filename=path)):
        if not any(mid.line.strip() and mid.line.strip() in t for t in texts):
            continue
        k = mutant_key(source, mutated(path, source, mid))
        lines.setdefault((k["function"], k["before"], k["after"]), []).append(k["line"])
    out = []
    for k in keys:
        ls = sorted(lines.get((k["function"], k["before"], k["after"]), []))
        out.append((len(ls), ls.index(k["line"]) + 1 if k["line"] in ls else 0))
    return out


def package_dirs(work: Path) -> dict[str, Path]:
    """The package -> folder map of the copy's pyproject.toml ([tool.setuptools.package-dir]:
    ftcbed.fdm is fdm/, ftcbed.controller is controller/, ...)."""
    import tomllib
    pd = tomllib.loads((work / "pyproject.toml").read_text())["tool"]["setuptools"]["package-dir"]
    return {name: work / folder for name, folder in pd.items()}


class _CopyFinder:
    """Finds the packages of package-dir in the scratch copy. Without it the editable install's
    finder (setuptools' __editable__ finder, on sys.meta_path) maps ftcbed.fdm and
    ftcbed.controller to the working tree, and every mutant of fdm/ or controller/ would be
    tested against the unmutated source (it would survive)."""

    def __init__(self, dirs: dict[str, Path]):
        self.dirs = dirs

    def find_spec(self, fullname, path=None, target=None):
        d = self.dirs.get(fullname)
        if d is None:
            return None
        import importlib.util
        init = d / "__init__.py"
        if init.is_file():
            return importlib.util.spec_from_file_location(fullname, init,
                                                          submodule_search_locations=[str(d)])
        from importlib.machinery import ModuleSpec
        spec = ModuleSpec(fullname, None, is_package=True)
        spec.submodule_search_locations = [str(d)]
        return spec


def import_from(work: Path) -> None:
    """In a child: every project package is imported from `work` (none is imported yet)."""
    sys.meta_path.insert(0, _CopyFinder(package_dirs(work)))


def module_name(work: Path, path: str) -> str:
    """The import name of the file `path` of the copy (fdm/ideal.py -> ftcbed.fdm.ideal)."""
    f = (work / path).resolve()
    for name, d in sorted(package_dirs(work).items(), key=lambda kv: -len(str(kv[1]))):
        try:
            rel = f.relative_to(d.resolve())
        except ValueError:
            continue
        return ".".join([name, *rel.with_suffix("").parts])
    raise SystemExit(f"{path}: in no package of pyproject.toml's package-dir")


def check_resolution(work: Path, path: str) -> None:
    """Stop unless a child imports the module under test from the copy's file."""
    name = module_name(work, path)
    pid = os.fork()
    if pid == 0:
        try:
            os.chdir(work)
            sys.path.insert(0, str(work))
            import_from(work)
            import importlib
            f = Path(importlib.import_module(name).__file__).resolve()
            os._exit(0 if f == (work / path).resolve() else 3)
        except BaseException:
            os._exit(4)
    _, status = os.waitpid(pid, 0)
    code = os.waitstatus_to_exitcode(status)
    if code:
        raise SystemExit(f"{name} is not imported from the scratch copy (child exit {code})")


def groups(tests) -> list[list[str]]:
    """A test set as pytest command lines: a list of arguments is one, a list of lists is
    several, run in turn (pytest takes one -k and one -m per command line)."""
    return [list(g) for g in tests] if tests and isinstance(tests[0], list) else [list(tests)]


def run_tests(work: Path, args, timeout_s: float) -> tuple[str, float]:
    """Fork; the child runs pytest on the test set `args` in `work` (`groups`), stopping at
    the first failure. Returns (status, seconds)."""
    t0 = time.monotonic()
    pid = os.fork()
    if pid == 0:  # child
        try:
            os.chdir(work)
            sys.path.insert(0, str(work))
            # a fresh aircraft cache per run: a wrapped aircraft cached by an earlier run
            # (keyed by its files and WRAPPER_VERSION, not by fdm/jsbsim/fcs.py) would hide
            # the mutated generator
            os.environ["FTCBED_CACHE_DIR"] = tempfile.mkdtemp(prefix="cache-", dir=work)
            import_from(work)
            fd = os.open(os.devnull, os.O_WRONLY)
            os.dup2(fd, 1)
            os.dup2(fd, 2)
            import pytest
            for group in groups(args):
                rc = pytest.main(["-x", "-q", "-p", "no:cacheprovider", *group])
                if int(rc) != 0:
                    os._exit(1)
            os._exit(0)
        except BaseException:
            os._exit(1)
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            code = os.waitstatus_to_exitcode(status)
            return ("survived" if code == 0 else "killed"), time.monotonic() - t0
        if time.monotonic() - t0 > timeout_s:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            return "timeout", time.monotonic() - t0
        time.sleep(0.02)


def run_module(name: str, a) -> dict | None:
    """Mutate module `name` in a fresh scratch copy; the result (None: the unmutated tests fail)."""
    path, scope, sets = MODULES[name]
    tests = sets.get(a.tests or ("before" if a.rev else "after"), sets["after"])
    with tempfile.TemporaryDirectory(prefix=f"ftcbed-mutation-{name}-") as d:
        work = Path(d)
        scratch_copy(work, a.rev)
        check_resolution(work, path)
        target = work / path
        source = target.read_text()
        mids = list_mutants(path, source, scope)
        n_all = len(mids)
        if a.sample and a.sample < n_all:
            import random
            pick = sorted(random.Random(a.sample_seed).sample(range(n_all), a.sample))
            mids = [mids[i] for i in pick]
        print(f"[{name}] {path}: {len(mids)} of {n_all} mutants in scope "
              f"{scope or 'whole file'}; tests: "
              f"{' | '.join(' '.join(g) for g in groups(tests))}", flush=True)
        if a.list:
            return {"module": path, "mutants_in_scope": n_all}
        base, t_base = run_tests(work, tests, 1e9)
        if base != "survived":
            print(f"[{name}] the tests fail without any mutant: fix them first", file=sys.stderr)
            return None
        timeout = max(2.5 * t_base, t_base + 10.0)  # a hanging or diverging mutant is a kill
        print(f"[{name}] unmutated tests pass in {t_base:.1f} s; timeout {timeout:.0f} s a mutant",
              flush=True)
        count = {"killed": 0, "survived": 0, "timeout": 0}
        survivors, timeouts = [], []
        t_start = time.monotonic()
        for k, mid in enumerate(mids):
            new = mutated(path, source, mid)
            target.write_text(new)
            status, _ = run_tests(work, tests, timeout)
            target.write_text(source)
            count[status] += 1
            if status != "killed":
                entry = mutant_key(source, new)
                (survivors if status == "survived" else timeouts).append(entry)
                print(f"  {status.upper()} {entry['function']} line {entry['line']}: "
                      f"{entry['before']!r}  ->  {entry['after']!r}", flush=True)
            if (k + 1) % 10 == 0:
                print(f"  {k + 1}/{len(mids)} ({time.monotonic() - t_start:.0f} s)", flush=True)
        for e, (n, k) in zip(survivors + timeouts, key_counts(path, source, survivors + timeouts)):
            # mutants of the file with this key (>1: a verdict names the occurrence k)
            e["same_key"], e["occurrence"] = n, k
        tested = sum(count.values())
        score = (count["killed"] + count["timeout"]) / tested if tested else float("nan")
        res = {"name": name, "module": path, "scope": scope, "tests": tests, "rev": a.rev,
               **count, "mutants": tested, "mutants_in_scope": n_all,
               "sample_seed": a.sample_seed if a.sample else None, "score": round(score, 4),
               "baseline_s": round(t_base, 2), "timeout_s": round(timeout, 1),
               "wall_s": round(time.monotonic() - t_start, 1), "survivors": survivors,
               "timeouts": timeouts}
        print(json.dumps({k: v for k, v in res.items()
                          if k not in ("survivors", "timeouts", "tests")}), flush=True)
        return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("module", nargs="+", choices=sorted(MODULES) + ["all"],
                    help="one or more keys of MODULES (all: every one), measured one at a time")
    ap.add_argument("--rev", help="mutate this git revision (e.g. the commit before the tests)")
    ap.add_argument("--tests", default=None, choices=("before", "after"),
                    help="test set (default: before with --rev, after without)")
    ap.add_argument("--json", help="also write the result here (one module)")
    ap.add_argument("--out-dir", help="also write each module's result to DIR/NAME.json")
    ap.add_argument("--list", action="store_true", help="count the mutants only, test nothing")
    ap.add_argument("--sample", type=int, default=0,
                    help="test only N mutants drawn at random (seeded, --sample-seed; the "
                         "same N for the same source, so before and after compare)")
    ap.add_argument("--sample-seed", type=int, default=17)
    a = ap.parse_args(argv)
    names = list(MODULES) if "all" in a.module else a.module
    sys.dont_write_bytecode = True
    os.environ["PYTHONDONTWRITEBYTECODE"] = "1"
    os.environ["FTCBED_JIT"] = "0"   # the kernels as Python: a mutant is not recompiled
    os.environ.setdefault("MPLBACKEND", "Agg")
    os.environ.setdefault("JSBSIM_DEBUG", "0")
    for m in PRELOAD:
        __import__(m)
    failed = 0
    for name in names:
        res = run_module(name, a)
        if res is None:
            failed += 1
            continue
        if a.list:
            continue
        if a.json and len(names) == 1:
            Path(a.json).write_text(json.dumps(res, indent=1) + "\n")
        if a.out_dir:
            Path(a.out_dir).mkdir(parents=True, exist_ok=True)
            (Path(a.out_dir) / f"{name}.json").write_text(json.dumps(res, indent=1) + "\n")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
