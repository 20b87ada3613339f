"""The JSBSim plant's observation arithmetic as one kernel (ftcbed.fdm.jit.kernel).

`JSBSimPlant._observe` reads its properties (the order of `ftcbed.fdm.jsbsim.plant._OBSERVED`) into
one tuple and calls `observation_fields` once: the unit conversions, the body -> NED rotation,
gamma', alpha', the paper's d_true (`ftcbed.fdm.paper_model.terms` / `disturbances`, the formulas
written once) and the north/east distances, compiled with Numba (plain Python with
FTCBED_JIT=0; the two agree bit for bit, tests/test_jsbsim_kernel.py).
"""
from __future__ import annotations

import math

from ftcbed.fdm import paper_model
from ftcbed.fdm.jsbsim.airframe import FT_M, LBF_N, SLUGFT3_KGM3
from ftcbed.fdm.jit import kernel

_terms = kernel(paper_model.terms)
_disturbances = kernel(paper_model.disturbances)


@kernel
def observation_fields(raw, wind_prev_fps, site, model, u0_rad, k):
    """The fields of the Observation after a run(), from JSBSim's raw property values.

    raw: the 44 values of ftcbed.fdm.jsbsim.plant._OBSERVED, in that order (JSBSim units: ft, fps,
      slug, lbf, rad, deg). wind_prev_fps: JSBSim's total wind (N, E, D) before the step, ft/s.
    site: (dt_s, 1/dt_s, lat0_rad, lon0_rad, meridian radius m, prime-vertical radius m,
      cos(lat0)) of the start point. model: the `paper_model.terms` airframe numbers after
      the state (wing_area_m2, mass_kg, CL0, CLalpha, chord_m, Cmalpha, Cm0, Cmq, Cmde,
      iyy_kgm2, g_mps2). u0_rad: the applied elevator command (before fault and actuator).
    k: the number of steps since the start (a float), t_s = k * dt_s.

    Returns (fields, gamma_dot_rad_s, alpha_dot_rad_s): `fields` are the Observation's
    fields from t_s to on_ground in the dataclass's order (everything but `extra`).
    gamma' comes from the NED acceleration R_b2n (UVWdot + PQR x UVW); alpha' from the
    air-relative body velocity: UVWdot + PQR x W_b - R_n2b Wdot_ned with Wdot_ned the change
    of the total wind over the step / dt; q' is JSBSim's qdot (see docs/aircraft.md).
    """
    (vt_fps, alpha, q, gamma, phi, theta, psi, p, r, u, v, w,
     ud, vd_, wd, vn, ve, vdn, rho_slug, thrust_lbf, wn, we, wdn,
     q_dot, lat_deg, lon_deg, h, m_slug, elevator_pos, throttle_applied, vg_fps, beta,
     fbx, fby, fbz, wow, u0_fcs, elevator_faulted, aileron_pos, rudder_pos,
     q_aero, turb_p, turb_q, turb_r) = raw
    dt_s, inv_dt, lat0, lon0, rm, rn, cos_lat0 = site
    V = vt_fps * FT_M
    rho = rho_slug * SLUGFT3_KGM3
    thrust = thrust_lbf * LBF_N

    # body -> NED rotation (3-2-1 Euler angles)
    cph, sph = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cps, sps = math.cos(psi), math.sin(psi)
    r11, r12, r13 = cth * cps, sph * sth * cps - cph * sps, cph * sth * cps + sph * sps
    r21, r22, r23 = cth * sps, sph * sth * sps + cph * cps, cph * sth * sps - sph * cps
    r31, r32, r33 = -sth, sph * cth, cph * cth

    # earth-relative acceleration in body axes, then NED (ft/s^2)
    ax = ud + q * w - r * v
    ay = vd_ + r * u - p * w
    az = wd + p * v - q * u
    an = r11 * ax + r12 * ay + r13 * az
    ae = r21 * ax + r22 * ay + r23 * az
    ad = r31 * ax + r32 * ay + r33 * az
    vh2 = vn * vn + ve * ve
    vh = math.sqrt(vh2)
    if vh > 1e-9:
        vh_dot = (vn * an + ve * ae) / vh
        gamma_dot = (-vh * ad + vdn * vh_dot) / (vh2 + vdn * vdn)
    else:
        gamma_dot = math.nan

    # air-relative body velocity and its body-frame derivative
    wbx = r11 * wn + r21 * we + r31 * wdn
    wby = r12 * wn + r22 * we + r32 * wdn
    wbz = r13 * wn + r23 * we + r33 * wdn
    dwn = (wn - wind_prev_fps[0]) * inv_dt
    dwe = (we - wind_prev_fps[1]) * inv_dt
    dwd = (wdn - wind_prev_fps[2]) * inv_dt
    dwbx = r11 * dwn + r21 * dwe + r31 * dwd
    dwbz = r13 * dwn + r23 * dwe + r33 * dwd
    ua, wa = u - wbx, w - wbz
    # d/dt(W_b) = R_n2b Wdot - PQR x W_b
    uad = ud - (dwbx - (q * wbz - r * wby))
    wad = wd - (dwbz - (p * wby - q * wbx))
    den = ua * ua + wa * wa
    alpha_dot = (ua * wad - wa * uad) / den if den > 0 else math.nan

    # the paper's f_i, g_i (docs/reference/paper-spec.md (5)-(6))
    if V > 1e-9:
        (wing_area, mass, cl0, cla, chord, cma, cm0, cmq, cmde, iyy, g0) = model
        f1, g1, f3, g3 = _terms(gamma, alpha, q, V, rho, thrust, wing_area, mass, cl0, cla,
                                chord, cma, cm0, cmq, cmde, iyy, g0)
        d_true = _disturbances(gamma_dot, alpha_dot, q_dot, alpha, q, u0_rad, f1, g1, f3, g3)
    else:
        d_true = (math.nan, math.nan, math.nan)

    lat = math.radians(lat_deg)
    lon = math.radians(lon_deg)
    north = (lat - lat0) * (rm + h)
    east = (lon - lon0) * (rn + h) * cos_lat0
    fs = FT_M / m_slug
    fields = (k * dt_s, gamma, alpha, q, theta, V, h, north, rho, elevator_pos, throttle_applied,
              d_true, east, vg_fps * FT_M, -vdn * FT_M, phi, psi, beta, p, r,
              (fbx * fs, fby * fs, fbz * fs), math.degrees(lat), math.degrees(lon),
              (wn * FT_M, we * FT_M, wdn * FT_M), thrust, wow > 0.0)
    return fields, gamma_dot, alpha_dot


@kernel
def observe(raw, wind_prev_fps, site, model, u0_rad, k):
    """`observation_fields`, and what the plant keeps of the raw values: (fields,
    gamma_dot_rad_s, alpha_dot_rad_s, extras, wind_fps). extras: the raw values behind the
    Observation's `extra` (_OBSERVED[36:44], then qdot); wind_fps: JSBSim's total wind (N, E,
    D) now, ft/s (the next step's wind_prev_fps). raw: the 44-tuple."""
    fields, gamma_dot, alpha_dot = observation_fields(raw, wind_prev_fps, site, model, u0_rad, k)
    extras = (raw[36], raw[37], raw[38], raw[39], raw[40], raw[41], raw[42], raw[43], raw[23])
    return fields, gamma_dot, alpha_dot, extras, (raw[20], raw[21], raw[22])

