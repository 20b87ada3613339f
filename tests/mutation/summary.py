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
verdict matches no survivor. --verify plants each killed_after mutant (its before -> after,
once in its module) with plant.py and runs its test (`args`: its pytest arguments where
`test` is not just split at spaces; `jit`: the kernel mode, FTCBED_JIT=0 unless "1"); exit
1 unless every one fails.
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


def indented(source: str, before: str, after: str) -> tuple[str, str]:
    """before and after (dedented statements) at the indentation `before` has in `source`."""
    import textwrap
    first = before.split("\n")[0]
    for line in source.split("\n"):
        if line.strip() == first.strip() and line.endswith(first):
            pad = line[:len(line) - len(first)]
            if not pad.strip():
                return (textwrap.indent(before, pad),
                        textwrap.indent(after, pad))
    return before, after


def verify(d: Path) -> int:
    """Plant each killed_after mutant and run its test; 0 when every one fails."""
    modules = {name: r["module"] for name, r in results(d)}
    bad = skipped = 0
    for name, entries in load("killed_after").items():
        if not (ROOT / modules[name]).is_file():   # e.g. laws: controller/kernels.py, split since
            skipped += len(entries)
            print(f"skip `{name}`: {modules[name]} no longer exists ({len(entries)} entries)")
            continue
        source = (ROOT / modules[name]).read_text()
        for e in entries:
            old, new = indented(source, e["before"], e["after"])
            cmd = [sys.executable, str(HERE / "plant.py"), modules[name], old, new,
                   "--", *(e.get("args") or e["test"].split())]
            env = {**os.environ, "FTCBED_PLANT_JIT": e.get("jit", "0")}
            p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env=env)
            ok = p.returncode == 0
            bad += not ok
            print(f"{'ok  ' if ok else 'FAIL'} `{name}` {e['function']}: {e['test']}: "
                  f"{(p.stdout.strip().splitlines() or [p.stderr.strip()])[-1]}", flush=True)
    print(f"{'all' if not bad else bad} killed_after entries "
          f"{'fail their tests' if not bad else 'NOT failing their tests'}"
          f" ({skipped} skipped: module file gone)")
    return 1 if bad else 0


def main(argv: list[str]) -> int:
    check = "--verify" in argv
    argv = [a for a in argv if a != "--verify"]
    d = Path(argv[0]) if argv else ROOT / "bench" / "results" / "mutation"
    return verify(d) if check else summary(d)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
