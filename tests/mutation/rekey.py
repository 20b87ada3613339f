"""Give the stored results' survivors the keys of run_mutation.mutant_key (function, the whole
statement before and after) without re-running the mutants: the results of before that key
recorded only the mutmut line (`line`, `from`, `to`).

    .venv/bin/python tests/mutation/rekey.py [DIR]     (default bench/results/mutation)

For each DIR/NAME.json without keys: the module's source at the commit that last wrote the
file (or, where its lines do not match, the commits before it), the seeded sample redrawn
from it, each survivor found in the sample by (line, from, to) and re-keyed; the commit is
recorded as `keyed_at`. Stops when a survivor is not found or is found twice.
"""
from __future__ import annotations

import json
import random
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import run_mutation as rm  # noqa: E402

ROOT = rm.ROOT


def git(*args) -> str:
    return subprocess.run(["git", *args], cwd=ROOT, check=True, capture_output=True,
                          text=True).stdout


def rekey(f: Path) -> bool:
    r = json.loads(f.read_text())
    entries = r["survivors"] + r.get("timeouts", [])
    if all("before" in e for e in entries):
        return False
    rel = f.resolve().relative_to(ROOT)
    commits = git("log", "--format=%H", "--", str(rel)).split()
    commits += [c for c in git("log", "--format=%H", "-40", commits[0] if commits else "HEAD",
                               "--", r["module"]).split() if c not in commits]
    for c in commits:
        try:
            source = git("show", f"{c}:{r['module']}")
        except subprocess.CalledProcessError:
            continue
        mids = rm.list_mutants(r["module"], source, r["scope"])
        if len(mids) != r["mutants_in_scope"]:
            continue
        if r.get("sample_seed") is not None and r["mutants"] < len(mids):
            pick = sorted(random.Random(r["sample_seed"]).sample(range(len(mids)), r["mutants"]))
            mids = [mids[i] for i in pick]
        found, ok = [], True
        for e in entries:
            hits = []
            for mid in mids:
                if mid.line_number + 1 != e["line"] or mid.line.strip() != e["from"]:
                    continue
                new = rm.mutated(r["module"], source, mid)
                if new.split("\n")[mid.line_number].strip() == e["to"]:
                    hits.append(new)
            if len(hits) != 1:
                ok = False
                break
            found.append(rm.mutant_key(source, hits[0]))
        if not ok:
            continue
        counts = rm.key_counts(r["module"], source, found)
        for e, k, (n, occ) in zip(entries, found, counts):
            del e["from"], e["to"]
            e.update(k, same_key=n, occurrence=occ)
        r["keyed_at"] = c
        f.write_text(json.dumps(r, indent=1) + "\n")
        print(f"{f.name}: {len(entries)} re-keyed at {c[:10]}")
        return True
    raise SystemExit(f"{f}: no commit of {r['module']} gives its survivors")


def main(argv: list[str]) -> int:
    d = Path(argv[0]) if argv else ROOT / "bench" / "results" / "mutation"
    for f in sorted(d.glob("*.json")):
        rekey(f)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
