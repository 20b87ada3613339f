"""fdm/dryden.py `first_order_recursion` replaces `scipy.signal.lfilter([1.0], [1.0, -a], g,
zi=[z])` in the Dryden cascades (issue 26: scipy.signal's import was the largest serial part
of a turbulent run): its output and final state are lfilter's, bit for bit, over random and
special inputs (signed zeros, subnormals, infinities, a = +-0), and building a turbulent
wind field no longer imports scipy.signal."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from ftcbed.fdm.dryden import first_order_recursion

signal = pytest.importorskip("scipy.signal")

SPECIAL = np.array([0.0, -0.0, 5e-324, -5e-324, 2.2e-308, -1e-310, 1.0, -1.0, 1e300,
                    -1e300, np.inf, -np.inf])


def _lfilter(g, a, z):
    y, zf = signal.lfilter([1.0], [1.0, -a], g, zi=[z])
    return y, float(zf[0])


def _same_bits(got, want):
    y, z = got
    wy, wz = want
    assert np.asarray(y, dtype=float).tobytes() == wy.tobytes()
    assert np.float64(z).tobytes() == np.float64(wz).tobytes()


def test_random_inputs_give_lfilters_bits():
    rng = np.random.default_rng(26)
    for _ in range(400):
        m = int(rng.integers(1, 600))
        g = rng.standard_normal(m) * 10.0 ** rng.uniform(-5, 5)
        a = float(rng.choice([rng.uniform(0.9, 1.0), rng.uniform(-1.0, 1.0),
                              rng.uniform(-3.0, 3.0)]))
        z = float(rng.standard_normal())
        _same_bits(first_order_recursion(g, a, z), _lfilter(g, a, z))


@pytest.mark.parametrize("a", [0.0, -0.0, 0.5, -0.5, 1.0, 1e-320, -2.0])
@pytest.mark.parametrize("z", [0.0, -0.0, 1.0, -1e-310])
def test_special_values_give_lfilters_bits(a, z):
    """Zeros of both signs are where x*0.0 - y*(-a) and a*y differ."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        g = rng.choice(SPECIAL, size=int(rng.integers(1, 40)))
        _same_bits(first_order_recursion(g, a, z), _lfilter(g, a, z))


def test_a_4096_point_segment_gives_lfilters_bits():
    g = np.random.default_rng(1).standard_normal(4096)
    _same_bits(first_order_recursion(g, 0.99875, 0.25), _lfilter(g, 0.99875, 0.25))


def test_a_turbulent_wind_field_does_not_import_scipy_signal():
    code = ("import sys\n"
            "from ftcbed.fdm.wind import TurbulenceConfig, WindConfig, build_wind_field\n"
            "cfg = WindConfig(model='physical', turbulence=TurbulenceConfig(intensity='moderate',"
            " pitch_rate_gust=True, wingspan_m=2.9))\n"
            "f = build_wind_field(cfg, seed=1, duration_s=30.0, airspeed_mps=25.0,"
            " altitude_m=300.0, heading_rad=0.0, wingspan_m=2.9)\n"
            "f.sample(12.0)\n"
            "print('scipy.signal' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "False"
