"""ftcbed.fdm.jit's process-wide choice (FTCBED_JIT and a command's plan) and what the CLI makes of
it: each case runs in a fresh interpreter, since the choice is made once per process."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _choice(env_value: str | None, code: str) -> str:
    env = {k: v for k, v in os.environ.items() if k != "FTCBED_JIT"}
    if env_value is not None:
        env["FTCBED_JIT"] = env_value
    env["PYTHONPATH"] = str(ROOT)
    out = subprocess.run([sys.executable, "-c", "from ftcbed.fdm import jit\n" + code
                          + "\nprint(jit.enabled(), jit.backend())"],
                         env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.split()[0]


@pytest.mark.parametrize("env_value, code, compiled", [
    (None, "", "True"),                                  # auto, no plan: a library user
    (None, "jit.plan(jit.AUTO_MIN_TICKS - 1)", "False"),  # a short command
    (None, "jit.plan(jit.AUTO_MIN_TICKS)", "True"),
    ("auto", "jit.plan(10)", "False"),
    ("1", "jit.plan(10)", "True"),                        # explicit: the plan is ignored
    ("0", "", "False"),
    (None, "jit.enabled(); jit.plan(10)", "True"),        # a plan after the choice: no effect
])
def test_the_choice(env_value, code, compiled):
    assert _choice(env_value, code) == compiled


def test_a_bad_value_is_bad_input(tmp_path):
    env = dict(os.environ, FTCBED_JIT="yes", PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-m", "ftcbed.cli", "validate",
                          str(ROOT / "scenarios" / "paper-calm.yaml")],
                         env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert "FTCBED_JIT='yes'" in out.stderr and "Traceback" not in out.stderr


@pytest.mark.slow
@pytest.mark.parametrize("duration_s, expected", [("40", "python"), ("600", "numba")])
def test_a_run_compiles_only_when_it_flies_enough(tmp_path, duration_s, expected):
    """`ftcbed run` of 40 s (4 001 ticks) runs Python kernels, one of 600 s (60 001 ticks >=
    AUTO_MIN_TICKS) compiled; the record's provenance says which."""
    env = {k: v for k, v in os.environ.items() if k != "FTCBED_JIT"}
    env["PYTHONPATH"] = str(ROOT)
    out = tmp_path / "o"
    r = subprocess.run([sys.executable, "-m", "ftcbed.cli", "run",
                        str(ROOT / "scenarios" / "paper-calm.yaml"), "--plant", "ideal",
                        "--out", str(out), "--no-figures", "--set", f"duration_s={duration_s}",
                        "--set", "sim_rate_hz=100", "--set", "outputs.telemetry.enabled=false"],
                       env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    from ftcbed.flight.record import Record
    assert Record.load(out / "record.npz").meta["versions"]["kernels"].split()[0] == expected


@pytest.mark.slow
def test_a_small_campaign_plans_before_it_builds_its_controllers(tmp_path):
    """A one-run campaign (4 001 ticks) runs Python kernels: the plan comes before the
    controllers are built (building one loads the kernels and makes the choice)."""
    env = {k: v for k, v in os.environ.items() if k != "FTCBED_JIT"}
    env["PYTHONPATH"] = str(ROOT)
    out = tmp_path / "c"
    r = subprocess.run([sys.executable, "-m", "ftcbed.cli", "campaign",
                        str(ROOT / "scenarios" / "paper-calm.yaml"), "--plants", "ideal",
                        "--seeds", "1", "--jobs", "1", "--out", str(out)],
                       env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    from ftcbed.flight.record import Record
    records = sorted(out.rglob("record.npz"))
    assert records, sorted(p.name for p in out.rglob("*"))
    assert Record.load(records[0]).meta["versions"]["kernels"] == "python"


# ----------------------------------------------------------------- the cache's folder
def _tree(root: Path, files: dict) -> list[Path]:
    for rel, text in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    return [root / "fdm", root / "controller"]


def test_the_cache_folder_follows_every_kernel_source(tmp_path):
    """The fingerprint naming the cache changes with any kernel source (a callee's file
    too: Numba's own cache would keep a caller compiled with the old callee), with a file
    moved between the packages and with Numba's version; not with anything else."""
    from ftcbed.fdm.jit import fingerprint
    base = {"fdm/a.py": "x = 1\n", "fdm/b.py": "y = 2\n", "controller/c.py": "z = 3\n"}
    fp = fingerprint(_tree(tmp_path / "t0", base), "0.68.1")
    assert fp == fingerprint(_tree(tmp_path / "t1", base), "0.68.1")   # same sources
    assert len(fp) == 16 and int(fp, 16) >= 0
    for change in ({"fdm/b.py": "y = 3\n"}, {"controller/c.py": "z = 3 \n"},
                   {"fdm/new.py": ""}):
        assert fingerprint(_tree(tmp_path / f"t{len(change)}{hash(str(change))}",
                                 {**base, **change}), "0.68.1") != fp, change
    moved = {"fdm/a.py": "x = 1\n", "controller/b.py": "y = 2\n", "controller/c.py": "z = 3\n"}
    assert fingerprint(_tree(tmp_path / "t2", moved), "0.68.1") != fp
    assert fingerprint(_tree(tmp_path / "t1", base), "0.69.0") != fp
    (tmp_path / "t1" / "fdm" / "notes.txt").write_text("not a source")
    assert fingerprint([tmp_path / "t1" / "fdm", tmp_path / "t1" / "controller"],
                       "0.68.1") == fp


def test_a_compiling_process_caches_in_its_fingerprint_folder(tmp_path):
    """NUMBA_CACHE_DIR is the base when set; the process's Numba caches in
    <base>/<fingerprint of fdm/ and controller/>; an unwritable base is skipped."""
    code = ("from ftcbed.fdm import jit; jit.enabled(); import numba; from pathlib import Path; "
            "print(numba.config.CACHE_DIR); "
            "print(jit.fingerprint([Path('fdm'), Path('controller')], numba.__version__))")
    ro = tmp_path / "ro"
    ro.mkdir()
    for base, want_base in ((tmp_path / "nc", tmp_path / "nc"), (ro / "sub", None)):
        if want_base is None:
            ro.chmod(0o500)
        env = {**os.environ, "FTCBED_JIT": "1", "NUMBA_CACHE_DIR": str(base),
               "PYTHONPATH": str(ROOT)}
        try:
            out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env,
                                 capture_output=True, text=True, timeout=120)
        finally:
            ro.chmod(0o700)
        assert out.returncode == 0, out.stderr
        used, fp = out.stdout.split()
        assert Path(used).name == fp and Path(used).is_dir()
        if want_base is not None:
            assert Path(used).parent == want_base
        elif os.geteuid() != 0:       # root writes anywhere: nothing to skip
            assert not Path(used).is_relative_to(ro)


def test_a_cold_cache_is_one_without_compiled_kernels(tmp_path, monkeypatch):
    """cache_is_cold: the process compiles and its folder holds no Numba index (.nbi) yet;
    what `ftcbed run` announces before a 7-12 s compile, and the warm-up tells apart."""
    from ftcbed.fdm import jit
    monkeypatch.setattr(jit, "cache_folder", lambda: str(tmp_path))
    assert jit.cache_is_cold()
    # another checkout of the same sources: its own sub-folder, not this one's kernels
    other = tmp_path / jit._numba_subpath(tmp_path / "elsewhere" / "fdm" / "x.py")
    other.mkdir()
    (other / "ideal._step-12.py311.nbi").write_bytes(b"")
    assert jit.cache_is_cold()
    mine = tmp_path / jit._numba_subpath(ROOT / "fdm" / "x.py")
    assert mine.name.startswith("fdm_") and mine != other
    mine.mkdir()
    (mine / "ideal._step-12.py311.nbc").write_bytes(b"")
    assert jit.cache_is_cold()                   # machine code without its index: not usable
    (mine / "ideal._step-12.py311.nbi").write_bytes(b"")
    assert not jit.cache_is_cold()
    monkeypatch.setattr(jit, "cache_folder", lambda: None)   # Python kernels: nothing to compile
    assert not jit.cache_is_cold()
