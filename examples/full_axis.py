"""An example full-axis plug-in for ftcbed: the paper's longitudinal law with a lateral law of
the user's own that keeps the wings level when the aileron does not answer, using the rudder.

    controller:
      name: proposed                                  # the paper's law flies elevator, throttle
      lateral: {name: "full_axis:LqrLateral", params: {q_phi: 10.0}}

ftcbed finds `full_axis` next to the scenario file (examples/aileron-stuck-rudder.yaml) and
flies ftcbed.controller.lateral.FullAxis(paper's law, LqrLateral(setup, params)): the Command
then carries aileron_cmd_rad and rudder_cmd_rad, and the plant's own lateral hold stands
aside (only a plant with the `lateral_commands` capability takes it: JSBSim).

LqrLateral, designed on the linear model of the aircraft at the scenario's trim
(`setup.linear_model(full=True)`: ftcbed.fdm.jsbsim.linearize, A and B by JSBSim itself):
the lateral states x = (v, p, r, phi - phi_c) of that model (body side velocity m/s, roll
and yaw rate rad/s, bank error rad; phi_c the bank command from the heading error,
ftcbed.controller.lateral.bank_command_rad) are augmented with the integral of the bank
error, and u = (aileron_rad, rudder_rad) = -K x with K the LQR gain of
diag(q_v, q_p, q_r, q_phi, q_int) and diag(r_aileron, r_rudder) (python-control's `lqr`
when installed, the `control` extra; else scipy's continuous Riccati solver: the same K).
The integral is what holds the wings level against a stuck aileron's moment: its rudder
gain rolls the aircraft through sideslip and dihedral, so a steady rudder replaces the
missing aileron. Its sign and size come from the model's B, not from a tuning by hand. No
fault detection: the same law flies before and after the fault; each command is clipped to
its travel and the integral stops at the rudder's (no wind-up).

RudderAssistLateral (the earlier PID version, kept for comparison): the hold's roll loop
plus the rudder's bank terms tuned by hand,
    rudder = k_r r - k_phi_rudder e - ki_rudder I,   e = phi_c - phi,  I' = e.
Signs are JSBSim's: + aileron rolls right, + rudder yaws left.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ftcbed.controller.lateral import bank_command_rad


@dataclass(frozen=True)
class Params:
    """Gains: k_phi rad aileron per rad bank error, k_p rad per rad/s roll rate, k_psi rad
    bank per rad heading error, phi_max_rad bank limit, k_r rad rudder per rad/s yaw rate,
    k_phi_rudder rad rudder per rad bank error, ki_rudder_1_s rad rudder per rad s, the
    rudder travel rudder_max_rad (the integral stops there)."""

    k_phi: float = 0.2
    k_p: float = 0.02
    k_psi: float = 0.5
    phi_max_rad: float = 0.35
    k_r: float = 0.1
    k_phi_rudder: float = 1.2
    ki_rudder_1_s: float = 0.6
    rudder_max_rad: float = math.radians(25.0)

    def __post_init__(self):
        for name in ("k_phi", "k_p", "k_psi", "phi_max_rad", "k_r", "k_phi_rudder",
                     "ki_rudder_1_s", "rudder_max_rad"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name}: must be finite and >= 0, got {v!r}")


class RudderAssistLateral:
    """Bank / heading hold on aileron and rudder, the rudder rolling by sideslip."""

    Params = Params
    name = "full_axis:RudderAssistLateral"

    def __init__(self, setup, params: Params | None = None):
        self.params = params or Params()
        self.period_s = setup.period_s
        self.reset()

    def reset(self) -> None:
        self._i = 0.0

    def update(self, t_s: float, obs, reference) -> tuple[float, float]:
        g = self.params
        e = bank_command_rad(reference, obs.psi_rad, g.k_psi, g.phi_max_rad) - obs.phi_rad
        aileron = g.k_phi * e - g.k_p * obs.p_rad_s
        rudder = g.k_r * obs.r_rad_s - g.k_phi_rudder * e - g.ki_rudder_1_s * self._i
        if abs(rudder) < g.rudder_max_rad:          # no wind-up against the travel
            self._i += e * self.period_s
        return aileron, max(-g.rudder_max_rad, min(g.rudder_max_rad, rudder))


@dataclass(frozen=True)
class LqrParams:
    """LqrLateral's design: the LQR weights of the states (v m/s, p rad/s, r rad/s, bank
    error rad, its integral rad s) and inputs (aileron rad, rudder rad); k_psi rad bank per
    rad heading error and phi_max_rad the bank limit of the bank command; aileron_max_rad
    and rudder_max_rad the travel each command is clipped to (the integral stops at the
    rudder's)."""

    q_v: float = 0.01
    q_p: float = 0.1
    q_r: float = 0.1
    q_phi: float = 10.0
    q_int: float = 5.0
    r_aileron: float = 1.0
    r_rudder: float = 0.5
    k_psi: float = 0.5
    phi_max_rad: float = 0.35
    aileron_max_rad: float = math.radians(25.0)
    rudder_max_rad: float = math.radians(25.0)

    def __post_init__(self):
        for name in ("q_v", "q_p", "q_r", "q_phi", "q_int", "k_psi", "phi_max_rad"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name}: must be finite and >= 0, got {v!r}")
        for name in ("r_aileron", "r_rudder", "aileron_max_rad", "rudder_max_rad"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name}: must be finite and > 0, got {v!r}")


LATERAL_STATES = ("v_mps", "p_rad_s", "r_rad_s", "phi_rad")
LATERAL_INPUTS = ("aileron_rad", "rudder_rad")


def lateral_model(model):
    """(A, B) of the lateral states LATERAL_STATES driven by LATERAL_INPUTS, cut from a full
    ftcbed.fdm.jsbsim.linearize.LinearModel, augmented with the integral of the bank: 5 x 5
    and 5 x 2 (SI)."""
    import numpy as np
    missing = [n for n in LATERAL_STATES + LATERAL_INPUTS if n not in model.states + model.inputs]
    if missing:
        raise ValueError(f"LqrLateral: the linear model has no {', '.join(missing)} (a full "
                         "model with radian lateral inputs: linear_model(full=True))")
    ix = [model.states.index(s) for s in LATERAL_STATES]
    iu = [model.inputs.index(u) for u in LATERAL_INPUTS]
    a = np.zeros((5, 5))
    a[:4, :4] = model.A[np.ix_(ix, ix)]
    a[4, 3] = 1.0                                    # d/dt (integral) = bank error
    b = np.zeros((5, 2))
    b[:4] = model.B[np.ix_(ix, iu)]
    return a, b


def lqr_gain(a, b, q, r):
    """The LQR gain K (u = -K x) of (A, B) for the weights Q, R: python-control's `lqr` when
    it is installed, else K = R^-1 B' P with P from scipy's continuous algebraic Riccati
    equation (the same problem)."""
    import numpy as np
    try:
        import control
    except ImportError:
        import scipy.linalg
        p = scipy.linalg.solve_continuous_are(a, b, q, r)
        return np.linalg.solve(r, b.T @ p)
    k, _, _ = control.lqr(a, b, q, r)
    return np.asarray(k, dtype=float)


class LqrLateral:
    """The lateral LQR with bank integral (module docstring), designed at construction from
    setup.linear_model(full=True)."""

    Params = LqrParams
    name = "full_axis:LqrLateral"

    def __init__(self, setup, params: LqrParams | None = None):
        import numpy as np
        self.params = g = params or LqrParams()
        self.period_s = setup.period_s
        linear = getattr(setup, "linear_model", None)
        if linear is None:
            raise ValueError("LqrLateral needs the aircraft's linear model "
                             "(ControllerSetup.linear_model: a JSBSim plant)")
        a, b = lateral_model(linear(full=True))
        self.K = lqr_gain(a, b, np.diag([g.q_v, g.q_p, g.q_r, g.q_phi, g.q_int]),
                          np.diag([g.r_aileron, g.r_rudder]))
        #: closed-loop eigenvalues of the design (1/s), for the user to check
        self.poles = np.linalg.eigvals(a - b @ self.K)
        self.reset()

    def reset(self) -> None:
        self._i = 0.0

    def update(self, t_s: float, obs, reference) -> tuple[float, float]:
        g, k = self.params, self.K
        e = obs.phi_rad - bank_command_rad(reference, obs.psi_rad, g.k_psi, g.phi_max_rad)
        x = (obs.airspeed_mps * math.sin(obs.beta_rad), obs.p_rad_s, obs.r_rad_s, e, self._i)
        aileron = -sum(k[0, j] * x[j] for j in range(5))
        rudder = -sum(k[1, j] * x[j] for j in range(5))
        if abs(rudder) < g.rudder_max_rad:          # no wind-up against the travel
            self._i += e * self.period_s
        lim_a, lim_r = g.aileron_max_rad, g.rudder_max_rad
        return (max(-lim_a, min(lim_a, float(aileron))), max(-lim_r, min(lim_r, float(rudder))))
