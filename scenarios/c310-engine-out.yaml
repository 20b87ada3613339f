name: c310-engine-out
description: >
  JSBSim's bundled twin, the Cessna 310 (c310, wrapped, never edited), at 50 m/s and
  1000 m: the right engine (engine[1]) flames out at 10 s (its throttle to 0). The paper's
  law (model identified at the trim point) flies the elevator and the shared throttle; the
  plant's own lateral hold flies aileron and rudder (no rudder trim against the asymmetric
  thrust). The nose yaws toward the dead engine (heading to the right, sideslip past
  10 deg), the good engine at full throttle cannot hold 50 m/s level, and the flight ends
  in a stall (exit status stall: the airspeed under the c310's envelope minimum) 5 to 10 s
  after the fault.
seed: 1
duration_s: 60.0
sim_rate_hz: 120.0
control_rate_hz: 60.0
initial: {altitude_m: 1000.0, airspeed_mps: 50.0}
reference: {initial_deg: 0.0}
controller: {name: proposed}
plant: {name: jsbsim, aircraft: c310}
faults:
  - {target: "engine[1]", kind: zero, start_s: 10.0}
