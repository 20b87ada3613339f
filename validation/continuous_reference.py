"""An independent continuous-time reference for the proposed controller on the ideal plant.

The closed loop "ideal plant (ftcbed.fdm.ideal.dynamics) + proposed controller" is written as ONE
ordinary differential equation and integrated by scipy.integrate.solve_ivp with a stiff,
implicit method (Radau by default) at tight tolerances. The control law is the controller's
own code: `controller.proposed.virtual_alpha`, `virtual_q`, `elevator_law`,
`controller.observer.ObserverGains.output`, `.bound_rate`, `FilterGains.h`,
`controller.prefilter.derivative` and `controller.model.model_terms`; only the
integration differs from the digital controller (no sampling, no zero-order hold, no
implicit-Euler/Heun/ZOH discretisation). It is the yardstick the digital controller at
50 Hz - 1 kHz is measured against (tests/test_closed_loop_ideal.py, docs/controller.md);
`simulate_digital_ideal` flies the digital controller with the same arguments through the
product's only loop (ftcbed.flight.simulate.simulate), and `python -m
validation.continuous_reference` prints the comparison table of docs/controller.md.
This is a reference, not part of the product package.

Jacobian: supplied by central differences with a 1e-10 step (`_Law.jac`); scipy's default
finite-difference steps are too coarse for this law (see there) and made Radau crawl.

State (13): plant (gamma, theta, q) [V is constant: the ideal plant's speed_model
"constant", V' = 0; north/altitude do not feed back and are not integrated], prefilter
x1c and (second_order) x1c', filters x2c (37) and x3c (44), observer s1..s3 and p_hat1..3.

    z1 = x1 - x1c,  x2d = virtual_alpha(z1, f1, g1, d1_hat, x1c'),   x2c' = -h2(x2c - x2d)
    z2 = x2 - x2c,  x3d = virtual_q(z1, z2, f2, g1, d2_hat, x2c'),  x3c' = -h3(x3c - x3d)
    z3 = x3 - x3c,  u0  = elevator_law(z2, z3, f3, g3, d3_hat, x3c')
    s1' = D1 + f1 + g1 x2,  s2' = D2 + (-gamma'_model + x3),  s3' = D3 + f3 + g3 u0
    p_i' = |pi_i| - a p_i - b p_i^3,   d_i_hat = D_i(pi_i, p_i),  pi_i = x_i - s_i
    f2 = -gamma'_model = -(f1 + g1 x2 + d1_hat)         (the same f2 choice as the digital law)

u0 is an algebraic function of the state (x3c' = -h3(y3) is a state function), so there is
no algebraic loop. The plant sees the surface p1 u0 + b (ftcbed.fdm.ideal.surface) and the trim
thrust: throttle is constant at its trim value. (The digital airspeed hold keeps it there
too: on the constant-speed ideal plant its error is zero to round-off.)

Initial state, as the digital controller does it on its first tick: x1c = gamma(0) at rest,
x2c = x2d(0), x3c = x3d(0) (filters start at their input, y(0) = 0), s = x (pi = 0),
p_hat = 0. The plant starts at trim ("trim") or at x(0) = 0 ("zero": gamma = theta = q = 0).

Discontinuities: the reference y_d is piecewise constant and the fault is a step, so the
integration is split at every reference step and at the fault time; the state is continuous
across a split, only the right-hand side jumps.

Sampling convention (the same as the runner's record): a sample at t_k holds the state at
t_k, the controller outputs computed with the reference in force at t_k (y_d(t_k), right
limit), and the plant-side signals (elevator surface, d_true) with the fault and command of
the interval ending at t_k (left limit), as a sensor sampled at t_k has seen them. Left and
right limits differ only at a switching instant.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Literal, Sequence

import numpy as np
from scipy.integrate import solve_ivp

from ftcbed.controller.base import Reference
from ftcbed.controller.model import ModelParams, model_terms
from ftcbed.controller import prefilter
from ftcbed.controller.proposed import (ProposedConfig, ProposedController, elevator_law, virtual_alpha,
                                 virtual_q)
from ftcbed.fdm.jsbsim.airframe import atmosphere_density_kgm3, load_airframe
from ftcbed.fdm.ideal import IdealParams, IdealPlant, air_relative, dynamics, surface, trim
from ftcbed.fdm.plant import NOMINAL, FaultState, InitialCondition
from ftcbed.flight.metrics import window_metrics

N_STATE = 13
# state indices
_G, _TH, _Q, _X1C, _V1C, _X2C, _X3C, _S1, _S2, _S3, _P1, _P2, _P3 = range(N_STATE)

# Default tolerances (Radau with the central-difference Jacobian below). Convergence study on
# the paper scenario, rtol 1e-8..1e-10 x atol 1e-9..1e-11: the post-fault max|e1| and RMS e1
# move by < 1e-8 deg and the elevator TV by < 1e-5 deg/s (BDF: < 2e-7 deg). A tighter atol on
# the filter state x3c (1e-12) makes Radau's Newton iteration stall: the round-off of
# y3 = x3c - x3d (~1e-17) is amplified by h3'(0) = 10010 1/s into ~1e-13 rad/s of noise in
# x3c', i.e. into increments comparable to such an atol, and the step collapses.
RTOL = 1e-10
ATOL = 1e-10


@dataclass(frozen=True, slots=True)
class Segment:
    """One interval [t0, t1) on which y_d and the fault are constant."""

    t0: float
    t1: float
    gamma_cmd_rad: float
    fault: FaultState


class _Law:
    """The closed-loop right-hand side and the algebraic outputs, for one airframe/config."""

    def __init__(self, mp: ModelParams, ip: IdealParams, cfg: ProposedConfig, v_mps: float,
                 alt_m: float, thrust_n: float):
        self.mp, self.ip, self.cfg = mp, ip, cfg
        self.v, self.alt, self.thrust = v_mps, alt_m, thrust_n
        self.rho = ip.rho_kgm3
        self.og = cfg.observer
        self.g = cfg.gains
        self.h2 = cfg.gains.filter2.h
        self.h3 = cfg.gains.filter3.h
        self.pre = (cfg.prefilter, cfg.prefilter_bandwidth_rad_s)
        self.second = cfg.prefilter == "second_order"

    def evaluate(self, y, yd: float, fault: FaultState):
        """Everything at one state: (ydot list, outputs tuple (alpha, model terms, u0,
        surface, plant xdot, x1c', x2d, x3d, y2, y3, z1, z2, z3, d_hat, p_hat))."""
        gamma, theta, q = y[_G], y[_TH], y[_Q]
        x1c, v1c, x2c, x3c = y[_X1C], y[_V1C], y[_X2C], y[_X3C]
        og, g = self.og, self.g
        va, gam_a = air_relative(gamma, self.v, 0.0, 0.0)
        alpha = theta - gam_a
        mt = model_terms(gamma, alpha, q, va, self.rho, self.thrust, self.mp)
        pi1, pi2, pi3 = gamma - y[_S1], alpha - y[_S2], q - y[_S3]
        p1, p2, p3 = y[_P1], y[_P2], y[_P3]
        d1 = og.output(pi1, p1)
        d2 = og.output(pi2, p2)
        d3 = og.output(pi3, p3)
        use = self.cfg.use_observer
        drift1 = mt.f1 + mt.g1 * alpha
        gdot_model = drift1 + (d1 if use else 0.0)
        drift2 = -gdot_model + q
        d1u, d2u, d3u = (d1, d2, d3) if use else (0.0, 0.0, 0.0)  # what the law uses
        # reference prefilter (the same code as the digital one's ODE form)
        x1c_dot, v1c_dot = prefilter.derivative(*self.pre, yd, x1c, v1c)
        if not self.second:
            v1c_dot = -v1c  # unused state, stays 0 (keeps the Jacobian nonsingular)
        # backstepping + filters (37), (44)
        z1 = gamma - x1c
        x2d = virtual_alpha(z1, mt.f1, mt.g1, d1u, x1c_dot, g)
        y2 = x2c - x2d
        x2c_dot = -self.h2(y2)
        z2 = alpha - x2c
        x3d = virtual_q(z1, z2, -gdot_model, mt.g1, d2u, x2c_dot, g)
        y3 = x3c - x3d
        x3c_dot = -self.h3(y3)
        z3 = q - x3c
        u0 = elevator_law(z2, z3, mt.f3, mt.g3, d3u, x3c_dot, g)
        # observer (14)-(16)
        s1_dot = d1 + drift1
        s2_dot = d2 + drift2
        s3_dot = d3 + mt.f3 + mt.g3 * u0
        # plant
        de = surface(u0, fault, 0.0, self.ip)
        xd = dynamics(0.0, (gamma, theta, q, self.v, 0.0, self.alt),
                      (de, self.thrust, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), self.ip)
        ydot = [xd[0], xd[1], xd[2], x1c_dot, v1c_dot, x2c_dot, x3c_dot,
                s1_dot, s2_dot, s3_dot,
                og.bound_rate(pi1, p1), og.bound_rate(pi2, p2), og.bound_rate(pi3, p3)]
        nan3 = (math.nan,) * 3  # as the digital diagnostics without observer
        return ydot, (alpha, mt, u0, de, xd, x1c_dot, x2d, x3d, y2, y3, z1, z2, z3,
                      (d1, d2, d3) if use else nan3, (p1, p2, p3) if use else nan3)

    def rhs(self, yd: float, fault: FaultState):
        ev = self.evaluate

        def f(t, y):
            return ev(y, yd, fault)[0]
        return f

    def jac(self, yd: float, fault: FaultState, rel_step: float = 1e-10):
        """Jacobian by central differences with a small step h_j = rel_step max(1, |y_j|).

        scipy's own num_jac steps (~1e-8 |y|) are too coarse here: the law maps a 1e-8 change
        of gamma into ~6e-5 rad/s of y3, i.e. across most of the 1e-4-wide smooth sign of
        filter (44), and the Jacobian it returns can then have spurious unstable eigenvalues
        (Newton fails, the step collapses). With h = 1e-10 the same perturbation moves y3 by
        < 1 % of that width while round-off stays ~1e-16/1e-10 of the entries."""
        ev = self.evaluate

        def J(t, y):
            n = y.size
            out = np.empty((n, n))
            yp = np.array(y, dtype=float)
            for j in range(n):
                h = rel_step * max(1.0, abs(yp[j]))
                v = yp[j]
                yp[j] = v + h
                fp = ev(yp, yd, fault)[0]
                yp[j] = v - h
                fm = ev(yp, yd, fault)[0]
                yp[j] = v
                out[:, j] = (np.asarray(fp) - np.asarray(fm)) / (2.0 * h)
            return out
        return J

    def initial_state(self, gamma: float, theta: float, q: float, yd: float) -> np.ndarray:
        """Controller states as the digital controller starts them on its first tick."""
        y = np.zeros(N_STATE)
        y[_G], y[_TH], y[_Q] = gamma, theta, q
        y[_X1C], y[_V1C] = gamma, 0.0
        alpha = theta - air_relative(gamma, self.v, 0.0, 0.0)[1]
        y[_S1], y[_S2], y[_S3] = gamma, alpha, q
        # x2c = x2d(0): with x2c = x2d, y2 = 0, h2(0) = 0; then x3c = x3d(0)
        y[_X2C] = 0.0
        y[_X3C] = 0.0
        out = self.evaluate(y, yd, NOMINAL)[1]
        y[_X2C] = out[6]
        out = self.evaluate(y, yd, NOMINAL)[1]
        y[_X3C] = out[7]
        return y


def _segments(t_end: float, gamma_cmd: Sequence[tuple[float, float]],
              fault_time_s: float | None, fault: FaultState) -> list[Segment]:
    cuts = {0.0, float(t_end)}
    for ts, _ in gamma_cmd:
        if 0.0 < ts < t_end:
            cuts.add(float(ts))
    if fault_time_s is not None and 0.0 < fault_time_s < t_end:
        cuts.add(float(fault_time_s))
    cuts = sorted(cuts)
    segs = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        yd = _yd_at(gamma_cmd, a)
        fs = fault if (fault_time_s is not None and a >= fault_time_s) else NOMINAL
        segs.append(Segment(a, b, yd, fs))
    return segs


def _yd_at(gamma_cmd: Sequence[tuple[float, float]], t: float) -> float:
    """y_d(t): the value of the last entry with t_s <= t (the first entry holds before it)."""
    val = gamma_cmd[0][1]
    for ts, v in gamma_cmd:
        if t >= ts:
            val = v
    return val


def simulate_continuous(t_end_s: float = 40.0, *,
                        gamma_cmd: Sequence[tuple[float, float]] = (
                            (0.0, math.radians(3.0)), (20.0, math.radians(5.0))),
                        fault_time_s: float | None = 20.0,
                        fault_effectiveness: float = 0.7,
                        fault_bias_rad: float = 0.07,
                        start: Literal["trim", "zero"] = "trim",
                        config: ProposedConfig = ProposedConfig(),
                        airspeed_mps: float = 25.0, altitude_m: float = 1000.0,
                        aircraft: str = "aerosonde",
                        t_eval: np.ndarray | None = None, sample_rate_hz: float = 100.0,
                        method: str = "Radau", rtol: float = RTOL,
                        atol: float | np.ndarray | None = None) -> dict:
    """Integrate the continuous closed loop; return arrays sampled on a grid + metrics.

    gamma_cmd: piecewise-constant raw reference y_d as ((t_s, value_rad), ...), y_d = value
      for t >= t_s (the first entry also before its t_s). The paper: 3 deg, 5 deg from 20 s.
    fault_time_s: elevator fault onset (None: no fault); then surface = p1 u0 + b with
      p1 = fault_effectiveness, b = fault_bias_rad (rad).
    start: "trim" (the ideal plant's trim at gamma = 0) or "zero" (the paper's x(0) = 0).
    config: gains, observer, prefilter kind/bandwidth, use_observer (the airspeed hold is
      not modelled: throttle is constant at trim, V constant).
    t_eval: sample times (default: 0 .. t_end_s at sample_rate_hz, t_end included).

    Returns a dict with float64 arrays t_s, gamma_rad, alpha_rad, q_rad_s, theta_rad,
    gamma_cmd_rad, gamma_ref_rad, gamma_ref_dot_rad_s, elevator_cmd_rad, elevator_rad,
    throttle, d_true (N,3), d_hat (N,3), p_hat (N,3), z (N,3), y (N,2), x2d_rad, x3d_rad_s,
    plus 'state' (N,13), 'metrics' (pre/post-fault windows from ftcbed.flight.metrics.window_metrics,
    elevator max and total variation per second of the sampled command, the Theorem-12
    bound), 'solver' (nfev, njev, nlu, wall_time_s, method, rtol).
    """
    if start not in ("trim", "zero"):
        raise ValueError(f"start: {start!r} (trim, zero)")
    if not gamma_cmd:
        raise ValueError("gamma_cmd: at least one (t_s, value_rad) entry")
    af = load_airframe(aircraft)
    rho = atmosphere_density_kgm3(altitude_m)
    ip = IdealParams(af, rho, "constant", False)
    mp = ModelParams.from_airframe(af)
    a_t, de_t, thrust_t = trim(af, rho, airspeed_mps, 0.0)
    law = _Law(mp, ip, config, airspeed_mps, altitude_m, thrust_t)
    fault = FaultState(elevator_effectiveness=fault_effectiveness, elevator_bias_rad=fault_bias_rad)
    segs = _segments(t_end_s, gamma_cmd, fault_time_s, fault)
    if t_eval is None:
        n = int(round(t_end_s * sample_rate_hz))
        t_eval = np.arange(n + 1) / sample_rate_hz
    t_eval = np.asarray(t_eval, dtype=float)
    if t_eval.size == 0 or t_eval[0] < 0 or t_eval[-1] > t_end_s + 1e-12 or np.any(np.diff(t_eval) <= 0):
        raise ValueError("t_eval: increasing times within [0, t_end_s]")
    at = ATOL if atol is None else atol
    if start == "trim":
        g0, th0 = 0.0, a_t
    else:
        g0, th0 = 0.0, 0.0
    y = law.initial_state(g0, th0, 0.0, segs[0].gamma_cmd_rad)
    states = np.full((t_eval.size, N_STATE), np.nan)
    stats = {"nfev": 0, "njev": 0, "nlu": 0}
    t0w = time.perf_counter()
    for k, sg in enumerate(segs):
        last = k == len(segs) - 1
        sel = (t_eval >= sg.t0 - 1e-12) & ((t_eval <= sg.t1 + 1e-12) if last else (t_eval < sg.t1 - 1e-12))
        te = np.clip(t_eval[sel], sg.t0, sg.t1)
        # always ask for t1 as well: its state starts the next segment
        te_s = te if (te.size and te[-1] == sg.t1) else np.append(te, sg.t1)
        sol = solve_ivp(law.rhs(sg.gamma_cmd_rad, sg.fault), (sg.t0, sg.t1), y, method=method,
                        t_eval=te_s, rtol=rtol, atol=at, first_step=1e-6,
                        **({} if method in ("RK45", "RK23", "DOP853")
                           else {"jac": law.jac(sg.gamma_cmd_rad, sg.fault)}))
        if not sol.success or sol.t.size != te_s.size:
            raise RuntimeError(f"solve_ivp failed on [{sg.t0}, {sg.t1}]: {sol.message}")
        states[sel] = sol.y[:, :te.size].T
        y = sol.y[:, -1].copy()
        for key in stats:
            stats[key] += int(getattr(sol, key, 0))
    wall = time.perf_counter() - t0w
    out = _outputs(law, segs, t_eval, states)
    out["solver"] = dict(stats, wall_time_s=wall, method=method, rtol=rtol)
    out["metrics"] = continuous_metrics(out, fault_time_s if fault_time_s is not None else math.inf,
                                        config)
    out["trim"] = {"alpha_rad": a_t, "elevator_rad": de_t, "thrust_n": thrust_t,
                   "throttle": thrust_t / af.thrust_max_n}
    return out


def _outputs(law: _Law, segs: list[Segment], t_eval: np.ndarray, states: np.ndarray) -> dict:
    n = t_eval.size
    keys1 = ("gamma_rad", "alpha_rad", "q_rad_s", "theta_rad", "gamma_cmd_rad", "gamma_ref_rad",
             "gamma_ref_dot_rad_s", "elevator_cmd_rad", "elevator_rad", "throttle", "x2d_rad",
             "x3d_rad_s")
    a = {k: np.full(n, np.nan) for k in keys1}
    for k, m in (("d_true", 3), ("d_hat", 3), ("p_hat", 3), ("z", 3), ("y", 2)):
        a[k] = np.full((n, m), np.nan)
    starts = np.array([s.t0 for s in segs])
    for i, (t, st) in enumerate(zip(t_eval, states)):
        j = int(np.searchsorted(starts, t + 1e-12, side="right") - 1)  # segment in force at t
        sg = segs[j]
        _, o = law.evaluate(st, sg.gamma_cmd_rad, sg.fault)
        alpha, mt, u0, de, xd, x1c_dot, x2d, x3d, y2, y3, z1, z2, z3, dh, ph = o
        # plant-side signals: left limit at a switching instant (interval ending at t)
        if j > 0 and abs(t - sg.t0) < 1e-12:
            pl = segs[j - 1]
            _, o_l = law.evaluate(st, pl.gamma_cmd_rad, pl.fault)
            u_pl, de_pl, xd_pl, mt_pl = o_l[2], o_l[3], o_l[4], o_l[1]
        else:
            u_pl, de_pl, xd_pl, mt_pl = u0, de, xd, mt
        gamma_dot, theta_dot, q_dot = xd_pl[0], xd_pl[1], xd_pl[2]
        # d_i = x_i' - f_i - g_i x_{i+1} from the exact derivatives (as fdm/ideal.py): calm
        # air, so gamma_air = gamma and alpha' = theta' - gamma'
        d_true = (gamma_dot - mt_pl.f1 - mt_pl.g1 * alpha,
                  (theta_dot - gamma_dot) + gamma_dot - st[_Q],
                  q_dot - mt_pl.f3 - mt_pl.g3 * u_pl)
        a["gamma_rad"][i] = st[_G]
        a["alpha_rad"][i] = alpha
        a["q_rad_s"][i] = st[_Q]
        a["theta_rad"][i] = st[_TH]
        a["gamma_cmd_rad"][i] = sg.gamma_cmd_rad
        a["gamma_ref_rad"][i] = st[_X1C]
        a["gamma_ref_dot_rad_s"][i] = x1c_dot
        a["elevator_cmd_rad"][i] = u0
        a["elevator_rad"][i] = de_pl
        a["throttle"][i] = law.thrust / law.ip.af.thrust_max_n
        a["x2d_rad"][i] = x2d
        a["x3d_rad_s"][i] = x3d
        a["d_true"][i] = d_true
        a["d_hat"][i] = dh
        a["p_hat"][i] = ph
        a["z"][i] = (z1, z2, z3)
        a["y"][i] = (y2, y3)
    a["t_s"] = t_eval.copy()
    a["state"] = states
    return a


def elevator_tv_deg(t_s: np.ndarray, elevator_cmd_rad: np.ndarray,
                    exclude: Sequence[tuple[float, float]] = ()) -> float:
    """Total variation (deg) of a sampled elevator command, sum |de_k+1 - de_k|, leaving out
    the increments that touch a sample inside an excluded window [t0, t1]."""
    d = np.abs(np.diff(np.degrees(elevator_cmd_rad)))
    keep = np.ones(d.size, bool)
    for t0, t1 in exclude:
        inside = (t_s >= t0 - 1e-9) & (t_s <= t1 + 1e-9)
        keep &= ~(inside[:-1] | inside[1:])
    return float(d[keep].sum())


def continuous_metrics(a: dict, t_f: float, config: ProposedConfig = ProposedConfig()) -> dict:
    """The ftcbed.flight.metrics numbers for a sampled run (continuous or digital): pre/post-fault
    windows (window_metrics), elevator max |command| (deg) and total variation (deg/s)."""
    t = a["t_s"]
    dur = float(t[-1] - t[0])
    return {
        "pre_fault": window_metrics(a, 0.0, t_f),
        "post_fault": window_metrics(a, t_f, math.inf) if math.isfinite(t_f) else None,
        "elevator_max_abs_deg": float(np.degrees(np.max(np.abs(a["elevator_cmd_rad"])))),
        "elevator_tv_deg_s": elevator_tv_deg(t, a["elevator_cmd_rad"]) / dur if dur > 0 else math.nan,
        "fixed_time_bound_s": config.gains.fixed_time_bound_s(),
    }


def simulate_digital_ideal(t_end_s: float = 40.0, *, control_rate_hz: float = 100.0,
                           sim_rate_hz: float = 1000.0,
                           gamma_cmd: Sequence[tuple[float, float]] = (
                               (0.0, math.radians(3.0)), (20.0, math.radians(5.0))),
                           fault_time_s: float | None = 20.0, fault_effectiveness: float = 0.7,
                           fault_bias_rad: float = 0.07, start: Literal["trim", "zero"] = "trim",
                           config: ProposedConfig = ProposedConfig(), airspeed_mps: float = 25.0,
                           altitude_m: float = 1000.0, aircraft: str = "aerosonde") -> dict:
    """The digital ProposedController on ftcbed.fdm.ideal.IdealPlant, same arguments as
    simulate_continuous, flown by ftcbed.flight.simulate.simulate (the product's only loop) in calm
    air: one record row per control tick, t = 0 included; the fault acts from the first
    plant step with t >= fault_time_s; the reference of a tick is y_d(t_k). Returns the
    record's columns + 'metrics' (continuous_metrics) + 'wall_time_s'."""
    from ftcbed.fdm.faults import FaultEvent
    from ftcbed.fdm.wind import CalmWind
    from ftcbed.flight.simulate import simulate
    plant = IdealPlant(aircraft, sim_rate_hz)
    ctrl = ProposedController(ModelParams.from_airframe(plant.af), config, 1.0 / control_rate_hz)
    faults = []
    if fault_time_s is not None:
        if fault_effectiveness != 1.0:
            faults.append(FaultEvent("elevator", "effectiveness", fault_time_s,
                                     magnitude=fault_effectiveness))
        if fault_bias_rad != 0.0:
            faults.append(FaultEvent("elevator", "bias", fault_time_s, magnitude=fault_bias_rad))

    def reference(t):
        return Reference(_yd_at(gamma_cmd, t), airspeed_mps)

    rec = simulate(plant, ctrl, reference, CalmWind(t_end_s), faults,
                   InitialCondition(altitude_m=altitude_m, airspeed_mps=airspeed_mps,
                                    trim=start == "trim"),
                   sim_rate_hz=sim_rate_hz, control_rate_hz=control_rate_hz, duration_s=t_end_s)
    a = dict(rec.arrays)
    a["wall_time_s"] = rec.wall_time_s
    a["metrics"] = continuous_metrics(a, fault_time_s if fault_time_s is not None else math.inf,
                                      config)
    return a


def arguments_from_scenario(scenario) -> dict:
    """simulate_continuous / simulate_digital_ideal keyword arguments for a Scenario
    (duck-typed, ftcbed.scenario.schema.Scenario), for what the continuous reference models: calm
    air, step segments of the reference, one elevator effectiveness and/or bias step (no
    ramp, no end), the proposed controller. Anything else raises ValueError."""
    ref = scenario.reference
    steps = []
    for seg in ref.segments:
        if seg.kind != "step":
            raise ValueError(f"reference: {seg.kind} segments are not modelled (steps only)")
        steps.append((seg.start_s, seg.value_deg))
    value = ref.initial_deg
    gamma_cmd = [(0.0, math.radians(value))]
    for ts, dv in sorted(steps):
        value += dv
        gamma_cmd.append((ts, math.radians(value)))
    eff, bias, onsets = 1.0, 0.0, set()
    for e in scenario.faults:
        if e.target != "elevator" or e.kind not in ("effectiveness", "bias") or e.ramp_s or \
                e.end_s is not None:
            raise ValueError(f"faults: {e.target} {e.kind} is not modelled (elevator "
                             "effectiveness/bias steps to the end of the run only)")
        onsets.add(e.start_s)
        if e.kind == "effectiveness":
            eff = e.magnitude
        else:
            bias = e.magnitude
    if len(onsets) > 1:
        raise ValueError("faults: one onset time only")
    wind = getattr(scenario, "wind", None)
    if wind is not None and getattr(wind, "model", "calm") not in ("calm", "none"):
        raise ValueError("wind: the continuous reference flies in calm air only")
    if scenario.controller.name != "proposed":
        raise ValueError("controller: the continuous reference is the proposed law")
    cs = scenario.controller
    cfg = ProposedConfig(gains=cs.gains, observer=cs.observer, prefilter=ref.prefilter,
                         prefilter_bandwidth_rad_s=ref.prefilter_bandwidth_rad_s,
                         airspeed_hold=cs.airspeed_hold, use_observer=cs.use_observer)
    ini = scenario.initial
    if ini.gamma_deg != 0.0:
        raise ValueError("initial.gamma_deg: the continuous reference starts at gamma = 0")
    return dict(t_end_s=scenario.duration_s, gamma_cmd=tuple(gamma_cmd),
                fault_time_s=min(onsets) if onsets else None, fault_effectiveness=eff,
                fault_bias_rad=bias, start=ini.start, config=cfg,
                airspeed_mps=ini.airspeed_mps, altitude_m=ini.altitude_m,
                aircraft=scenario.plant.aircraft)


SPIKE_WINDOW_S = 0.1  # [t_step, t_step + 0.1 s]: the first-order prefilter's elevator spike


def comparison_table(rates_hz: Sequence[float] = (50.0, 100.0, 1000.0),
                     prefilters: Sequence[str] = ("first_order", "second_order"),
                     t_end_s: float = 40.0, start: str = "trim") -> list[dict]:
    """Continuous reference vs the digital controller at each rate (plant 1 kHz, or the
    control rate if higher), paper scenario. Per row: post-fault max|e1| and RMS e1 (deg),
    settling (s), elevator TV (deg/s) of the run sampled at the digital rate, whole run and
    without the window [20, 20.1] s, and the continuous values at the same sampling."""
    rows = []
    t_step = 20.0
    for pk in prefilters:
        cfg = ProposedConfig(prefilter=pk)
        for rate in rates_hz:
            c = simulate_continuous(t_end_s, start=start, config=cfg, sample_rate_hz=rate)
            d = simulate_digital_ideal(t_end_s, control_rate_hz=rate,
                                       sim_rate_hz=max(1000.0, rate), start=start, config=cfg)
            ex = ((t_step, t_step + SPIKE_WINDOW_S),)
            for name, r in (("continuous", c), (f"{rate:g} Hz", d)):
                post = r["metrics"]["post_fault"]
                rows.append({
                    "prefilter": pk, "sampling_hz": rate, "run": name,
                    "post_e1_max_deg": post["e1_max_abs_deg"], "post_e1_rms_deg": post["e1_rms_deg"],
                    "post_settling_s": post["settling_time_s"],
                    "tv_deg_s": elevator_tv_deg(r["t_s"], r["elevator_cmd_rad"]) / t_end_s,
                    "tv_no_spike_deg_s": elevator_tv_deg(r["t_s"], r["elevator_cmd_rad"], ex) / t_end_s,
                    "elevator_max_deg": r["metrics"]["elevator_max_abs_deg"],
                    "p_hat_max": float(np.nanmax(r["p_hat"])),
                })
    return rows


def main() -> None:  # pragma: no cover - a report, run by hand
    """python -m validation.continuous_reference: print the comparison table of docs/controller.md."""
    t0 = time.perf_counter()
    rows = comparison_table()
    print("| prefilter | sampling | run | post max|e1| deg | post RMS e1 deg | settling s | "
          "TV deg/s | TV w/o [20,20.1] s deg/s | max|de| deg | max p_hat |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['prefilter']} | {r['sampling_hz']:g} Hz | {r['run']} | "
              f"{r['post_e1_max_deg']:.3f} | {r['post_e1_rms_deg']:.4f} | "
              f"{r['post_settling_s']:.2f} | {r['tv_deg_s']:.3f} | {r['tv_no_spike_deg_s']:.3f} | "
              f"{r['elevator_max_deg']:.1f} | {r['p_hat_max']:.4f} |")
    print(f"({time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":  # pragma: no cover
    main()
