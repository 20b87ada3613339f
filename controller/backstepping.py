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

Implementation: the whole tick is one kernel, `controller.kernels.backstepping_tick`
(compiled with Numba through ftcbed.fdm.jit, plain Python with FTCBED_JIT=0), on a state array
(float64, `kernel_layout.S_*`) and a gains array built at reset from the parts
(`kernel_layout.G_*`).
The part objects (observer, filters, prefilter, hold) say what the tick runs (their kind
and gains); their own methods call the same kernels when used on their own.
"""
from __future__ import annotations

import math

from ftcbed.controller.actuator_model import ActuatorParams
from ftcbed.controller.airspeed_hold import AirspeedHold
from ftcbed.controller import kernel_layout as L
from ftcbed.controller.base import Diagnostics, Reference, new_diagnostics
from ftcbed.controller.model import G0_MPS2, ModelParams
from ftcbed.controller.prefilter import Prefilter
from ftcbed.fdm.plant import Command, Observation, new_command

_NAN3 = (math.nan,) * 3
_NO_DIAG = Diagnostics(math.nan, math.nan, _NAN3, _NAN3, _NAN3, (math.nan, math.nan),
                       math.nan, math.nan)
OBSERVER_INPUTS = ("command", "actuator_model", "surface_sensor")   # L.INPUT_* order


class ObserverBackstepping:
    """Base of the backstepping controllers. Subclasses give `name`, `law_code`
    (kernel_layout.LAW_*) and `law_gains()` (the floats at kernel_layout.G_LAW_GAINS)."""

    name = "backstepping"
    law_code: int

    def __init__(self, params: ModelParams, dt_s: float, observer, filter2, filter3,
                 prefilter: Prefilter, hold: AirspeedHold, use_observer: bool,
                 observer_input: str = "command", actuator: ActuatorParams | None = None):
        if not dt_s > 0.0:
            raise ValueError("dt_s: must be > 0")
        if observer_input not in OBSERVER_INPUTS:
            raise ValueError(f"observer_input: unknown {observer_input!r} "
                             f"({', '.join(OBSERVER_INPUTS)})")
        if observer_input == "actuator_model" and actuator is None:
            raise ValueError("observer_input: actuator_model needs the actuator's numbers")
        from ftcbed.controller import kernels     # imports Numba: only when a controller is built
        from ftcbed.fdm.jit import enabled, entry_point
        self._k = kernels
        self._compiled = enabled()
        # the compiled tick called directly (ftcbed.fdm.jit.entry_point): the state and gains are
        # C-contiguous float64 vectors (`reset`), the nine measurements floats
        self._tick = entry_point(kernels.backstepping_tick,
                                 "(float64[::1], float64[::1]" + ", float64" * 9 + ")")
        self._input = observer_input
        self._actuator = actuator if observer_input == "actuator_model" else None
        self.params = params
        self.dt_s = dt_s
        self._obs = observer
        self._f2 = filter2
        self._f3 = filter3
        self._pre = prefilter
        self._hold = hold
        self._use_observer = use_observer
        self.reset()

    @property
    def period_s(self) -> float:
        """The control period the law was built for, s."""
        return self.dt_s

    def law_gains(self) -> tuple[float, ...]:
        raise NotImplementedError

    # -- Controller protocol --------------------------------------------------------
    def reset(self) -> None:
        """Forget the state; (re)build the gains array from the parts."""
        import numpy as np
        from ftcbed.controller.observer import DisturbanceObserver
        from ftcbed.controller.sign_observer import SignObserver
        for part in (self._obs, self._f2, self._f3, self._pre, self._hold):
            part.reset()
        gp = np.zeros(L.G_SIZE)
        p = self.params
        gp[L.G_DT] = self.dt_s
        gp[L.G_MODEL:L.G_MODEL + 12] = (
            p.wing_area_m2, p.mass_kg, p.CL0, p.CLalpha, p.chord_m, p.Cmalpha, p.Cm0, p.Cmq,
            p.Cmde, p.iyy_kgm2, getattr(p, "g_mps2", G0_MPS2), p.thrust_max_n)
        hg = self._hold.gains
        gp[L.G_HOLD:L.G_HOLD + 2] = hg.kp_per_mps, hg.ki_per_m
        gp[L.G_PRE:L.G_PRE + 2] = float(self._pre.kind == "second_order"), self._pre.w
        gp[L.G_USE_OBS] = float(self._use_observer)
        gp[L.G_INPUT] = OBSERVER_INPUTS.index(self._input)
        st = np.zeros(L.S_SIZE)
        if isinstance(self._obs, SignObserver):
            sg = self._obs.gains
            gp[L.G_OBS_KIND] = L.OBS_SIGN
            for i in range(3):
                gp[L.G_OBS + 7 * i:L.G_OBS + 7 * i + 3] = sg.k[i], sg.l[i], sg.phi[i]
            st[L.S_OBS_P:L.S_OBS_P + 3] = math.nan        # no adaptive bound
        elif isinstance(self._obs, DisturbanceObserver):
            gp[L.G_OBS_KIND] = L.OBS_ADAPTIVE
            for i, og in enumerate(self._obs.gains):
                gp[L.G_OBS + 7 * i:L.G_OBS + 7 * i + 7] = (og.l1, og.l2, og.l3, og.eps,
                                                           og.delta, og.a, og.b)
        else:
            raise TypeError(f"observer: a DisturbanceObserver or a SignObserver, got "
                            f"{type(self._obs).__name__}")
        for at, f in ((L.G_F2, self._f2), (L.G_F3, self._f3)):
            gp[at] = f.method_code
            gp[at + 1:at + 5] = f.kernel_gains
        if self._actuator is not None:
            a = self._actuator
            gp[L.G_ACT:L.G_ACT + 5] = (a.tau_s, a.rate_max_rad_s, a.min_rad, a.max_rad,
                                       a.substeps)
        gp[L.G_LAW] = self.law_code
        lg = self.law_gains()
        gp[L.G_LAW_GAINS:L.G_LAW_GAINS + len(lg)] = lg
        self._tick_diag = None     # kernels.tick_diagnostics of the last tick (None: none yet)
        if self._compiled:
            self._gp, self._st = gp, st
        else:   # Python floats for the Python kernels: faster, and Python's float errors
            self._gp, self._st = gp.tolist(), st.tolist()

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
            self._st, self._gp, o.gamma_rad, o.alpha_rad, o.q_rad_s, o.airspeed_mps,
            o.rho_kgm3, o.elevator_rad, o.throttle, reference.gamma_cmd_rad,
            reference.airspeed_cmd_mps)
        return new_command(u0, thr)       # Command(elevator_cmd_rad=u0, throttle_cmd=thr)
