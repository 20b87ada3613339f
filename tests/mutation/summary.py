"""The mutation scores table of docs/testing.md from run_mutation.py's results.

    .venv/bin/python tests/mutation/summary.py [DIR]            (DIR: run_mutation.py --out-dir;
                                                                 default bench/results/mutation)
    .venv/bin/python tests/mutation/summary.py --verify [DIR]   (re-plant every killed_after entry)

For each DIR/NAME.json: mutants tested, killed (a timeout counts as killed: a mutant that
hangs or slows the tests 2.5x is caught), survived, and the survivors' verdicts:
equivalent (equivalent.json: the reason no test can kill it), tolerated (tolerated.json: the
change moves results by less than a stated tolerance, and the named test enforces that
tolerance), killed after (killed_after.json: the test written for it, planted with
plant.py and seen failing that test), code deleted (a survivor the result file moved to
`deleted`: its code was dead and is removed since). Scores: killed / (tested - equivalent -
deleted) of the run, and (killed + killed after) / (tested - equivalent - deleted) after the
new tests; a tolerated mutant stays in the denominator and is not a kill (a tolerance is not
a proof of equivalence).

A verdict names its mutant by (module key, function, before, after): `function` the qualified
name around the change, `before`/`after` every line of the changed statement (a compound
statement's header only); where more than one mutant of the file has that key (the run
records how many, `same_key`), the verdict also names its `occurrence` (1-based, in line
order). Exit 1 when a survivor has no verdict, a verdict
matches a key that more than one mutant shares (ambiguous), a survivor has two verdicts or a
verdict matches no survivor.

--verify [--only KEY,KEY...] plants each killed_after mutant with plant.py and runs its test
(`args`: its pytest arguments where `test` is not just split at spaces; `jit`: the kernel
mode, FTCBED_JIT=0 unless "1"). The mutant's site: the whole lines that dedent to `before`,
inside `function` (decorators included), the `occurrence`-th where the verdict names one;
`after` goes there at that indentation. First each verdict's tests are collected (a test
that no longer exists is a FAIL, not a kill) and run without the bug (a test that fails
then is a FAIL). A verdict of a module file deleted since is printed HIST: historical, with
the commit its result was keyed at, not planted. Exit 1 unless every other one fails its
test on the planted mutant.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
FILES = {"equivalent": "equivalent.json", "tolerated": "tolerated.json",
         "killed_after": "killed_after.json"}


def load(kind: str) -> dict[str, list[dict]]:
    """module key -> [{"function", "before", "after", ["context",] "why" or "test", ...}]."""
    f = HERE / FILES[kind]
    return json.loads(f.read_text()) if f.is_file() else {}


def matches(entry: dict, s: dict) -> bool:
    return ((entry["function"], entry["before"], entry["after"])
            == (s["function"], s["before"], s["after"])
            and ("occurrence" not in entry or entry["occurrence"] == s.get("occurrence")))


def verdict_of(name: str, s: dict, books: dict, problems: list[str]) -> tuple[str, dict] | None:
    """The one verdict (kind, entry) on survivor s, None; ambiguities go to `problems`."""
    hits = [(k, e) for k, book in books.items() for e in book.get(name, []) if matches(e, s)]
    where = f"`{name}` {s['function']} line {s['line']}: {s['before']!r} -> {s['after']!r}"
    if len(hits) > 1:
        problems.append(f"{where}: {len(hits)} verdicts")
    for _, e in hits:
        if s.get("same_key", 1) != 1 and "occurrence" not in e:
            problems.append(f"{where}: ambiguous, {s['same_key']} mutants of the file share the "
                            f"verdict's key (name its \"occurrence\": {s.get('occurrence')})")
    return hits[0] if hits else None


def flat(text: str) -> str:
    """A statement on one line (a markdown list item): its lines joined by a space."""
    return " ".join(line.strip() for line in text.split("\n"))


def results(d: Path):
    for f in sorted(d.glob("*.json")):
        r = json.loads(f.read_text())
        yield r.get("name", f.stem), r


def summary(d: Path) -> int:
    books = {k: load(k) for k in FILES}
    rows, notes, problems, used = [], [], [], set()
    for name, r in results(d):
        n = {k: 0 for k in FILES}
        for s in r["survivors"]:
            v = verdict_of(name, s, books, problems)
            head = (f"- `{name}` `{s['function']}` line {s['line']}: `{flat(s['before'])}` -> "
                    f"`{flat(s['after'])}`")
            if v is None:
                problems.append(f"{head[2:]}: NOT EXPLAINED")
                notes.append(f"{head}: NOT EXPLAINED")
                continue
            kind, e = v
            used.add(id(e))
            n[kind] += 1
            text = {"equivalent": f"equivalent: {e.get('why')}",
                    "tolerated": f"tolerated: {e.get('why')} (enforced by `{e.get('test')}`)",
                    "killed_after": f"killed by `{e.get('test')}`"
                                    + (f" ({e['note']})" if e.get("note") else "")}[kind]
            notes.append(f"{head}: {text}")
        for s in r.get("deleted", []):
            notes.append(f"- `{name}` `{s['function']}` line {s['line']}: `{flat(s['before'])}` -> "
                         f"`{flat(s['after'])}`: the code is deleted since: {s['deleted']}")
        for s in r.get("timeouts", []):
            notes.append(f"- `{name}` `{s['function']}` line {s['line']}: `{flat(s['before'])}` -> "
                         f"`{flat(s['after'])}`: timeout (> {r['timeout_s']:.0f} s), counted as killed")
        killed = r["killed"] + r["timeout"]
        denom = r["mutants"] - n["equivalent"] - len(r.get("deleted", []))
        score = killed / denom if denom else float("nan")
        after = (killed + n["killed_after"]) / denom if denom else float("nan")
        scope = "whole file" if not r["scope"] else f"{len(r['scope'])} functions"
        rows.append(f"| `{name}` | `{r['module']}` ({scope}) | {r['mutants']} of "
                    f"{r['mutants_in_scope']} | {killed} ({r['timeout']} timeouts) | "
                    f"{r['survived']} | {n['equivalent']} | {len(r.get('deleted', []))} | "
                    f"{n['tolerated']} | {score:.2f} | "
                    f"{n['killed_after']} | **{after:.2f}** | {r['baseline_s']:.0f} s |")
    for kind, book in books.items():
        for name, entries in book.items():
            for e in entries:
                if id(e) not in used:
                    problems.append(f"{FILES[kind]} `{name}` {e['function']}: "
                                    f"{e['before']!r} -> {e['after']!r}: matches no survivor")
    print("| key | module (scope) | mutants (sample of) | killed | survived | equivalent | "
          "code deleted | tolerated | score excl. equivalents | survivors killed by new tests | "
          "score after | tests' time |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))
    print()
    print("\n".join(notes))
    for p in problems:
        print(f"summary.py: {p}", file=sys.stderr)
    return 1 if problems else 0


def function_spans(source: str, qual: str) -> list[tuple[int, int]]:
    """The 1-based lines (first, last) of each function or class named `qual` (qualified:
    `Class.method`) in `source`, decorators included."""
    import ast
    out = []

    def walk(node, prefix):
        for ch in ast.iter_child_nodes(node):
            if isinstance(ch, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                q = f"{prefix}{ch.name}"
                if q == qual:
                    out.append((min([ch.lineno] + [d.lineno for d in ch.decorator_list]),
                                ch.end_lineno))
                walk(ch, q + ".")
    walk(ast.parse(source), "")
    return out


def site(source: str, e: dict) -> tuple[int, str, str]:
    """Where the mutant of verdict `e` goes in `source`: (line, old, new). `line` is 1-based,
    `old` the source's lines there that dedent to e["before"] (whole lines, inside the
    function e["function"]; the e["occurrence"]-th such site in line order where the verdict
    names one), `new` e["after"] at old's indentation. LookupError (why) when there is no
    such site, or more than one and no occurrence."""
    import textwrap
    lines = source.split("\n")
    want = e["before"].split("\n")
    spans = [(1, len(lines))] if e["function"] == "<module>" else function_spans(source,
                                                                                e["function"])
    if not spans:
        raise LookupError(f"no function {e['function']} in the file")
    sites = []
    for i in sorted({i for a, b in spans for i in range(a - 1, b - len(want) + 1)}):
        line = lines[i]
        if not line.strip() or not line.endswith(want[0]):
            continue
        pad = line[:len(line) - len(want[0])]
        window = lines[i:i + len(want)]
        if pad.strip() or textwrap.dedent("\n".join(window)).strip("\n") != e["before"]:
            continue
        sites.append((i + 1, "\n".join(window), textwrap.indent(e["after"], pad)))
    k = e.get("occurrence")
    if not sites:
        raise LookupError(f"the statement is not in {e['function']}")
    if k is None and len(sites) > 1:
        raise LookupError(f"{len(sites)} sites in {e['function']} (lines "
                          f"{', '.join(str(s[0]) for s in sites)}) and no occurrence")
    if k is not None and not 1 <= k <= len(sites):
        raise LookupError(f"occurrence {k} of {len(sites)} sites in {e['function']}")
    return sites[(k or 1) - 1]


def node_ids(e: dict) -> list[str]:
    """The test files and node ids a verdict's pytest arguments name (not -k/-m expressions)."""
    args = e.get("args") or e["test"].split()
    out, skip = [], False
    for x in args:
        if skip:
            skip = False
        elif x in ("-k", "-m"):
            skip = True
        elif not x.startswith("-"):
            out.append(x)
    return out


def collected(ids: list[str]) -> set[str]:
    """The node ids pytest collects from the files of `ids` (collect only, in ROOT)."""
    files = sorted({i.split("::")[0] for i in ids if (ROOT / i.split("::")[0]).is_file()})
    if not files:
        return set()
    p = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q",
                        "-p", "no:cacheprovider", *files], cwd=ROOT, capture_output=True,
                       text=True, env={**os.environ, "FTCBED_JIT": "0"})
    return {line.strip() for line in p.stdout.splitlines() if "::" in line}


def missing(ids: list[str], found: set[str]) -> list[str]:
    """The ids (files or node ids, a parametrised test by its bare name too) that name no
    collected test."""
    def names(i: str) -> bool:
        return any(f == i or f.startswith(i + "::") or f.startswith(i + "[") for f in found)
    return [i for i in ids if not names(i)]


def baseline(groups: dict[tuple, list[dict]]) -> dict[int, str]:
    """Run each verdict's tests on the unmutated tree (one pytest run per kernel mode for
    plain node ids, one per distinct argument list otherwise). id(entry) -> why its test
    fails without the bug (absent: it passes). A test that fails without the bug says nothing
    about the mutant."""
    bad: dict[int, str] = {}
    for (jit, args), entries in groups.items():
        cmd = [sys.executable, "-m", "pytest", "-q", "-rfE", "-p", "no:cacheprovider",
               *(args or sorted({e["test"] for e in entries}))]
        p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True,
                           env={**os.environ, "FTCBED_JIT": jit, "MPLBACKEND": "Agg"})
        failed = {line.split()[1] for line in p.stdout.splitlines()
                  if line.startswith(("FAILED ", "ERROR "))}
        for e in entries:
            if args and p.returncode != 0:
                bad[id(e)] = f"its tests exit {p.returncode} without the bug"
            elif any(f == e["test"] or f.startswith(e["test"] + "[") for f in failed):
                bad[id(e)] = "the test fails without the bug"
    return bad


def historical(path: str) -> str:
    """'deleted in COMMIT' for a module file that no longer exists (git log), '' unknown."""
    p = subprocess.run(["git", "log", "-1", "--diff-filter=D", "--format=%h", "--", path],
                       cwd=ROOT, capture_output=True, text=True)
    return f"deleted in {p.stdout.strip()}" if p.returncode == 0 and p.stdout.strip() else ""


def verify(d: Path, only: set[str] | None = None) -> int:
    """Plant each killed_after mutant and run its test; 0 when every one fails. `only`: these
    module keys alone. A verdict of a module file deleted since is reported as historical
    (with the commit its result was keyed at), not planted."""
    res = dict(results(d))
    book = {n: es for n, es in load("killed_after").items() if only is None or n in only}
    todo, hist = [], 0
    for name, entries in book.items():
        path = res[name]["module"]
        if not (ROOT / path).is_file():
            hist += len(entries)
            at = (res[name].get("keyed_at") or "?")[:10]
            for e in entries:
                print(f"HIST `{name}` {e['function']}: {e['test']}: module deleted, historical "
                      f"({path} measured at {at}, {historical(path) or 'deleted since'})",
                      flush=True)
            continue
        todo += [(name, path, e) for e in entries]
    found = collected([i for _, _, e in todo for i in node_ids(e)])
    why: dict[int, str] = {}
    for _, _, e in todo:
        gone = missing(node_ids(e), found)
        if gone:
            why[id(e)] = f"no such test: {', '.join(gone)}"
    groups: dict[tuple, list[dict]] = {}
    for _, _, e in todo:
        if id(e) not in why:
            key = (e.get("jit", "0"), tuple(e["args"]) if e.get("args") else ())
            groups.setdefault(key, []).append(e)
    why.update(baseline(groups))
    ok_n = bad = 0
    for name, path, e in todo:
        line = 0
        if id(e) not in why:
            try:
                line, old, new = site((ROOT / path).read_text(), e)
            except LookupError as err:
                why[id(e)] = f"not planted: {err}"
        if id(e) in why:
            msg = why[id(e)]
        else:
            cmd = [sys.executable, str(HERE / "plant.py"), path, old, new, "--line", str(line),
                   "--", *(e.get("args") or e["test"].split())]
            env = {**os.environ, "FTCBED_PLANT_JIT": e.get("jit", "0")}
            p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env=env)
            msg = (p.stdout.strip().splitlines() or [p.stderr.strip()])[-1]
            if p.returncode != 0:
                why[id(e)] = msg
            else:   # plant.py's last line: FILE: OLD -> NEW: FAILED on the planted bug (S s)
                msg = msg.rsplit(": ", 1)[-1]
        ok = id(e) not in why
        ok_n += ok
        bad += not ok
        print(f"{'ok  ' if ok else 'FAIL'} `{name}` {e['function']}"
              f"{f' line {line}' if line else ''}: {e['test']}: {msg}", flush=True)
    print(f"{ok_n} killed_after entries fail their tests on the planted mutant, {bad} do not "
          f"(FAIL), {hist} historical (module deleted, not planted)")
    return 1 if bad else 0


def main(argv: list[str]) -> int:
    check = "--verify" in argv
    argv = [a for a in argv if a != "--verify"]
    only = None
    if "--only" in argv:
        i = argv.index("--only")
        only = set(argv[i + 1].split(","))
        del argv[i:i + 2]
    d = Path(argv[0]) if argv else ROOT / "bench" / "results" / "mutation"
    return verify(d, only) if check else summary(d)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
