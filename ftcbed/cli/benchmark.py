"""`ftcbed benchmark list|show|run|report|compare`: the FTC benchmark (docs/benchmark.md).

The project's speed benchmarks are in bench/; this is the fault-tolerant-control one.
"""
from __future__ import annotations

import argparse
import difflib
import json
import signal
import sys
from pathlib import Path

from ftcbed.cli.common import ExitCode as Exit

# Exit.TERMINATED: a flight failed (timeout, error: not judged); Exit.SIGINT / SIGTERM: stopped


def register(subparsers) -> argparse.ArgumentParser:
    b = subparsers.add_parser("benchmark", help="the FTC benchmark: versioned suites, "
                              "score a law, reports, paired comparison",
                              description=__doc__.splitlines()[0])
    bs = b.add_subparsers(dest="benchmark_command", required=True, metavar="ACTION")
    bs.add_parser("list", help="the packaged suites")
    sh = bs.add_parser("show", help="a suite's parts, hash and tiers")
    sh.add_argument("suite", metavar="SUITE", help="a packaged suite's name or a suite file")
    sh.add_argument("--json", action="store_true", help="print JSON")
    r = bs.add_parser("run", help="fly a tier for one law into a result folder (resumable)")
    r.add_argument("suite", metavar="SUITE")
    r.add_argument("--tier", default="quick", help="quick (default), standard or full")
    r.add_argument("--controller", required=True, metavar="NAME",
                   help="a built-in law or a module:Class plug-in (importable from the "
                        "working directory)")
    r.add_argument("--out", required=True, metavar="DIR", help="result folder (a run store)")
    r.add_argument("--executor", choices=("local", "dask"), default="local")
    r.add_argument("--jobs", type=int, default=1, metavar="N")
    r.add_argument("--scheduler", metavar="ADDR", help="Dask scheduler address")
    r.add_argument("--timeout-s", type=float, default=600.0, metavar="S",
                   help="wall-clock limit per flight (a timeout is 'failed', not 'lost')")
    r.add_argument("--force", action="store_true", help="fly every run again")
    rp = bs.add_parser("report", help="tables, figures and the HTML page of result folders")
    rp.add_argument("results", nargs="+", metavar="DIR")
    rp.add_argument("--out", required=True, metavar="DIR")
    rp.add_argument("--style", choices=("screen", "paper"), default="screen")
    rp.add_argument("--format", default="png", metavar="LIST", help="png, pdf, svg")
    rp.add_argument("--screenshot", metavar="PNG",
                    help="also write a screenshot of the HTML page (headless Chromium)")
    rp.add_argument("--docs", metavar="MD",
                    help="also rewrite the generated section of this Markdown file "
                         "(docs/benchmark.md) and write benchmark-page.png beside it")
    c = bs.add_parser("compare", help="paired comparison of two laws' results")
    c.add_argument("a", metavar="A")
    c.add_argument("b", metavar="B")
    c.add_argument("--json", action="store_true")
    b.set_defaults(func=main)
    return b


def _err(msg: str) -> int:
    print(f"ftcbed: error: {msg}", file=sys.stderr)
    return Exit.BAD_INPUT


def main(args) -> int:
    from ftcbed.benchmark import suite as S  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.scenario.config import ConfigError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    try:
        return _ACTIONS[args.benchmark_command](args, S)
    except ConfigError as e:
        return _err(str(e).splitlines()[0])
    except (ValueError, FileNotFoundError) as e:
        return _err(str(e))


def _list(args, S) -> int:
    for name in S.suite_names():
        s = S.load_suite(name)
        print(f"{name}  sha256 {s.sha256[:16]}  {s.file.scope}  tiers: {', '.join(s.tiers)}")
    return Exit.OK


def _show(args, S) -> int:
    d = S.describe(S.load_suite(args.suite))
    if args.json:
        print(json.dumps(d, indent=1))
        return Exit.OK
    print(f"{d['name']} (version {d['version']}, sha256 {d['sha256']})\n{d['description']}")
    print(f"scope: {d['scope']}\nairframes: {', '.join(d['airframes'])}")
    print("faults:")
    for k, v in d["faults"].items():
        print(f"  {k}: {v}")
    print(f"onsets: {', '.join(f'{o:g} s' for o in d['onsets_s'])}\n"
          f"winds: {', '.join(d['winds'])}\nsensors: {', '.join(d['sensors'])}\ntiers:")
    for k, t in d["tiers"].items():
        print(f"  {k}: {t['cases']} cases, {t['flights_per_law']} flights per law "
              f"({t['deterministic_cases']} deterministic cases flown once); {t['cost']}")
    if d["pinned_by_builder"]:
        print("pinned by the builder (the settings it was defined with, under its base): "
              + json.dumps(d["pinned_by_builder"]))
    return Exit.OK


def _run(args, S) -> int:

    from ftcbed.benchmark.score import RESULT_FILE, run_benchmark  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.campaign.store import StoreBusy  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.registry import RegistryError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.cli.common import BadInput, check_out_folder  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    if args.jobs < 1:
        return _err("--jobs: must be >= 1")
    s = S.load_suite(args.suite)
    if args.tier not in s.tiers:
        close = difflib.get_close_matches(args.tier, list(s.tiers), 1, 0.6)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        return _err(f"--tier {args.tier}: no such tier of {s.name} "
                    f"({', '.join(s.tiers)}){hint}")
    try:
        check_out_folder(Path(args.out), "benchmark run")
    except BadInput as e:
        return _err(str(e))
    if ":" in args.controller:
        sys.path.insert(0, str(Path.cwd()))
    state = {"sig": None}

    def on_signal(signum, frame):
        state["sig"] = signum

    old = {g: signal.signal(g, on_signal) for g in (signal.SIGINT, signal.SIGTERM)}
    try:
        doc = run_benchmark(s, args.tier, args.controller, args.out, executor=args.executor,
                            jobs=args.jobs, scheduler=args.scheduler, timeout_s=args.timeout_s,
                            force=args.force, progress=True, stop=lambda: state["sig"] is not None)
    except (StoreBusy, RegistryError) as e:
        return _err(str(e))
    finally:
        for g, h in old.items():
            signal.signal(g, h)
    if doc.get("interrupted"):
        by = signal.Signals(state["sig"] or signal.SIGINT).name
        print(f"ftcbed: interrupted ({by}): {doc['done']} of {doc['flights']} flights in "
              f"{args.out} (no {RESULT_FILE} written; the same command resumes)",
              file=sys.stderr)
        return Exit.SIGTERM if by == "SIGTERM" else Exit.SIGINT
    n = doc["counts"]
    agg = doc["aggregate"]["score"]
    print(f"{doc['controller']} on {doc['suite']} {doc['tier']}: score "
          f"{'n/a' if agg is None else f'{agg:.2f}'}; {n['survived']} survived, {n['lost']} "
          f"lost, {n['failed']} failed of {len(doc['rows'])} flights; "
          f"result sha256 {doc['result_sha256']}; {doc['run']['wall_time_s']:.0f} s wall")
    if state["sig"] is not None:     # it came after the last flight: the result is whole
        return Exit.SIGTERM if state["sig"] == signal.SIGTERM else Exit.SIGINT
    return Exit.OK if not n["failed"] else Exit.TERMINATED


def _report(args, S) -> int:
    from ftcbed.benchmark.report import write_report  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.benchmark.score import load_result  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    from ftcbed.cli.common import BadInput, check_file_out, check_out_folder  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    try:
        check_out_folder(Path(args.out), "benchmark report")
        if args.screenshot:
            check_file_out(Path(args.screenshot), "--screenshot")
    except BadInput as e:
        return _err(str(e))
    results = [load_result(p) for p in args.results]
    formats = tuple(f.strip() for f in args.format.split(","))
    paths = write_report(results, args.out, style=args.style, formats=formats)
    if args.screenshot:
        from ftcbed.benchmark.browser import screenshot  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
        screenshot(paths["benchmark.html"], Path(args.screenshot))
        paths["screenshot"] = Path(args.screenshot)
    if args.docs:
        from ftcbed.benchmark.report import write_docs  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
        for i, p in enumerate(write_docs(results, args.docs, paths["benchmark.html"])):
            paths[f"docs{i}"] = p
    for p in paths.values():
        print(p)
    return Exit.OK


def _compare(args, S) -> int:
    from ftcbed.benchmark.score import compare_results, load_result  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    a, b = load_result(args.a), load_result(args.b)
    if a == b:
        raise ValueError(f"{args.a} and {args.b} are the same benchmark result "
                         f"({a['controller']}): nothing to compare")
    d = compare_results(a, b)
    if d["a"] == d["b"]:          # one law flown twice: name each result by its path
        d["a"], d["b"] = f"{d['a']} ({args.a})", f"{d['b']} ({args.b})"
    if args.json:
        print(json.dumps(d, indent=1))
        return Exit.OK
    sv = d["survival"]
    print(f"{d['b']} vs {d['a']} on {d['suite']} {d['tier']}: {d['n_pairs']} pairs by "
          f"(case, seed), {d['n_failed_pairs']} with a failed flight left out")
    p = sv["sign_test_p"]
    print(f"  survival: only {d['a']} survived {sv['only_a_survived']}, only {d['b']} "
          f"{sv['only_b_survived']} (sign test p = {'n/a' if p is None else f'{p:.3g}'})")
    print(f"  {'metric':24s} {'n':>4s} {'mean b-a':>10s} {'95 % bootstrap CI':>22s} "
          f"{'b<a':>4s} {'b>a':>4s} {'sign p':>7s}")
    for _k, st in d["metrics"].items():
        name = f"{st['label']} [{st['unit']}]"
        if not st["n"]:
            print(f"  {name:24s} {0:4d}")
            continue
        print(f"  {name:24s} {st['n']:4d} {st['mean_diff']:10.4g} "
              f"[{st['ci_low']:9.4g}, {st['ci_high']:9.4g}] {st['b_lower']:4d} "
              f"{st['b_higher']:4d} {st['sign_test_p']:7.3g}" if st["sign_test_p"] is not None
              else f"  {name:24s} {st['n']:4d} {st['mean_diff']:10.4g} (all ties)")
    return Exit.OK


_ACTIONS = {"list": _list, "show": _show, "run": _run, "report": _report, "compare": _compare}
