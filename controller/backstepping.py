"""The observer-based dynamic-surface backstepping loop shared by the proposed law and
the conventional fractional-power law (they differ only in their three virtual laws
and in their filters).

One control tick, in this order (all on the model (5)-(6), g2 = 1):
1. airspeed hold -> throttle; model terms f1, g1, f3, g3 at the measured state with
   the thrust of the throttle that acted over the last period;
2. observer channels 1, 2, 3 advanced to the new measurement (channel 2's drift uses
   gamma'_model = f1 + g1 x2 + d_hat1, so f2 = -gamma'_model; channel 3's drift the
   elevator command held over the period);
3. prefilter -> x1c, x1c'; z1 -> x2d -> filter 2 -> x2c, x2c'; z2 -> x3d -> filter 3
   -> x3c, x3c'; z3 -> u0;
4. the observer stores the drift with the commands that act until the next tick.

Observer input (`observer_input`): what channel 3's drift f3 + g3 u uses for u.
- command (default, the paper's design): the elevator command held over the period;
- surface_sensor: the surface position in the observation (`elevator_rad`: the
  surface-position sensor when one is configured, else the plant's surface), at both ends
  of the period (Heun: u_{k-1} then u_k);
- actuator_model: the position of a servo model (controller/actuator_model.py) driven by
  the command, at both ends of the period.
With an applied-surface input, d_hat3 estimates x3' - f3 - g3 delta (delta the surface)
instead of x3' - f3 - g3 u0: a surface that clips, rate-limits or sticks is then no
disturbance for the observer to cancel, so the command does not wind up through d_hat3.

Implementation: the tick is one kernel of (state, params, law gains, measurements),
`proposed_tick` or `fractional_tick` in controller/kernels.py (compiled with Numba through
ftcbed.fdm.jit, plain Python with FTCBED_JIT=0), on named records
(ftcbed.controller.record): `BacksteppingState` (zeros at reset), `BacksteppingParams` and the
law's gains record, built at reset from the gains dataclasses field by field, by name.
"""
from __future__ import annotations

import math

from ftcbed.controller import kernels
from ftcbed.controller.actuator_model import ActuatorGains, ActuatorParams, ActuatorState
from ftcbed.controller.airspeed_hold import AirspeedHoldGains, HoldGains, HoldState
from ftcbed.controller.base import Diagnostics, Reference, new_diagnostics
from ftcbed.controller.fixed_time_filter import FilterParams, FilterState
from ftcbed.controller.model import ModelParams, ModelRecord
from ftcbed.controller.observer import AdaptiveGains, ObserverGains, ObserverState, Vec3
from ftcbed.controller.prefilter import PrefilterKind, PrefilterParams, PrefilterState, prefilter_params
from ftcbed.controller.record import allocate, fill, get, put, record
from ftcbed.controller.sign_observer import SignGains, SignObserverGains
from ftcbed.controller.variants import OBS_ADAPTIVE, OBS_SIGN, OBSERVER_INPUTS
from ftcbed.fdm.jit import enabled, entry_point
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
    record of their gains), `tick_name` (their kernel in controller/kernels.py) and
    `fill_law(params, law)` (their filters and gains into the records)."""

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
        fn = getattr(kernels, self.tick_name + "_one")
        if self._compiled:
            # the compiled tick called directly (ftcbed.fdm.jit.entry_point): the types of
            # the three record arrays and of the nine measurements (floats)
            import numba      # present: the kernels are compiled
            sig = tuple(numba.typeof(a) for a in (self._st, self._p, self._law)) + (
                numba.float64,) * 9
            self._tick = entry_point(fn, sig)
        else:
            self._tick = fn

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
        self._tick_diag = None     # kernels.tick_diagnostics of the last tick (None: none yet)

    @property
    def diagnostics(self) -> Diagnostics:
        """Built when asked from what the last tick returned (NaN before the first update)."""
        if self._tick_diag is None:
            return _NO_DIAG
        _, x1c, x1c_dot, dh, ph, z, y, x2d, x3d = self._tick_diag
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
