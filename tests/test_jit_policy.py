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


# ----------------------------------------------------------------- when the choice is made
_KERNEL_MODULES = ("ftcbed.fdm.ideal", "ftcbed.fdm.jsbsim.observation",
                   *(f"ftcbed.controller.{m}" for m in (
                       "smooth_sign", "model", "observer", "sign_observer", "fixed_time_filter",
                       "prefilter", "airspeed_hold", "actuator_model", "backstepping", "proposed",
                       "fractional")))


@pytest.mark.parametrize("env_value, form", [("1", "CPUDispatcher"), ("0", "function")])
def test_the_choice_is_made_at_the_first_kernel_call(env_value, form):
    """Importing every kernel module imports no Numba and makes no choice; the first call of
    a kernel makes it, and then every kernel of those modules is its chosen form in its
    module (the compiled dispatcher, or the Python source function itself, the ideal
    model's hypotenuse Python's math.hypot), so kernels call kernels without a detour."""
    code = f"""
import importlib, math, sys, types
from ftcbed.fdm import jit
mods = [importlib.import_module(m) for m in {_KERNEL_MODULES!r}]
assert jit.chosen() is None and "numba" not in sys.modules, (jit.chosen(), "numba" in sys.modules)
pending = {{(m.__name__, n): v.py_func for m in mods for n, v in vars(m).items()
           if isinstance(v, jit.Kernel)}}
assert len(pending) > 40, len(pending)
from ftcbed.fdm import ideal
assert ideal.__dict__["_clip"](5.0, 0.0, 1.0) == 1.0 and jit.chosen() is not None
left = [k for m in mods for k, v in vars(m).items() if isinstance(v, jit.Kernel)]
assert not left, left
forms = {{type(getattr(sys.modules[m], n)).__name__ for (m, n) in pending if n != "_hypot"}}
if jit.enabled():
    assert all(getattr(sys.modules[m], n).py_func is f for (m, n), f in pending.items())
else:
    assert all(getattr(sys.modules[m], n) is f for (m, n), f in pending.items()
               if n != "_hypot"), "a Python kernel is not its source function"
    assert ideal._hypot is math.hypot
print(",".join(sorted(forms)))
"""
    env = dict(os.environ, FTCBED_JIT=env_value, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split()[-1] == form


# ----------------------------------------------------------------- the cache
def _module(tmp_path, name: str, text: str):
    """Import `text` as a fresh module `name` from tmp_path."""
    import importlib.util
    path = tmp_path / f"{name}.py"
    path.write_text(text)
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


_SOURCE = """
import math
from const_{tag} import SCALE

def helper(x):
    return math.sqrt(x) * SCALE

def caller(x):
    return helper(x) + 1.0

def unrelated():
    \"\"\"{doc}\"\"\"
    return 0
"""


def test_a_kernel_stamp_follows_what_it_is_compiled_from(tmp_path, monkeypatch):
    """source_stamp changes with the kernel's source, a callee's source and a constant it
    reads from another module; not with another function's docstring (Numba's own cache
    would keep a caller compiled with an old callee; a fingerprint of every file would
    recompile on any edit)."""
    from ftcbed.fdm.jit import source_stamp
    monkeypatch.syspath_prepend(str(tmp_path))

    def stamp(tag, scale="2.0", doc="one", helper="math.sqrt(x) * SCALE", own="helper(x) + 1.0"):
        _module(tmp_path, f"const_{tag}", f"SCALE = {scale}\n")
        text = _SOURCE.format(tag=tag, doc=doc).replace("math.sqrt(x) * SCALE", helper) \
            .replace("helper(x) + 1.0", own)
        return source_stamp(_module(tmp_path, f"mod_{tag}", text).caller)

    base = stamp("a")
    assert len(base) == 16 and int(base, 16) >= 0
    assert stamp("b") == base                       # the same sources
    assert stamp("c", doc="another docstring") == base
    assert stamp("d", scale="3.0") != base          # a constant the callee reads
    assert stamp("e", helper="math.sqrt(x) * SCALE * 1.0") != base   # the callee's source
    assert stamp("f", own="helper(x) + 2.0") != base                 # its own source


@pytest.mark.slow
def test_a_compiling_process_caches_in_ftcbed_folder_and_leaves_numba_alone(tmp_path):
    """ftcbed's kernels are cached in <XDG_CACHE_HOME>/ftcbed/numba (NUMBA_CACHE_DIR when
    set: a user's own @njit caches there too, as Numba reads it), one index per kernel
    named after its stamp; Numba's own CACHE_DIR stays unset, so a user's own
    @njit(cache=True) function caches where Numba puts it (beside its source), not in
    ftcbed's folder; an unwritable base is skipped."""
    user = tmp_path / "user"
    user.mkdir()
    (user / "mine.py").write_text("import numba\n\n@numba.njit(cache=True)\n"
                                  "def twice(x):\n    return 2.0 * x\n")
    code = ("import sys; sys.path.insert(0, %r)\n"
            "from ftcbed.fdm import jit, ideal\n"
            "assert ideal._clip(5.0, 0.0, 1.0) == 1.0\n"
            "import numba, mine\n"
            "assert mine.twice(2.0) == 4.0\n"
            "print(repr(numba.config.CACHE_DIR), jit.cache_folder(), jit._index_name(ideal._clip.py_func))"
            % str(user))
    ro = tmp_path / "ro"
    ro.mkdir()
    for env_extra, want in (({"XDG_CACHE_HOME": str(tmp_path / "xdg")}, tmp_path / "xdg" / "ftcbed" / "numba"),
                            ({"NUMBA_CACHE_DIR": str(tmp_path / "nc")}, tmp_path / "nc"),
                            ({"XDG_CACHE_HOME": str(ro / "sub")}, None)):
        env = {k: v for k, v in os.environ.items()
               if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME", "FTCBED_CACHE_DIR")}
        env.update(env_extra, FTCBED_JIT="1", PYTHONPATH=str(ROOT))
        if want is None:
            ro.chmod(0o500)
        try:
            out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env,
                                 capture_output=True, text=True, timeout=300)
        finally:
            ro.chmod(0o700)
        assert out.returncode == 0, out.stderr
        numba_dir, used, index = out.stdout.split()
        assert (Path(used) / index).is_file()
        if want is None:
            if os.geteuid() != 0:       # root writes anywhere: nothing to skip
                assert not Path(used).is_relative_to(ro)
            continue
        assert Path(used) == want
        if "NUMBA_CACHE_DIR" in env_extra:
            assert numba_dir.strip("'") == str(tmp_path / "nc")     # the user's own setting
        else:
            assert numba_dir == "''"                                  # not set by ftcbed
            assert not any("mine" in p.name for p in Path(used).rglob("*"))
            assert any(p.name.startswith("mine.twice") for p in (user / "__pycache__").iterdir())


def test_a_cold_cache_is_one_without_any_kernel_index(tmp_path, monkeypatch):
    """cache_is_cold: the process compiles and none of its kernels has an index (.nbi) for
    its current stamp in the folder (before any kernel is defined: no index for this Python
    at all): what `ftcbed run` announces before a 5-12 s compile, and the warm-up tells
    apart."""
    from ftcbed.fdm import jit
    if not jit.enabled():
        monkeypatch.setattr(jit, "cache_folder", lambda: None)
        assert not jit.cache_is_cold()            # Python kernels: nothing to compile
        return
    from ftcbed.fdm import ideal
    monkeypatch.setattr(jit, "cache_folder", lambda: str(tmp_path))
    assert jit.cache_is_cold()
    name = jit._index_name(ideal._clip.py_func)
    (tmp_path / name.replace(jit.source_stamp(ideal._clip), "0" * 16)).write_bytes(b"")
    assert jit.cache_is_cold()                    # another stamp's index: not this source's
    (tmp_path / name.replace(".nbi", ".1.nbc")).write_bytes(b"")
    assert jit.cache_is_cold()                    # machine code without its index: not usable
    (tmp_path / name).write_bytes(b"")
    assert not jit.cache_is_cold()
    monkeypatch.setattr(jit, "cache_folder", lambda: None)
    assert not jit.cache_is_cold()


@pytest.mark.slow
def test_a_command_asking_before_any_kernel_is_defined_hears_the_truth(tmp_path):
    """`ftcbed run` asks cache_is_cold before it builds anything (no kernel defined yet): a
    fresh cache folder is cold, one holding a compiled kernel of this Python is not, and a
    compiled run on a warm cache prints no 'compiling' line."""
    env = {k: v for k, v in os.environ.items() if k != "XDG_CACHE_HOME"}
    env.update(FTCBED_JIT="1", PYTHONPATH=str(ROOT), NUMBA_CACHE_DIR=str(tmp_path / "nc"))
    ask = "from ftcbed.fdm import jit; print(jit.cache_is_cold())"
    cold = subprocess.run([sys.executable, "-c", ask], env=env, capture_output=True, text=True)
    assert cold.stdout.split() == ["True"], cold.stderr
    run = [sys.executable, "-m", "ftcbed.cli", "run", str(ROOT / "scenarios" / "paper-calm.yaml"),
           "--plant", "ideal", "--no-figures", "--set", "duration_s=1",
           "--set", "reference.segments=[]", "--set", "faults=[]",
           "--set", "outputs.telemetry.enabled=false"]
    first = subprocess.run(run + ["--out", str(tmp_path / "a")], env=env, capture_output=True,
                           text=True, timeout=600)
    assert first.returncode == 0 and "compiling the kernels" in first.stderr, first.stderr
    warm = subprocess.run([sys.executable, "-c", ask], env=env, capture_output=True, text=True)
    assert warm.stdout.split() == ["False"], warm.stderr
    second = subprocess.run(run + ["--out", str(tmp_path / "b")], env=env, capture_output=True,
                            text=True, timeout=600)
    assert second.returncode == 0 and "compiling" not in second.stderr, second.stderr


_NRT_CHILD = '''
import numpy as np, numba
from ftcbed.fdm import jit, ideal

@jit.kernel(allocates=True)
def ones3(x):
    return np.ones(3) * x

@jit.kernel
def ones3_undeclared(x):
    return np.ones(3) * x

assert jit.enabled()
assert ones3(2.0).tolist() == [2.0, 2.0, 2.0]
try:
    ones3_undeclared(2.0)
    print("undeclared compiled")
except numba.core.errors.NumbaError as e:
    print("undeclared refused", type(e).__name__)
print("rhs nrt", ideal._rhs.targetoptions.get("_nrt", True),
      "ones3 nrt", ones3.targetoptions.get("_nrt", True))
print("stamps differ", jit.source_stamp(ones3) != jit.source_stamp(ones3_undeclared))
'''


def test_kernels_compile_without_reference_counts_unless_declared_allocating(tmp_path):
    """The hot kernels (here the ideal model's right-hand side) are compiled without NRT; a
    kernel declared `allocates=True` is compiled with it and returns its array; one that
    allocates undeclared fails loudly at its first call (never silently); the declaration
    enters the cache stamp (a cache compiled with NRT is not reused without)."""
    env = dict(os.environ, FTCBED_JIT="1", NUMBA_CACHE_DIR=str(tmp_path),
               PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", _NRT_CHILD], env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert "undeclared refused TypingError" in lines
    assert "rhs nrt False ones3 nrt True" in lines
    assert "stamps differ True" in lines


_REJECTING_CHILD = '''
import sys
import numba
real_njit = numba.njit


def njit(*args, **options):      # a Numba without the private option: its own KeyError
    if "_nrt" in options and sys.argv[1] == "reject":
        options["_nrt_unknown"] = options.pop("_nrt")
    return real_njit(*args, **options)


numba.njit = njit
from ftcbed.fdm import jit, ideal
assert jit.enabled()
print(ideal._hypot(3.0, 4.0), ideal._clip(5.0, 0.0, 1.0), jit._SWITCH.nrt_off,
      ideal._clip.targetoptions.get("_nrt", True), jit.source_stamp(ideal._clip))
'''


@pytest.mark.slow   # two fresh processes, each compiling every kernel into a cold cache
def test_a_numba_rejecting_the_private_option_compiles_with_reference_counts(tmp_path):
    """A Numba that rejects `_nrt=False` (KeyError "Unrecognized options" at the compile:
    here the real Numba given an unknown option in its place) makes the process compile
    every kernel with reference counting, plain njit(nogil=True): the kernels compile and
    give the same numbers, and their stamps differ from the NRT-free ones (no cache
    shared between the two)."""
    got = {}
    for how in ("accept", "reject"):     # own folders: a Numba's cache is its own
        env = dict(os.environ, FTCBED_JIT="1", NUMBA_CACHE_DIR=str(tmp_path / how),
                   PYTHONPATH=str(ROOT))
        out = subprocess.run([sys.executable, "-c", _REJECTING_CHILD, how], env=env,
                             capture_output=True, text=True, timeout=300)
        assert out.returncode == 0, out.stderr[-2000:]
        got[how] = out.stdout.split()
    assert got["accept"][:4] == ["5.0", "1.0", "True", "False"]
    assert got["reject"][:4] == ["5.0", "1.0", "False", "True"]
    assert got["accept"][4] != got["reject"][4]


def test_source_stamps_read_each_function_once_and_keep_their_bits(monkeypatch):
    """source_stamp reads each function's source once per process (fdm/jit.py `_source`:
    kernels share callees, each inspect.getsource tokenises the whole file again), and
    the stamps, hence the cache's file names, are those of reading every source afresh."""
    import inspect
    import types
    from ftcbed.fdm import ideal, jit
    fns = [v.py_func for v in vars(ideal).values()
           if isinstance(getattr(v, "py_func", None), types.FunctionType)]
    assert len(fns) >= 5
    jit._source.cache_clear()
    reads: list = []
    real = inspect.getsource
    monkeypatch.setattr(inspect, "getsource", lambda o: reads.append(o) or real(o))
    stamps = [jit.source_stamp(f) for f in fns]
    again = [jit.source_stamp(f) for f in fns]
    funcs = [o for o in reads if isinstance(o, types.FunctionType)]
    assert stamps == again
    assert funcs and len(funcs) == len(set(funcs))          # each function read once
    monkeypatch.setattr(jit, "_source", jit._source.__wrapped__)   # every source afresh
    assert [jit.source_stamp(f) for f in fns] == stamps


