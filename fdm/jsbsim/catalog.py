"""Named tables of fdm's extension points (fault kinds, wind components): one rule for
adding an entry, so every table refuses a taken name the same way."""
from __future__ import annotations


def add_entry(table: dict, entry, what: str):
    """table[entry.name] = entry; ValueError naming `what` if the name is taken."""
    if entry.name in table:
        raise ValueError(f"{what} {entry.name!r} is already registered")
    table[entry.name] = entry
    return entry
