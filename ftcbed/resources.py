"""Where the package data lives: one root for the aircraft and the scenarios.

Read through importlib.resources, so the same code finds them in a checkout (the card's
top-level `aircraft/` and `scenarios/`) and in an installed wheel (`ftcbed/aircraft/`,
`ftcbed/scenarios/`). Installs must be unpacked folders (JSBSim reads real files).
"""
from __future__ import annotations

from importlib.resources import files
from pathlib import Path


def aircraft_dir() -> Path:
    """The folder of ftcbed's own JSBSim aircraft (`aerosonde/`, `engine/`, `systems/`)."""
    return Path(str(files("ftcbed.aircraft")))


def jsbsim_root() -> Path:
    """The JSBSim root directory: the folder holding `aircraft/` (JSBSim's paths are relative to it)."""
    return aircraft_dir().parent


def scenarios_dir() -> Path:
    """The folder of the scenario files shipped with ftcbed."""
    return Path(str(files("ftcbed.scenarios")))
