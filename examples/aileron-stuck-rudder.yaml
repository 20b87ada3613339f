# The aileron sticks off-centre and the example full-axis plug-in (examples/full_axis.py)
# keeps the wings level with the rudder.
name: aileron-stuck-rudder
description: >
  The Aerosonde's aileron runs away at 0.1 rad/s from 10 s and sticks at about 0.035 rad
  (2 deg, a right-rolling moment) from 10.35 s to the end. The paper's law flies the
  elevator and throttle; the example lateral LQR of examples/full_axis.py (designed on the
  aircraft's linear model at the trim) flies aileron and rudder and rolls with the rudder
  (sideslip and dihedral). The flight completes, and the
  bank error is back under 10 deg within 10 s of the fault and stays there. JSBSim, 40 s,
  heading held at the initial 0 deg.
seed: 2
duration_s: 40.0
initial: {altitude_m: 1000.0, airspeed_mps: 25.0}
reference: {initial_deg: 0.0}
controller:
  name: proposed
  lateral:
    name: "full_axis:LqrLateral"          # designed on the Aerosonde's linear model
    params: {q_phi: 10.0, q_int: 5.0, r_rudder: 0.5}
plant: {name: jsbsim}
faults:
  - {target: aileron, kind: runaway, magnitude: 0.1, start_s: 10.0, end_s: 10.35}
  - {target: aileron, kind: stuck, start_s: 10.35}
