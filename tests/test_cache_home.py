"""ftcbed.fdm.cache_home: one cache folder for the array cache, the compiled kernels and
the wrapped aircraft: $FTCBED_CACHE_DIR, else $XDG_CACHE_HOME/ftcbed, else ~/.cache/ftcbed."""
from __future__ import annotations

from pathlib import Path

from ftcbed.fdm import array_cache, jit
from ftcbed.fdm.cache_home import cache_home
from ftcbed.fdm.jsbsim import aircraft


def _folders():
    return (cache_home(), array_cache.cache_folder(), Path(jit.cache_root()),
            aircraft.cache_dir())


def test_every_cache_is_under_the_one_folder(tmp_path, monkeypatch):
    for k in ("FTCBED_CACHE_DIR", "XDG_CACHE_HOME", "NUMBA_CACHE_DIR"):
        monkeypatch.delenv(k, raising=False)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    for env, base in ((None, tmp_path / "home" / ".cache" / "ftcbed"),
                      (("XDG_CACHE_HOME", tmp_path / "xdg"), tmp_path / "xdg" / "ftcbed"),
                      (("FTCBED_CACHE_DIR", tmp_path / "own"), tmp_path / "own")):
        if env is not None:
            monkeypatch.setenv(env[0], str(env[1]))
        assert _folders() == (base, base / "arrays", base / "numba", base / "aircraft"), env
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "nc"))   # Numba's own variable
    assert Path(jit.cache_root()) == tmp_path / "nc"
