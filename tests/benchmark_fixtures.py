"""A small suite on the ideal plant (seconds, not minutes) for the benchmark tests."""
from __future__ import annotations

from pathlib import Path

TINY_SUITE = """\
name: tiny-v1
version: 1
description: two faults on the ideal model, 24 s
scope: test
base:
  duration_s: 24.0
  initial: {altitude_m: 1000.0, airspeed_mps: 25.0, gamma_deg: 0.0, start: trim}
  reference:
    initial_deg: 3.0
    segments:
      - {kind: step, start_s: 20.0, value_deg: 2.0}
  plant: {name: ideal}
airframes:
  - {id: aerosonde, set: ["initial.airspeed_mps=25.0"]}
faults:
  - {id: elevator-effectiveness, target: elevator, kind: effectiveness,
     severities: [{id: moderate, magnitude: 0.7}]}
  - {id: elevator-hardover, target: elevator, kind: hardover,
     severities: [{id: total, magnitude: 1.0}]}
onsets_s: [20.0]
winds:
  - {id: calm, wind: {model: none}}
  - {id: dryden-light, wind: {model: physical, turbulence: {intensity: light}}}
sensors:
  - {id: truth, sensors: null}
tiers:
  quick:
    cost: "6 flights of 24 s on the ideal model"
    airframes: [aerosonde]
    faults: all
    onsets_s: [20.0]
    winds: [calm, dryden-light]
    sensors: [truth]
    seeds: [1, 2]
"""


def tiny_suite(folder: Path) -> Path:
    p = Path(folder) / "tiny-v1.yaml"
    p.write_text(TINY_SUITE)
    return p
