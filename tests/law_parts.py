"""Parts of the backstepping law run on their own, for the tests: the kernels the tick
calls (`observer_correct`, `observer_commit` of controller/observer.py, `filter_update` of
controller/fixed_time_filter.py, `actuator_update` of controller/actuator_model.py), on records allocated for this process's kernels
(compiled: NumPy records; Python: record objects). Only the binding of a record to its
kernel is here, no formula.
"""
from __future__ import annotations

from ftcbed.controller import actuator_model, fixed_time_filter, observer
from ftcbed.controller.actuator_model import ActuatorGains, ActuatorParams, ActuatorState
from ftcbed.controller.backstepping import BacksteppingParams
from ftcbed.controller.fixed_time_filter import FilterGains, FilterParams, FilterState, filter_params
from ftcbed.controller.observer import ObserverGains, ObserverState
from ftcbed.controller.record import allocate, fill, get, put
from ftcbed.controller.sign_observer import SignObserverGains
from ftcbed.controller.variants import OBS_ADAPTIVE, OBS_SIGN
from ftcbed.fdm.jit import enabled


class Observer:
    """The three observer channels of the tick (observer.observer_correct/observer_commit)
    with the adaptive observer's gains (one ObserverGains for all channels) or the sign
    observer's."""

    def __init__(self, gains: ObserverGains | SignObserverGains):
        c = enabled()
        self.state = allocate(ObserverState, c)[0]
        self.params = allocate(BacksteppingParams, c)[0]
        if isinstance(gains, SignObserverGains):
            put(self.params, "observer_kind", OBS_SIGN)
            fill(get(self.params, "sign"), gains)
        else:
            put(self.params, "observer_kind", OBS_ADAPTIVE)
            for i in range(3):
                fill(get(self.params, "adaptive"), gains, channel=i)
        self.started = False

    def correct(self, i: int, x: float, drift_now: float, dt_s: float) -> float:
        """Channel i to the new measurement x (observer.observer_correct). Returns d_hat_i."""
        return observer.observer_correct(self.state, self.params, i, x, drift_now, dt_s,
                                         self.started)

    def commit(self, i: int, x: float, drift: float) -> None:
        """Store channel i's x and the drift acting until the next tick; later ticks are
        started ones."""
        observer.observer_commit(self.state, i, x, drift)
        self.started = True

    def field(self, name: str, i: int) -> float:
        """Entry i of ObserverState field `name` (s, p_hat, d_hat, sigma, x_prev, drift_prev)."""
        return float(get(self.state, name)[i])

    def shift_s(self, i: int, delta: float) -> None:
        get(self.state, "s")[i] += delta

    def pi(self, i: int) -> float:
        """pi_i = x_i - s_i at the last tick."""
        return self.field("x_prev", i) - self.field("s", i)


class Filter:
    """One dynamic-surface filter of the tick (fixed_time_filter.filter_update): fixed-time with
    FilterGains (method implicit_euler or forward_euler) or first-order (tau_s)."""

    def __init__(self, gains: FilterGains | None = None, method: str | None = "implicit_euler",
                 tau_s: float | None = None):
        c = enabled()
        self.state = allocate(FilterState, c)[0]
        self.params = allocate(FilterParams, c)[0]
        filter_params(self.params, method if gains is not None else None, gains, tau_s)
        self.started = False

    def update(self, xd: float, dt_s: float) -> tuple[float, float]:
        out = fixed_time_filter.filter_update(self.state, self.params, xd, dt_s, self.started)
        self.started = True
        return out

    @property
    def xc(self) -> float:
        return float(get(self.state, "xc"))

    @property
    def y(self) -> float:
        return float(get(self.state, "y"))


class Actuator:
    """The servo model of observer_input actuator_model (actuator_model.actuator_update)."""

    def __init__(self, params: ActuatorParams):
        c = enabled()
        self.state = allocate(ActuatorState, c)[0]
        self.params = allocate(ActuatorGains, c)[0]
        fill(self.params, params)

    def start(self, position_rad: float) -> None:
        put(self.state, "lag", position_rad)
        put(self.state, "position", position_rad)

    def step(self, command_rad: float, dt_s: float) -> float:
        return actuator_model.actuator_update(self.state, self.params, command_rad, dt_s)
