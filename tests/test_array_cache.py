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
