"""Optional compilation of scalar kernels with Numba.

    from ftcbed.fdm.jit import kernel

    @kernel
    def sat(z, k, eps): ...

`kernel` compiles a pure scalar/array function with `numba.njit(cache=True)` when kernels
are compiled in this process, and otherwise returns the function unchanged, so the same
source runs as plain Python. The two give the same floating-point numbers bit for bit when
a kernel keeps to the operations known to agree (measured with Numba 0.68: +, -, *, /, abs,
math.sqrt, tanh, exp, sin, cos, atan2 and `x ** 3.0`; an integer power `x ** 3` and
`x ** 2.0` do not always agree: write `x ** 3.0` and `x * x`). tests/test_jit.py,
test_ideal_kernel.py and test_jsbsim_kernel.py hold the two equal, so the choice changes
speed, never a number.

Whether this process compiles: the environment variable FTCBED_JIT.
- `1`: compile (Numba must be installed);
- `0`: run the kernels as Python;
- `auto` or unset (the default): compile, unless the command said beforehand that it flies
  less than AUTO_MIN_TICKS control ticks (`plan`). Numba costs a process about 1 s of CPU
  (import, then setting up its cached code on the first call) and 120 MiB of memory; the
  compiled kernels save 10-20 us per control tick, so a single 40-s flight is faster as
  Python and a campaign, a long flight or a benchmark is faster compiled.
The choice is made once per process, when the first kernel is defined (or `enabled()` is
asked): the one process-wide setting of this package, like Numba's own configuration.

Import kernel modules only where kernels are built (a run), never from what `ftcbed
validate` or `list` import. The compiled code is cached (`cache_dir`: ~/.cache/ftcbed/numba/
<fingerprint>), so only the first run after an install or a change compiles (5-12 s of CPU for ftcbed's
kernels, measured on two machines).

Numba's cache knows a kernel's own file, not the files of the kernels it calls: a change to
fdm/paper_model.py alone would leave the JSBSim observation kernel (fdm/jsbsim/observation.py,
which calls it) compiled with the old formulas. So the cache lives in a folder named after a
fingerprint of every kernel source (`cache_dir`): any change to fdm/ or controller/ (an
edit, an upgrade) starts a fresh cache, and the old one is never read again.

Hot calls (once per plant step or control tick) go through `entry_point(kernel, signature)`:
the compiled function itself, without the Numba dispatcher's type check of every argument
on every call (0.25-1 us per call, more than some kernels take to run).
"""
from __future__ import annotations

import hashlib
import os
import sys
import tempfile
from pathlib import Path

MODES = ("auto", "1", "0")
#: with FTCBED_JIT=auto, a command flying fewer control ticks than this runs Python kernels
AUTO_MIN_TICKS = 50_000


class _Switch:
    """The process's decision: compiled (True), Python (False) or not made yet (None)."""

    __slots__ = ("compiled", "numba", "planned_ticks")

    def __init__(self):
        self.compiled = None
        self.numba = None
        self.planned_ticks = None


_SWITCH = _Switch()


def mode() -> str:
    """FTCBED_JIT as one of MODES; ValueError naming the variable for anything else."""
    v = os.environ.get("FTCBED_JIT", "auto").strip().lower() or "auto"
    if v not in MODES:
        raise ValueError(f"FTCBED_JIT={v!r}: expected one of {', '.join(MODES)}")
    return v


def plan(control_ticks: int) -> None:
    """A command's estimate of the control ticks it will fly, given before it builds any
    part. With FTCBED_JIT=auto, fewer than AUTO_MIN_TICKS makes this process run the kernels
    as Python. No effect once the choice is made, or with FTCBED_JIT=0/1."""
    if _SWITCH.compiled is None:
        _SWITCH.planned_ticks = int(control_ticks)


def _decide() -> bool:
    if _SWITCH.compiled is not None:
        return _SWITCH.compiled
    m = mode()
    want = m == "1" or (m == "auto" and (_SWITCH.planned_ticks is None
                                         or _SWITCH.planned_ticks >= AUTO_MIN_TICKS))
    if want:
        try:
            import numba
        except ImportError:
            if m == "1":
                raise ImportError("FTCBED_JIT=1 but Numba is not installed") from None
            numba = None
        _SWITCH.numba = numba
    if _SWITCH.numba is not None:
        # before any kernel is defined: the cache folder of this source fingerprint
        _SWITCH.numba.config.CACHE_DIR = cache_dir(_SWITCH.numba.__version__)
    _SWITCH.compiled = _SWITCH.numba is not None
    return _SWITCH.compiled


#: the packages whose sources the kernels are compiled from (their fingerprint names the cache)
KERNEL_PACKAGES = ("fdm", "controller")
_ROOT = Path(__file__).resolve().parent.parent     # the folder holding KERNEL_PACKAGES


def fingerprint(folders, numba_version: str) -> str:
    """16 hex digits of SHA-256 over the .py files of `folders` (relative name and bytes,
    sorted), the Numba version and Python's: what the compiled kernels were made from."""
    h = hashlib.sha256(f"numba {numba_version}; python {sys.version}".encode())
    for folder in folders:
        folder = Path(folder)
        for f in sorted(folder.glob("*.py")):
            h.update(f"\0{folder.name}/{f.name}\0".encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def cache_folder() -> str | None:
    """The folder this process caches its compiled kernels in (None: Python kernels)."""
    return _SWITCH.numba.config.CACHE_DIR if _decide() else None


def cache_is_cold() -> bool:
    """True when this process compiles and no compiled kernel of this checkout is cached
    yet (the first compiled run after an install, an edit of a kernel source or in a new
    clone: 5-12 s of compiling). Numba files a source's kernels under a sub-folder named
    after that source's folder path, so each checkout of the same sources has its own."""
    folder = cache_folder()
    if folder is None:
        return False
    subs = [_numba_subpath(_ROOT / pkg / "x.py") for pkg in KERNEL_PACKAGES]
    if None in subs:      # a Numba without that locator: any compiled kernel in the folder
        return not any(Path(folder).rglob("*.nbi"))
    return not any(any((Path(folder) / sub).glob("*.nbi")) for sub in subs)


def _numba_subpath(py_file: Path) -> str | None:
    """The sub-folder Numba's cache keeps a source file's kernels in (its folder's name and
    path hash: numba.core.caching's `_CacheLocator.get_suitable_cache_subpath`), None if
    this Numba has no such function."""
    try:
        from numba.core.caching import _CacheLocator
        return _CacheLocator.get_suitable_cache_subpath(str(py_file))
    except (ImportError, AttributeError):
        return None


def cache_dir(numba_version: str) -> str:
    """The folder Numba caches the compiled kernels in: <base>/<fingerprint>, base
    NUMBA_CACHE_DIR if set, else ~/.cache/ftcbed/numba (XDG_CACHE_HOME respected), else (not
    writable) a per-user folder in the temporary directory."""
    fp = fingerprint([_ROOT / p for p in KERNEL_PACKAGES], numba_version)
    bases = [os.environ.get("NUMBA_CACHE_DIR"),
             Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "ftcbed" / "numba",
             Path(tempfile.gettempdir()) / f"ftcbed-numba-{getattr(os, 'getuid', lambda: 0)()}"]
    for base in bases:
        if not base:
            continue
        d = Path(base) / fp
        try:
            d.mkdir(parents=True, exist_ok=True)
            if os.access(d, os.W_OK):
                return str(d)
        except OSError:
            continue
    return str(Path(tempfile.mkdtemp(prefix="ftcbed-numba-")) / fp)


def enabled() -> bool:
    """True when this process compiles its kernels (makes the choice if not made yet)."""
    return _decide()


def backend() -> str:
    """'numba <version>' when kernels are compiled, 'python' when they run as Python."""
    return f"numba {_SWITCH.numba.__version__}" if _decide() else "python"


def chosen() -> str | None:
    """backend() if this process has made its choice, else None (makes no choice)."""
    return backend() if _SWITCH.compiled is not None else None


def kernel(fn):
    """fn compiled (nopython, cached) when this process compiles, else fn itself."""
    if not _decide():
        return fn
    return _SWITCH.numba.njit(cache=True, nogil=True)(fn)


def entry_point(fn, signature: str):
    """The direct entry point of kernel `fn` compiled for `signature`, to call once per step.

    signature: the argument types as Numba writes them, e.g. "(float64[::1], float64,
    UniTuple(float64, 3))" (a C-contiguous float64 vector, a float, a 3-tuple of floats):
    exactly the types the dispatcher would find for the arguments passed (`numba.typeof`).
    With compiled kernels: `fn` is compiled for that signature (or loaded from the cache)
    and `fn.overloads[types].entry_point` is returned: Numba's C wrapper of the compiled code,
    which converts the arguments to those types without choosing an overload. Same code,
    same numbers as calling `fn`; the caller must pass those types: a float64 vector that is
    not C-contiguous is read as if it were (wrong values, no error), a wrong dtype, a list for
    an array or a tuple of another length raise TypeError/ValueError, an int for a float64 is
    converted. Numba 0.59-0.68 keep `Dispatcher.overloads` (keyed by the tuple of argument
    types) and `CompileResult.entry_point`; if either is missing, `fn` itself is returned
    (the dispatcher: slower, same numbers). With Python kernels: `fn` itself.
    """
    if not hasattr(fn, "overloads") or not hasattr(fn, "compile"):
        return fn                         # a Python kernel (or not a Numba dispatcher)
    from numba.core import sigutils
    args, _ = sigutils.normalize_signature(signature)
    fn.compile(signature)
    cres = fn.overloads.get(tuple(args))
    return getattr(cres, "entry_point", None) or fn
