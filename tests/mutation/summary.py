"""The mutation scores table of docs/testing.md from run_mutation.py's results.

    .venv/bin/python tests/mutation/summary.py [DIR]   (DIR: run_mutation.py --out-dir;
                                                        default bench/results/mutation)

For each DIR/NAME.json: mutants tested, killed (a timeout counts as killed: a mutant that
hangs or slows the tests 2.5x is caught), survived, equivalent (a survivor listed in
equivalent.json with the reason no test can kill it, matched on its source line before
and after), killed after (a survivor listed in killed_after.json with the test written
for it, each planted with plant.py and seen failing that test), and the scores
killed / (tested - equivalent) of the run and after the new tests. Then every survivor
with its verdict: equivalent (why), the test that now kills it, or "NOT EXPLAINED".
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def verdicts() -> dict[str, list[dict]]:
    """module key -> [{"from", "to", "why"}] of equivalent mutants."""
    return json.loads((HERE / "equivalent.json").read_text())


def kills() -> dict[str, list[dict]]:
    """module key -> [{"from", "to", "test"}] of survivors killed by a test written since."""
    return json.loads((HERE / "killed_after.json").read_text())


def main(argv: list[str]) -> int:
    d = Path(argv[0]) if argv else HERE.parents[1] / "bench" / "results" / "mutation"
    eq, ka = verdicts(), kills()
    rows, notes, unexplained = [], [], 0
    for f in sorted(d.glob("*.json")):
        r = json.loads(f.read_text())
        name = r.get("name", f.stem)
        known = {(e["from"], e["to"]): e["why"] for e in eq.get(name, [])}
        later = {(e["from"], e["to"]): e["test"] for e in ka.get(name, [])}
        n_eq = n_after = 0
        for s in r["survivors"]:
            why = known.get((s["from"], s["to"]))
            test = later.get((s["from"], s["to"]))
            n_eq += why is not None
            n_after += test is not None
            unexplained += why is None and test is None
            verdict = (f"equivalent: {why}" if why else f"killed by `{test}`" if test
                       else "NOT EXPLAINED")
            notes.append(f"- `{name}` line {s['line']}: `{s['from']}` -> `{s['to']}`: {verdict}")
        for s in r.get("timeouts", []):
            notes.append(f"- `{name}` line {s['line']}: `{s['from']}` -> `{s['to']}`: "
                         f"timeout (> {r['timeout_s']:.0f} s), counted as killed")
        killed = r["killed"] + r["timeout"]
        denom = r["mutants"] - n_eq
        score = killed / denom if denom else float("nan")
        after = (killed + n_after) / denom if denom else float("nan")
        scope = "whole file" if not r["scope"] else f"{len(r['scope'])} functions"
        rows.append(f"| `{name}` | `{r['module']}` ({scope}) | {r['mutants']} of "
                    f"{r['mutants_in_scope']} | {killed} ({r['timeout']} timeouts) | "
                    f"{r['survived']} | {n_eq} | {score:.2f} | {n_after} | **{after:.2f}** | "
                    f"{r['baseline_s']:.0f} s |")
    print("| key | module (scope) | mutants (sample of) | killed | survived | equivalent | "
          "score excl. equivalents | survivors killed by new tests | score after | "
          "tests' time |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))
    print()
    print("\n".join(notes))
    return 1 if unexplained else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
