"""The paper's longitudinal model in strict-feedback form (5)-(6): its f_i, g_i terms and
the true lumped disturbances d_i, written once.

    x1' = f1 + g1 x2 + d1,  x2' = f2 + g2 x3 + d2,  x3' = f3 + g3 u0 + d3
    f1 = qbar S C_L0 /(m V) - (g/V) cos(gamma)     g1 = (qbar S C_La + T)/(m V)
    f3 = qbar S c (C_ma alpha + C_m0 + (c q /(2V)) C_mq)/Iyy     g3 = qbar S c C_mde / Iyy
    f2 = -gamma', g2 = 1;   d_i = x_i' - f_i - g_i x_{i+1}

x = (gamma, alpha, q) in rad, rad, rad/s; V airspeed m/s; rho kg/m^3; thrust N; u0 the
elevator command (rad). `p` is any object with the airframe fields mass_kg, iyy_kgm2,
wing_area_m2, chord_m, CL0, CLalpha, Cm0, Cmalpha, Cmq, Cmde (ftcbed.fdm.jsbsim.airframe.Airframe,
ftcbed.controller.model.ModelParams). Used by both plants (d_true) and by the model-based laws.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

G0_MPS2 = 9.80665


@dataclass(frozen=True, slots=True)
class ModelTerms:
    """f1, g1, f3, g3 of (6) at one state (f2 = -gamma' and g2 = 1 are handled by the caller)."""

    f1: float  # rad/s
    g1: float  # 1/s
    f3: float  # rad/s^2
    g3: float  # 1/s^2


def terms(gamma_rad, alpha_rad, q_rad_s, airspeed_mps, rho_kgm3, thrust_n, wing_area_m2,
          mass_kg, CL0, CLalpha, chord_m, Cmalpha, Cm0, Cmq, Cmde, iyy_kgm2, g_mps2):
    """(f1, g1, f3, g3) of (6) at a state, from plain floats: the formula, written once.
    Scalar-only, so that controller/model.py compiles this same function for the
    controller's tick (ftcbed.fdm.jit.kernel); `model_terms` calls it as Python."""
    v = airspeed_mps
    qbar_s = 0.5 * rho_kgm3 * v * v * wing_area_m2
    mv = mass_kg * v
    f1 = qbar_s * CL0 / mv - g_mps2 / v * math.cos(gamma_rad)
    g1 = (qbar_s * CLalpha + thrust_n) / mv
    c = chord_m
    f3 = qbar_s * c * (Cmalpha * alpha_rad + Cm0 + c * q_rad_s / (2.0 * v) * Cmq) / iyy_kgm2
    g3 = qbar_s * c * Cmde / iyy_kgm2
    return f1, g1, f3, g3


def model_terms(gamma_rad: float, alpha_rad: float, q_rad_s: float, airspeed_mps: float,
                rho_kgm3: float, thrust_n: float, p, g_mps2: float | None = None) -> ModelTerms:
    """Evaluate (6) at a state. thrust_n enters g1 as in the paper. g_mps2: gravity
    (default: p.g_mps2 if p has one, else standard gravity)."""
    if g_mps2 is None:
        g_mps2 = getattr(p, "g_mps2", G0_MPS2)
    return ModelTerms(*terms(gamma_rad, alpha_rad, q_rad_s, airspeed_mps, rho_kgm3, thrust_n,
                             p.wing_area_m2, p.mass_kg, p.CL0, p.CLalpha, p.chord_m, p.Cmalpha,
                             p.Cm0, p.Cmq, p.Cmde, p.iyy_kgm2, g_mps2))


def lumped_disturbances(gamma_dot: float, alpha_dot: float, q_dot: float, alpha_rad: float,
                        q_rad_s: float, elevator_cmd_rad: float,
                        mt: ModelTerms) -> tuple[float, float, float]:
    """The true d_i = x_i' - f_i - g_i x_{i+1} (f2 = -gamma', g2 = 1, x4 = u0)."""
    return disturbances(gamma_dot, alpha_dot, q_dot, alpha_rad, q_rad_s, elevator_cmd_rad,
                        mt.f1, mt.g1, mt.f3, mt.g3)


def disturbances(gamma_dot, alpha_dot, q_dot, alpha_rad, q_rad_s, elevator_cmd_rad,
                 f1, g1, f3, g3):
    """`lumped_disturbances` from plain floats (f1, g1, f3, g3 as `terms` returns them):
    the formula, written once. Scalar-only, so that fdm/jsbsim/observation.py compiles this same
    function for the JSBSim plant's observation (ftcbed.fdm.jit.kernel)."""
    return (gamma_dot - f1 - g1 * alpha_rad,
            alpha_dot + gamma_dot - q_rad_s,
            q_dot - f3 - g3 * elevator_cmd_rad)
