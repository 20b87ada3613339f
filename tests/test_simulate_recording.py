"""The flight loop's block-wise recording (ftcbed.flight.simulate._RowBuffer) writes exactly what
`a[column][k] = column.get(tick)` writes, row for row and bit for bit, across block
boundaries and for a partial last block; the row a sink gets is the same row.
(Planted: flush() not advancing `start` -> the second block overwrote the first: fails;
the vector columns given slots one float off in the block: fails.)"""
from __future__ import annotations

import random

import numpy as np
import pytest

from ftcbed.controller.base import Diagnostics, Reference
from ftcbed.fdm.plant import NOMINAL, Command, Observation, WindSample
from ftcbed.flight.record import COLUMNS, ColumnSpool
from ftcbed.flight.simulate import _Arrays, _RowBuffer, _Tick


def _ticks(n: int, seed: int = 3):
    rnd = random.Random(seed)
    r = rnd.random
    for k in range(n):
        t = _Tick()
        t.t = k * 0.01
        t.obs = Observation(t_s=t.t, gamma_rad=r(), alpha_rad=r(), q_rad_s=r(), theta_rad=r(),
                            airspeed_mps=20 + r(), altitude_m=1000 * r(), north_m=r(),
                            rho_kgm3=1.1, elevator_rad=r(), throttle=r(), d_true=(r(), r(), r()),
                            accel_body_mps2=(r(), r(), r()), psi_rad=r(), phi_rad=r(),
                            wind_ned_mps=(r(), 0.0, r()) if k % 2 else (0.0, 0.0, 0.0))
        t.cmd = Command(r(), r())
        t.diag = Diagnostics(r(), r(), (r(), r(), r()), (r(), r(), r()), (r(), r(), r()),
                             (r(), r()), r(), r())
        t.ref = Reference(r(), 25.0)
        t.wind = WindSample((r(), r(), r()), (0.0, r(), 0.0), (r(), r(), r()))
        t.fault = NOMINAL
        yield t


def _empty(rows):
    return {c.name: (np.full(rows, np.nan) if c.width == 1 else np.full((rows, c.width), np.nan))
            for c in COLUMNS}


@pytest.mark.parametrize("generated", [True, False])
@pytest.mark.parametrize("sink", ["ram", "disk"])
def test_block_recording_equals_per_column_assignment(sink, generated, tmp_path):
    """In RAM (_Arrays) and on disk (ColumnSpool: what a run with an output folder
    records into) the same bytes, with the generated row reader and with its fallback, the
    getters' loop (ftcbed.flight.rows). (Planted: the spool writing each block at the
    column's start (offset 0): the disk case fails; the generated reader reading one
    vector column's path for another: the generated cases fail.)"""
    n = 2 * _RowBuffer.BLOCK + 37           # two full blocks and a partial one
    rows = n + 5                             # the flight ended before its last rows
    want = _empty(rows)
    widths = {c.name: c.width for c in COLUMNS}
    store = _Arrays(widths, rows) if sink == "ram" else ColumnSpool(widths, tmp_path)
    rec = _RowBuffer(COLUMNS, store, generated=generated)
    sink_rows = []
    for k, tick in enumerate(_ticks(n)):
        for c in COLUMNS:
            if c.get is not None:
                want[c.name][k] = c.get(tick)
        rec.put(k, tick)
        if k in (0, 5, _RowBuffer.BLOCK, n - 1):
            sink_rows.append((k, rec.row(k)))
    rec.flush(n)
    got = store.columns(n)
    assert list(tmp_path.iterdir()) == []     # the spool's files are anonymous
    for c in COLUMNS:
        if c.get is None:                     # filled after the flight
            continue
        np.testing.assert_array_equal(got[c.name], want[c.name][:n], err_msg=c.name)
        assert got[c.name].tobytes() == want[c.name][:n].tobytes(), c.name
    for k, row in sink_rows:
        assert list(row) == [c.name for c in COLUMNS]
        for name, v in row.items():
            np.testing.assert_array_equal(v, want[name][k], err_msg=f"{name} row {k}")


def test_constant_sample_is_what_sample_returns_everywhere():
    """A steady wind alone is sampled once by the loop: constant_sample() must be the
    value sample() gives at every time and altitude; a gust or turbulence makes the field
    vary (None). (Planted: constant_sample ignoring gusts -> fails on the gust field.)"""
    from ftcbed.fdm.wind import (CalmWind, DiscreteGust, SteadyWind, TurbulenceConfig, WindConfig,
                          build_wind_field)

    def field(**kw):
        return build_wind_field(WindConfig(model="physical", steady=SteadyWind(4.0, 30.0), **kw),
                                seed=0, duration_s=10.0, airspeed_mps=25.0, altitude_m=500.0,
                                wingspan_m=2.9)

    steady = field()
    c = steady.constant_sample()
    assert c is not None and any(c.wind_ned_mps)
    for t, h in ((0.0, None), (3.3, 500.0), (9.99, 120.0)):
        assert steady.sample(t, h) == c
    assert CalmWind().constant_sample() == CalmWind().sample(5.0)
    assert field(gusts=(DiscreteGust(start_s=2.0, amplitude_mps=2.0, duration_s=1.0),)
                 ).constant_sample() is None
    assert field(turbulence=TurbulenceConfig(intensity="light")).constant_sample() is None


@pytest.mark.parametrize("generated", [True, False])
def test_a_column_of_the_wrong_width_is_named(generated):
    """A law whose diagnostics hold a vector of the wrong length (or a non-number) is
    refused with the column's name, not written shifted into its neighbours (either row
    reader)."""
    tick = next(_ticks(1))
    rec = _RowBuffer(COLUMNS, _Arrays({c.name: c.width for c in COLUMNS}, 3),
                     generated=generated)
    tick.diag = Diagnostics(d_hat=(0.1, 0.2))
    with pytest.raises(ValueError, match="record column d_hat: expected 3 floats"):
        rec.put(0, tick)
    tick.diag = Diagnostics(x2d_rad=None)
    with pytest.raises(ValueError, match="record column x2d_rad: expected 1 float"):
        rec.put(0, tick)
