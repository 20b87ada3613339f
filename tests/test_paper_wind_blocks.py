"""The paper's wind (56) flown physically (JSBSim) costs memory and set-up time independent
of the flight's length (issue 23, new-user defect 3): ftcbed.fdm.wind.Paper56Physical gives
the samples of a ReplayWind of the whole grid, bit for bit, while holding one block of it.
The peak RSS of paper-case15 for 360 s and 3600 s on JSBSim: bench/bench_paper_wind.py,
bench/results/paper-wind.json."""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest

from ftcbed.fdm.wind import Paper56Physical, ReplayWind, paper56_as_physical
from ftcbed.flight.assemble import scenario_wind_field
from ftcbed.scenario.schema import load_scenario

ROOT = Path(__file__).resolve().parent.parent
CASE15 = ROOT / "scenarios" / "paper-case15.yaml"


def _whole_grid_replay(field, duration_s, heading_rad, rate_hz=1000.0):
    """The construction before the blocks: the whole grid at once, as a ReplayWind."""
    n = int(math.ceil(duration_s * rate_hz)) + 2
    t = np.minimum(np.arange(n) / rate_hz, getattr(field, "_t_max", duration_s))
    s = field.series(t)
    w = np.array(s["wind_ned_mps"], dtype=float)
    w[:, 0] += s["paper_wind_x_mps"] * math.cos(heading_rad)
    w[:, 1] += s["paper_wind_x_mps"] * math.sin(heading_rad)
    w[:, 2] -= s["paper_wind_h_mps"]
    return ReplayWind(t, w, s["gust_pqr_rad_s"])


@pytest.mark.parametrize("heading_rad", [0.0, 0.7])
def test_blocks_give_the_whole_grids_samples_bit_for_bit(heading_rad):
    field = scenario_wind_field(load_scenario(CASE15, ("duration_s=24",)))
    old = _whole_grid_replay(field, 24.0, heading_rad)
    new = paper56_as_physical(field, duration_s=24.0, heading_rad=heading_rad)
    B = Paper56Physical.BLOCK / 1000.0
    rng = np.random.default_rng(5)
    times = ([k / 1000.0 for k in range(24003)]                      # the loop's grid times
             + [B, 2 * B, B - 1e-12, B + 1e-12, -1.0, 0.0, old.duration_s, old._t_max]
             + list(rng.uniform(0.0, old._t_max, 200)))              # and any order
    assert all(old.sample(x) == new.sample(x) for x in times)
    assert (new.info, new.duration_s, new._t_max) == (old.info, old.duration_s, old._t_max)
    with pytest.raises(ValueError, match="beyond the recorded wind"):
        new.sample(old._t_max + 1e-6)


def test_a_long_flight_holds_one_block_and_builds_at_once():
    field = scenario_wind_field(load_scenario(CASE15, ("duration_s=3600",)))
    sizes = []
    series = field.series

    def counted(t):
        sizes.append(np.asarray(t).size)
        return series(t)
    field.series = counted
    t0 = time.process_time()
    wind = paper56_as_physical(field, duration_s=3600.0)
    assert time.process_time() - t0 < 1.0          # (the whole grid: ~10 s of CPU)
    for t in np.linspace(0.0, 3600.0, 40):
        wind.sample(float(t))
    assert max(sizes) <= Paper56Physical.BLOCK + 1
    assert len(wind._bt) <= Paper56Physical.BLOCK + 1
