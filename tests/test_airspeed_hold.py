"""The airspeed hold (controller/airspeed_hold.py, kernel hold_update/hold_step) against its
stated law, tick by tick: throttle = I + kp e, I' = ki e (forward Euler), e = V_cmd - V,
the output clipped to [0, 1]; I starts at the observed throttle; clamping anti-windup: I is
held while the unclipped output is at or beyond a limit AND the error pushes further into
it, and integrates as soon as the error points back. Exact to 1e-15 (a few operations)."""
from __future__ import annotations

import pytest

from ftcbed.controller.airspeed_hold import AirspeedHold, AirspeedHoldGains

KP, KI, DT = 0.08, 0.04, 0.01


def _law(i: float, e: float) -> tuple[float, float]:
    """One tick of the stated law from integrator i: (new i, throttle)."""
    raw = i + KP * e
    if not ((raw >= 1.0 and e > 0.0) or (raw <= 0.0 and e < 0.0)):
        i += KI * e * DT
    return i, min(max(i + KP * e, 0.0), 1.0)


def _fly(throttle0: float, errors) -> list[float]:
    h = AirspeedHold(AirspeedHoldGains(KP, KI))
    return [h.update(25.0 + e, 25.0, throttle0, DT) for e in errors]


def test_unsaturated_pi_from_the_trim_throttle():
    """From 0.4, errors +-2 m/s: I + kp e with I integrating ki e dt from 0.4."""
    errors = [2.0] * 30 + [-2.0] * 30 + [0.5] * 10
    got = _fly(0.4, errors)
    i = 0.4
    for e, thr in zip(errors, got):
        i, want = _law(i, e)
        assert thr == pytest.approx(want, abs=1e-15)
    assert got[0] == pytest.approx(0.4 + KI * 2.0 * DT + KP * 2.0, abs=1e-15)


@pytest.mark.parametrize("e", [0.5, 3.0, 20.0])
def test_held_at_full_throttle_while_the_error_asks_for_more(e):
    """At I = 0.99 an error of 0.5, 3 or 20 m/s puts the raw output over 1: throttle 1 and
    I frozen at 0.99 for as long as the error lasts (a small error too); when the error
    turns negative the output leaves the limit at once, I - ... integrating from 0.99."""
    got = _fly(0.99, [e] * 200 + [-1.0])
    assert got[:200] == [1.0] * 200
    i_frozen = 0.99            # 0.99 + kp e >= 1 for every e here: never integrated
    assert got[200] == pytest.approx(i_frozen + KI * -1.0 * DT + KP * -1.0, abs=1e-15)


@pytest.mark.parametrize("e", [-0.5, -3.0])
def test_held_at_idle_while_the_error_asks_for_less(e):
    got = _fly(0.01, [e] * 200 + [1.0])
    assert got[:200] == [0.0] * 200
    assert got[200] == pytest.approx(0.01 + KI * 1.0 * DT + KP * 1.0, abs=1e-15)


def test_leaving_a_limit_integrates_and_clips():
    """Raw output over 1 with a negative error (coming back): I integrates; the output is
    clipped at 1 until raw falls below it; the same at 0."""
    errors = [-0.1] * 5
    i, want = 1.5, []
    for e in errors:
        i, thr = _law(i, e)
        want.append(thr)
    assert _fly(1.5, errors) == pytest.approx(want, abs=1e-15)
    assert want == [1.0] * 5
    assert _fly(-0.5, [0.1] * 3) == [0.0] * 3


def test_gains_are_checked():
    for bad in ((-0.1, KI), (KP, -0.1)):
        with pytest.raises(ValueError, match="gains must be >= 0"):
            AirspeedHoldGains(*bad)


@pytest.mark.parametrize("i0, e_at, e_back", [(0.92, 1.0, -1.0), (0.08, -1.0, 1.0)],
                         ids=["at_full", "at_idle"])
def test_an_output_exactly_at_a_limit_holds_the_integrator(i0, e_at, e_back):
    """The raw output exactly at a limit (0.92 + 0.08 x 1 = 1 and 0.08 - 0.08 x 1 = 0, both
    exact in binary) with the error pushing into it: "at or beyond" holds I; the first tick
    with the error reversed shows I (to 1e-15)."""
    errors = [e_at] * 10 + [e_back]
    assert i0 + KP * e_at in (0.0, 1.0)
    i, want = i0, []
    for e in errors:
        i, thr = _law(i, e)
        want.append(thr)
    assert _fly(i0, errors) == pytest.approx(want, abs=1e-15)
    assert want[-1] == pytest.approx(i0 + KI * e_back * DT + KP * e_back, abs=1e-15)


def test_a_positive_error_below_idle_integrates_back_up():
    """I = -0.05 (raw below 0) and e = +0.5 m/s: the error points back, so I integrates
    (ki e dt = 2e-4 a tick) and the throttle leaves 0 once I + kp e > 0 (after 50 ticks)."""
    errors = [0.5] * 80
    i, want = -0.05, []
    for e in errors:
        i, thr = _law(i, e)
        want.append(thr)
    got = _fly(-0.05, errors)
    assert got == pytest.approx(want, abs=1e-15)
    assert got[40] == 0.0 and got[-1] > 0.005


def test_zero_gains_are_allowed_and_the_defaults_are_the_documented_ones():
    """kp >= 0 and ki >= 0 (0: a P-only or I-only hold); the defaults are docs/controller.md's
    ("kp = 0.08 1/(m/s), ki = 0.04 1/(m s)")."""
    import re
    from pathlib import Path
    AirspeedHoldGains(KP, 0.0)
    AirspeedHoldGains(0.0, KI)
    text = (Path(__file__).resolve().parents[1] / "docs" / "controller.md").read_text()
    kp, ki = re.search(r"kp = ([0-9.]+) 1/\(m/s\),\s*ki = ([0-9.]+) 1/\(m s\)", text).groups()
    assert AirspeedHoldGains() == AirspeedHoldGains(float(kp), float(ki))
