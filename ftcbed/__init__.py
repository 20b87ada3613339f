"""ftcbed: a JSBSim-in-the-loop testbed for fault-tolerant flight control.

    import ftcbed
    rec = ftcbed.fly("scenarios/paper-calm.yaml", plant="ideal")
    cmp = ftcbed.compare("scenarios/paper-calm.yaml")

The package imports nothing heavy until a function needs it (`ftcbed --help`, `validate`
and `list` stay fast).
"""

__all__ = ["fly", "compare", "load", "Comparison"]


def __getattr__(name):
    if name == "__version__":   # read when asked: importlib.metadata costs the start-up budget
        from importlib.metadata import PackageNotFoundError, version  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
        try:
            return version("ftcbed")          # the installed distribution's (pyproject.toml)
        except PackageNotFoundError:          # sources on sys.path without installing
            return "0+unknown"
    if name in __all__:
        from ftcbed import api  # lazy: start-up budget: loads jsbsim only when used
        return getattr(api, name)
    raise AttributeError(f"module 'ftcbed' has no attribute {name!r}")
