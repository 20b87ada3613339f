"""Bare-JSBSim timing helpers for the benchmark script (bench/run_bench.py).

`bare_run` loads and trims the same aircraft the JSBSim plant flies (same files, same dt set
before load_model, same longitudinal trim) and times ONLY the `run()` loop: no controller, no
Python observation, no logging. Compare it with the closed-loop wall time to see what the
plant wrapper and the controller cost on top of JSBSim itself.
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

os.environ.setdefault("JSBSIM_DEBUG", "0")
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from ftcbed.fdm.jsbsim.airframe import FT_M, new_fdm  # noqa: E402


def _trimmed_fdm(sim_rate_hz: float, aircraft: str = "aerosonde", altitude_m: float = 1000.0,
                 airspeed_mps: float = 25.0):
    fdm = new_fdm(aircraft, 1.0 / sim_rate_hz)
    fdm["atmosphere/turb-type"] = 0
    fdm["ic/h-sl-ft"] = altitude_m / FT_M
    fdm["ic/vt-fps"] = airspeed_mps / FT_M
    fdm["ic/gamma-rad"] = 0.0
    fdm["fcs/throttle-cmd-norm"] = 0.5
    if not fdm.run_ic():
        raise RuntimeError("run_ic failed")
    fdm.do_trim(0)
    return fdm


def bare_run(duration_s: float, sim_rate_hz: float = 120.0) -> tuple[float, float]:
    """(CPU s, wall s) of round(duration_s * sim_rate_hz) bare `run()` calls from trim."""
    fdm = _trimmed_fdm(sim_rate_hz)
    n = int(round(duration_s * sim_rate_hz))
    run = fdm.run
    c0, t0 = time.process_time(), time.perf_counter()
    for _ in range(n):
        run()
    return time.process_time() - c0, time.perf_counter() - t0


def bare_step_us(duration_s: float = 40.0, sim_rate_hz: float = 120.0, repeats: int = 3) -> float:
    """Best-of-`repeats` CPU microseconds per bare run() step."""
    n = int(round(duration_s * sim_rate_hz))
    return min(bare_run(duration_s, sim_rate_hz)[0] for _ in range(repeats)) / n * 1e6


def plant_run(duration_s: float, sim_rate_hz: float = 120.0,
              control_rate_hz: float | None = None) -> tuple[float, float]:
    """(CPU s, wall s) of the same flight through the JSBSim plant wrapper (trim command
    held, calm air), stepped as the flight loop steps it: `advance` on the sub-steps and
    `step` (with its Observation) once per control period (control_rate_hz, default: every
    step). The plant wrapper's cost without a controller, wind, faults or recording."""
    from ftcbed.fdm.jsbsim.plant import JSBSimPlant
    from ftcbed.fdm.plant import CALM, InitialCondition

    plant = JSBSimPlant(sim_rate_hz=sim_rate_hz)
    plant.reset(InitialCondition(), 0)
    cmd = plant.trim_command()
    m = int(round(sim_rate_hz / (control_rate_hz or sim_rate_hz)))
    ticks = int(round(duration_s * sim_rate_hz)) // m
    step, advance = plant.step, plant.advance
    c0, t0 = time.process_time(), time.perf_counter()
    for _ in range(ticks):
        for _ in range(m - 1):
            advance(cmd, CALM)
        step(cmd, CALM)
    return time.process_time() - c0, time.perf_counter() - t0


if __name__ == "__main__":
    dur, rate = 40.0, 120.0
    cpu = min(bare_run(dur, rate)[0] for _ in range(3))
    print(f"bare JSBSim: {dur} s at {rate} Hz in {cpu:.4f} s CPU "
          f"({cpu / (dur * rate) * 1e6:.2f} us/step, {dur / cpu:.0f}x real time)")
    cpu = min(plant_run(dur, rate)[0] for _ in range(3))
    print(f"JSBSimPlant.step: {cpu:.4f} s CPU ({cpu / (dur * rate) * 1e6:.2f} us/step)")
