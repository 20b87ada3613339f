"""The JSBSim plant: the Aerosonde of aircraft/ flown by JSBSim 1.3, behind `ftcbed.fdm.plant.Plant`.

Conventions (see docs/aircraft.md for the full story):
- SI across the boundary; the ft/slug/lbf conversions live here (and in fdm/jsbsim/airframe.py).
- One JSBSim `run()` per `step()`; dt = 1/sim_rate_hz is set before `load_model`.
- Every property is resolved ONCE into a property node right after the model is loaded; a name
  JSBSim does not know raises PlantError naming it (JSBSim itself would silently create it).
- Faults act INSIDE JSBSim's FCS (aircraft/systems/ftcbed_fcs.xml); `apply_faults` only writes the
  fault properties. Nothing is faulted in Python.
- Wind: the runner's total air-mass velocity `wind.wind_ned_mps` (steady + gust) is written, all of
  it, into `atmosphere/gust-{north,east,down}-fps` (JSBSim's steady `wind-*` stays 0), and
  `wind.gust_pqr_rad_s` into `ftcbed/gust/{p,q,r}-rad_sec` (the aerodynamics see body rates minus
  these). JSBSim's own turbulence, if asked for, is added by JSBSim on top; the total it applies
  is reported in `Observation.wind_ned_mps`.
- Lateral "pilot" (not the studied controller): a wings-level + heading hold on aileron and
  rudder, evaluated by JSBSim's FCS in every run() (aircraft/systems/ftcbed_lateral.xml,
  generated from ftcbed.fdm.lateral_hold, the one statement of the law; gains: the
  Aerosonde's declared in ftcbed_fcs.xml from the same module, a wrapped aircraft's placed
  here from its identified roll and yaw control power). The plant only switches it on after the
  trim (ftcbed/lateral/hold-on) and sets its heading reference, dt and (wrapped) gains.
- Timing inside JSBSim: a run() first integrates, then evaluates every model at the new state.
  So after a run() the state, alpha, the surface and the state derivatives all belong to the same
  instant t_{k+1}; the command written before that run() sets the surface (through the actuator)
  at t_{k+1} and therefore the derivatives at t_{k+1}.
"""
from __future__ import annotations

import math
import re

import jsbsim

from ftcbed.fdm.faults import AILERON_SIDES
from ftcbed.fdm.jit import entry_point
from ftcbed.fdm.jsbsim import observation
from ftcbed.fdm.jsbsim.axes import (NATIVE_SURFACES, aircraft_capabilities,
                                    aircraft_fault_targets, fault_surfaces)
from ftcbed.fdm.jsbsim.aircraft import (NO_ACTUATOR_CHANGE, Actuators, AircraftError, actuator_values,
                          apply_actuators, resolve_aircraft)
from ftcbed.fdm.jsbsim.airframe import FT_M, G0_MPS2, Airframe, new_fdm
from ftcbed.fdm.units import LBF_N
from ftcbed.fdm.jsbsim.airframe import c_stdout_silenced as _c_stdout_silenced
from ftcbed.fdm.jsbsim.identify import identify, model_airframe
from ftcbed.fdm.jsbsim.trim import (TrimError, evaluate, flown_as_glider, release, trim_aircraft,
                                    trim_condition)
from ftcbed.fdm.plant import (CALM, ENGINE_COMMANDS, LATERAL_COMMANDS, LATERAL_FAULTS, NOMINAL,
                              NO_SURFACE_FAULT, Command, FaultState, InitialCondition,
                              Observation, PlantError, WindSample, new_observation)

# WGS84, for north/east distances from the start (local tangent plane at the start point).
_WGS84_A = 6378137.0
_WGS84_E2 = 6.69437999014e-3

_TURB_TYPES = {"milspec": 3, "tustin": 4}

# Every JSBSim property the plant touches: key -> name. Resolved once at start-up.
PROPERTIES: dict[str, str] = {
    # inputs written each step
    "elevator_cmd_in": "ftcbed/elevator-cmd-in-rad",
    "elevator_cmd_norm": "fcs/elevator-cmd-norm",
    "pitch_trim_norm": "fcs/pitch-trim-cmd-norm",
    "throttle_cmd": "fcs/throttle-cmd-norm",
    "aileron_cmd": "ftcbed/aileron-cmd-rad",      # the manual lateral commands (hold off)
    "rudder_cmd": "ftcbed/rudder-cmd-rad",
    # lateral hold (aircraft/systems/ftcbed_lateral.xml): switch, reference, gains, state
    "hold_on": "ftcbed/lateral/hold-on",
    "heading_ref": "ftcbed/lateral/heading-ref-rad",
    "hold_dt": "ftcbed/lateral/dt-sec",
    "hold_int": "ftcbed/lateral/integral",
    "k_phi": "ftcbed/lateral/k-phi",
    "k_p": "ftcbed/lateral/k-p",
    "k_psi": "ftcbed/lateral/k-psi",
    "phi_max": "ftcbed/lateral/phi-max-rad",
    "phi_min": "ftcbed/lateral/phi-min-rad",
    "k_r": "ftcbed/lateral/k-r",
    "ki_kphi": "ftcbed/lateral/ki-kphi",
    "hold_max": "ftcbed/lateral/max-cmd",
    "hold_min": "ftcbed/lateral/min-cmd",
    "aileron_hold": "ftcbed/lateral/aileron-cmd",
    "rudder_hold": "ftcbed/lateral/rudder-cmd",
    "gust_n": "atmosphere/gust-north-fps",
    "gust_e": "atmosphere/gust-east-fps",
    "gust_d": "atmosphere/gust-down-fps",
    "gust_p": "ftcbed/gust/p-rad_sec",
    "gust_q": "ftcbed/gust/q-rad_sec",
    "gust_r": "ftcbed/gust/r-rad_sec",
    # fault hooks
    "f_el_eff": "ftcbed/fault/elevator-effectiveness",
    "f_el_bias": "ftcbed/fault/elevator-bias-rad",
    "f_el_rate": "ftcbed/fault/elevator-rate-scale",
    "f_el_hodir": "ftcbed/fault/elevator-hardover-dir",
    "f_el_stuck": "fcs/elevator-actuator/malfunction/fail_stuck",
    "f_el_hardover": "fcs/elevator-actuator/malfunction/fail_hardover",
    "f_el_zero": "fcs/elevator-actuator/malfunction/fail_zero",
    "f_el_limit": "ftcbed/fault/elevator-limit-scale",
    "el_rate_max": "ftcbed/elevator/rate-max-rad_sec",
    "f_th_eff": "ftcbed/fault/throttle-effectiveness",
    "f_th_bias": "ftcbed/fault/throttle-bias",
    "f_th_stuck": "fcs/throttle-actuator/malfunction/fail_stuck",
    # FCS outputs
    "u0": "ftcbed/elevator-cmd-rad",
    "elevator_faulted": "ftcbed/elevator-faulted-cmd-rad",
    "elevator_pos": "fcs/elevator-pos-rad",
    "throttle_applied": "ftcbed/throttle-applied-norm",
    "aileron_pos": "fcs/aileron-pos-rad",
    "rudder_pos": "fcs/rudder-pos-rad",
    "thrust": "propulsion/engine/thrust-lbs",
    # state
    "vt": "velocities/vt-fps",
    "vg": "velocities/vg-fps",
    "u": "velocities/u-fps",
    "v": "velocities/v-fps",
    "w": "velocities/w-fps",
    "vn": "velocities/v-north-fps",
    "ve": "velocities/v-east-fps",
    "vd": "velocities/v-down-fps",
    "p": "velocities/p-rad_sec",
    "q": "velocities/q-rad_sec",
    "r": "velocities/r-rad_sec",
    "q_aero": "aero/ftcbed/q-aero-rad_sec",
    "phi": "attitude/phi-rad",
    "theta": "attitude/theta-rad",
    "psi": "attitude/psi-rad",
    "alpha": "aero/alpha-rad",
    "beta": "aero/beta-rad",
    "gamma": "flight-path/gamma-rad",
    "h": "position/h-sl-meters",
    "lat": "position/lat-geod-deg",
    "lon": "position/long-gc-deg",
    "rho": "atmosphere/rho-slugs_ft3",
    "wind_n": "atmosphere/total-wind-north-fps",
    "wind_e": "atmosphere/total-wind-east-fps",
    "wind_d": "atmosphere/total-wind-down-fps",
    "turb_p": "atmosphere/p-turb-rad_sec",
    "turb_q": "atmosphere/q-turb-rad_sec",
    "turb_r": "atmosphere/r-turb-rad_sec",
    # derivatives (JSBSim's own, evaluated at the state after the run)
    "udot": "accelerations/udot-ft_sec2",
    "vdot": "accelerations/vdot-ft_sec2",
    "wdot": "accelerations/wdot-ft_sec2",
    "qdot": "accelerations/qdot-rad_sec2",
    "fbx": "forces/fbx-total-lbs",
    "fby": "forces/fby-total-lbs",
    "fbz": "forces/fbz-total-lbs",
    "mass": "inertia/mass-slugs",
    "wow": "gear/wow",
    # environment / set-up
    "turb_type": "atmosphere/turb-type",
    "turb_severity": "atmosphere/turbulence/milspec/severity",
    "turb_w20": "atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps",
    "seed_sim": "simulation/randomseed",
    "seed_atm": "atmosphere/randomseed",
    "elevator_max": "ftcbed/elevator/max-rad",
    "ic_h": "ic/h-sl-ft",
    "ic_vt": "ic/vt-fps",
    "ic_gamma": "ic/gamma-rad",
    "ic_alpha": "ic/alpha-rad",
    "ic_beta": "ic/beta-rad",
    "ic_theta": "ic/theta-rad",
    "ic_phi": "ic/phi-rad",
    "ic_p": "ic/p-rad_sec",
    "ic_q": "ic/q-rad_sec",
    "ic_r": "ic/r-rad_sec",
    "ic_lat": "ic/lat-geod-deg",
    "ic_lon": "ic/long-gc-deg",
    "ic_psi": "ic/psi-true-rad",
}


def _surface_properties(s: str, actuator: str) -> dict[str, str]:
    """The fault hooks of surface `s` (ftcbed.fdm.jsbsim.fcs `_fault_chain`) and its actuator's
    malfunctions, keyed f_<s>_<hook>."""
    f = f"ftcbed/fault/{s}"
    return {f"f_{s}_eff": f"{f}-effectiveness", f"f_{s}_bias": f"{f}-bias-rad",
            f"f_{s}_rate": f"{f}-rate-scale", f"f_{s}_hodir": f"{f}-hardover-dir",
            f"f_{s}_limit": f"{f}-limit-scale", f"{s}_rate_max": f"ftcbed/{s}/rate-max-rad_sec",
            f"f_{s}_stuck": f"{actuator}/malfunction/fail_stuck",
            f"f_{s}_hardover": f"{actuator}/malfunction/fail_hardover",
            f"f_{s}_zero": f"{actuator}/malfunction/fail_zero"}


def _engine_properties(i: int) -> dict[str, str]:
    """Engine i's fault hooks, command inputs and applied throttle (ftcbed.fdm.jsbsim.fcs
    `_engine_chain`), keyed e<i>_<name>."""
    e = f"ftcbed/engine{i}"
    return {f"e{i}_eff": f"ftcbed/fault/engine{i}-effectiveness",
            f"e{i}_bias": f"ftcbed/fault/engine{i}-bias",
            f"e{i}_stuck": f"{e}/servo/malfunction/fail_stuck",
            f"e{i}_cmd_on": f"{e}/cmd-on", f"e{i}_cmd": f"{e}/throttle-cmd-norm",
            f"e{i}_applied": f"{e}/applied-norm"}


#: the native (Aerosonde) FCS's lateral surfaces (ftcbed.fdm.jsbsim.axes): fault hooks, the
#: law's switch and command
NATIVE_LATERAL_PROPERTIES: dict[str, str] = {
    "aileron_law_on": "ftcbed/aileron/law-on", "rudder_law_on": "ftcbed/rudder/law-on",
    "aileron_law_cmd": "ftcbed/aileron-cmd-rad", "rudder_law_cmd": "ftcbed/rudder-cmd-rad",
    **_surface_properties("aileron", "fcs/aileron-actuator"),
    **_surface_properties("rudder", "fcs/rudder-actuator")}

_ELEVATOR_HOOKS = {"eff": "f_el_eff", "bias": "f_el_bias", "rate": "f_el_rate",
                   "hodir": "f_el_hodir", "limit": "f_el_limit", "rate_max": "el_rate_max",
                   "stuck": "f_el_stuck", "hardover": "f_el_hardover", "zero": "f_el_zero"}


# A wrapped (foreign) aircraft: ftcbed_wrap's servos and the aircraft's own command inputs
# (fdm/jsbsim/aircraft.py) instead of the Aerosonde's ftcbed_fcs names.
WRAPPED_PROPERTIES: dict[str, str] = {
    "f_el_stuck": "ftcbed/elevator-servo/malfunction/fail_stuck",
    "f_el_hardover": "ftcbed/elevator-servo/malfunction/fail_hardover",
    "f_el_zero": "ftcbed/elevator-servo/malfunction/fail_zero",
    "f_th_stuck": "ftcbed/throttle-servo/malfunction/fail_stuck",
    "aileron_cmd": "fcs/aileron-cmd-norm",
    "rudder_cmd": "fcs/rudder-cmd-norm",
    "aileron_pos": "fcs/left-aileron-pos-rad",
    "q_aero": "velocities/q-aero-rad_sec",
    "thrust": "forces/fbx-prop-lbs",          # all engines, along the body x axis
}

# Lateral hold of a wrapped aircraft, placed from its identified roll and yaw control power:
# roll loop p' = L_p p + L_da a  closed to wn, zeta; yaw damper adds YAW_DAMPING_1_S to N_r.
ROLL_WN_RAD_S = 2.5
ROLL_ZETA = 0.8
YAW_DAMPING_1_S = 1.0
ROLL_KI_1_S = 0.5         # integral of the bank error, as a fraction of K_PHI per second


# What `_observe` reads, in this order, once per observed step (bound getters, one pass).
_OBSERVED: tuple[str, ...] = (
    "vt", "alpha", "q", "gamma", "phi", "theta", "psi", "p", "r", "u", "v", "w",
    "udot", "vdot", "wdot", "vn", "ve", "vd", "rho", "thrust", "wind_n", "wind_e", "wind_d",
    "qdot", "lat", "lon", "h", "mass", "elevator_pos", "throttle_applied", "vg", "beta",
    "fbx", "fby", "fbz", "wow", "u0", "elevator_faulted", "aileron_pos", "rudder_pos",
    "q_aero", "turb_p", "turb_q", "turb_r")


def _trim_reason(text: str) -> str:
    """What JSBSim printed about a failed trim, as ' (...)' for a one-line error: the
    controls it ran out of and the axes it could not zero ('' when it said nothing)."""
    lines = [" ".join(x.split()) for x in re.sub(r"\x1b\[[0-9;]*m", "", text).splitlines()]
    keep = [x for x in lines if x and re.search(r"(?i)limit|trimmable|fail|not|cannot|sorry", x)]
    if not keep:
        return ""
    out = "; ".join(dict.fromkeys(keep))
    meaning = {"wdot": "no angle of attack within the limits makes lift balance weight: "
                       "too slow (near or below the stall speed) or too heavy",
               "udot": "the throttle cannot balance drag along the path",
               "qdot": "the elevator cannot balance the pitching moment"}
    why = [m for axis, m in meaning.items() if re.search(rf"\b{axis}\b", out)]
    out = out + (": " + "; ".join(why) if why else "")
    return f" ({out[:300]}{'...' if len(out) > 300 else ''})"


class JSBSimPlant:
    """JSBSim-in-the-loop plant (see the module docstring).

    native_turbulence: None (calm apart from the runner's wind) or
      {"type": "milspec" | "tustin", "severity": int >= 1, "w20_mps": float}: JSBSim's own
      Dryden turbulence, enabled AFTER the trim and seeded from the reset seed
      (simulation/randomseed and atmosphere/randomseed).
    """

    name = "jsbsim"
    # actuator_dynamics: servo lag, rate and position limits inside JSBSim's FCS;
    # native_turbulence: JSBSim's own Milspec/Tustin generators; elevator_limits: always;
    # six_dof: full 6-DOF with lateral motion and a lateral hold; engine_commands and
    # lateral_faults (engine[i]; the native aircraft also aileron and rudder) always;
    # lateral_commands: the native aircraft and a wrapped one whose aileron and rudder maps
    # were measured (radian commands through their inverse). Per instance: see
    # `capabilities` and `fault_targets` after construction.
    capabilities = frozenset({"actuator_dynamics", "native_turbulence", "elevator_limits",
                              "six_dof", ENGINE_COMMANDS, LATERAL_FAULTS})

    def __init__(self, aircraft: str = "aerosonde", sim_rate_hz: float = 120.0,
                 native_turbulence: dict | None = None,
                 actuators: Actuators = NO_ACTUATOR_CHANGE):
        if not sim_rate_hz > 0:
            raise PlantError(f"sim_rate_hz: must be > 0, got {sim_rate_hz}")
        self.aircraft = aircraft
        self.sim_rate_hz = float(sim_rate_hz)
        self.dt_s = 1.0 / self.sim_rate_hz
        self.native_turbulence = self._check_turbulence(native_turbulence)
        self.actuators = actuators
        try:
            self.ac = resolve_aircraft(aircraft)
            if self.ac.native:
                self.af: Airframe | None = model_airframe(aircraft, 25.0, 1000.0,
                                                          actuators=actuators)
            else:
                self.af = None     # identified at the trim point, in reset()
        except (AircraftError, RuntimeError) as exc:
            raise PlantError(str(exc)) from exc
        self.n_engines = max(1, self.ac.n_engines)
        self.surfaces: tuple[str, ...] = fault_surfaces(self.ac)
        #: the fault targets this aircraft has (aircraft_fault_targets)
        self.fault_targets = aircraft_fault_targets(self.ac)
        self._lateral_maps = {k for k, _ in self.ac.lateral_maps}
        self.capabilities = type(self).capabilities | aircraft_capabilities(self.ac)
        # the observation's kernel, called through ftcbed.fdm.jit.entry_point (no dispatch
        # on each call; made on first use), see `_observe`
        self._observe_fn = None
        self._build()          # validates every property name now
        self._fresh = True     # the exec has not been used yet
        self._trim: Command | None = None
        self._fault = NOMINAL
        self._last_cmd = self._last_wind = None
        self._k, self._k_observed = 0, -1   # steps since the start, at the last observation

    # ------------------------------------------------------------------ set-up
    @staticmethod
    def _check_turbulence(nt: dict | None) -> dict | None:
        if nt is None:
            return None
        unknown = set(nt) - {"type", "severity", "w20_mps"}
        if unknown:
            raise PlantError(f"native_turbulence: unknown keys {sorted(unknown)}")
        kind = nt.get("type")
        if kind not in _TURB_TYPES:
            raise PlantError(f"native_turbulence.type: {kind!r} is not one of {sorted(_TURB_TYPES)}")
        sev = nt.get("severity", 0)
        # JSBSim's Milspec/Tustin give nothing at all below severity 1 (even with W20 set)
        if int(sev) != sev or not 1 <= sev <= 7:
            raise PlantError(f"native_turbulence.severity: integer 1..7, got {sev!r}")
        w20 = float(nt.get("w20_mps", 0.0))
        if not w20 >= 0.0:
            raise PlantError(f"native_turbulence.w20_mps: must be >= 0, got {w20}")
        return {"type": kind, "severity": int(sev), "w20_mps": w20}

    def _build(self) -> None:
        """A fresh FGFDMExec (dt set before load_model) and every property node resolved."""
        try:
            self.fdm = new_fdm(self.aircraft if self.ac.native else self.ac, self.dt_s)
            apply_actuators(self.fdm, self.ac, self.actuators)
            if self.ac.wrapped and self.actuators.throttle_max is None \
                    and flown_as_glider(self.fdm):
                # a glider's throttle servo clips at 0 (a rocket's: below its minimum
                # throttle, not lit); the scenario's plant.actuators.throttle wins
                self.fdm["ftcbed/throttle/max"] = 0.0
        except (RuntimeError, AircraftError) as exc:
            raise PlantError(str(exc)) from exc
        pm = self.fdm.get_property_manager()
        nodes = {}
        pmap = dict(self.property_map())
        if self.ac.wrapped:
            pmap.update(WRAPPED_PROPERTIES)
            if self.ac.elevator is not None and self.ac.elevator.pilot:
                # a fly-by-wire pitch channel: the elevator's faults act on its own surface
                pmap.update({k: v.replace("ftcbed/elevator-servo/", "ftcbed/elevator-fault-servo/")
                             for k, v in WRAPPED_PROPERTIES.items() if k.startswith("f_el_")})
            for name in self._lateral_maps:
                pmap.update({f"{name}_law_cmd": f"ftcbed/{name}-cmd-rad",
                             f"{name}_law_on": f"ftcbed/{name}/law-on"})
            for name in self.surfaces:
                pmap.update(_surface_properties(name, f"ftcbed/{name}-fault-servo"))
        else:
            pmap.update(NATIVE_LATERAL_PROPERTIES)
        for i in range(self.n_engines):
            pmap.update(_engine_properties(i))
            if self.n_engines > 1:    # a twin's engines, each in the observation's extra
                pmap[f"e{i}_thrust"] = f"propulsion/engine[{i}]/thrust-lbs"
        for key, prop in pmap.items():
            node = pm.get_node(prop, False) if pm.hasNode(prop) else None
            if node is None:
                raise PlantError(f"JSBSim model {self.aircraft!r} has no property {prop!r}")
            nodes[key] = node
        self._n = nodes
        # bound accessors for the hot path
        self._get = {k: n.get_double_value for k, n in nodes.items()}
        self._set = {k: n.set_double_value for k, n in nodes.items()}
        self._run = self.fdm.run
        self._obs_get = tuple(self._get[k] for k in _OBSERVED)
        self._wind_get = tuple(self._get[k] for k in ("wind_n", "wind_e", "wind_d"))
        #: (extra key, getter, factor to SI) of each engine of a twin: applied throttle, thrust
        self._engine_get = tuple(
            (key, self._get[f"e{i}_{src}"], f) for i in range(self.n_engines)
            for key, src, f in ((f"engine{i}_throttle", "applied", 1.0),
                                (f"engine{i}_thrust_n", "thrust", LBF_N))) \
            if self.n_engines > 1 else ()
        s = self._set
        self._set_cmd = (s["elevator_cmd_in"], s["throttle_cmd"])
        self._extra_cmd = (None, None, None)   # the lateral / engine commands in force
        self._set_wind = tuple(s[k] for k in ("gust_n", "gust_e", "gust_d",
                                              "gust_p", "gust_q", "gust_r"))

    @property
    def lateral_limits_rad(self) -> dict[str, tuple[float, float]]:
        """The travel (min, max) rad of the surfaces the Observation's aileron_rad and
        rudder_rad are: the native FCS's actuators (ftcbed/<s>/{min,max}-rad), a wrapped
        aircraft's left aileron (or its one aileron) and rudder as measured."""
        if self.ac.native:
            return {s: (float(self.fdm[f"ftcbed/{s}/min-rad"]), float(self.fdm[f"ftcbed/{s}/max-rad"]))
                    for s in NATIVE_SURFACES}
        return {k: (m.min_rad, m.max_rad) for k, m in self.ac.lateral_maps}

    @classmethod
    def property_map(cls) -> dict[str, str]:
        """The property names the plant resolves (override in a subclass to test)."""
        return PROPERTIES

    # ------------------------------------------------------------------ protocol
    def reset(self, initial_condition: InitialCondition, seed: int) -> Observation:
        ic = initial_condition
        if not self._fresh:
            self._build()      # a new exec per run: nothing carries over (bit-identical resets)
        self._fresh = False
        self._fault = NOMINAL  # a fresh exec has the nominal (default) fault properties
        if self.ac.wrapped:
            self._trim_wrapped(ic, seed)
        else:
            self._trim_native(ic, seed)
        return self._start(ic)

    def _trim_wrapped(self, ic: InitialCondition, seed: int) -> None:
        """Trim a wrapped aircraft (JSBSim's trim, then ftcbed.fdm.jsbsim.trim's solver), identify its
        model at that point (self.af, lateral hold gains), and start from the trim or the
        paper's x(0) = 0."""
        s = self._set
        s["turb_type"](0.0)
        s["seed_sim"](float(int(seed) % 2147483647))
        s["seed_atm"](float(int(seed) % 2147483647))
        s["aileron_cmd"](0.0)
        s["rudder_cmd"](0.0)
        self._hold_reference(ic)
        vals = actuator_values(self.fdm)
        where = trim_condition(self.ac.name, ic.airspeed_mps, ic.altitude_m, ic.gamma_rad)
        try:
            with _c_stdout_silenced():
                tp = trim_aircraft(self.fdm, ic.airspeed_mps, ic.altitude_m, ic.gamma_rad,
                                   (vals["elevator_min_rad"], vals["elevator_max_rad"]),
                                   self.ac.alpha_max_rad,
                                   (vals.get("throttle_min", 0.0), vals.get("throttle_max", 1.0)),
                                   ic.heading_rad, ic.latitude_deg, ic.longitude_deg)
                ident = identify(self.aircraft, ic.airspeed_mps, ic.altitude_m, ic.gamma_rad,
                                 self.actuators, ic.latitude_deg, ic.longitude_deg)
        except (TrimError, AircraftError) as exc:
            raise PlantError(f"cannot trim {where}: {exc}") from None
        self.af = ident.airframe
        self.identification = ident
        self._trim = Command(elevator_cmd_rad=tp.elevator_rad, throttle_cmd=tp.throttle)
        self.trim_point = tp
        ex = dict(ident.extras)
        lda, lp = ex["Lda_rad_s2"], ex["Lp_1_s"]
        ndr = ex["Ndr_rad_s2"]
        fbw_roll = abs(lda) < 1e-6 and "aileron" in self.ac.fbw_lateral
        if abs(lda) < 1e-6 and not fbw_roll:
            raise PlantError(f"the {self.ac.name} has no roll control power at the trim "
                             f"(L_da {lda:.3g} rad/s^2 per unit command): the lateral hold "
                             "needs fcs/aileron-cmd-norm")
        if fbw_roll:
            # a rate-command fly-by-wire roll channel (its own integral of the roll-rate
            # error): the command 0 holds the bank the trim left, wings level; no hold
            k_phi = k_p = 0.0
        else:
            k_phi = ROLL_WN_RAD_S ** 2 / lda
            k_p = (2.0 * ROLL_ZETA * ROLL_WN_RAD_S + lp) / lda
        if k_p * lda < 0.0:
            k_p = 0.0                     # the airframe alone damps the roll enough
        s["k_phi"](k_phi)
        s["k_p"](k_p)
        # no yaw control power (the Wright Flyer's rudder input moves nothing): no yaw damper;
        # nor for a rate-command fly-by-wire yaw channel (its own integral of the yaw-rate
        # error damps it; the frozen N_dr is that integrator's growth, whose damper through
        # the FBW's rate command was a positive feedback: the f22's sideslip grew to 45 deg)
        fbw_yaw = "rudder" in self.ac.fbw_lateral
        s["k_r"](-YAW_DAMPING_1_S / ndr if abs(ndr) >= 1e-6 and not fbw_yaw else 0.0)
        # integral action holds the bank against propeller torque and rigging (which a
        # proportional loop would leave as a heading drift); the commands are normalised
        s["ki_kphi"](ROLL_KI_1_S * k_phi)
        s["hold_max"](1.0)
        s["hold_min"](-1.0)
        if not ic.trim:
            with _c_stdout_silenced():
                evaluate(self.fdm, ic.airspeed_mps, ic.altitude_m, 0.0, 0.0, tp.elevator_rad,
                         tp.throttle, ic.heading_rad)
            release(self.fdm)

    def _trim_native(self, ic: InitialCondition, seed: int) -> None:
        s, g = self._set, self._get
        s["turb_type"](0.0)
        s["seed_sim"](float(int(seed) % 2147483647))
        s["seed_atm"](float(int(seed) % 2147483647))
        self._hold_reference(ic)
        s["ic_h"](ic.altitude_m / FT_M)
        s["ic_vt"](ic.airspeed_mps / FT_M)
        s["ic_lat"](ic.latitude_deg)
        s["ic_lon"](ic.longitude_deg)
        s["ic_psi"](ic.heading_rad)
        s["ic_gamma"](ic.gamma_rad)
        s["elevator_cmd_in"](0.0)
        s["elevator_cmd_norm"](0.0)
        s["pitch_trim_norm"](0.0)
        s["throttle_cmd"](0.5)
        if not self.fdm.run_ic():
            raise PlantError("JSBSim run_ic failed")
        said: list = []
        try:
            with _c_stdout_silenced(said):  # JSBSim says why a trim fails on stdout
                self.fdm.do_trim(0)    # longitudinal trim: alpha, throttle, pitch trim
        except jsbsim.TrimFailureError as exc:
            raise PlantError(
                f"JSBSim cannot trim "
                f"{trim_condition(self.aircraft, ic.airspeed_mps, ic.altitude_m, ic.gamma_rad)}"
                f": {exc}"
                f"{_trim_reason(''.join(said))}") from exc
        # Move the trimmed pitch-trim into the radian command, bit-exactly:
        # u0 = in + (norm + trim) * max  and  (0 + t) * max == t * max.
        u0_trim = g["pitch_trim_norm"]() * g["elevator_max"]()
        s["elevator_cmd_in"](u0_trim)
        s["pitch_trim_norm"](0.0)
        s["elevator_cmd_norm"](0.0)
        self._trim = Command(elevator_cmd_rad=u0_trim, throttle_cmd=g["throttle_cmd"]())
        if not ic.trim:
            # The paper's x(0) = 0: gamma = alpha = theta = q = 0 at the same speed and height,
            # controls held at the trim just found (actuators already at trim).
            s["ic_alpha"](0.0)
            s["ic_beta"](0.0)
            s["ic_phi"](0.0)
            s["ic_theta"](0.0)
            s["ic_p"](0.0)
            s["ic_q"](0.0)
            s["ic_r"](0.0)
            s["ic_vt"](ic.airspeed_mps / FT_M)
            s["ic_h"](ic.altitude_m / FT_M)
            if not self.fdm.run_ic():
                raise PlantError("JSBSim run_ic failed (x(0) = 0 start)")

    def _hold_reference(self, ic: InitialCondition) -> None:
        """The lateral hold's heading reference and time step (written before the trim, so
        that the hold's command computed in the trim's last run() belongs to this flight)."""
        s = self._set
        s["heading_ref"](float(ic.heading_rad))
        s["hold_dt"](self.dt_s)

    def _start_hold(self) -> None:
        """Switch the lateral hold on. Its first command (acting over the first step) must be
        the law at the start state: the Aerosonde's was computed in the trim's last run() at
        that state; a wrapped aircraft's gains were only placed after the trim, so it is
        evaluated once more there, as ftcbed.fdm.jsbsim.trim.evaluate does (trim mode, integration
        suspended: nothing moves), from a zero bank integral."""
        s = self._set
        s["hold_on"](1.0)
        if self.ac.wrapped:
            s["hold_int"](0.0)
            fdm = self.fdm
            fdm.set_trim_status(True)
            fdm.suspend_integration()
            fdm.run()
            fdm.resume_integration()
            fdm.set_trim_status(False)

    def _start(self, ic: InitialCondition) -> Observation:
        s, g = self._set, self._get
        self._start_hold()
        if self.native_turbulence is not None:
            nt = self.native_turbulence
            s["turb_severity"](float(nt["severity"]))
            s["turb_w20"](nt["w20_mps"] / FT_M)
            s["turb_type"](float(_TURB_TYPES[nt["type"]]))
        self._ic = ic
        self._k = 0
        self._fault = NOMINAL
        self._lat0 = math.radians(g["lat"]())
        self._lon0 = math.radians(g["lon"]())
        sl = math.sin(self._lat0)
        den = 1.0 - _WGS84_E2 * sl * sl
        self._rn = _WGS84_A / math.sqrt(den)                       # prime vertical
        self._rm = _WGS84_A * (1.0 - _WGS84_E2) / den ** 1.5       # meridian
        self._site = tuple(map(float, (self.dt_s, 1.0 / self.dt_s, self._lat0, self._lon0,
                                       self._rm, self._rn, math.cos(self._lat0))))
        af = self.af
        self._model = tuple(map(float, (af.wing_area_m2, af.mass_kg, af.CL0, af.CLalpha,
                                        af.chord_m, af.Cmalpha, af.Cm0, af.Cmq, af.Cmde,
                                        af.iyy_kgm2, G0_MPS2)))
        self._wind_prev = self._wind_ned_fps()
        if self._observe_fn is None:
            self._observe_fn = self._observer()
        self._last_cmd = self._last_wind = None  # write every input on the first step
        self._last_u0 = self._trim.elevator_cmd_rad
        self._k_observed = -1
        self._obs = self._observe(self._trim.elevator_cmd_rad)
        return self._obs

    def apply_faults(self, fault: FaultState) -> None:
        """Write the fault in force into JSBSim's FCS (acts from the next run() on).

        Precedence as in the ideal model: stuck > zero > hardover > runaway >
        effectiveness/bias (a negative effectiveness is a reversal). Reduced position
        limits scale the actuator's clip (ftcbed/fault/elevator-limit-scale).
        Stuck and zero use the actuator's built-in malfunctions; a hardover sets the built-in
        fail_hardover and feeds the actuator +-1 (ftcbed/fault/elevator-hardover-dir) so that it
        runs, through lag and rate limit, to the limit of the requested sign.
        """
        if fault is self._fault or fault == self._fault:
            return             # already in force (the runner may call this every step)
        self._write_surface(_ELEVATOR_HOOKS, fault.elevator_effectiveness,
                            fault.elevator_bias_rad, fault.elevator_rate_limit_scale,
                            fault.elevator_limit_scale, fault.elevator_hardover,
                            fault.elevator_zero, fault.elevator_stuck,
                            fault.elevator_runaway_rate_rad_s)
        if fault.surfaces or self._fault.surfaces:
            self._write_targets(fault)
        s = self._set
        s["f_th_eff"](float(fault.throttle_effectiveness))
        s["f_th_bias"](float(fault.throttle_bias))
        s["f_th_stuck"](1.0 if fault.throttle_stuck else 0.0)
        self._fault = fault
        self._fresh = False    # the next reset() must start from a clean exec

    def _write_surface(self, keys: dict, eff, bias, rate_scale, limit_scale, hardover, zero,
                       stuck, runaway_rate) -> None:
        """One surface's fault hooks (keys: hook -> property key; see apply_faults)."""
        s = self._set
        s[keys["eff"]](float(eff))
        s[keys["bias"]](float(bias))
        runaway = 0.0 if (zero or hardover) else float(runaway_rate)
        if runaway:
            # a runaway feeds the actuator +-1 rad (beyond the travel) through a rate
            # limit of |rate|: the surface drifts from where it is at that rate to the limit
            s[keys["rate"]](abs(runaway) / self._get[keys["rate_max"]]())
        else:
            s[keys["rate"]](float(rate_scale))
        s[keys["limit"]](float(limit_scale))
        hardover = 0 if zero else int(hardover)
        direction = hardover or (math.copysign(1.0, runaway) if runaway else 0.0)
        s[keys["hodir"]](float(math.copysign(1.0, direction)) if direction else 0.0)
        s[keys["hardover"]](1.0 if hardover else 0.0)
        s[keys["zero"]](1.0 if zero else 0.0)
        s[keys["stuck"]](1.0 if stuck else 0.0)

    def _write_targets(self, fault: FaultState) -> None:
        """The faults of the aileron, rudder and engine[i] targets (FaultState.surfaces)."""
        s = self._set
        given = dict(fault.surfaces)
        unknown = set(given) - self.fault_targets
        if unknown:
            raise PlantError(f"the {self.ac.name} has no fault target "
                             f"{', '.join(sorted(unknown))} (it has "
                             f"{', '.join(sorted(self.fault_targets))})")
        for name in self.surfaces:
            f = given.get(name) or (given.get("aileron") if name in AILERON_SIDES else None) \
                or NO_SURFACE_FAULT
            self._write_surface({h: f"f_{name}_{h}" if h != "rate_max" else f"{name}_rate_max"
                                 for h in _ELEVATOR_HOOKS}, f.effectiveness, f.bias,
                                f.rate_limit_scale, f.limit_scale, f.hardover, f.zero, f.stuck,
                                f.runaway_rate_rad_s)
        for i in range(self.n_engines):
            f = given.get(f"engine[{i}]", NO_SURFACE_FAULT)
            s[f"e{i}_eff"](float(f.effectiveness))
            s[f"e{i}_bias"](float(f.bias))
            s[f"e{i}_stuck"](1.0 if f.stuck else 0.0)

    def _write_extra_commands(self, command: Command) -> None:
        """The lateral and per-engine commands of `command` (None: the hold and the shared
        throttle fly them): written only when they differ from those in force."""
        new = (command.aileron_cmd_rad, command.rudder_cmd_rad, command.engine_throttle_cmds)
        if new == self._extra_cmd:
            return
        s = self._set
        if (new[0] is not None or new[1] is not None) and LATERAL_COMMANDS not in self.capabilities:
            raise PlantError(f"the jsbsim plant takes no aileron or rudder command for the "
                             f"wrapped {self.ac.name}: its fcs/aileron-cmd-norm and "
                             "fcs/rudder-cmd-norm do not both move a surface ftcbed could map")
        for name, value in zip(("aileron", "rudder"), new[:2]):
            if value is None:
                if f"{name}_law_on" in s:
                    s[f"{name}_law_on"](0.0)
            else:
                s[f"{name}_law_cmd"](float(value))
                s[f"{name}_law_on"](1.0)
        engines = new[2]
        if engines is not None and len(engines) != self.n_engines:
            raise PlantError(f"engine_throttle_cmds: {len(engines)} throttles for the "
                             f"{self.ac.name}'s {self.n_engines} engine(s)")
        for i in range(self.n_engines):
            if engines is None:
                s[f"e{i}_cmd_on"](0.0)
            else:
                s[f"e{i}_cmd"](float(engines[i]))
                s[f"e{i}_cmd_on"](1.0)
        self._extra_cmd = new

    def trim_command(self) -> Command:
        if self._trim is None:
            raise PlantError("trim_command() before reset()")
        return self._trim

    def step(self, command: Command, wind: WindSample = CALM) -> Observation:
        # the total wind before this step (for alpha' in _observe): JSBSim's properties do not
        # change between run()s, so it is the last observation's unless sub-steps ran since
        if self._k != self._k_observed:
            self._wind_prev = self._wind_ned_fps()
        self.advance(command, wind)
        self._obs = self._observe(float(command.elevator_cmd_rad))
        return self._obs

    def advance(self, command: Command, wind: WindSample = CALM) -> None:
        """Exactly `step` without building the Observation (the runner's sub-steps): the
        inputs that changed, then one run() (the lateral hold runs inside it)."""
        # input properties persist between run() calls: write them only when they change
        # (the runner passes the same Command object for a whole control period)
        if command is not self._last_cmd:
            if self._trim is None:
                raise PlantError("step() before reset()")
            set_el, set_th = self._set_cmd
            set_el(float(command.elevator_cmd_rad))
            set_th(float(command.throttle_cmd))
            if command.aileron_cmd_rad is not None or command.rudder_cmd_rad is not None \
                    or command.engine_throttle_cmds is not None or self._extra_cmd[0] is not None \
                    or self._extra_cmd[1] is not None or self._extra_cmd[2] is not None:
                self._write_extra_commands(command)
            self._last_cmd = command
        if wind is not self._last_wind:
            sn, se, sd, sp, sq, sr = self._set_wind
            w = wind.wind_ned_mps
            sn(w[0] / FT_M)
            se(w[1] / FT_M)
            sd(w[2] / FT_M)
            gp = wind.gust_pqr_rad_s
            sp(gp[0])
            sq(gp[1])
            sr(gp[2])
            self._last_wind = wind
        self._run()
        self._k += 1

    def advance_steps(self, command: Command, wind: WindSample, n: int) -> None:
        """Exactly n x `advance(command, wind)` (the inputs written once, then n run()s)."""
        self.advance(command, wind)
        run = self._run
        for _ in range(n - 1):
            run()
        self._k += n - 1

    # ------------------------------------------------------------------ internals
    def _wind_ned_fps(self) -> tuple[float, float, float]:
        gn, ge, gd = self._wind_get
        return (gn(), ge(), gd())

    @staticmethod
    def _observer():
        """The entry point of the observation kernel (ftcbed.fdm.jit.entry_point): the 44 raw
        floats, the wind before (3), site (7), model (11), u0 and the step count as floats
        (`_start` makes site and model floats)."""
        return entry_point(observation.observe, "(UniTuple(float64, 44), UniTuple(float64, 3), "
                           "UniTuple(float64, 7), UniTuple(float64, 11), float64, float64)")

    def _observe(self, u0: float) -> Observation:
        """Observation at the current JSBSim state, with d_true (see docs/aircraft.md).

        d_i = x_i' - f_i - g_i x_{i+1} with the paper's f_i, g_i from the Airframe numbers,
        JSBSim's density rho, true airspeed V, thrust T and standard g0, and u0 the applied
        elevator COMMAND (before the fault and the actuator). The arithmetic (gamma', alpha',
        d_true, distances) is the kernel ftcbed.fdm.jsbsim.observation.observe, on the _OBSERVED values
        read by the bindings' getters.
        """
        k = self._k
        out = self._observe_fn(tuple([g() for g in self._obs_get]), self._wind_prev, self._site,
                               self._model, u0, float(k))
        fields, gamma_dot, alpha_dot, ex, self._wind_prev = out
        self._k_observed = k
        # ex: _OBSERVED[36:44], then qdot (tests/test_jsbsim_kernel.py checks each key against
        # its property)
        extra = {
            "elevator_cmd_rad": ex[0],
            "elevator_faulted_cmd_rad": ex[1],
            "aileron_rad": ex[2],
            "rudder_rad": ex[3],
            "q_aero_rad_s": ex[4],
            "turb_p_rad_s": ex[5],
            "turb_q_rad_s": ex[6],
            "turb_r_rad_s": ex[7],
            "gamma_dot_rad_s": gamma_dot,
            "alpha_dot_rad_s": alpha_dot,
            "q_dot_rad_s2": ex[8],
        }
        for key, get, factor in self._engine_get:
            extra[key] = get() * factor
        return new_observation(*fields, extra)
