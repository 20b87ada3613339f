"""ftcbed's own cache folder and its switch, decided in one place.

`cache_home()`: $FTCBED_CACHE_DIR if set, else $XDG_CACHE_HOME/ftcbed, else
~/.cache/ftcbed. Its sub-folders: `arrays/` (ftcbed.fdm.array_cache), `numba/`
(ftcbed.fdm.jit; NUMBA_CACHE_DIR replaces it), `aircraft/` (ftcbed.fdm.jsbsim.aircraft).
`array_cache_enabled()`: FTCBED_ARRAY_CACHE, `1` (default) or `0`; anything else is an
error naming the variable (docs/cli.md).
"""
from __future__ import annotations

import os
from pathlib import Path


def cache_home() -> Path:
    """ftcbed's cache folder: $FTCBED_CACHE_DIR, else $XDG_CACHE_HOME/ftcbed, else
    ~/.cache/ftcbed (not created here)."""
    env = os.environ.get("FTCBED_CACHE_DIR")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path(os.path.expanduser("~")) / ".cache") / "ftcbed"


def array_cache_enabled() -> bool:
    """FTCBED_ARRAY_CACHE: `1` or unset (the arrays are cached), `0` (computed each time);
    ValueError naming the variable for anything else."""
    v = os.environ.get("FTCBED_ARRAY_CACHE", "1").strip()
    if v not in ("0", "1"):
        raise ValueError(f"FTCBED_ARRAY_CACHE={v!r}: expected 1 or 0")
    return v == "1"
