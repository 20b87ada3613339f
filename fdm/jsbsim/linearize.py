"""The linear model of a JSBSim aircraft at its trim: xdot = A x + B u, y = C x + D u.

At the trim of (airspeed, altitude, gamma) (ftcbed.fdm.jsbsim.trim.trim_aircraft), every
state and input is perturbed by +-STEP (central differences) through the initial-condition
route (Euler angles first, then the body velocities and rates: JSBSim keeps the body
velocities when the attitude changes), JSBSim evaluates the derivatives with the integration
suspended (trim mode: actuators pass through), and the engine is quasi-steady (settled at
every evaluation, JSBSim's GetSteadyState) or, for an aircraft trimmed by flying, held as
flown. States and inputs (SI, deviations from the trim):

    longitudinal x = (u_mps, w_mps, q_rad_s, theta_rad, h_m), u = (elevator_rad, throttle)
    full x = (u_mps, v_mps, w_mps, p_rad_s, q_rad_s, r_rad_s, phi_rad, theta_rad, psi_rad,
              h_m), u = (elevator_rad, throttle, aileron_rad, rudder_rad)

u, v, w are body-axis velocities (x forward, z down), p, q, r body rates, phi, theta, psi
Euler angles, h the altitude. The elevator is ftcbed's radian command (the surface, positive
trailing edge down, through the measured map); aileron and rudder the lateral commands a law
gives (Command.aileron_cmd_rad, rudder_cmd_rad: the Aerosonde's surfaces, a wrapped
aircraft's left aileron and rudder through their measured maps), or JSBSim's normalised
commands (aileron_norm, rudder_norm) on a wrapped aircraft that takes no radian lateral
command. C is the identity (y = x) and D zero. The native Aerosonde is trimmed by the same
route as a wrapped aircraft (ftcbed.fdm.jsbsim.trim.trim_aircraft).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ftcbed.fdm.jsbsim.aircraft import actuator_values, resolve_aircraft
from ftcbed.fdm.jsbsim.airframe import FT_M, c_stdout_silenced
from ftcbed.fdm.jsbsim.trim import LATITUDE_DEG, LONGITUDE_DEG, release, trim_aircraft

LONG_STATES = ("u_mps", "w_mps", "q_rad_s", "theta_rad", "h_m")
FULL_STATES = ("u_mps", "v_mps", "w_mps", "p_rad_s", "q_rad_s", "r_rad_s", "phi_rad",
               "theta_rad", "psi_rad", "h_m")
LONG_INPUTS = ("elevator_rad", "throttle")
FULL_INPUTS = ("elevator_rad", "throttle", "aileron_rad", "rudder_rad")
#: the full inputs of a wrapped aircraft without radian lateral commands (no measured map)
FULL_INPUTS_NORM = ("elevator_rad", "throttle", "aileron_norm", "rudder_norm")
#: central-difference steps (SI): velocities, rates, angles, altitude, inputs
STEP = {"u_mps": 0.1, "v_mps": 0.1, "w_mps": 0.1, "p_rad_s": 0.01, "q_rad_s": 0.01,
        "r_rad_s": 0.01, "phi_rad": 0.01, "theta_rad": 0.01, "psi_rad": 0.01, "h_m": 5.0,
        "elevator_rad": math.radians(0.25), "throttle": 0.02, "aileron_norm": 0.02,
        "rudder_norm": 0.02, "aileron_rad": math.radians(0.25), "rudder_rad": math.radians(0.25)}

_IC = {"u_mps": ("ic/u-fps", 1 / FT_M), "v_mps": ("ic/v-fps", 1 / FT_M),
       "w_mps": ("ic/w-fps", 1 / FT_M), "p_rad_s": ("ic/p-rad_sec", 1.0),
       "q_rad_s": ("ic/q-rad_sec", 1.0), "r_rad_s": ("ic/r-rad_sec", 1.0),
       "phi_rad": ("ic/phi-rad", 1.0), "theta_rad": ("ic/theta-rad", 1.0),
       "psi_rad": ("ic/psi-true-rad", 1.0), "h_m": ("ic/h-sl-ft", 1 / FT_M)}
# the derivative of each state: property and its factor to SI
_DOT = {"u_mps": ("accelerations/udot-ft_sec2", FT_M), "v_mps": ("accelerations/vdot-ft_sec2", FT_M),
        "w_mps": ("accelerations/wdot-ft_sec2", FT_M),
        "p_rad_s": ("accelerations/pdot-rad_sec2", 1.0),
        "q_rad_s": ("accelerations/qdot-rad_sec2", 1.0),
        "r_rad_s": ("accelerations/rdot-rad_sec2", 1.0),
        "phi_rad": ("velocities/phidot-rad_sec", 1.0),
        "theta_rad": ("velocities/thetadot-rad_sec", 1.0),
        "psi_rad": ("velocities/psidot-rad_sec", 1.0), "h_m": ("velocities/h-dot-fps", FT_M)}
_INPUT = {"elevator_rad": "ftcbed/elevator-cmd-in-rad", "throttle": "fcs/throttle-cmd-norm",
          "aileron_norm": "fcs/aileron-cmd-norm", "rudder_norm": "fcs/rudder-cmd-norm",
          "aileron_rad": "ftcbed/aileron-cmd-rad", "rudder_rad": "ftcbed/rudder-cmd-rad"}
#: the switch that makes a law's radian lateral command fly the surface (fdm/jsbsim/fcs.py)
_LAW_ON = {"aileron_rad": "ftcbed/aileron/law-on", "rudder_rad": "ftcbed/rudder/law-on"}
_UNITS = {"mps": "m/s", "rad_s": "rad/s", "rad": "rad", "m": "m", "norm": "1", "throttle": "1"}


def unit_of(name: str) -> str:
    """The unit of a state or input name (its suffix)."""
    for suffix, unit in _UNITS.items():
        if name.endswith(suffix):
            return unit
    return "1"


@dataclass(frozen=True)
class LinearModel:
    """(A, B, C, D) at a trim point: deviations of `states` driven by `inputs` (names carry
    their units, docs in the module docstring); x0, u0 the trim state and inputs (SI)."""

    aircraft: str
    airspeed_mps: float
    altitude_m: float
    gamma_rad: float
    trim_method: str
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    x0: np.ndarray
    u0: np.ndarray

    def as_dict(self) -> dict:
        return {"aircraft": self.aircraft, "airspeed_mps": self.airspeed_mps,
                "altitude_m": self.altitude_m, "gamma_rad": self.gamma_rad,
                "trim_method": self.trim_method,
                "states": [{"name": s, "unit": unit_of(s)} for s in self.states],
                "inputs": [{"name": u, "unit": unit_of(u)} for u in self.inputs],
                "A": self.A.tolist(), "B": self.B.tolist(), "C": self.C.tolist(),
                "D": self.D.tolist(), "x0": self.x0.tolist(), "u0": self.u0.tolist()}

    def save_npz(self, path) -> None:
        np.savez(path, A=self.A, B=self.B, C=self.C, D=self.D, x0=self.x0, u0=self.u0,
                 states=np.array(self.states), inputs=np.array(self.inputs))

    def to_control(self):
        """A python-control StateSpace (the optional extra `control`); ImportError if absent."""
        import control  # lazy: python-control, optional (the linearize command)
        return control.ss(self.A, self.B, self.C, self.D, states=list(self.states),
                          inputs=list(self.inputs), outputs=list(self.states))

    def modes(self) -> list[dict]:
        """The oscillatory modes: natural frequency (rad/s), damping ratio, eigenvalue,
        sorted by frequency."""
        out = []
        for lam in np.linalg.eigvals(self.A):
            if lam.imag > 1e-9:
                wn = abs(lam)
                out.append({"wn_rad_s": float(wn), "zeta": float(-lam.real / wn),
                            "eigenvalue": complex(lam)})
        return sorted(out, key=lambda m: m["wn_rad_s"])


def _set_state(fdm, x: dict, lat_deg, lon_deg) -> None:
    fdm["ic/lat-geod-deg"] = lat_deg
    fdm["ic/long-gc-deg"] = lon_deg
    fdm["ic/h-sl-ft"] = x["h_m"] / FT_M
    for k in ("phi_rad", "theta_rad", "psi_rad"):           # attitude first
        prop, f = _IC[k]
        fdm[prop] = x[k] * f
    for k in ("u_mps", "v_mps", "w_mps", "p_rad_s", "q_rad_s", "r_rad_s"):
        prop, f = _IC[k]
        fdm[prop] = x[k] * f


def _derivatives(fdm, x: dict, u: dict, settle: bool, lat_deg, lon_deg) -> dict:
    _set_state(fdm, x, lat_deg, lon_deg)
    for k, v in u.items():
        fdm[_INPUT[k]] = v
    fdm["fcs/pitch-trim-cmd-norm"] = 0.0
    fdm.set_trim_status(True)
    if fdm.integration_suspended():
        fdm.resume_integration()
    if not fdm.run_ic():
        raise RuntimeError("JSBSim run_ic failed")
    fdm.suspend_integration()
    if settle:
        fdm.get_propulsion().get_steady_state()
    fdm.run()
    return {k: fdm[p] * f for k, (p, f) in _DOT.items()}


def linearize(aircraft: str, airspeed_mps: float, altitude_m: float, gamma_rad: float = 0.0,
              full: bool = False, latitude_deg: float | None = None,
              longitude_deg: float | None = None) -> LinearModel:
    """The linear model of `aircraft` at its trim (module docstring). AircraftError /
    TrimError (one line) when it cannot be loaded or trimmed."""
    lat = LATITUDE_DEG if latitude_deg is None else latitude_deg
    lon = LONGITUDE_DEG if longitude_deg is None else longitude_deg
    ac = resolve_aircraft(aircraft)
    fdm = ac.new_fdm(1.0 / 120.0)
    radian = ac.native or {"aileron", "rudder"} <= {k for k, _ in ac.lateral_maps}
    vals = actuator_values(fdm)
    with c_stdout_silenced():
        tp = trim_aircraft(fdm, airspeed_mps, altitude_m, gamma_rad,
                           (vals["elevator_min_rad"], vals["elevator_max_rad"]),
                           ac.alpha_max_rad, (vals.get("throttle_min", 0.0),
                                              vals.get("throttle_max", 1.0)), 0.0, lat, lon)
        release(fdm)
        states = FULL_STATES if full else LONG_STATES
        inputs = (FULL_INPUTS if radian else FULL_INPUTS_NORM) if full else LONG_INPUTS
        for name in inputs:
            if name in _LAW_ON:
                fdm[_LAW_ON[name]] = 1.0
        x0 = {"u_mps": fdm["velocities/u-fps"] * FT_M, "v_mps": fdm["velocities/v-fps"] * FT_M,
              "w_mps": fdm["velocities/w-fps"] * FT_M, "p_rad_s": 0.0, "q_rad_s": 0.0,
              "r_rad_s": 0.0, "phi_rad": 0.0, "theta_rad": fdm["attitude/theta-rad"],
              "psi_rad": fdm["attitude/psi-rad"], "h_m": altitude_m}
        u0 = {"elevator_rad": tp.elevator_rad, "throttle": tp.throttle, "aileron_norm": 0.0,
              "rudder_norm": 0.0, "aileron_rad": 0.0, "rudder_rad": 0.0}
        u0 = {k: u0[k] for k in inputs}         # only the inputs the aircraft has
        settle = tp.method != "time-march"
        A = np.zeros((len(states), len(states)))
        B = np.zeros((len(states), len(inputs)))
        for j, s in enumerate(states):
            d = STEP[s]
            fp = _derivatives(fdm, {**x0, s: x0[s] + d}, u0, settle, lat, lon)
            fm = _derivatives(fdm, {**x0, s: x0[s] - d}, u0, settle, lat, lon)
            A[:, j] = [(fp[k] - fm[k]) / (2 * d) for k in states]
        for j, i in enumerate(inputs):
            d = STEP[i]
            fp = _derivatives(fdm, x0, {**u0, i: u0[i] + d}, settle, lat, lon)
            fm = _derivatives(fdm, x0, {**u0, i: u0[i] - d}, settle, lat, lon)
            B[:, j] = [(fp[k] - fm[k]) / (2 * d) for k in states]
    n = len(states)
    return LinearModel(ac.name, float(airspeed_mps), float(altitude_m), float(gamma_rad),
                       tp.method, states, inputs, A, B, np.eye(n), np.zeros((n, len(inputs))),
                       np.array([x0[s] for s in states]), np.array([u0[i] for i in inputs]))
