name: rudder-hardover
description: >
  The Aerosonde's rudder runs hard over to -25 deg (trailing edge right, nose right) at
  10 s and stays there. The paper's law flies the elevator and throttle; the plant's own
  lateral hold (aileron bank/heading hold, yaw damper on a rudder it no longer has) holds
  the wings near level against the sideslip with the aileron. The flight completes:
  from 15 s on a steady sideslip of about -7 deg (between -9 and -5 deg), the wings within
  5 deg of level, the heading turning right at 1.5 to 3.5 deg/s, the flight path within
  0.5 deg of its command.
seed: 2
duration_s: 40.0
initial: {altitude_m: 1000.0, airspeed_mps: 25.0}
reference: {initial_deg: 0.0}
plant: {name: jsbsim}
faults:
  - {target: rudder, kind: hardover, magnitude: -1, start_s: 10.0}
