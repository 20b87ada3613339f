"""Optional compilation of scalar kernels with Numba.

    from fdm.jit import kernel

    @kernel
    def sat(z, k, eps): ...

`kernel` compiles a pure scalar/array function with `numba.njit(cache=True)` when Numba is
importable and the environment variable FTCBED_JIT is not "0"; otherwise it returns the
function unchanged, so the same source runs as plain Python. The two give the same floating
point numbers bit for bit when a kernel keeps to the operations that are known to agree
(measured with Numba 0.68: +, -, *, /, abs, math.sqrt, tanh, exp, sin, cos, atan2 and
`x ** 3.0`; an integer power `x ** 3` does not agree: Numba expands it into multiplications,
Python calls pow()). tests/test_jit.py holds the two equal.

Import this module only where kernels are built (a run), never from what `ftcbed validate`
or `list` import: importing Numba costs about 0.5 s. The compiled code is cached beside the
source (`__pycache__`), so only the first run after an install or a change compiles.
"""
from __future__ import annotations

import os

_WANTED = os.environ.get("FTCBED_JIT", "1").strip() != "0"

try:
    if not _WANTED:
        raise ImportError("FTCBED_JIT=0")
    import numba as _numba
except ImportError:    # no Numba, or switched off: the kernels run as Python
    _numba = None

#: "numba <version>" when kernels are compiled, "python" when they run as Python.
BACKEND = f"numba {_numba.__version__}" if _numba is not None else "python"


def kernel(fn):
    """fn compiled (nopython, cached) when Numba is on, else fn itself."""
    if _numba is None:
        return fn
    return _numba.njit(cache=True, nogil=True)(fn)


def enabled() -> bool:
    """True when kernels are compiled."""
    return _numba is not None
