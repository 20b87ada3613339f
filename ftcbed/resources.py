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


def scenario_file(name: str | Path) -> Path:
    """A scenario argument as a file: the path itself when it exists, else the packaged
    scenario of that bare name ('paper-calm' or 'paper-calm.yaml' -> scenarios_dir() /
    'paper-calm.yaml') when there is one, else the path unchanged (its loader says 'no such
    file')."""
    path = Path(name)
    if path.exists() or len(path.parts) != 1:
        return path
    stem = path.name if path.suffix in (".yaml", ".yml") else f"{path.name}.yaml"
    packaged = scenarios_dir() / stem
    return packaged if packaged.is_file() else path
