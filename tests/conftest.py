"""Session fixtures: the expensive flights, computed once and shared by every test file
that checks them (a fixture's result must not be modified by a test).

- paper_continuous / paper_continuous_zero / paper_continuous_second: the continuous-time
  reference of the paper scenario (40 s, ideal plant; from trim, from x(0) = 0, and with
  the second-order prefilter), validation.continuous_reference.simulate_continuous.
- paper_digital / paper_digital_second: the 100 Hz digital law on the 1 kHz ideal plant,
  validation.continuous_reference.simulate_digital_ideal.
- paper_case_run(case, plant, seed, *sets): ftcbed.fly of a scenario file under
  scenarios/ (no figures, no telemetry), cached per arguments.
"""
from __future__ import annotations

import os
import signal
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# the checkout is not on the session's path (`python -m pytest` puts the working directory
# there): `fdm` and `controller` are ftcbed.fdm and ftcbed.controller, never top-level
# names; the checkout's scripts load by their file path (tests/scripts.py)
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != ROOT]

from scripts import load_script  # noqa: E402  (tests/ is on the path: pytest's rootdir insertion)


def pytest_configure(config):
    """Make this test process's kernel choice now (ftcbed.fdm.jit: FTCBED_JIT, compiled by
    default), so that an in-process CLI test's plan() cannot switch the kernels of the
    tests after it to Python."""
    from ftcbed.fdm import jit
    jit.enabled()
    # A suite started in the background (`cmd &` in a script) inherits SIGINT ignored, and so
    # would every command line the signal tests start: ftcbed keeps an ignored SIGINT
    # ignored (nohup). A Python handler here makes exec give the children the default.
    if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    # The subprocesses the tests start read this process's compiled kernels: many test
    # modules point FTCBED_CACHE_DIR at a fresh temporary folder when they are imported
    # (their wrapped aircraft stay out of the user's cache), and a child inheriting it
    # would otherwise compile every kernel again from a cold numba/ under it (about 10 CPU s
    # a child). A test that wants a cold or a particular cache sets NUMBA_CACHE_DIR itself.
    if jit.cache_folder() is not None:
        os.environ.setdefault("NUMBA_CACHE_DIR", jit.cache_folder())

NO_FILES = ("outputs.figures=false", "outputs.telemetry.enabled=false")
T_END_S = 40.0


@pytest.fixture(scope="session")
def paper_continuous():
    return load_script("validation/continuous_reference.py").simulate_continuous(T_END_S)


@pytest.fixture(scope="session")
def paper_continuous_zero():
    return load_script("validation/continuous_reference.py").simulate_continuous(T_END_S, start="zero")


@pytest.fixture(scope="session")
def paper_continuous_second():
    from ftcbed.controller.proposed import ProposedConfig
    return load_script("validation/continuous_reference.py").simulate_continuous(T_END_S, config=ProposedConfig(prefilter="second_order"))


@pytest.fixture(scope="session")
def paper_digital():
    return load_script("validation/continuous_reference.py").simulate_digital_ideal(T_END_S, control_rate_hz=100.0, sim_rate_hz=1000.0)


@pytest.fixture(scope="session")
def paper_digital_second():
    from ftcbed.controller.proposed import ProposedConfig
    return load_script("validation/continuous_reference.py").simulate_digital_ideal(T_END_S, control_rate_hz=100.0, sim_rate_hz=1000.0,
                                  config=ProposedConfig(prefilter="second_order"))


@pytest.fixture(scope="session")
def paper_case_run():
    from ftcbed import fly
    from ftcbed.scenario.schema import load_scenario
    cache: dict = {}

    def get(case: str, plant: str, seed: int, *sets: str):
        key = (case, plant, seed, sets)
        if key not in cache:
            sc = load_scenario(ROOT / "scenarios" / case, NO_FILES + tuple(sets), seed=seed)
            cache[key] = fly(sc, plant=plant)
        return cache[key]
    return get
