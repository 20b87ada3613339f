# ftcbed's fault-tolerant-control benchmark, version 1 (docs/benchmark.md).
# A suite never changes under its name: its sha256 is locked in suites/SHA256SUMS and a
# changed file is refused; lateral targets (aileron, rudder) and more airframes come in
# ftc-uav-v2.
name: ftc-uav-v1
version: 1
description: >
  Longitudinal fault-tolerant flight-path-angle tracking on three JSBSim airframes:
  gamma_d 3 -> 5 deg at 20 s through the first-order prefilter 5/(s+5) (the paper's
  (54)-(55)), one actuator fault at the onset, 40 s. e1 is scored against this
  reference through this prefilter, computed by ftcbed (the same for every law).
scope: longitudinal (elevator and throttle faults)
# the scenario every case starts from (a scenario file's keys); per airframe and case
# the suite sets plant.aircraft, initial.airspeed_mps, faults, wind, sensors and seed
base:
  duration_s: 40.0
  sim_rate_hz: 1000.0
  control_rate_hz: 100.0
  initial: {altitude_m: 1000.0, airspeed_mps: 25.0, gamma_deg: 0.0, start: trim}
  reference:
    initial_deg: 3.0
    segments:
      - {kind: step, start_s: 20.0, value_deg: 2.0}
    prefilter: first_order
    prefilter_bandwidth_rad_s: 5.0
  plant: {name: jsbsim, aircraft: aerosonde}
  # recovery: |e1| back inside 0.5 deg for good (the default 0.1 deg band is inside
  # light turbulence's tracking noise: no flight would ever "recover")
  metrics: {settling_band_deg: 0.5}
airframes:
  - {id: aerosonde, set: ["plant.aircraft=aerosonde", "initial.airspeed_mps=25.0"]}
  - {id: c172x, set: ["plant.aircraft=c172x", "initial.airspeed_mps=45.0"]}
  - {id: j3cub, set: ["plant.aircraft=J3Cub", "initial.airspeed_mps=25.0",
                      "plant.actuators={elevator: {tau_s: 0.05}}"]}
# GUAM's failure set on the longitudinal actuators; magnitude per severity (units of
# the kind: docs/faults.md); a kind without a magnitude has one severity, 'total'
faults:
  - {id: elevator-effectiveness, target: elevator, kind: effectiveness,
     severities: [{id: moderate, magnitude: 0.7}, {id: severe, magnitude: 0.4}]}
  - {id: elevator-bias, target: elevator, kind: bias,
     severities: [{id: moderate, magnitude: 0.03}, {id: severe, magnitude: 0.07}]}
  - {id: elevator-stuck, target: elevator, kind: stuck, severities: [{id: total}]}
  - {id: elevator-hardover, target: elevator, kind: hardover,
     severities: [{id: total, magnitude: 1.0}]}
  - {id: elevator-reversal, target: elevator, kind: reversal,
     severities: [{id: moderate, magnitude: 0.3}, {id: severe, magnitude: 0.7}]}
  - {id: elevator-runaway, target: elevator, kind: runaway,
     severities: [{id: moderate, magnitude: 0.02}, {id: severe, magnitude: 0.1}]}
  - {id: elevator-position-limit, target: elevator, kind: position_limit,
     severities: [{id: moderate, magnitude: 0.5}, {id: severe, magnitude: 0.2}]}
  - {id: throttle-effectiveness, target: throttle, kind: effectiveness,
     severities: [{id: moderate, magnitude: 0.6}, {id: severe, magnitude: 0.3}]}
  - {id: engine-loss, target: throttle, kind: zero, severities: [{id: total}]}
onsets_s: [20.0, 10.0]
winds:
  - {id: calm, wind: {model: none}}
  - {id: dryden-light, wind: {model: physical, turbulence: {intensity: light}}}
  - {id: dryden-moderate, wind: {model: physical, turbulence: {intensity: moderate}}}
  - id: paper56
    wind:
      model: paper56
      paper56:
        horizontal:
          sines:
            - {amplitude_mps: 0.8, frequency_hz: 0.25}
            - {amplitude_mps: 0.3, frequency_hz: 0.7, phase_deg: 40.0}
          turbulence: {source: dryden, w20_mps: 7.62, severity: 1}
          smoothing_s: 0.5
        vertical:
          sines:
            - {amplitude_mps: 0.12, frequency_hz: 0.1}
            - {amplitude_mps: 0.036, frequency_hz: 0.35, phase_deg: 70.0}
          turbulence: {source: dryden, w20_mps: 7.62, severity: 1}
          smoothing_s: 100.0
sensors:
  - {id: truth, sensors: null}
  - {id: adis16470-ins, sensors: {preset: adis16470_ins}}
# a tier names a subset; a case without randomness (calm air, true state) is flown
# once whatever the seeds (its seeds would give identical flights): said in the report
tiers:
  quick:
    cost: "45 flights of 40 s per law, about 1.5 CPU-minutes per law"
    airframes: [aerosonde, c172x, j3cub]
    faults: {elevator-effectiveness: [severe], elevator-bias: [severe], elevator-stuck: [total],
             engine-loss: [total], elevator-runaway: [moderate]}
    onsets_s: [20.0]
    winds: [calm, dryden-light]
    sensors: [truth]
    seeds: [1, 2]
  standard:
    cost: "1620 flights of 40 s per law, about 50 CPU-minutes per law (Dask, or 2 cores for half an hour)"
    airframes: [aerosonde, c172x, j3cub]
    faults: all
    onsets_s: [20.0]
    winds: [calm, dryden-light, dryden-moderate, paper56]
    sensors: [truth, adis16470-ins]
    seeds: [1, 2, 3, 4, 5]
  full:
    cost: "12690 flights of 40 s per law, about 6 CPU-hours per law (meant for Dask)"
    airframes: [aerosonde, c172x, j3cub]
    faults: all
    onsets_s: [20.0, 10.0]
    winds: [calm, dryden-light, dryden-moderate, paper56]
    sensors: [truth, adis16470-ins]
    seeds: 1-20
