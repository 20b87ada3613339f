"""The observer-based dynamic-surface backstepping loop shared by the proposed law and
the conventional fractional-power law (they differ only in their three virtual laws
and in their filters).

One control tick, in this order (all on the model (5)-(6), g2 = 1):
1. airspeed hold -> throttle; model terms f1, g1, f3, g3 at the measured state with
   the thrust of the throttle that acted over the last period;
2. observer channels 1, 2, 3 advanced to the new measurement (channel 2's drift uses
   gamma'_model = f1 + g1 x2 + d_hat1, so f2 = -gamma'_model);
3. prefilter -> x1c, x1c'; z1 -> x2d -> filter 2 -> x2c, x2c'; z2 -> x3d -> filter 3
   -> x3c, x3c'; z3 -> u0;
4. the observer stores the drift with the commands that act until the next tick.

`observer_input` says what channel 3's drift f3 + g3 u uses for u: the command (default,
the paper's design), the surface in the observation, or a servo model's position
(docs/controller.md, "How controller/backstepping.py works").

Steps 1-3 up to the reference are the kernel `tick_observe`, step 4 `tick_commit`; each
law's tick (`proposed_tick`, `fractional_tick`, in the law's module) runs its own steps
between them on named records (ftcbed.controller.record): `BacksteppingState`,
`BacksteppingParams` and the law's gains record, built at reset field by field, by name.
"""
from __future__ import annotations

import math
import sys

from ftcbed.controller.actuator_model import (ActuatorGains, ActuatorParams, ActuatorState,
                                              actuator_update)
from ftcbed.controller.airspeed_hold import AirspeedHoldGains, HoldGains, HoldState, hold_update
from ftcbed.controller.base import Diagnostics, Reference, new_diagnostics
from ftcbed.controller.fixed_time_filter import FilterParams, FilterState
from ftcbed.controller.model import ModelParams, ModelRecord, model_at
from ftcbed.controller.observer import (AdaptiveGains, ObserverGains, ObserverState, Vec3,
                                        observer_commit, observer_correct)
from ftcbed.controller.prefilter import (PrefilterKind, PrefilterParams, PrefilterState,
                                         prefilter_params, prefilter_update)
from ftcbed.controller.record import allocate, fill, get, put, record
from ftcbed.controller.sign_observer import SignGains, SignObserverGains
from ftcbed.controller.variants import (INPUT_ACTUATOR_MODEL, INPUT_COMMAND,
                                        INPUT_SURFACE_SENSOR, OBS_ADAPTIVE, OBS_SIGN,
                                        OBSERVER_INPUTS)
from ftcbed.fdm.jit import enabled, entry_point, kernel
from ftcbed.fdm.plant import Command, Observation, new_command

_NAN3 = (math.nan,) * 3
_NO_DIAG = Diagnostics(math.nan, math.nan, _NAN3, _NAN3, _NAN3, (math.nan, math.nan),
                       math.nan, math.nan)


@record
class BacksteppingState:
    """Everything the tick keeps between ticks (zeros at reset). started: 1 after the first
    tick; u_prev (rad), thr_prev: the commands that acted over the last period; the parts'
    states; x1c (rad), x1c_dot (rad/s), z (z1 rad, z2 rad, z3 rad/s), x2d (rad), x3d (rad/s):
    the diagnostics of the last tick."""

    started: int
    u_prev: float
    thr_prev: float
    hold: HoldState
    prefilter: PrefilterState
    observer: ObserverState
    filter2: FilterState
    filter3: FilterState
    actuator: ActuatorState
    x1c: float
    x1c_dot: float
    z: Vec3
    x2d: float
    x3d: float


@record
class BacksteppingParams:
    """What the tick reads besides the law's gains. dt_s: control period, s; model: the
    airframe numbers of (6); observer_kind: OBS_ADAPTIVE (gains `adaptive`, per channel) or
    OBS_SIGN (`sign`); use_observer: 0 gives d_hat = 0 in the laws (ablation);
    observer_input: INPUT_* (controller/variants.py); actuator: the servo model's numbers
    (observer_input actuator_model); filter2, filter3: the two dynamic-surface filters."""

    dt_s: float
    model: ModelRecord
    hold: HoldGains
    prefilter: PrefilterParams
    observer_kind: int
    use_observer: int
    observer_input: int
    adaptive: AdaptiveGains
    sign: SignGains
    actuator: ActuatorGains
    filter2: FilterParams
    filter3: FilterParams


class ObserverBackstepping:
    """Base of the backstepping controllers. Subclasses give `name`, `law_record` (the
    record of their gains), `tick_name` (the name of their tick kernel, defined in their
    own module with `<tick_name>_one`, the tick on item 0 of record arrays: `tick_kernel()`)
    and `fill_law(params, law)` (their filters and gains into the records). A subclass
    of a law (e.g. of ProposedController, in a module of its own) ticks with that law's
    kernel."""

    name = "backstepping"
    law_record: type
    tick_name: str

    def __init__(self, params: ModelParams, dt_s: float,
                 observer: ObserverGains | tuple | SignObserverGains,
                 prefilter: PrefilterKind, prefilter_bandwidth_rad_s: float, hold: AirspeedHoldGains,
                 use_observer: bool, observer_input: str = "command",
                 actuator: ActuatorParams | None = None):
        """observer: the adaptive observer's gains (one ObserverGains for the three
        channels, or a tuple of three) or the sign observer's (SignObserverGains)."""
        if not dt_s > 0.0:
            raise ValueError("dt_s: must be > 0")
        if observer_input not in OBSERVER_INPUTS:
            raise ValueError(f"observer_input: unknown {observer_input!r} "
                             f"({', '.join(OBSERVER_INPUTS)})")
        if observer_input == "actuator_model" and actuator is None:
            raise ValueError("observer_input: actuator_model needs the actuator's numbers")
        if isinstance(observer, ObserverGains):
            observer = (observer,) * 3
        if not (isinstance(observer, SignObserverGains) or (
                isinstance(observer, tuple) and len(observer) == 3
                and all(isinstance(g, ObserverGains) for g in observer))):
            raise TypeError(f"observer: ObserverGains (or 3 of them) or SignObserverGains, got "
                            f"{type(observer).__name__}")
        self._compiled = enabled()
        self._observer = observer
        self._input = observer_input
        self._actuator = actuator if observer_input == "actuator_model" else None
        self._prefilter = (prefilter, prefilter_bandwidth_rad_s)
        self._hold = hold
        self._use_observer = use_observer
        self.params = params
        self.dt_s = dt_s
        self.reset()
        fn = self.tick_kernel()
        if self._compiled:
            # the compiled tick called directly (ftcbed.fdm.jit.entry_point): the types of
            # the three record arrays and of the nine measurements (floats)
            import numba  # lazy: optional at run time: only when the kernels are compiled
            sig = tuple(numba.typeof(a) for a in (self._st, self._p, self._law)) + (
                numba.float64,) * 9
            self._tick = entry_point(fn, sig)
        else:
            self._tick = fn

    @classmethod
    def tick_kernel(cls):
        """The law's tick kernel `<tick_name>_one`, read when asked from the module of the
        class that declares `tick_name` (the nearest in the MRO): a subclass defined in
        another module ticks with its base's kernel, and the module global read is the
        kernel's chosen form (ftcbed.fdm.jit replaces it there when the process chooses;
        a reference taken at class creation would keep the Python form)."""
        for c in cls.__mro__:
            if "tick_name" in vars(c):
                return getattr(sys.modules[c.__module__], vars(c)["tick_name"] + "_one")
        raise TypeError(f"{cls.__name__} declares no tick_name (the name of its tick kernel)")

    @property
    def period_s(self) -> float:
        """The control period the law was built for, s."""
        return self.dt_s

    def fill_law(self, p, law) -> None:
        """Fill the filters (p.filter2, p.filter3 of the BacksteppingParams record p) and the
        law's gains record `law`."""
        raise NotImplementedError

    # -- Controller protocol --------------------------------------------------------
    def reset(self) -> None:
        """Forget the state; (re)build the parameter records from the parts."""
        c = self._compiled
        st, pa, la = (allocate(BacksteppingState, c), allocate(BacksteppingParams, c),
                      allocate(self.law_record, c))
        p = pa[0]
        put(p, "dt_s", self.dt_s)
        fill(get(p, "model"), self.params)
        fill(get(p, "hold"), self._hold)
        prefilter_params(get(p, "prefilter"), *self._prefilter)
        put(p, "use_observer", int(self._use_observer))
        put(p, "observer_input", OBSERVER_INPUTS.index(self._input))
        obs = get(st[0], "observer")
        if isinstance(self._observer, SignObserverGains):
            put(p, "observer_kind", OBS_SIGN)
            fill(get(p, "sign"), self._observer)
            p_hat = get(obs, "p_hat")
            for i in range(3):
                p_hat[i] = math.nan                      # no adaptive bound
        else:
            put(p, "observer_kind", OBS_ADAPTIVE)
            for i, og in enumerate(self._observer):
                fill(get(p, "adaptive"), og, channel=i)
        if self._actuator is not None:
            fill(get(p, "actuator"), self._actuator)
        self.fill_law(p, la[0])
        self._st, self._p, self._law = st, pa, la
        self._tick_diag = None     # tick_diagnostics of the last tick (None: none yet)

    @property
    def diagnostics(self) -> Diagnostics:
        """Built when asked from what the last tick returned (NaN before the first update)."""
        if self._tick_diag is None:
            return _NO_DIAG
        return self.diagnostics_of(self._tick_diag)

    def diagnostics_of(self, tick_diag) -> Diagnostics:
        """The Diagnostics of a `tick_diagnostics` tuple (its values may be arrays over
        many ticks: ftcbed.flight.batch records a batch's rows from them)."""
        _, x1c, x1c_dot, dh, ph, z, y, x2d, x3d = tick_diag
        if not self._use_observer:
            dh = ph = _NAN3
        # every field positional, with its own `extra` (ftcbed.controller.base.new_diagnostics)
        return new_diagnostics(x1c, x1c_dot, dh, ph, z, y, x2d, x3d, {})

    def update(self, t_s: float, observation: Observation, reference: Reference) -> Command:
        o = observation
        u0, thr, self._tick_diag = self._tick(
            self._st, self._p, self._law, o.gamma_rad, o.alpha_rad, o.q_rad_s, o.airspeed_mps,
            o.rho_kgm3, o.elevator_rad, o.throttle, reference.gamma_cmd_rad,
            reference.airspeed_cmd_mps)
        return new_command(u0, thr)       # Command(elevator_cmd_rad=u0, throttle_cmd=thr)


# ================================================= the steps both laws share (order above)

@kernel
def observed_elevator(st, p, elevator_rad):
    """The elevator the observer's channel 3 sees now (`observer_input`): the command held
    over the period, the observed surface or the servo model's position, rad."""
    if p.observer_input == INPUT_COMMAND:
        return st.u_prev
    if p.observer_input == INPUT_SURFACE_SENSOR:
        return elevator_rad
    return st.actuator.position


@kernel
def tick_observe(st, p, x1, x2, x3, v, rho, elevator_rad, throttle, gamma_cmd_rad,
                 airspeed_cmd_mps):
    """Steps 1-3 of the tick up to the reference: the hold's throttle, the model terms,
    the three observer channels and the prefilter. Returns (thr, f1, g1, f3, g3,
    gdot_model, d1, d2, d3, x1c, x1c'); d_i = 0 when the observer is off (ablation)."""
    dt = p.dt_s
    started = st.started != 0
    if not started:
        st.thr_prev = throttle
        st.u_prev = elevator_rad
        if p.observer_input == INPUT_ACTUATOR_MODEL:
            st.actuator.lag = elevator_rad
            st.actuator.position = elevator_rad
    u_obs = observed_elevator(st, p, elevator_rad)
    thr = hold_update(st.hold, p.hold, airspeed_cmd_mps, v, throttle, dt, started)
    f1, g1, f3, g3 = model_at(p.model, x1, x2, x3, v, rho, st.thr_prev)
    # observer: channel 1, then 2 (its drift uses d_hat1), then 3 (the elevator u_obs)
    use = p.use_observer != 0
    o = st.observer
    drift1 = f1 + g1 * x2
    d1 = observer_correct(o, p, 0, x1, drift1, dt, started)
    gdot_model = drift1 + (d1 if use else 0.0)
    d2 = observer_correct(o, p, 1, x2, -gdot_model + x3, dt, started)
    d3 = observer_correct(o, p, 2, x3, f3 + g3 * u_obs, dt, started)
    if not use:
        d1 = d2 = d3 = 0.0
    x1c, x1c_dot = prefilter_update(st.prefilter, p.prefilter, gamma_cmd_rad, x1, dt, started)
    return thr, f1, g1, f3, g3, gdot_model, d1, d2, d3, x1c, x1c_dot


@kernel
def tick_commit(st, p, x1, x2, x3, v, rho, elevator_rad, thr, gdot_model, u0, x1c, x1c_dot,
                z1, z2, z3, x2d, x3d):
    """Step 4 of the tick: the observer stores the drift with the commands that act until
    the next tick, the servo model advances, the diagnostics are kept. Returns
    (u0, thr, `tick_diagnostics(st)`)."""
    u_obs = observed_elevator(st, p, elevator_rad)
    f1n, g1n, f3n, g3n = model_at(p.model, x1, x2, x3, v, rho, thr)
    u_next = u0 if p.observer_input == INPUT_COMMAND else u_obs
    o = st.observer
    observer_commit(o, 0, x1, f1n + g1n * x2)
    observer_commit(o, 1, x2, -gdot_model + x3)
    observer_commit(o, 2, x3, f3n + g3n * u_next)
    if p.observer_input == INPUT_ACTUATOR_MODEL:
        actuator_update(st.actuator, p.actuator, u0, p.dt_s)
    st.u_prev = u0
    st.thr_prev = thr
    st.started = 1
    st.x1c, st.x1c_dot = x1c, x1c_dot
    st.z[0], st.z[1], st.z[2] = z1, z2, z3
    st.x2d, st.x3d = x2d, x3d
    return u0, thr, tick_diagnostics(st)


@kernel
def tick_diagnostics(st):
    """The internals of the last tick as stored in st, in the order of
    ftcbed.controller.base.Diagnostics: (started, x1c rad, x1c' rad/s, d_hat (3), p_hat (3),
    z (3), y (y2, y3), x2d rad, x3d rad/s); started 0 before the first tick."""
    o = st.observer
    return (st.started, st.x1c, st.x1c_dot, (o.d_hat[0], o.d_hat[1], o.d_hat[2]),
            (o.p_hat[0], o.p_hat[1], o.p_hat[2]), (st.z[0], st.z[1], st.z[2]),
            (st.filter2.y, st.filter3.y), st.x2d, st.x3d)
