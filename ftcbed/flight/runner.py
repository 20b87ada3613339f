"""`run(scenario, plant_name)`: fly a scenario (kept for existing callers).

It is `ftcbed.flight.assemble.assemble(...)` + `Flight.fly()`: the loop itself is
`ftcbed.flight.simulate.simulate`, the only one. New code: `ftcbed.fly(...)` or assemble.
"""
from __future__ import annotations

from typing import Callable

from ftcbed.flight.assemble import assemble, plant_notes  # noqa: F401  (re-exported)
from ftcbed.flight.record import Record
from ftcbed.flight.simulate import Envelope, ExitStatus  # noqa: F401  (re-exported)

RunResult = Record


def run(scenario, plant_name: str | None = None, *, controller=None, wind_field=None,
        progress: Callable[[float, float], None] | None = None,
        tick_sink: Callable[[dict], None] | None = None,
        envelope: Envelope | None = None) -> Record:
    """Fly `scenario` on `plant_name` (default: the scenario's plant) with `controller`
    (default: the scenario's), in `wind_field` (default: the scenario's realisation).
    envelope overrides the scenario's; tick_sink(row) gets each record row."""
    flight = assemble(scenario, plant_name, controller, wind_field=wind_field)
    if envelope is not None:
        flight.envelope = envelope
    return flight.fly(sinks=(tick_sink,) if tick_sink is not None else (), progress=progress)
