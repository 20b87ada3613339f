"""The paper's model parameters of any aircraft, identified from JSBSim itself at a trim point.

At the trim (ftcbed.fdm.jsbsim.trim.trim_aircraft) of (airspeed, altitude, gamma), JSBSim's
forces and moments are read at the trimmed state and at central perturbations of alpha, q
and the elevator, each evaluated with the engine settled and the integration suspended
(ftcbed.fdm.jsbsim.trim.evaluate):

    CL = (Fx sin a - Fz cos a) / (qbar S),  CD = -(Fx cos a + Fz sin a) / (qbar S)
    Cm = moments/m-total-lbsft / (qbar S c),  T = forces/fbx-prop-lbs

and differenced into C_La, C_ma, C_Lq, C_mq, C_Lde, C_mde, C_L0, C_m0, a drag polar tangent
at the trim and thrust_max_n = T / throttle (static derivatives: forces/hold-down set, no
alpha-dot terms). The steps and the extras (lateral derivatives of wrapped aircraft):
docs/aircraft.md ("How fdm/jsbsim/identify.py works"). An aircraft driven at its fly-by-wire
pilot input gets the closed FBW's Cm0..Cm_de, identified in flight from the same trim
(ftcbed.fdm.jsbsim.closed_fbw; pitch_model "closed-fbw"). Central differences are exact for
the Aerosonde's linear lift and moment and its quadratic polar, so there the identified
numbers equal the declared ones to rounding (tests/test_aircraft_identify.py).
"""
from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any

from ftcbed.fdm.jsbsim.aircraft import NO_ACTUATOR_CHANGE, Actuators, AircraftError, \
    ElevatorServo, actuator_values, apply_actuators, resolve_aircraft
from ftcbed.fdm.jsbsim.airframe import FT_M, LBF_N, SLUGFT2_KGM2, SLUG_KG, SQFT_M2, Airframe, load_airframe
from ftcbed.fdm.jsbsim.closed_fbw import identify_closed_fbw
from ftcbed.fdm.jsbsim.trim import LATITUDE_DEG, LONGITUDE_DEG, TrimError, TrimPoint, evaluate, trim_aircraft

PSF_PA = LBF_N / SQFT_M2
D_ALPHA_RAD = math.radians(0.25)
D_Q_RAD_S = 0.1
D_DE_RAD = math.radians(0.25)
D_THR = 0.02
D_V_MPS = 0.5
D_LAT = 0.05           # rad/s of p, r; norm of aileron, rudder

# the identified coefficients, in the order printed
COEFFICIENTS = ("CL0", "CLalpha", "CLq", "CLde", "CDp", "oswald", "Cm0", "Cmalpha", "Cmq",
                "Cmde")


@dataclass(frozen=True)
class Identification:
    """The paper's parameters of `aircraft` at one trim point (SI, coefficients per rad)."""

    aircraft: str
    airspeed_mps: float
    altitude_m: float
    gamma_rad: float
    trim: TrimPoint
    airframe: Airframe
    extras: tuple[tuple[str, float], ...]
    # "airframe": Cm0..Cmde are the frozen derivatives; "closed-fbw": the closed fly-by-wire
    # loop's from the pilot input, identified in flight (ftcbed.fdm.jsbsim.closed_fbw)
    pitch_model: str = "airframe"

    def extra(self, name: str) -> float:
        return dict(self.extras)[name]

    def as_dict(self) -> dict:
        af = self.airframe
        return {
            "aircraft": self.aircraft, "airspeed_mps": self.airspeed_mps,
            "altitude_m": self.altitude_m, "gamma_rad": self.gamma_rad,
            "trim": {"alpha_rad": self.trim.alpha_rad, "elevator_rad": self.trim.elevator_rad,
                     "throttle": self.trim.throttle, "method": self.trim.method,
                     "residual_udot_wdot_mps2_qdot_rad_s2": list(self.trim.residual)},
            "mass_kg": af.mass_kg, "iyy_kgm2": af.iyy_kgm2, "ixx_kgm2": af.ixx_kgm2,
            "izz_kgm2": af.izz_kgm2, "wing_area_m2": af.wing_area_m2, "span_m": af.span_m,
            "chord_m": af.chord_m, "thrust_max_n": af.thrust_max_n,
            "coefficients": {k: getattr(af, k) for k in COEFFICIENTS},
            "elevator_min_rad": af.elevator_min_rad, "elevator_max_rad": af.elevator_max_rad,
            "elevator_rate_max_rad_s": af.elevator_rate_max_rad_s,
            "elevator_tau_s": af.elevator_tau_s,
            "pitch_model": self.pitch_model,
            "extras": dict(self.extras),
        }


def _read(fdm, S, c):
    qbar = fdm["aero/qbar-psf"] * PSF_PA
    a = fdm["aero/alpha-rad"]
    fx, fz = fdm["forces/fbx-aero-lbs"] * LBF_N, fdm["forces/fbz-aero-lbs"] * LBF_N
    lift = fx * math.sin(a) - fz * math.cos(a)
    drag = -(fx * math.cos(a) + fz * math.sin(a))
    m = fdm["moments/m-total-lbsft"] * LBF_N * FT_M
    return {"CL": lift / (qbar * S), "CD": drag / (qbar * S), "Cm": m / (qbar * S * c),
            "T": fdm["forces/fbx-prop-lbs"] * LBF_N,
            "l": fdm["moments/l-total-lbsft"] * LBF_N * FT_M,
            "n": fdm["moments/n-total-lbsft"] * LBF_N * FT_M}


def identify(aircraft: str, airspeed_mps: float, altitude_m: float, gamma_rad: float = 0.0,
             actuators: Actuators = NO_ACTUATOR_CHANGE, latitude_deg: float = LATITUDE_DEG,
             longitude_deg: float = LONGITUDE_DEG) -> Identification:
    """Identify (cached per arguments). AircraftError / TrimError (one line) on failure."""
    return _identify(str(aircraft), float(airspeed_mps), float(altitude_m), float(gamma_rad),
                     actuators, float(latitude_deg), float(longitude_deg))


@functools.lru_cache(maxsize=64)
def _identify(aircraft, V, h, gamma, act, lat, lon) -> Identification:
    ac = resolve_aircraft(aircraft)
    try:
        fdm = ac.new_fdm(1.0 / 120.0)
    except RuntimeError as exc:
        raise AircraftError(str(exc)) from None
    apply_actuators(fdm, ac, act)
    vals = actuator_values(fdm)
    lims = (vals["elevator_min_rad"], vals["elevator_max_rad"])
    thr_lims = (vals.get("throttle_min", 0.0), vals.get("throttle_max", 1.0))
    tp = trim_aircraft(fdm, V, h, gamma, lims, ac.alpha_max_rad, thr_lims, 0.0, lat, lon)
    S = fdm["metrics/Sw-sqft"] * SQFT_M2
    c = fdm["metrics/cbarw-ft"] * FT_M
    b = fdm["metrics/bw-ft"] * FT_M
    a0, de0, thr0 = tp.alpha_rad, tp.elevator_rad, tp.throttle

    # an engine trimmed by flying (time-march) is held as flown: its steady state from
    # JSBSim's GetSteadyState is what the static methods could not use; a glide is trimmed
    # and flown with the engines as they are (not started, propellers feathered): so are
    # its derivatives
    settle = tp.method not in ("time-march", "glide")

    def at(alpha=a0, q=0.0, de=de0, thr=thr0, v=V, extra=None):
        evaluate(fdm, v, h, gamma, alpha, de, thr, q_rad_s=q, extra=extra, settle_engine=settle)
        return _read(fdm, S, c)

    # forces/hold-down zeroes JSBSim's accelerations, hence aero/alphadot-rad_sec (computed
    # from the previous frame's accelerations): the derivatives are the static ones, without
    # the alpha-dot terms a perturbation would otherwise excite (25 % of Cm_alpha on the c172x)
    fdm["forces/hold-down"] = 1.0
    base = at()
    mass = fdm["inertia/mass-slugs"] * SLUG_KG
    inertia = {k: fdm[f"inertia/{k}-slugs_ft2"] * SLUGFT2_KGM2 for k in ("ixx", "iyy", "izz", "ixz")}
    ap, am = at(alpha=a0 + D_ALPHA_RAD), at(alpha=a0 - D_ALPHA_RAD)
    qp, qm = at(q=D_Q_RAD_S), at(q=-D_Q_RAD_S)
    dp, dm = at(de=de0 + D_DE_RAD), at(de=de0 - D_DE_RAD)

    def d(p, m, key, step):
        return (p[key] - m[key]) / (2.0 * step)

    qhat = c / (2.0 * V)
    CLa, Cma, CDa = d(ap, am, "CL", D_ALPHA_RAD), d(ap, am, "Cm", D_ALPHA_RAD), \
        d(ap, am, "CD", D_ALPHA_RAD)
    CLq, Cmq = d(qp, qm, "CL", D_Q_RAD_S) / qhat, d(qp, qm, "Cm", D_Q_RAD_S) / qhat
    CLde, Cmde, CDde = d(dp, dm, "CL", D_DE_RAD), d(dp, dm, "Cm", D_DE_RAD), \
        d(dp, dm, "CD", D_DE_RAD)
    CL0 = base["CL"] - CLa * a0 - CLde * de0
    Cm0 = base["Cm"] - Cma * a0 - Cmde * de0
    if abs(Cmde) < 1e-6:
        raise AircraftError(f"aircraft {aircraft!r}: no elevator authority (dCm/d elevator = "
                            f"{Cmde:.3g} per rad at the trim): does its aerodynamics use "
                            "fcs/elevator-pos-rad?")
    ar = b * b / S
    cl_a = CL0 + CLa * a0
    K = CDa / (2.0 * cl_a * CLa) if cl_a * CLa != 0.0 else float("nan")
    if not (math.isfinite(K) and K > 0.0):
        K = 1.0 / (math.pi * 0.8 * ar)          # no usable polar slope at this point
    CDp = base["CD"] - K * cl_a * cl_a
    oswald = 1.0 / (math.pi * ar * K)
    T0 = base["T"]
    glider = tp.method == "glide"         # no engine: no thrust model to identify
    if not thr0 > 0.0 and not glider:
        raise TrimError(f"the trim needs no throttle ({thr0:g}): the paper's thrust model "
                        "T = T_max throttle cannot be identified there")
    thrust_max = 0.0 if glider else T0 / thr0
    full = at(thr=1.0)["T"]
    tp_, tm_ = at(thr=min(1.0, thr0 + D_THR)), at(thr=max(0.0, thr0 - D_THR))
    dT_dthr = (tp_["T"] - tm_["T"]) / (min(1.0, thr0 + D_THR) - max(0.0, thr0 - D_THR))
    vp, vm = at(v=V + D_V_MPS), at(v=V - D_V_MPS)
    dT_dV = d(vp, vm, "T", D_V_MPS)
    extras = {"CDalpha": CDa, "CDde": CDde, "CD_trim": base["CD"], "CL_trim": base["CL"],
              "thrust_trim_n": T0, "thrust_full_n": full, "dthrust_dthrottle_n": dT_dthr,
              "dthrust_dV_n_per_mps": dT_dV}
    if ac.wrapped:
        pp = at(extra={"ic/p-rad_sec": D_LAT})
        pm_ = at(extra={"ic/p-rad_sec": -D_LAT})
        rp = at(extra={"ic/r-rad_sec": D_LAT})
        rm = at(extra={"ic/r-rad_sec": -D_LAT})
        lap = at(extra={"fcs/aileron-cmd-norm": D_LAT})
        lam = at(extra={"fcs/aileron-cmd-norm": -D_LAT})
        rdp = at(extra={"fcs/rudder-cmd-norm": D_LAT})
        rdm = at(extra={"fcs/rudder-cmd-norm": -D_LAT})
        fdm["fcs/aileron-cmd-norm"] = 0.0
        fdm["fcs/rudder-cmd-norm"] = 0.0
        ix, iz = inertia["ixx"], inertia["izz"]
        extras.update({"Lp_1_s": d(pp, pm_, "l", D_LAT) / ix,
                       "Lda_rad_s2": d(lap, lam, "l", D_LAT) / ix,
                       "Nr_1_s": d(rp, rm, "n", D_LAT) / iz,
                       "Ndr_rad_s2": d(rdp, rdm, "n", D_LAT) / iz})
    fdm["forces/hold-down"] = 0.0
    coefs = {"CL0": CL0, "CLalpha": CLa, "CLq": CLq, "CLde": CLde, "CDp": CDp, "oswald": oswald,
             "Cm0": Cm0, "Cmalpha": Cma, "Cmq": Cmq, "Cmde": Cmde, "CDde": 0.0}
    pitch_model = "airframe"
    if ac.elevator is not None and ac.elevator.pilot:
        # the law's command is a pilot input: its pitch model is the closed FBW's, flown
        # from the same trim on a fresh exec (the frozen evaluations moved this one's FCS)
        fly = ac.new_fdm(1.0 / 120.0)
        apply_actuators(fly, ac, act)
        tp_f = trim_aircraft(fly, V, h, gamma, lims, ac.alpha_max_rad, thr_lims, 0.0, lat, lon)
        fit = identify_closed_fbw(fly, tp_f.alpha_rad, tp_f.elevator_rad, lims)
        if abs(fit.Cmde) < 1e-6:
            raise AircraftError(f"aircraft {aircraft!r}: the pilot input moves no pitch through "
                                f"its fly-by-wire (closed-loop dCm/du = {fit.Cmde:.3g} per rad)")
        extras.update({f"bare_{k}": coefs[k] for k in ("Cm0", "Cmalpha", "Cmq", "Cmde")})
        extras.update({"closed_fbw_r2": fit.r2, "closed_fbw_step_rad": fit.amplitude_rad})
        coefs.update(Cm0=fit.Cm0, Cmalpha=fit.Cmalpha, Cmq=fit.Cmq, Cmde=fit.Cmde)
        pitch_model = "closed-fbw"
    given = act.given()
    servo = ac.elevator_servo if ac.elevator_servo is not None else \
        ElevatorServo(vals["elevator_tau_s"], vals["elevator_rate_max_rad_s"])
    af = Airframe(
        name=ac.name, mass_kg=mass, ixx_kgm2=inertia["ixx"], iyy_kgm2=inertia["iyy"],
        izz_kgm2=inertia["izz"], ixz_kgm2=-inertia["ixz"], wing_area_m2=S, span_m=b, chord_m=c,
        thrust_max_n=thrust_max,
        elevator_min_rad=vals["elevator_min_rad"], elevator_max_rad=vals["elevator_max_rad"],
        # the servo: the scenario's where given, else the aircraft's own (measured)
        elevator_rate_max_rad_s=given.get("elevator_rate_max_rad_s", servo.rate_max_rad_s),
        elevator_tau_s=given.get("elevator_tau_s", servo.tau_s),
        coefficients=tuple(sorted(coefs.items())), **coefs)
    return Identification(aircraft, V, h, gamma, tp, af, tuple(sorted(extras.items())),
                          pitch_model)


def model_airframe(aircraft: str, airspeed_mps: float, altitude_m: float, gamma_rad: float = 0.0,
                   actuators: Actuators = NO_ACTUATOR_CHANGE, latitude_deg: float = LATITUDE_DEG,
                   longitude_deg: float = LONGITUDE_DEG) -> Airframe:
    """The airframe numbers the ideal model and the model-based controllers use: a native
    aircraft's declared aero/coef/* (the Aerosonde: its records stay bit for bit), any other
    aircraft's identified ones at this trim point. Actuator settings given replace the
    airframe's servo numbers."""
    ac = resolve_aircraft(aircraft)
    if ac.native:
        af = load_airframe(ac.name)
        g = actuators.given()
        repl: dict[str, Any] = {k: v for k, v in g.items() if k.startswith("elevator_")}
        return dataclasses.replace(af, **repl) if repl else af
    return identify(aircraft, airspeed_mps, altitude_m, gamma_rad, actuators, latitude_deg,
                    longitude_deg).airframe
