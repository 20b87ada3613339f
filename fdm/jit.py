"""Optional compilation of scalar kernels with Numba.

    from ftcbed.fdm.jit import kernel

    @kernel
    def sat(z, k, eps): ...

`kernel` marks a pure scalar/array function as a kernel (compiled without Numba's
reference counting unless declared `allocates=True`: `kernel`; with it everywhere when
this Numba rejects the private option `_nrt=False` at the process's first compile:
`_nrt_off_accepted`). The process chooses once, at the first call of any kernel (or when
`enabled()` or `entry_point` is asked), whether kernels are compiled (`numba.njit`,
nopython, cached) or run as the plain Python function; until
then importing kernels imports no Numba. At the choice every kernel defined so far takes
its chosen form in the modules that hold it. The two forms give the same bits when a
kernel keeps to the operations known to agree (docs/speed.md).

FTCBED_JIT (docs/cli.md): `1` compile, `0` Python, `auto` (default) compile unless the
command said beforehand (`plan`) that it flies fewer than AUTO_MIN_TICKS control ticks.

The compiled code is cached in ftcbed's own folder (`cache_root()`), each kernel under a
stamp of what it is compiled from (`source_stamp`), through a cache locator of ftcbed's
kernels only: Numba's own settings are left as they are (docs/speed.md, "How fdm/jit.py
works"). Hot calls go through `entry_point(kernel, signature)`: the compiled function
itself, without the dispatcher's type check of every argument.
"""
from __future__ import annotations

import functools
import hashlib
import inspect
import os
import sys
import tempfile
import threading
import types
from pathlib import Path
from typing import Any, Callable

MODES = ("auto", "1", "0")
#: with FTCBED_JIT=auto, a command flying fewer control ticks than this runs Python kernels
AUTO_MIN_TICKS = 50_000


class _Switch:
    """The process's decision: compiled (True), Python (False) or not made yet (None), and
    the kernels defined before it (each with the namespace that defined it)."""

    def __init__(self):
        self.compiled: bool | None = None
        self.numba: Any = None            # the numba module once compiled kernels are chosen
        self.planned_ticks: int | None = None
        self.pending: list[tuple[Kernel, dict]] = []
        self.forms: dict = {}            # Python function -> its compiled dispatcher
        self.allocating: set = set()     # the Python functions of kernels declared allocating
        self.root: str | None = None     # cache_root() at the choice (compiled), kept
        #: kernels not declared allocating compiled with njit(_nrt=False); False when this
        #: Numba rejected the option at the first compile (or a bench's A/B asks for NRT)
        self.nrt_off = True
        self.lock = threading.RLock()


_SWITCH = _Switch()


def mode() -> str:
    """FTCBED_JIT as one of MODES; ValueError naming the variable for anything else."""
    v = os.environ.get("FTCBED_JIT", "auto").strip().lower() or "auto"
    if v not in MODES:
        raise ValueError(f"FTCBED_JIT={v!r}: expected one of {', '.join(MODES)}")
    return v


def plan(control_ticks: int) -> None:
    """A command's estimate of the control ticks it will fly, given before it flies. With
    FTCBED_JIT=auto, fewer than AUTO_MIN_TICKS makes this process run the kernels as
    Python. No effect once the choice is made, or with FTCBED_JIT=0/1."""
    if _SWITCH.compiled is None:
        _SWITCH.planned_ticks = int(control_ticks)


class Kernel:
    """A kernel whose form is not chosen yet: calling it makes the process's choice (then
    it calls the chosen form). `py_func` is the Python source function."""

    def __init__(self, fn, python=None):
        functools.update_wrapper(self, fn)
        self.py_func = fn
        self.python = python if python is not None else fn
        self.chosen: Callable | None = None   # the compiled or the Python form, once decided

    def __call__(self, *args):
        fn = self.chosen
        if fn is None:
            _decide()
            fn = self.chosen
        return fn(*args)  # type: ignore[misc]  # _decide() sets chosen

    def __repr__(self) -> str:
        return f"<ftcbed kernel {self.py_func.__module__}.{self.py_func.__qualname__}>"


def kernel(fn=None, python=None, *, allocates: bool = False):
    """fn as a kernel: compiled (nopython, cached) when this process compiles, else
    `python` (default: fn itself). Before the process's choice: a `Kernel`, replaced in the
    defining module's namespace by its chosen form when the choice is made.

    A kernel computes on the floats, tuples and arrays it is given and allocates no array,
    so it is compiled without Numba's reference counting (NRT: an atomic increment and
    decrement of every array argument in each call, a quarter of the batched flight's time;
    docs/speed.md, "Kernels without reference counts"). `allocates=True` (as
    `@kernel(allocates=True)`) compiles it with NRT, for a kernel that creates or returns an
    array, and for any kernel calling one; without it such a kernel fails to compile at its
    first call (Numba's TypingError: no implementation of np.ones... for its signature)."""
    if fn is None:
        return functools.partial(kernel, python=python, allocates=allocates)
    fn = getattr(fn, "py_func", fn)
    with _SWITCH.lock:
        if allocates:
            _SWITCH.allocating.add(fn)
        if _SWITCH.compiled is None:
            k = Kernel(fn, python)
            _SWITCH.pending.append((k, sys._getframe(1).f_globals))
            return k
    return _form(fn, python)


def _form(fn, python):
    """The chosen form of the kernel with source fn (the choice is made)."""
    if not _SWITCH.compiled:
        return python if python is not None else fn
    disp = _SWITCH.forms.get(fn)
    if disp is None:
        if _with_nrt(fn):
            disp = _SWITCH.numba.njit(nogil=True)(fn)
        else:
            disp = _SWITCH.numba.njit(nogil=True, _nrt=False)(fn)
        cache = _cache_of(fn)
        if cache is not None:
            disp._cache = cache          # what Dispatcher.enable_caching does, ftcbed's locator
        _SWITCH.forms[fn] = disp
    return disp


def _with_nrt(fn) -> bool:
    """Whether kernel source fn is compiled with Numba's reference counting: declared
    allocating, or this process compiles none without it (`_SWITCH.nrt_off`)."""
    return fn in _SWITCH.allocating or not _SWITCH.nrt_off


def _probe_nrt_off(x):
    return x + 1.0


def _nrt_off_accepted(numba) -> bool:
    """Whether this Numba compiles with `_nrt=False`, a private option (0.68 has it): the
    process's first compile, of `_probe_nrt_off` (cached like a kernel). A Numba that
    rejects it (KeyError "Unrecognized options" at the compile) makes the process compile
    every kernel with reference counting: slower, the same numbers."""
    disp = numba.njit(nogil=True, _nrt=False)(_probe_nrt_off)
    cache = _cache_of(_probe_nrt_off)
    if cache is not None:
        disp._cache = cache
    try:
        disp.compile("float64(float64)")
    except (KeyError, TypeError):   # Numba's "Unrecognized options"; njit refusing the keyword
        return False
    return True


def with_reference_counting() -> None:
    """Make this process compile every kernel with Numba's reference counting (the
    fallback of a Numba without `_nrt=False`), for an A/B measurement of it
    (bench/bench_gym.py --with-nrt). RuntimeError once the process has made its choice."""
    with _SWITCH.lock:
        if _SWITCH.compiled is not None:
            raise RuntimeError("with_reference_counting(): the kernels' form is chosen already")
        _SWITCH.nrt_off = False


def _decide() -> bool:
    if _SWITCH.compiled is not None:
        return _SWITCH.compiled
    with _SWITCH.lock:
        if _SWITCH.compiled is not None:
            return _SWITCH.compiled
        m = mode()
        want = m == "1" or (m == "auto" and (_SWITCH.planned_ticks is None
                                             or _SWITCH.planned_ticks >= AUTO_MIN_TICKS))
        numba: types.ModuleType | None = None
        if want:
            try:
                numba = _import_numba()
            except ImportError:
                if m == "1":
                    raise ImportError("FTCBED_JIT=1 but Numba is not installed") from None
        _SWITCH.numba = numba
        _SWITCH.compiled = numba is not None
        if numba is not None:
            _SWITCH.root = cache_root()      # once: a later change of the variables moves nothing
            if _SWITCH.nrt_off:
                _SWITCH.nrt_off = _nrt_off_accepted(numba)
            _teach_numba_kernels(numba)
        pending, _SWITCH.pending = _SWITCH.pending, []
        for k, _ in pending:
            k.chosen = _form(k.py_func, k.python)
        for ns in {id(ns): ns for _, ns in pending}.values():
            for name, v in list(ns.items()):
                if isinstance(v, Kernel) and v.chosen is not None:
                    ns[name] = v.chosen
    return _SWITCH.compiled


def _import_numba():
    """The numba module, imported when compiled kernels are chosen."""
    import numba      # lazy: the choice, not an import, decides whether Numba loads
    return numba


def _teach_numba_kernels(numba) -> None:
    """Let compiled code call a `Kernel` held somewhere its module did not replace (a name
    imported from a kernel module before the choice): typed as its compiled form."""
    from numba.extending import typeof_impl     # lazy: Numba only when compiling
    typeof_impl.register(Kernel)(lambda val, c: numba.typeof(val.chosen, c.purpose))


def enabled() -> bool:
    """True when this process compiles its kernels (makes the choice if not made yet)."""
    return _decide()


def backend() -> str:
    """'numba <version>' when kernels are compiled, 'python' when they run as Python."""
    return f"numba {_SWITCH.numba.__version__}" if _decide() else "python"


def chosen() -> str | None:
    """backend() if this process has made its choice, else None (makes no choice)."""
    return backend() if _SWITCH.compiled is not None else None


# --------------------------------------------------------------------------- the cache
def cache_root() -> str:
    """The folder ftcbed's compiled kernels are cached in: NUMBA_CACHE_DIR if set, else
    `ftcbed.fdm.cache_home.cache_home()`/numba, else (not writable) a per-user folder
    in the temporary directory. Read, never written into Numba's configuration."""
    from ftcbed.fdm.cache_home import cache_home  # lazy: only when compiling
    bases = [os.environ.get("NUMBA_CACHE_DIR"), cache_home() / "numba",
             Path(tempfile.gettempdir()) / f"ftcbed-numba-{getattr(os, 'getuid', lambda: 0)()}"]
    for base in bases:
        if not base:
            continue
        try:
            Path(base).mkdir(parents=True, exist_ok=True)
            if os.access(base, os.W_OK):
                return str(base)
        except OSError:
            continue
    return tempfile.mkdtemp(prefix="ftcbed-numba-")


def cache_folder() -> str | None:
    """The folder this process caches its compiled kernels in (None: Python kernels):
    cache_root() when the process chose compiled kernels."""
    return _SWITCH.root if _decide() else None


def source_stamp(fn) -> str:
    """16 hex digits of SHA-256 over what kernel `fn` is compiled from: Numba's and Python's
    versions, fn's source, and for each global name its code reads the value's stamp (a
    kernel's or function's `source_stamp`, a number's or tuple's repr, an array's bytes,
    an ftcbed class's source, ftcbed modules by the attributes read, other modules by name
    and version)."""
    return _stamp(getattr(fn, "py_func", fn), {})


def _stamp(fn, seen: dict) -> str:
    if fn in seen:
        return seen[fn] or f"recursive {fn.__qualname__}"
    seen[fn] = None
    numba = sys.modules.get("numba")
    h = hashlib.sha256(f"numba {getattr(numba, '__version__', '-')}; python {sys.version}; "
                       f"nrt {_with_nrt(fn)}".encode())
    h.update(_source(fn))
    names = _names(fn.__code__)
    g = fn.__globals__
    for name in sorted(names):
        if name in g:
            h.update(f"\0{name}={_value_stamp(g[name], names, seen)}".encode())
    for cell in fn.__closure__ or ():
        h.update(f"\0cell={_value_stamp(cell.cell_contents, names, seen)}".encode())
    seen[fn] = h.hexdigest()[:16]
    return seen[fn]


@functools.lru_cache(maxsize=None)
def _source(fn) -> bytes:
    """fn's source text (its bytecode if it has none), read once per function object in a
    process: kernels share their callees, and each inspect.getsource tokenises the file
    again (docs/speed.md, "Source stamps read each function once")."""
    try:
        return inspect.getsource(fn).encode()
    except (OSError, TypeError):
        return fn.__code__.co_code


def _names(code) -> set[str]:
    """The global and attribute names a code object (and the code nested in it) reads."""
    out = set(code.co_names)
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            out |= _names(c)
    return out


def _value_stamp(v, names: set[str], seen: dict) -> str:
    if isinstance(v, (bool, int, float, complex, str, bytes, type(None))):
        return repr(v)
    if isinstance(v, tuple):
        return "(" + ",".join(_value_stamp(x, names, seen) for x in v) + ")"
    py = getattr(v, "py_func", None)
    if isinstance(py, types.FunctionType):
        return _stamp(py, seen)
    if isinstance(v, types.FunctionType):
        return _stamp(v, seen)
    if isinstance(v, types.ModuleType):
        if v.__name__.split(".")[0] != "ftcbed" or v in seen:
            return f"{v.__name__} {getattr(v, '__version__', '')}"
        seen[v] = v.__name__
        return v.__name__ + "".join(f";{a}={_value_stamp(getattr(v, a), names, seen)}"
                                    for a in sorted(names) if hasattr(v, a))
    if isinstance(v, type) and v.__module__.split(".")[0] == "ftcbed":
        try:
            return f"class {v.__qualname__}: " + hashlib.sha256(
                inspect.getsource(v).encode()).hexdigest()
        except (OSError, TypeError):
            return f"class {v.__module__}.{v.__qualname__}"
    if type(v).__module__ == "numpy" and hasattr(v, "tobytes"):
        return f"{v.dtype}{getattr(v, 'shape', ())}" + hashlib.sha256(v.tobytes()).hexdigest()
    return f"{type(v).__module__}.{type(v).__qualname__}"


def _index_name(fn) -> str:
    """The file name of Numba's index of kernel fn's compiled code in cache_root()."""
    mod = os.path.splitext(os.path.basename(inspect.getfile(fn)))[0]
    name = f"{mod}.{fn.__qualname__}".replace("<", "").replace(">", "")
    return (f"{name}-{source_stamp(fn)}.py{sys.version_info[0]}{sys.version_info[1]}"
            f"{getattr(sys, 'abiflags', '')}.nbi")


@functools.lru_cache(maxsize=1)
def _cache_class():
    """Numba's FunctionCache with one locator: cache_root(), the kernel's source_stamp as
    its freshness and its file-name disambiguator. None if this Numba lacks the classes
    (numba.core.caching: 0.59-0.68 have them): kernels are then compiled in every process."""
    try:
        from numba.core.caching import (  # lazy: Numba only when compiling
            CompileResultCacheImpl, FunctionCache, _CacheLocator)
    except ImportError:
        return None

    class KernelLocator(_CacheLocator):
        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            self._stamp = source_stamp(py_func)
            self._path = _SWITCH.root or cache_root()

        def get_cache_path(self):
            return self._path

        def get_source_stamp(self):
            return self._stamp

        def get_disambiguator(self):
            return self._stamp

        @classmethod
        def from_function(cls, py_func, py_file):
            self = cls(py_func, py_file)
            try:
                self.ensure_cache_path()
            except OSError:
                return None
            return self

    class KernelCacheImpl(CompileResultCacheImpl):
        _locator_classes = [KernelLocator]

    class KernelCache(FunctionCache):
        _impl_class = KernelCacheImpl

    return KernelCache


def _cache_of(fn):
    cls = _cache_class()
    if cls is None:
        return None
    try:
        return cls(fn)
    except RuntimeError:       # no writable folder: compiled, not cached
        return None


def cache_is_cold() -> bool:
    """True when this process compiles and none of the kernels defined so far has compiled
    code cached for its current source_stamp, or, before any kernel is defined (a command
    asking before it builds anything), when the folder holds no compiled kernel for this
    Python at all: the first compiled run after an install or in a new Python (every kernel
    compiled; docs/cli.md says how long). An edit recompiles only the kernels it
    concerns, without this warning."""
    folder = cache_folder()
    if folder is None:
        return False
    if not _SWITCH.forms:
        tag = f".py{sys.version_info[0]}{sys.version_info[1]}{getattr(sys, 'abiflags', '')}.nbi"
        return not any(p.name.endswith(tag) and not p.name.startswith("jit._probe_nrt_off")
                       for p in Path(folder).glob("*.nbi"))
    return not any((Path(folder) / _index_name(fn)).is_file() for fn in _SWITCH.forms)


def entry_point(fn, signature: str | tuple):
    """The direct entry point of kernel `fn` compiled for `signature`, to call once per step.

    signature: the argument types as Numba writes them (or a tuple of Numba types), e.g. "(float64[::1], float64,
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
    (the dispatcher: slower, same numbers). With Python kernels: the Python form.
    """
    if isinstance(fn, Kernel):
        _decide()
        fn = fn.chosen
    if not hasattr(fn, "overloads") or not hasattr(fn, "compile"):
        return fn                         # a Python kernel (or not a Numba dispatcher)
    from numba.core import sigutils      # lazy: Numba only when compiling
    args, _ = sigutils.normalize_signature(signature)
    fn.compile(signature)
    cres = fn.overloads.get(tuple(args))
    return getattr(cres, "entry_point", None) or fn
