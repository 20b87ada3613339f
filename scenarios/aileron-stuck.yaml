name: aileron-stuck
description: >
  The Aerosonde's aileron runs away at 0.1 rad/s from 10 s and sticks at about 0.035 rad
  (2 deg, a right-rolling moment) from 10.35 s. The paper's law flies the elevator and
  throttle; the plant's own lateral hold has only the yaw damper on the rudder, so nothing
  counters the roll: the bank passes 45 deg within 5 s of the fault and the flight ends
  in a stall (exit status stall) before 20 s. examples/aileron-stuck-rudder.yaml flies the
  same fault with a lateral law that rolls with the rudder, and completes.
seed: 2
duration_s: 40.0
initial: {altitude_m: 1000.0, airspeed_mps: 25.0}
reference: {initial_deg: 0.0}
plant: {name: jsbsim}
faults:
  - {target: aileron, kind: runaway, magnitude: 0.1, start_s: 10.0, end_s: 10.35}
  - {target: aileron, kind: stuck, start_s: 10.35}
