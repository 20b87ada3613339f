"""ftcbed.fdm.array_cache: a hit gives the computed bits, a damaged file is computed again,
the key tells the inputs apart, an unwritable folder only costs the computation, and a
turbulent flight that finds its Dryden coefficients cached imports no scipy."""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from ftcbed.fdm import array_cache, dryden


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("FTCBED_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("FTCBED_ARRAY_CACHE", raising=False)
    return tmp_path / "arrays"


def _counting(values):
    calls = []

    def compute():
        calls.append(1)
        return values
    return compute, calls


def _w_cascade():
    """The Dryden w filter and its q_g lag (3 states) at 25 m/s: a real cascade."""
    p = dryden.dryden_parameters(1000.0, 7.62, 1)
    A, B, C = dryden.vw_system(p.sigma_w_mps, p.spectral_lengths_m[2], 25.0)
    A, B = dryden.append_lag_of_derivative(A, B, C, 1.0 / 25.0, 0.1)
    return np.ascontiguousarray(A), np.ascontiguousarray(B)


def test_hit_gives_the_bits_computed(cache):
    A, B = _w_cascade()
    args = (A.tobytes(), B.tobytes(), 3, 1, 0.01)
    fresh = dryden._compute_coefficients(*args)
    first = array_cache.cached_arrays("t", args, ((3, 3),) * 3,
                                      lambda: dryden._compute_coefficients(*args))
    compute, calls = _counting(None)
    again = array_cache.cached_arrays("t", args, ((3, 3),) * 3, compute)
    assert calls == []                                 # read from the file
    for a, b, c in zip(fresh, first, again):
        assert a.tobytes() == b.tobytes() == c.tobytes()
    assert len(list(cache.iterdir())) == 1


@pytest.mark.parametrize("damage", ["flip", "truncate", "empty"])
def test_damaged_file_is_computed_again(cache, damage):
    x = np.arange(6.0).reshape(2, 3)
    compute, calls = _counting([x])
    array_cache.cached_arrays("t", ("k",), ((2, 3),), compute)
    (path,) = cache.iterdir()
    data = bytearray(path.read_bytes())
    if damage == "flip":
        data[-3] ^= 0x10                               # one bit of the last value
    elif damage == "truncate":
        data = data[:-8]
    else:
        data = bytearray()
    path.write_bytes(bytes(data))
    got = array_cache.cached_arrays("t", ("k",), ((2, 3),), compute)
    assert len(calls) == 2
    assert got[0].tobytes() == x.tobytes()
    assert array_cache._read(path, [(2, 3)])[0].tobytes() == x.tobytes()   # written again


def test_key_tells_inputs_apart(cache, monkeypatch):
    keys = {array_cache.key_of("t", ("a", 1), ("numpy",)),
            array_cache.key_of("t", ("a", 2), ("numpy",)),
            array_cache.key_of("t", ("a1",), ("numpy",)),      # parts are length-prefixed
            array_cache.key_of("u", ("a", 1), ("numpy",)),
            array_cache.key_of("t", ("a", 1), ("numpy", "scipy"))}
    assert len(keys) == 5
    before = array_cache.key_of("t", ("a", 1), ("numpy",))
    array_cache.processor.cache_clear()
    monkeypatch.setattr(array_cache.platform, "processor", lambda: "another processor")
    try:
        assert array_cache.key_of("t", ("a", 1), ("numpy",)) != before
    finally:
        array_cache.processor.cache_clear()


def test_unwritable_folder_computes_each_time(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("FTCBED_CACHE_DIR", str(blocker))
    compute, calls = _counting([np.ones((1, 1))])
    for _ in range(2):
        assert array_cache.cached_arrays("t", ("k",), ((1, 1),), compute)[0][0, 0] == 1.0
    assert len(calls) == 2


def test_switched_off(cache, monkeypatch):
    monkeypatch.setenv("FTCBED_ARRAY_CACHE", "0")
    compute, calls = _counting([np.zeros((1, 1))])
    for _ in range(2):
        array_cache.cached_arrays("t", ("k",), ((1, 1),), compute)
    assert len(calls) == 2 and not cache.exists()


def test_wrong_shape_is_an_error(cache):
    with pytest.raises(ValueError, match="shapes"):
        array_cache.cached_arrays("t", ("k",), ((2, 2),), lambda: [np.zeros(3)])


def test_cached_turbulent_field_imports_no_scipy(tmp_path):
    """Two fresh processes build paper-case15's wind field (Dryden in (56)) and sample it:
    the first computes and caches the coefficients, the second finds them and imports no
    scipy; both give the same samples, bit for bit."""
    code = ("import hashlib, sys, numpy as np\n"
            "from ftcbed.resources import scenarios_dir\n"
            "from ftcbed.scenario.schema import load_scenario\n"
            "from ftcbed.flight.assemble import scenario_wind_field\n"
            "wf = scenario_wind_field(load_scenario(scenarios_dir() / 'paper-case15.yaml'))\n"
            "s = wf.series(np.arange(0.0, 40.0, 0.01))\n"
            "sys.stdout.write(repr(any(m.split('.')[0] == 'scipy' for m in sys.modules)) + ' '"
            " + hashlib.sha256(np.concatenate([np.ravel(s[k]) for k in sorted(s)]).tobytes())"
            ".hexdigest())\n")
    env = dict(os.environ, FTCBED_CACHE_DIR=str(tmp_path), FTCBED_ARRAY_CACHE="1")
    outs = [subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                           text=True, check=True).stdout.split() for _ in range(2)]
    assert outs[0][0] == "True" and outs[1][0] == "False"
    assert outs[0][1] == outs[1][1]


def _module_copy(monkeypatch, path, name, text):
    """fdm/dryden.py's text as its own module, from a file of its own (its __file__)."""
    import importlib.util
    path.write_text(text)
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, name, mod)      # its dataclasses look it up there
    spec.loader.exec_module(mod)
    return mod


def test_an_edit_of_the_computing_module_misses(cache, tmp_path, monkeypatch):
    """The key holds the sha256 of fdm/dryden.py: a copy of it whose `_cholesky_last_row`
    doubles its row computes its own (L, L0), exactly 2x the original's (a doubling is
    exact), instead of reading the original's cached file; a copy with the same bytes finds
    that file (the content, not the path, is in the key)."""
    from pathlib import Path
    A, B = _w_cascade()
    args = (A.tobytes(), B.tobytes(), A.shape[0], B.shape[1], 0.01)
    Phi, L, L0 = dryden._compute_coefficients(*args)
    dryden._cascade_coefficients.cache_clear()
    dryden._cascade_coefficients(*args)
    assert len(list(cache.glob("dryden-cascade-*.bin"))) == 1
    src = Path(dryden.__file__).read_text()
    old = "    return np.linalg.cholesky(S)[-1]\n"
    assert src.count(old) == 1
    same = _module_copy(monkeypatch, tmp_path / "dryden_same.py", "dryden_same", src)
    got = same._cascade_coefficients(*args)
    assert all(np.array_equal(x, y) for x, y in zip(got, (Phi, L, L0)))
    assert len(list(cache.glob("dryden-cascade-*.bin"))) == 1
    edited = _module_copy(monkeypatch, tmp_path / "dryden_edited.py", "dryden_edited",
                          src.replace(old, "    return 2.0 * np.linalg.cholesky(S)[-1]\n"))
    Phi2, L2, L02 = edited._cascade_coefficients(*args)
    assert np.array_equal(Phi2, Phi)
    assert np.array_equal(L2, 2.0 * L) and np.array_equal(L02, 2.0 * L0)
    assert len(list(cache.glob("dryden-cascade-*.bin"))) == 2


def test_the_key_holds_the_cache_modules_own_source(tmp_path, monkeypatch):
    """fdm/array_cache.py's bytes are in every key (its reading and writing decide the
    bits too): the same call keyed from an edited copy of it gives another key."""
    from pathlib import Path
    args = ("t", ("k",), ("numpy",), (dryden.__file__,))
    base = array_cache.key_of(*args)
    copy = tmp_path / "array_cache.py"
    copy.write_text(Path(array_cache.__file__).read_text() + "\n# edited\n")
    monkeypatch.setattr(array_cache, "__file__", str(copy))
    assert array_cache.key_of(*args) != base


@pytest.mark.parametrize("value", ["yes", "2", "off"])
def test_a_bad_switch_is_bad_input(value):
    """FTCBED_ARRAY_CACHE is 1 or 0 like FTCBED_JIT: anything else is exit 2 with one line
    naming the variable, before any work."""
    from pathlib import Path
    root = Path(__file__).resolve().parent.parent
    env = dict(os.environ, FTCBED_ARRAY_CACHE=value)
    out = subprocess.run([sys.executable, "-m", "ftcbed.cli", "validate",
                          str(root / "scenarios" / "paper-calm.yaml")],
                         env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert out.stderr.strip() == f"ftcbed: error: FTCBED_ARRAY_CACHE={value!r}: expected 1 or 0"
