"""What the JSBSim plant of a resolved aircraft will have, known without JSBSim: its fault
targets and the command capabilities beyond the plant class's.

Both are read from the resolved aircraft (ftcbed.fdm.jsbsim.aircraft.resolve_aircraft):
the native Aerosonde's from its own FCS, a wrapped aircraft's from what its wrapper
measured (the surfaces and lateral maps of its cache entry) and from the engine count of
its model file. The built plant (ftcbed.fdm.jsbsim.plant.JSBSimPlant) has exactly these
(tests/test_review_fixa.py), and `validate` checks a scenario with them before any FDM is
built (ftcbed.flight.preflight).
"""
from __future__ import annotations

from ftcbed.fdm.faults import AILERON_SIDES
from ftcbed.fdm.plant import LATERAL_COMMANDS

#: the native (Aerosonde) FCS's lateral surfaces with fault hooks
NATIVE_SURFACES: tuple[str, ...] = ("aileron", "rudder")


def fault_surfaces(ac) -> tuple[str, ...]:
    """The lateral surfaces of resolved aircraft `ac` (ftcbed.fdm.jsbsim.aircraft) that have
    fault hooks: the native FCS's, a wrapped aircraft's measured ones."""
    return NATIVE_SURFACES if ac.native else tuple(t for t, *_ in ac.surfaces)


def aircraft_fault_targets(ac) -> frozenset:
    """The fault targets (ftcbed.fdm.faults: elevator, throttle, surfaces, engine[i]) the
    plant of resolved aircraft `ac` has; "aileron" on an aircraft with separate sides acts
    on both."""
    surfaces = fault_surfaces(ac)
    sides = AILERON_SIDES & set(surfaces)
    return frozenset({"elevator", "throttle", *surfaces, *(("aileron",) if sides else ()),
                      *(f"engine[{i}]" for i in range(ac.n_engines))})


def aircraft_capabilities(ac) -> frozenset:
    """The capabilities the plant of resolved aircraft `ac` has beyond the class's:
    lateral_commands for the native FCS's radian inputs, or a wrapped aircraft whose aileron
    and rudder maps were measured (the wrapper's inverse tables)."""
    maps = {k for k, _ in ac.lateral_maps}
    return frozenset({LATERAL_COMMANDS} if ac.native or {"aileron", "rudder"} <= maps else ())
