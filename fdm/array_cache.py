"""Float64 arrays computed once per machine, kept on disk by what computed them.

    Phi, L = cached_arrays("dryden-cascade", (a_bytes, b_bytes, repr(h)), ((n, n), (n, n)),
                           compute, libraries=("scipy", "numpy"), sources=(__file__,))

`cached_arrays` returns the arrays `compute()` returns, read from a file when one exists
for this key, else computed and written. The key is a sha256 over the name, the given
parts, the sha256 of the `sources` files (the module that computes them) and of this
module, the versions of `libraries` (the code that computes the bits) and this machine's
processor (OpenBLAS picks its kernels by processor, so another one may give other bits):
a hit gives what `compute()` gives here, bit for bit, and an edit of the computing
module misses. A file holds the sha256 of its
arrays' bytes before them; a short, damaged or unreadable file is computed and written
again. When the folder cannot be written the arrays are computed each time (nothing
fails). It exists so that a flight with turbulence need not import scipy.linalg
(0.2-0.3 s of CPU, more than its Dryden filters' expm costs: docs/speed.md).

Folder: `cache_folder()` = `ftcbed.fdm.cache_home.cache_home()`/arrays.
FTCBED_ARRAY_CACHE=0 turns the cache off (every call computes; 1 or 0 only: docs/cli.md).
"""
from __future__ import annotations

import functools
import hashlib
import os
import platform
import tempfile
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from ftcbed.fdm.cache_home import array_cache_enabled, cache_home

FORMAT = b"ftcbed-arrays-1\0"


def cache_folder() -> Path:
    return cache_home() / "arrays"


def enabled() -> bool:
    """FTCBED_ARRAY_CACHE as a bool (ValueError naming the variable unless 1 or 0)."""
    return array_cache_enabled()


@functools.lru_cache(maxsize=None)
def _file_sha256(path: str) -> str:
    """The sha256 of a source file's bytes (once per process: the file it imported)."""
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


@functools.lru_cache(maxsize=None)
def _library_version(name: str) -> str:
    if name == "numpy":
        return np.__version__
    from importlib import metadata  # lazy: start-up budget (a dist-info lookup, not an import of NAME)
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "absent"


@functools.lru_cache(maxsize=1)
def processor() -> str:
    """This machine's processor as its kernel names it (model and flags), for the key."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            text = f.read()
    except OSError:
        text = ""
    first = text.split("\n\n", 1)[0]
    lines = [ln for ln in first.splitlines()
             if ln.split(":", 1)[0].strip() in ("vendor_id", "model name", "flags")]
    return "\n".join([platform.machine(), platform.processor()] + lines)


def key_of(name: str, parts: Sequence, libraries: Sequence[str],
           sources: Sequence[str] = ()) -> str:
    """The file name's hex digest: the name, the parts, the sha256 of the `sources` files
    and of this module, the libraries' versions, the processor."""
    h = hashlib.sha256(FORMAT + name.encode() + b"\0")
    for p in parts:
        b = p if isinstance(p, bytes) else str(p).encode()
        h.update(len(b).to_bytes(8, "little") + b)
    for src in (*sources, __file__):
        h.update(f"source={_file_sha256(os.fspath(src))}\0".encode())
    for lib in libraries:
        h.update(f"{lib}={_library_version(lib)}\0".encode())
    h.update(processor().encode())
    return h.hexdigest()


def _read(path: Path, shapes) -> list[np.ndarray] | None:
    size = sum(8 * int(np.prod(s)) for s in shapes)
    try:
        data = path.read_bytes()
    except OSError:
        return None
    if len(data) != 32 + size or hashlib.sha256(data[32:]).digest() != data[:32]:
        return None
    out, at = [], 32
    for s in shapes:
        n = 8 * int(np.prod(s))
        out.append(np.frombuffer(data, dtype="<f8", count=n // 8, offset=at).reshape(s).copy())
        at += n
    return out


def _write(path: Path, arrays) -> None:
    payload = b"".join(np.ascontiguousarray(a, dtype="<f8").tobytes() for a in arrays)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(hashlib.sha256(payload).digest() + payload)
            os.replace(tmp, path)
        except BaseException:
            os.unlink(tmp)
            raise
    except OSError:                  # a read-only or missing home: computed each time
        pass


def cached_arrays(name: str, parts: Sequence, shapes: Sequence[tuple[int, ...]],
                  compute: Callable[[], Sequence[np.ndarray]],
                  libraries: Sequence[str] = ("numpy",),
                  sources: Sequence[str] = ()) -> list[np.ndarray]:
    """The arrays of `compute()` (float64, of `shapes`), from the cache when this key
    (module docstring) is there; computed and written otherwise. `sources`: the files of
    the code `compute()` runs (at least the caller's module, `__file__`)."""
    shapes = [tuple(int(d) for d in s) for s in shapes]
    if not enabled():
        return [np.asarray(a, dtype=float) for a in compute()]
    path = cache_folder() / f"{name}-{key_of(name, parts, libraries, sources)[:32]}.bin"
    got = _read(path, shapes)
    if got is not None:
        return got
    arrays = [np.asarray(a, dtype=float) for a in compute()]
    if [a.shape for a in arrays] != shapes:
        raise ValueError(f"{name}: compute() gave shapes {[a.shape for a in arrays]}, "
                         f"declared {shapes}")
    _write(path, arrays)
    return arrays
