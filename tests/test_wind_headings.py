"""Wind signs and projections at several headings, on both plants.

An aircraft trimmed at 25 m/s, level, flying at heading psi (0, 90, 180, 270 deg and an
oblique 30 deg) meets a steady wind that is, relative to ITS track, a 5 m/s headwind,
tailwind, crosswind from the right, or a 2 m/s updraft. The wind vector in NED is built
here from the heading (track unit vector t = (cos psi, sin psi, 0), right r =
(-sin psi, cos psi, 0), down = +z), not with any function of fdm/. What physics says:

    headwind  w = -5 t  airspeed 25 -> 30, alpha unchanged, more lift: gamma rises
    tailwind  w = +5 t  airspeed 25 -> 20, alpha unchanged, less lift: gamma falls
    crosswind w = -5 r  (air moving to the left): JSBSim (6 DoF) sideslips,
                        beta = +atan(5/25) (wind from the right), V_air = sqrt(25^2 + 5^2),
                        and weathervanes (turns right, into the wind);
                        the ideal model (longitudinal) sees nothing: its projection on the
                        track is 0
    updraft   w = (0, 0, -2)  V_air = sqrt(25^2 + 2^2), alpha + atan(2/25), gamma rises

and the response must not depend on the heading. Last: the vertical wind of the paper's
(56), omega_h (up positive), reaches JSBSim as a physical updraft (NED down = -omega_h).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from ftcbed.fdm.ideal import IdealPlant
from ftcbed.fdm.jsbsim.plant import JSBSimPlant
from ftcbed.fdm.plant import InitialCondition, WindSample
from ftcbed.fdm.wind import Paper56Config, Paper56Signal, WindConfig, build_wind_field, paper56_as_physical

HEADINGS_DEG = (0.0, 90.0, 180.0, 270.0, 30.0)
V0 = 25.0


def wind_ned(kind: str, psi: float) -> tuple[float, float, float]:
    t = (math.cos(psi), math.sin(psi))
    r = (-math.sin(psi), math.cos(psi))
    if kind == "headwind":
        return (-5.0 * t[0], -5.0 * t[1], 0.0)
    if kind == "tailwind":
        return (5.0 * t[0], 5.0 * t[1], 0.0)
    if kind == "crosswind":
        return (-5.0 * r[0], -5.0 * r[1], 0.0)
    if kind == "updraft":
        return (0.0, 0.0, -2.0)
    raise AssertionError(kind)


# expected (airspeed m/s, alpha change rad) right after the wind appears, per plant
EXPECT_IDEAL = {"headwind": (30.0, 0.0), "tailwind": (20.0, 0.0), "crosswind": (V0, 0.0),
                "updraft": (math.hypot(V0, 2.0), math.atan(2.0 / V0))}
EXPECT_JSBSIM = {"headwind": (30.0, 0.0), "tailwind": (20.0, 0.0),
                 "crosswind": (math.hypot(V0, 5.0), 0.0),
                 "updraft": (math.hypot(V0, 2.0), math.atan(2.0 / V0))}
# sign of the flight-path change over the next 0.3 s (+1 climbs, -1 descends, 0 none)
GAMMA_SIGN = {"headwind": 1, "tailwind": -1, "crosswind": 0, "updraft": 1}
KINDS = tuple(EXPECT_IDEAL)


def _fly(plant, psi, wind, seconds):
    """Reset trimmed at heading psi, then the trim command in `wind` for `seconds`.
    Returns (observation at reset, after the first step, at the end)."""
    o0 = plant.reset(InitialCondition(airspeed_mps=V0, heading_rad=psi), 0)
    tc = plant.trim_command()
    w = WindSample(wind_ned_mps=wind)
    o1 = plant.step(tc, w)
    n = int(round(seconds / plant.dt_s))
    for _ in range(n - 2):
        plant.advance(tc, w)
    return o0, o1, plant.step(tc, w)


def _all_runs(plant):
    """Every (heading, wind kind) flight of 0.3 s, and the calm one per heading."""
    out = {}
    for h in HEADINGS_DEG:
        psi = math.radians(h)
        out[(h, "calm")] = _fly(plant, psi, (0.0, 0.0, 0.0), 0.3)
        for k in KINDS:
            out[(h, k)] = _fly(plant, psi, wind_ned(k, psi), 0.3)
    return out


@pytest.fixture(scope="module")
def ideal_runs():
    return _all_runs(IdealPlant(sim_rate_hz=1000.0))


@pytest.fixture(scope="module")
def jsbsim_runs():
    return _all_runs(JSBSimPlant(sim_rate_hz=120.0))


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("heading", HEADINGS_DEG)
def test_ideal_plant_wind_at_heading(ideal_runs, heading, kind):
    """Ideal plant, first 1 ms step: airspeed and alpha as physics says (tolerances 1e-3
    m/s and 5e-4 rad: the state moves over the step, gamma' ~ 0.17 rad/s; measured <=
    3.1e-4 m/s and 1.75e-4 rad), the recorded wind is the one applied (exact), and over
    0.3 s gamma moves the right way by more than 1 deg (measured +2.20 deg headwind, -1.94
    tailwind, +1.68 updraft) or, for the crosswind, stays the calm flight's (measured
    identical; 1e-12 rad)."""
    o0, o1, o_end = ideal_runs[(heading, kind)]
    calm_end = ideal_runs[(heading, "calm")][2]
    v_exp, da_exp = EXPECT_IDEAL[kind]
    assert o1.airspeed_mps == pytest.approx(v_exp, abs=1e-3)
    assert o1.alpha_rad - o0.alpha_rad == pytest.approx(da_exp, abs=5e-4)
    assert o1.wind_ned_mps == wind_ned(kind, math.radians(heading))
    dg = o_end.gamma_rad - calm_end.gamma_rad
    if GAMMA_SIGN[kind] == 0:
        assert abs(dg) < 1e-12
        assert abs(o_end.airspeed_mps - calm_end.airspeed_mps) < 1e-9
    else:
        assert GAMMA_SIGN[kind] * dg > math.radians(1.0)
    # the position follows the heading (north/east along the track)
    psi = math.radians(heading)
    dist = math.hypot(o_end.north_m, o_end.east_m)
    assert dist > 5.0
    assert o_end.north_m == pytest.approx(math.cos(psi) * dist, abs=1e-9)
    assert o_end.east_m == pytest.approx(math.sin(psi) * dist, abs=1e-9)


@pytest.mark.parametrize("kind", KINDS)
def test_ideal_plant_response_independent_of_heading(ideal_runs, kind):
    """The same wind relative to the track gives the same flight at every heading: gamma,
    alpha, q, airspeed after 0.3 s agree with heading 0 to 1e-12 (measured identical: the
    along-track projection of these winds rounds to the same double)."""
    ref = ideal_runs[(0.0, kind)][2]
    for h in HEADINGS_DEG[1:]:
        o = ideal_runs[(h, kind)][2]
        for k in ("gamma_rad", "alpha_rad", "q_rad_s", "airspeed_mps", "altitude_m"):
            assert getattr(o, k) == pytest.approx(getattr(ref, k), abs=1e-12), (h, k)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("heading", HEADINGS_DEG)
def test_jsbsim_wind_at_heading(jsbsim_runs, heading, kind):
    """JSBSim, first 1/120 s step (the observation after run() holds the new wind with the
    state barely moved): airspeed and alpha as physics says (tolerances 1e-4 m/s and 1e-6
    rad; measured <= 4.6e-6 m/s and 1.9e-8 rad), the crosswind's sideslip +atan(5/25) =
    11.3099 deg (0.01 deg; measured 11.3100; 0 for the others, 0.01 deg). Over 0.3 s gamma
    moves as on the ideal plant (measured +2.15 headwind, -1.89 tailwind, +1.78 updraft
    deg: asserted > 1 deg; crosswind +0.25: asserted < 0.5), and the crosswind turns the
    nose into the wind (weathervane, Cn_beta > 0: heading +11.5 deg, asserted > 2 deg;
    the others hold the heading within 0.1 deg)."""
    o0, o1, o_end = jsbsim_runs[(heading, kind)]
    calm_end = jsbsim_runs[(heading, "calm")][2]
    v_exp, da_exp = EXPECT_JSBSIM[kind]
    assert o1.airspeed_mps == pytest.approx(v_exp, abs=1e-4)
    assert o1.alpha_rad - o0.alpha_rad == pytest.approx(da_exp, abs=1e-6)
    assert o1.wind_ned_mps == pytest.approx(wind_ned(kind, math.radians(heading)), abs=1e-9)
    beta_exp = math.atan(5.0 / V0) if kind == "crosswind" else 0.0
    assert o1.beta_rad == pytest.approx(beta_exp, abs=math.radians(0.01))
    dg = o_end.gamma_rad - calm_end.gamma_rad
    if GAMMA_SIGN[kind] == 0:
        assert abs(dg) < math.radians(0.5)
    else:
        assert GAMMA_SIGN[kind] * dg > math.radians(1.0)
    dpsi = math.degrees(math.remainder(o_end.psi_rad - math.radians(heading), 2 * math.pi))
    if kind == "crosswind":
        assert dpsi > 2.0
    else:
        assert abs(dpsi) < 0.1


@pytest.mark.parametrize("kind", KINDS)
def test_jsbsim_response_independent_of_heading(jsbsim_runs, kind):
    """JSBSim: the same track-relative wind gives nearly the same flight at every heading
    (Earth rotation and the lateral hold differ slightly): gamma, alpha, airspeed after
    0.3 s agree with heading 0 to 0.01 deg and 1e-3 m/s (measured <= 5.4e-4 deg in gamma,
    3.2e-3 deg in alpha, 5e-5 m/s; alpha gets 0.02 deg)."""
    ref = jsbsim_runs[(0.0, kind)][2]
    for h in HEADINGS_DEG[1:]:
        o = jsbsim_runs[(h, kind)][2]
        assert o.gamma_rad == pytest.approx(ref.gamma_rad, abs=math.radians(0.01)), h
        assert o.alpha_rad == pytest.approx(ref.alpha_rad, abs=math.radians(0.02)), h
        assert o.airspeed_mps == pytest.approx(ref.airspeed_mps, abs=1e-3), h


# ------------------------------------------------------------------ the paper's (56) on JSBSim

def _paper56_offsets(x_mps, h_mps):
    cfg = WindConfig(model="paper56", paper56=Paper56Config(
        horizontal=Paper56Signal(offset_mps=x_mps), vertical=Paper56Signal(offset_mps=h_mps)))
    return build_wind_field(cfg, seed=1, duration_s=2.0, airspeed_mps=V0, altitude_m=1000.0)


@pytest.mark.parametrize("heading", HEADINGS_DEG)
def test_paper56_vertical_wind_is_an_updraft_for_jsbsim(heading):
    """omega_x = +2 m/s (tailwind along the track) and omega_h = +1.5 m/s (updraft, up
    positive, as the paper's (56) defines them): paper56_as_physical gives the NED wind
    (2 cos psi, 2 sin psi, -1.5) exactly (1e-12), and JSBSim flying it sees its alpha rise
    by atan(1.5/23) = 3.73 deg and its airspeed drop to sqrt(23^2 + 1.5^2) = 23.05 m/s on
    the first step (tolerances 1e-6 rad, 1e-4 m/s as above). With the sign of the vertical
    wind flipped (mutant M3) alpha would fall by the same amount."""
    psi = math.radians(heading)
    field = _paper56_offsets(2.0, 1.5)
    phys = paper56_as_physical(field, duration_s=2.0, heading_rad=psi)
    s = phys.series(np.array([0.0, 0.5, 1.0]))["wind_ned_mps"]
    np.testing.assert_allclose(s, np.tile([2.0 * math.cos(psi), 2.0 * math.sin(psi), -1.5],
                                          (3, 1)), atol=1e-12, rtol=0)
    plant = JSBSimPlant(sim_rate_hz=120.0)
    o0 = plant.reset(InitialCondition(airspeed_mps=V0, heading_rad=psi), 0)
    o1 = plant.step(plant.trim_command(), phys.sample(0.0))
    assert o1.alpha_rad - o0.alpha_rad == pytest.approx(math.atan(1.5 / 23.0), abs=1e-6)
    assert o1.airspeed_mps == pytest.approx(math.hypot(23.0, 1.5), abs=1e-4)


def test_paper56_updraft_and_its_additive_terms_agree_in_sign():
    """The ideal model takes (56) as additive terms, JSBSim as the physical wind: both must
    push the same way. A rising updraft omega_h = 1.5 sin(2 pi 0.2 t) gives the ideal
    model dgamma = omega_h' > 0 at t = 0 and JSBSim an updraft (NED down < 0) at t = 1 s
    when omega_h > 0; their product of signs is positive."""
    from ftcbed.fdm.wind import SineTerm
    cfg = WindConfig(model="paper56", paper56=Paper56Config(
        vertical=Paper56Signal(sines=(SineTerm(1.5, 0.2),))))
    f = build_wind_field(cfg, seed=1, duration_s=3.0, airspeed_mps=V0, altitude_m=1000.0)
    assert f.sample(0.0).paper_delta[0] == pytest.approx(1.5 * 2 * math.pi * 0.2, rel=1e-12)
    wd = paper56_as_physical(f, duration_s=3.0).sample(1.0).wind_ned_mps[2]
    assert wd == pytest.approx(-1.5 * math.sin(2 * math.pi * 0.2), rel=1e-6)
    assert wd < 0.0


def test_paper56_as_physical_defaults_to_a_northbound_track():
    """Without heading_rad the track is north (heading 0, as InitialCondition's default):
    a tailwind omega_x = +2 m/s is +2 m/s north, 0 east (1e-12)."""
    s = paper56_as_physical(_paper56_offsets(2.0, 0.0), duration_s=2.0).sample(0.5)
    assert s.wind_ned_mps == pytest.approx((2.0, 0.0, 0.0), abs=1e-12)
