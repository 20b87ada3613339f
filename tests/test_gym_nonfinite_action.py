"""A non-finite action ends the episode with the termination penalty and a finite reward
(docs/rl.md, Reward): effort and variation of a NaN/inf command count as 0, and in the
batch environment one aircraft's NaN does not reach the others' rewards."""
from __future__ import annotations

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import ftcbed.gym  # noqa: E402,F401
from ftcbed.flight.reward import RewardTerms  # noqa: E402

SCENARIO = "scenarios/paper-calm.yaml"
WEIGHTS = {"tracking": 1.0, "effort": 0.5, "variation": 0.25, "termination": 100.0}


@pytest.mark.parametrize("env_id", ["ftcbed/Residual-v0", "ftcbed/Flight-v0"])
@pytest.mark.parametrize("bad", [np.nan])
def test_a_non_finite_action_costs_the_termination_penalty_only(env_id, bad):
    """(inf is clipped to the action space, as any out-of-range action: finite.)"""
    env = gymnasium.make(env_id, scenario=SCENARIO, plant="ideal", reward=WEIGHTS)
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape))
    a = np.zeros(env.action_space.shape)
    a[0] = bad
    _, reward, terminated, _, info = env.step(a)
    terms = info["reward_terms"]
    assert terminated and info["exit_status"] == "diverged"
    assert terms["effort"] == 0.0 and terms["variation"] == 0.0
    assert terms["termination"] == -100.0
    assert np.isfinite(terms["tracking"]) and terms["tracking"] <= 0.0
    assert reward == pytest.approx(sum(terms.values()), abs=0.0)
    assert np.isfinite(reward)


def test_one_aircraft_nan_does_not_poison_the_batch():
    n = 3
    venv = gymnasium.make_vec("ftcbed/IdealBatch-v0", num_envs=n, scenario=SCENARIO,
                              reward=WEIGHTS)
    venv.reset(seed=0)
    a0 = np.full((n, 1), 0.2)
    venv.step(a0)
    a = np.full((n, 1), 0.3)
    a[1, 0] = np.nan
    _, reward, terminated, _, info = venv.step(a)
    assert np.all(np.isfinite(reward))
    assert list(terminated) == [False, True, False]
    assert reward[1] <= -100.0
    # the others: the reward of the same step with every aircraft finite
    ref = gymnasium.make_vec("ftcbed/IdealBatch-v0", num_envs=n, scenario=SCENARIO,
                             reward=WEIGHTS)
    ref.reset(seed=0)
    ref.step(a0)
    _, ref_reward, _, _, _ = ref.step(np.full((n, 1), 0.3))
    assert reward[0] == ref_reward[0] and reward[2] == ref_reward[2]


def test_terms_arithmetic_on_arrays():
    """Effort -w_e |u|^2 dt and variation -w_v sum|u - u_prev| per row; 0 for a row whose
    action (or previous action, for the variation) is not finite."""
    t = RewardTerms(tracking=0.0, effort=2.0, variation=3.0, termination=10.0)
    u = np.array([[0.5], [np.nan], [-0.5]])
    prev = np.array([[0.0], [0.0], [np.inf]])
    p = t.terms(np.zeros(3), 0.0, u, prev, 10.0, np.array([False, True, False]))
    assert p["effort"].tolist() == [-2.0 * 0.25 / 10.0, 0.0, -2.0 * 0.25 / 10.0]
    assert p["variation"].tolist() == [-1.5, 0.0, 0.0]
    assert p["termination"].tolist() == [0.0, -10.0, 0.0]


def test_a_term_of_weight_zero_is_zero_in_the_tracking_terms_shape():
    """A zero weight skips the action's arithmetic (ftcbed.flight.reward): its term is 0
    for every action, even a non-finite one, with the shape of the tracking term (one
    environment: a scalar; a batch: (n,)), and the other terms are those with the weight
    set (the same arithmetic)."""
    u = np.array([[0.5], [np.nan], [-0.5]])
    prev = np.array([[0.0], [0.0], [np.inf]])
    gamma = np.array([0.01, -0.02, 0.0])
    term = np.array([False, True, False])
    full = RewardTerms(tracking=1.0, effort=2.0, variation=3.0).terms(
        gamma, 0.0, u, prev, 10.0, term)
    for zero in ("effort", "variation"):
        weights = {"tracking": 1.0, "effort": 2.0, "variation": 3.0, zero: 0.0}
        p = RewardTerms(**weights).terms(gamma, 0.0, u, prev, 10.0, term)
        assert p[zero].shape == (3,) and p[zero].tolist() == [0.0, 0.0, 0.0]
        other = ({"effort", "variation"} - {zero}).pop()
        for k in ("tracking", other, "termination"):
            assert p[k].tolist() == full[k].tolist(), k
    one = RewardTerms().terms(0.01, 0.0, np.array([np.inf]), np.zeros(1), 10.0, False)
    assert np.shape(one["effort"]) == () and float(one["effort"]) == 0.0
    assert float(one["variation"]) == 0.0


def test_zero_weight_terms_are_positive_zero_in_arrays_of_their_own():
    """Both action terms at weight 0: each is +0.0 (sign bit clear) in its own array, so that
    adding to one in place (a caller's running sum) leaves the other 0."""
    for gamma in (np.zeros(3), 0.01):
        p = RewardTerms(effort=0.0, variation=0.0).terms(
            gamma, 0.0, np.zeros((3, 1)) if np.ndim(gamma) else np.zeros(1),
            np.zeros((3, 1)) if np.ndim(gamma) else np.zeros(1), 10.0, False)
        assert not np.any(np.signbit(p["effort"])) and not np.any(np.signbit(p["variation"]))
        assert not np.shares_memory(p["effort"], p["variation"])
        p["effort"] += 1.0
        assert np.all(p["variation"] == 0.0) and np.all(p["effort"] == 1.0)
