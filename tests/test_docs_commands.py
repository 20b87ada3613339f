"""Every `ftcbed ...` command shown in a code block of README.md and docs/cli.md runs (issue
16: docs that stay true), and the README's quoted results equal
validation/readme_numbers.py's output.

Commands run in document order, in-process (`ftcbed.cli.main`), in a temporary folder that
links the repository's top-level files and folders (scenarios/, examples/, ...), so outputs (out/..., flight.tlog) never land in
the repository. They are shortened where that does not change what they show: flights get
`--set duration_s=20.5` (the fault at 20 s still happens) unless the command sets duration_s
itself, `--plant ideal` when a run that must succeed names no plant, `--no-figures` (the figure code has its own tests), campaigns fly 2 seeds on one
job, campaigns and compares of several controllers fly the ideal plant only, a live `--mavlink` stream gets `--speedup 1000`. A command followed by the comment
`# exit N` must exit with N, one shown with an `ftcbed: error:` line after it must exit 2,
every other one must exit 0. Placeholders in synopses
(SCENARIO, DIR, [...]) are not commands and are skipped.
"""
from __future__ import annotations

import glob
import re
import shlex
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ("README.md", "docs/cli.md")
SUBCOMMANDS = ("run", "compare", "campaign", "validate", "plot", "list", "export")
FLIES = ("run", "compare", "campaign")


def code_blocks(text: str) -> list[str]:
    return re.findall(r"^```[a-z]*\n(.*?)^```", text, flags=re.S | re.M)


def documented_commands(path: Path) -> list[tuple[list[str], int, str]]:
    """(argv after 'ftcbed', expected exit code, the line as shown) for every command line
    of the file's code blocks."""
    out = []
    for block in code_blocks(path.read_text()):
        lines = block.replace("\\\n", " ").splitlines()
        for k, line in enumerate(lines):
            s = line.strip()
            m = re.match(r"^(?:\$ )?(?:\.venv/bin/)?ftcbed\s+(.*)$", s)
            if not m:
                continue
            body, _, comment = m.group(1).partition("#")
            argv = shlex.split(body)
            if not argv or argv[0] not in SUBCOMMANDS:
                continue
            if any("[" in a or "|" in a or re.search(r"\b[A-Z]{3,}\b", a) for a in argv):
                continue   # a synopsis with placeholders
            ex = re.search(r"exit\s+(\d)", comment)
            nxt = lines[k + 1].strip() if k + 1 < len(lines) else ""
            if ex:
                code = int(ex.group(1))
            elif nxt.startswith(("ftcbed: error:", "usage: ftcbed")):
                code = 2      # shown with its bad-input message
            else:
                code = 0
            out.append((argv, code, s))
    return out


def shortened(argv: list[str], expected: int = 0) -> list[str]:
    argv = list(argv)
    cmd = argv[0]
    if cmd == "run" and expected == 0 and "--plant" not in argv:
        argv += ["--plant", "ideal"]     # cheaper; a documented failure keeps its plant
    if cmd in FLIES:
        if not any(a.startswith("duration_s=") for a in argv):
            argv += ["--set", "duration_s=20.5"]
        if cmd != "campaign" and "--no-figures" not in argv:
            argv.append("--no-figures")
    if cmd in ("compare", "campaign") and "--plants" not in argv and (
            cmd == "campaign" or "," in (argv[argv.index("--controllers") + 1]
                                         if "--controllers" in argv else "")):
        argv += ["--plants", "ideal"]    # still several runs: the controllers differ
    if cmd == "campaign":
        i = argv.index("--seeds")
        argv[i + 1] = "1-2"
        argv = [a for a in argv if a != "--figures"]
        if "--jobs" not in argv:
            argv += ["--jobs", "1"]
    if cmd == "run" and "--mavlink" in argv and "--speedup" not in argv:
        argv += ["--speedup", "1000"]
    return argv


def expand(argv: list[str]) -> list[str]:
    out = []
    for a in argv:
        hits = sorted(glob.glob(a)) if any(c in a for c in "*?") else []
        out.extend(hits or [a])
    return out


def test_the_docs_show_commands():
    """The extraction itself: README and cli.md show the commands this test runs."""
    cmds = {p: documented_commands(ROOT / p) for p in DOCS}
    assert len(cmds["README.md"]) >= 8, cmds["README.md"]
    assert len(cmds["docs/cli.md"]) >= 5, cmds["docs/cli.md"]
    shown = {c[0][0] for p in DOCS for c in cmds[p]}
    assert set(SUBCOMMANDS) <= shown, shown
    assert any(code != 0 for p in DOCS for _, code, _ in cmds[p]), "no failing example checked"


@pytest.mark.slow
@pytest.mark.parametrize("doc", DOCS)
def test_every_documented_command_runs(doc, tmp_path, monkeypatch, capsys):
    from ftcbed.cli.main import main
    for item in ROOT.iterdir():   # the repository's files, read-only by use; outputs land here
        if item.name not in ("out", ".git", ".venv") and not item.name.endswith(".tlog"):
            (tmp_path / item.name).symlink_to(item)
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    failures = []
    for argv, expected, line in documented_commands(ROOT / doc):
        run_argv = expand(shortened(argv, expected))
        for a in run_argv:   # every file a command reads must exist (outputs are made here)
            if a.endswith((".yaml", ".yml")) and not Path(a).exists():
                failures.append(f"{line}: {a} does not exist")
        rc = main(run_argv)
        cap = capsys.readouterr()
        if rc != expected:
            failures.append(f"{line}: exit {rc}, documented {expected}\n  argv {run_argv}\n"
                            f"  stderr: {cap.err.strip()[-400:]}")
        if "Traceback" in cap.err:
            failures.append(f"{line}: traceback on stderr")
    assert not failures, "\n".join(failures)
    assert not list(ROOT.glob("*.tlog")), "a documented command left a .tlog in the repository root"


@pytest.mark.slow
def test_readme_results_equal_the_script():
    """Each number validation/readme_numbers.py prints (quick part) is in README.md as
    printed, and the table rows are README's rows."""
    sys.path.insert(0, str(ROOT / "validation"))
    try:
        import readme_numbers
    finally:   # not pop(0): importing it puts the checkout in front (its own sys.path line)
        sys.path.remove(str(ROOT / "validation"))
    n = readme_numbers.quick_numbers()
    readme = (ROOT / "README.md").read_text()
    for row in readme_numbers.table(n).splitlines()[2:]:
        assert row in readme, f"README table row differs from the script:\n{row}"
    text = " ".join(readme.split())
    for key in ("ideal.tv_no_spike", "jsbsim.tv_no_spike", "ideal.rmse_d3_no_spike",
                "jsbsim.rmse_d3_no_spike"):
        assert n[key] in text, f"{key} = {n[key]} not in README"
