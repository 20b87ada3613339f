"""The variants the backstepping tick switches between, as the integer codes its parameter
records hold (the parts' kernels branch on them; controller/backstepping.py and the parts'
`*_params` functions write them). Plain numbers: no Numba, no kernel import.

- `FilterParams.method`: the fixed-time filter (37)/(44) stepped by implicit Euler (the
  design) or by forward Euler (the stiffness demonstration), or the first-order filter
  tau xc' = xd - xc of the fractional law (implicit Euler);
- `BacksteppingParams.observer_kind`: the paper's adaptive-bound observer (14)-(16) or the
  sign observer (controller/sign_observer.py);
- `BacksteppingParams.observer_input`: what channel 3's drift f3 + g3 u uses for u, the index
  of its name in OBSERVER_INPUTS (controller/backstepping.py).
"""
from __future__ import annotations

FILTER_IMPLICIT_EULER, FILTER_FORWARD_EULER, FILTER_FIRST_ORDER = 0, 1, 2
#: the fixed-time filter methods by name (`ProposedConfig.filter_method`)
FILTER_METHODS = {"implicit_euler": FILTER_IMPLICIT_EULER, "forward_euler": FILTER_FORWARD_EULER}

OBS_ADAPTIVE, OBS_SIGN = 0, 1

OBSERVER_INPUTS = ("command", "actuator_model", "surface_sensor")
INPUT_COMMAND, INPUT_ACTUATOR_MODEL, INPUT_SURFACE_SENSOR = 0, 1, 2
