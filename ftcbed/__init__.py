"""ftcbed: a JSBSim-in-the-loop testbed for fault-tolerant flight control.

    import ftcbed
    rec = ftcbed.fly("scenarios/paper-calm.yaml", plant="ideal")
    cmp = ftcbed.compare("scenarios/paper-calm.yaml")

The package imports nothing heavy until a function needs it (`ftcbed --help`, `validate`
and `list` stay fast).
"""

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("ftcbed")          # the installed distribution's (pyproject.toml)
except PackageNotFoundError:                  # sources on sys.path without installing
    __version__ = "0+unknown"

__all__ = ["fly", "compare", "load", "Comparison"]

# set on the package itself (ftcbed.api imports nothing heavy): no submodule of that name
# can ever shadow them, whatever is imported in which order
from ftcbed.api import Comparison, compare, fly, load  # noqa: E402
