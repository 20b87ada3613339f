"""The flight loop's own cost: `ftcbed.flight.simulate.simulate` with a stub plant and a stub
controller, so that only the loop remains (reference evaluation, fault schedule checks,
wind hand-over, record row, envelope check, the per-sub-step bookkeeping).

    .venv/bin/python bench/bench_loop.py [--repeats N] [--json PATH]

The stub plant returns one fixed Observation (in the envelope) and does nothing on a
sub-step; the stub controller returns one constant Command and fixed Diagnostics; the
reference is paper-calm's (a step at 20 s through ftcbed.scenario.reference.ReferenceSignal), the
wind calm (`constant_sample`), the faults paper-calm's two step events at 20 s (and, in
the "varying" case, an intermittent elevator fault from 20 s on, evaluated where its phase
may switch; in the "ramp" case, an effectiveness ramp from 20 s to 100 s, a new fault state
at every sub-step). Costs: CPU seconds (time.process_time), best of N; each case is flown
for two durations (4 s and 400 s, 100 s for the varying and ramp faults) and the difference
divided by the difference of ticks (the fixed per-flight cost, meta and provenance, cancels):
    per_tick_us     the loop's cost per control tick with one plant step per tick (m = 1)
    per_substep_us  the cost of each further plant step in a tick (from m = 1 and m = 10)
No unit test asserts these (docs/testing.md).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from ftcbed.controller.base import Diagnostics  # noqa: E402
from ftcbed.fdm.faults import FaultEvent, FaultSchedule  # noqa: E402
from ftcbed.fdm.plant import Command, InitialCondition, Observation  # noqa: E402
from ftcbed.fdm.wind import WindConfig, build_wind_field  # noqa: E402
from ftcbed.scenario.reference import ReferenceProfile, ReferenceSegment, ReferenceSignal  # noqa: E402
from ftcbed.flight.simulate import simulate  # noqa: E402

OBS = Observation(t_s=0.0, gamma_rad=0.01, alpha_rad=0.05, q_rad_s=0.001, theta_rad=0.06,
                  airspeed_mps=25.0, altitude_m=1000.0, north_m=0.0, rho_kgm3=1.11,
                  elevator_rad=-0.02, throttle=0.4, d_true=(0.001, 0.002, 0.003),
                  accel_body_mps2=(0.1, 0.0, -9.8), wind_ned_mps=(0.0, 0.0, 0.0))
CMD = Command(-0.02, 0.4)
DIAG = Diagnostics(gamma_ref_rad=0.05, d_hat=(0.0, 0.0, 0.0), p_hat=(0.1, 0.1, 0.1),
                   z=(0.0, 0.0, 0.0), y=(0.0, 0.0), x2d_rad=0.05, x3d_rad_s=0.0)


class StubPlant:
    """A plant that costs nothing: one fixed Observation, no-op sub-steps."""

    name = "stub"

    def __init__(self, sim_rate_hz: float):
        self.dt_s = 1.0 / sim_rate_hz

    def reset(self, initial, seed):
        return OBS

    def apply_faults(self, fault):
        pass

    def advance(self, command, wind):
        pass

    def step(self, command, wind):
        return OBS

    def trim_command(self):
        return CMD


class StubController:
    """A law that costs (almost) nothing: a constant Command, fixed diagnostics."""

    name = "stub"

    def __init__(self, control_rate_hz: float):
        self.period_s = 1.0 / control_rate_hz

    def reset(self):
        pass

    def update(self, t_s, observation, reference):
        return CMD

    @property
    def diagnostics(self):
        return DIAG


PAPER_FAULTS = (FaultEvent("elevator", "effectiveness", 20.0, magnitude=0.7),
                FaultEvent("elevator", "bias", 20.0, magnitude=0.07))
VARYING_FAULTS = (FaultEvent("elevator", "intermittent", 20.0, magnitude=0.5, period_s=1.0),
                  FaultEvent("elevator", "bias", 20.0, magnitude=0.07))
RAMP_FAULTS = (FaultEvent("elevator", "effectiveness", 20.0, ramp_s=80.0, magnitude=0.7),
               FaultEvent("elevator", "bias", 20.0, magnitude=0.07))


def fly_stub(duration_s: float, sim_rate_hz: float, control_rate_hz: float = 100.0,
             faults=PAPER_FAULTS):
    """One stub flight through simulate(); returns its Record."""
    ref = ReferenceSignal(ReferenceProfile(3.0, (ReferenceSegment("step", 20.0, value_deg=2.0),)),
                          25.0)
    wind = build_wind_field(WindConfig(), seed=0, duration_s=duration_s, airspeed_mps=25.0,
                            altitude_m=1000.0, wingspan_m=2.9)
    return simulate(StubPlant(sim_rate_hz), StubController(control_rate_hz), ref, wind,
                    FaultSchedule(faults), InitialCondition(), sim_rate_hz=sim_rate_hz,
                    control_rate_hz=control_rate_hz, duration_s=duration_s)


def _cpu(n: int, fn) -> float:
    best = math.inf
    for _ in range(n):
        c0 = time.process_time()
        fn()
        best = min(best, time.process_time() - c0)
    return best


def loop_costs(repeats: int = 5, short_s: float = 4.0, control_rate_hz: float = 100.0) -> dict:
    """Per-tick and per-sub-step CPU microseconds of the loop alone (see module doc). The
    flights of every case and plant rate are interleaved, repeats times, so that all see
    the same spells of load; the best of each."""
    cases = {"paper_faults": (PAPER_FAULTS, 400.0), "varying_fault": (VARYING_FAULTS, 100.0),
             "ramp_fault": (RAMP_FAULTS, 100.0)}
    best: dict = {}
    for _ in range(repeats):
        for case, (faults, long_s) in cases.items():
            for m in (1, 10):
                for dur in (short_s, long_s):
                    c = _cpu(1, lambda: fly_stub(dur, control_rate_hz * m, control_rate_hz,  # noqa: B023 (called at once by _cpu)
                                                 faults))  # noqa: B023 (called at once by _cpu)
                    key = (case, m, dur)
                    best[key] = min(best.get(key, math.inf), c)
    out = {}
    for case, (_, long_s) in cases.items():
        d_ticks = (long_s - short_s) * control_rate_hz
        per = {m: (best[(case, m, long_s)] - best[(case, m, short_s)]) / d_ticks * 1e6
               for m in (1, 10)}
        out[case] = {"per_tick_us": per[1], "per_substep_us": (per[10] - per[1]) / 9.0,
                     "per_tick_10_substeps_us": per[10]}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    fly_stub(1.0, 1000.0)   # warm-up (imports, provenance)
    res = loop_costs(args.repeats)
    for case, r in res.items():
        print(f"loop alone ({case}): {r['per_tick_us']:.2f} us per tick (1 plant step), "
              f"+{r['per_substep_us']:.3f} us per further plant step "
              f"({r['per_tick_10_substeps_us']:.2f} us per tick of 10 plant steps)")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
