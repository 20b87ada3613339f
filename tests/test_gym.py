"""ftcbed.gym: the Gymnasium environments fly the flight `simulate` flies (one stepper),
pass Gymnasium's checker on both plants, are reproducible bit for bit (processes, vector
envs, pickling) and draw their faults from a fault-suite distribution."""
from __future__ import annotations

import hashlib
import math
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import ftcbed.gym  # noqa: E402,F401  (registers the environments)
from ftcbed.flight.fly import scenario_of  # noqa: E402
from ftcbed.gym.env import FlightEnv  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PAPER = str(ROOT / "scenarios" / "paper-calm.yaml")
# 3 s of the paper's flight with its step at 1 s and no faults of its own (the
# distributions below give them)
SHORT = scenario_of(PAPER, {"duration_s": 3.0, "faults": [], "reference.segments": [
    {"kind": "step", "start_s": 1.0, "value_deg": 3.0}]}, None)
SUITE = {"onset_s": [0.5, 1.5], "kinds": [
    {"kind": "effectiveness", "magnitude": [0.3, 0.6]},
    {"kind": "bias", "magnitude": [0.02, 0.05], "signed": True}]}


def _episode(env, seed, n=None, action=None):
    """The observations and rewards of one episode (n steps at most) as one array."""
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rng = np.random.default_rng(seed)
    k = 0
    while n is None or k < n:
        a = rng.uniform(-0.3, 0.3, env.action_space.shape) if action is None else action
        obs, r, te, tr, _ = env.step(a)
        out.append(np.append(obs, r))
        k += 1
        if te or tr:
            break
    return np.concatenate(out)


@pytest.mark.parametrize("plant", ["ideal", "jsbsim"])
def test_check_env_passes_on_both_plants(plant):
    from gymnasium.utils.env_checker import check_env
    for mode in ("direct", "residual"):
        env = gymnasium.make(f"ftcbed/{'Flight' if mode == 'direct' else 'Residual'}-v0",
                             scenario=SHORT, plant=plant, faults=SUITE,
                             channels=("elevator", "throttle"))
        check_env(env.unwrapped, skip_render_check=True)
        assert env.unwrapped.mode == mode


@pytest.mark.parametrize("plant", ["ideal", "jsbsim"])
def test_residual_zero_action_is_the_scenarios_flight(plant):
    """One flight, two drivers: the base law plus a zero residual, stepped by the env,
    records what `simulate` records, bit for bit (every row and column but the last row's
    command and controller columns, which hold the last command: the env ends there)."""
    import ftcbed
    env = FlightEnv(PAPER, plant, mode="residual", duration_s=21.0)
    env.reset(seed=0)
    env.episode_scenario = lambda s: env.scenario   # the scenario's own seed and faults
    env._start(0)
    n = 0
    while True:
        _, _, te, tr, info = env.step(np.zeros(1))
        n += 1
        if te or tr:
            break
    assert tr and not te and info["exit_status"] == "completed" and n == 2100
    mine = env.flight_record()
    ref = ftcbed.fly(PAPER, plant=plant, set={"duration_s": 21.0})
    assert mine.n_rows == ref.n_rows == 2101
    held = {"elevator_cmd_rad", "throttle_cmd", "gamma_ref_rad", "x2d_rad", "x3d_rad_s",
            "d_hat", "p_hat", "z", "y", "gamma_ref_dot_rad_s"}
    for name in ref:
        a, b = np.asarray(mine[name]), np.asarray(ref[name])
        if name in held:
            a, b = a[:-1], b[:-1]
        assert a.tobytes() == b.tobytes(), name
    assert mine.meta.exit_status == "completed"


def test_reward_terms_are_the_documented_ones():
    env = FlightEnv(PAPER, "ideal", mode="direct", duration_s=21.0,
                    reward={"tracking": 2.0, "effort": 0.5, "variation": 0.25})
    env.reset(seed=4)
    a0, a1 = np.array([0.2]), np.array([-0.1])
    env.step(a0)
    _, r, _, _, info = env.step(a1)
    t = info["reward_terms"]
    obs = env.tick.obs
    e = (obs.gamma_rad - env.tick.ref.gamma_cmd_rad) / math.radians(1.0)
    assert t["tracking"] == pytest.approx(-2.0 * e * e * 0.01, rel=1e-12)
    assert t["effort"] == pytest.approx(-0.5 * 0.01 * 0.01, rel=1e-12)
    assert t["variation"] == pytest.approx(-0.25 * 0.3, rel=1e-12)
    assert t["termination"] == 0.0 and r == pytest.approx(sum(t.values()), rel=1e-15)
    with pytest.raises(ValueError, match="reward.trackin"):
        FlightEnv(PAPER, "ideal", reward={"trackin": 1.0})


def test_direct_action_maps_onto_the_surface_travel():
    env = FlightEnv(PAPER, "ideal", mode="direct", channels=("elevator", "throttle"),
                    duration_s=21.0)
    env.reset(seed=0)
    af = env.flight.plant.af
    env.step(np.array([1.0, -1.0]))
    row = env.flight_record()
    assert row["elevator_cmd_rad"][0] == af.elevator_max_rad and row["throttle_cmd"][0] == 0.0
    env.step(np.array([-1.0, 1.0]))
    row = env.flight_record()
    assert row["elevator_cmd_rad"][1] == af.elevator_min_rad and row["throttle_cmd"][1] == 1.0


def test_reset_draws_faults_from_the_distribution():
    env = FlightEnv(SHORT, "ideal", mode="residual", faults=SUITE)
    seen = set()
    for seed in range(12):
        _, info = env.reset(seed=seed)
        _, info2 = env.reset(seed=seed)
        assert info["fault_events"] == info2["fault_events"]
        (ev,) = info["fault_events"]
        assert 0.5 <= ev["start_s"] <= 1.5 and ev["target"] == "elevator"
        lo, hi = (0.3, 0.6) if ev["kind"] == "effectiveness" else (0.02, 0.05)
        assert lo <= abs(ev["magnitude"]) <= hi
        seen.add((ev["kind"], ev["magnitude"] > 0))
        assert info["episode_seed"] == env.episode_scenario(info["episode_seed"]).seed
    assert len(seen) >= 3                       # both kinds, both signs of the bias
    # the fault state is in info, in force from the onset on
    env.reset(seed=0)
    ev = env.flight.faults.events[0]
    while env.tick.t < ev.start_s + 0.02:
        _, _, _, _, info = env.step(np.zeros(1))
    f, want = info["fault"], env.flight.faults.state_at(env.tick.t)
    assert f == {k: getattr(want, k) for k in f}
    if ev.kind == "effectiveness":
        assert f["elevator_effectiveness"] == pytest.approx(ev.magnitude, abs=1e-12) != 1.0
    else:
        assert f["elevator_bias_rad"] == ev.magnitude
    with pytest.raises(ValueError, match="onset"):
        FlightEnv(SHORT, "ideal", faults={"onset_s": [1, 5]})
    from ftcbed.scenario.config import ConfigError
    with pytest.raises(ConfigError, match="faults.onset"):
        FlightEnv(SHORT, "ideal", faults={"onset": [1, 2]})


_CHILD = """
import hashlib, sys, numpy as np
sys.path.insert(0, {root!r})
from tests.test_gym import SHORT, SUITE, _episode
from ftcbed.gym.env import FlightEnv
env = FlightEnv(SHORT, {plant!r}, mode="residual", faults=SUITE)
print(hashlib.sha256(_episode(env, 7).tobytes()).hexdigest())
"""


@pytest.mark.slow
@pytest.mark.parametrize("plant", ["ideal", "jsbsim"])
def test_same_seed_same_trajectory_across_processes_and_vector_envs(plant):
    kw = dict(scenario=SHORT, plant=plant, mode="residual", faults=SUITE)
    here = hashlib.sha256(_episode(FlightEnv(**kw), 7).tobytes()).hexdigest()
    out = subprocess.run([sys.executable, "-c", _CHILD.format(root=str(ROOT), plant=plant)],
                         capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == here
    # vector envs: each sub-env with its own seed equals that env flown alone
    seeds = [3, 11]
    alone = [_episode(FlightEnv(**kw), s, n=40, action=np.full(1, 0.1)) for s in seeds]
    for vec_cls in (gymnasium.vector.SyncVectorEnv, gymnasium.vector.AsyncVectorEnv):
        venv = vec_cls([lambda: FlightEnv(**kw)] * 2)
        obs, _ = venv.reset(seed=seeds)
        rows = [[obs[i]] for i in range(2)]
        for _ in range(40):
            obs, r, _, _, _ = venv.step(np.full((2, 1), 0.1))
            for i in range(2):
                rows[i].append(np.append(obs[i], r[i]))
        venv.close()
        for i in range(2):
            assert np.concatenate(rows[i]).tobytes() == alone[i].tobytes(), (vec_cls, i)


@pytest.mark.parametrize("plant", ["ideal", "jsbsim"])
def test_pickles_between_and_in_the_middle_of_episodes(plant):
    kw = dict(scenario=SHORT, plant=plant, mode="residual", faults=SUITE)
    env = FlightEnv(**kw)
    env2 = pickle.loads(pickle.dumps(env))                      # before any episode
    assert _episode(env, 5).tobytes() == _episode(env2, 5).tobytes()
    env.reset(seed=9)
    acts = [np.array([0.05 * (i % 7) - 0.1]) for i in range(120)]
    for a in acts[:60]:
        env.step(a)
    mid = pickle.loads(pickle.dumps(env))                       # in the middle
    assert mid.tick.t == env.tick.t
    tail = [np.concatenate([env.step(a)[0] for a in acts[60:]])]
    tail.append(np.concatenate([mid.step(a)[0] for a in acts[60:]]))
    assert tail[0].tobytes() == tail[1].tobytes()
    # the next reset without a seed continues the same generator in both
    assert env.reset()[1]["episode_seed"] == mid.reset()[1]["episode_seed"]


def test_jsbsim_instances_in_one_process_do_not_interfere():
    kw = dict(scenario=SHORT, plant="jsbsim", mode="residual", faults=SUITE)
    alone = [_episode(FlightEnv(**kw), s) for s in (1, 2)]
    a, b = FlightEnv(**kw), FlightEnv(**kw)
    rows = [[a.reset(seed=1)[0]], [b.reset(seed=2)[0]]]
    rng = [np.random.default_rng(1), np.random.default_rng(2)]
    done = [False, False]
    while not all(done):
        for i, env in enumerate((a, b)):          # interleaved step by step
            if done[i]:
                continue
            obs, r, te, tr, _ = env.step(rng[i].uniform(-0.3, 0.3, (1,)))
            rows[i].append(np.append(obs, r))
            done[i] = te or tr
    for i in range(2):
        assert np.concatenate(rows[i]).tobytes() == alone[i].tobytes()


def test_with_sensors_the_observation_is_what_the_controller_measures():
    """sensor-gyro-bias: the agent's q_rad_s is the measured pitch rate (the record's
    meas_q_rad_s, biased after the fault), not the truth; the envelope reads the truth."""
    sc = scenario_of(str(ROOT / "scenarios" / "sensor-gyro-bias.yaml"),
                     {"duration_s": 12.0, "faults": [], "reference.segments": []}, None)
    env = FlightEnv(sc, "ideal", mode="residual", observation=("q_rad_s", "gamma_rad"))
    obs, _ = env.reset(seed=0)
    seen = [obs]
    for _ in range(1150):
        obs, _, te, tr, _ = env.step(np.zeros(1))
        seen.append(obs)
        assert not te
    rec = env.flight_record()
    seen = np.array(seen[:rec.n_rows])
    assert seen[:, 0].tobytes() == rec["meas_q_rad_s"][:len(seen)].tobytes()
    assert np.abs(seen[:, 0] - rec["q_rad_s"][:len(seen)]).max() > 1e-3


def test_fault_state_is_observed_only_when_asked():
    env = FlightEnv(SHORT, "ideal", mode="residual", faults=SUITE)
    assert not any(n.startswith("fault_") for n in env.observation_names)
    names = env.observation_names + ("fault_elevator_effectiveness", "fault_elevator_bias_rad")
    env = FlightEnv(SHORT, "ideal", mode="residual", faults=SUITE, observation=names)
    obs, info = env.reset(seed=2)
    while env.tick.t < 1.6:                   # past every onset of SUITE
        obs, _, _, _, info = env.step(np.zeros(1))
    assert obs[-2] == info["fault"]["elevator_effectiveness"]
    assert obs[-1] == info["fault"]["elevator_bias_rad"]
    assert (obs[-2], obs[-1]) != (1.0, 0.0)
    with pytest.raises(ValueError, match="observation: 'd_hat'"):
        FlightEnv(SHORT, "ideal", observation=("d_hat",))


def test_minimal_info_holds_the_time_and_the_end_only():
    """info="minimal" (what a vector env aggregates cheaply): {t_s} per step, exit_status
    at the end; the episode itself (observations, rewards) is info="full"'s bit for bit."""
    full = FlightEnv(SHORT, "ideal", mode="residual", faults=SUITE)
    lean = FlightEnv(SHORT, "ideal", mode="residual", faults=SUITE, info="minimal")
    assert _episode(full, 3).tobytes() == _episode(lean, 3).tobytes()
    _, info = lean.reset(seed=3)
    assert info == {"t_s": 0.0}
    _, _, _, _, info = lean.step(np.zeros(1))
    assert info == {"t_s": 0.01}
    while True:
        _, _, te, tr, info = lean.step(np.zeros(1))
        if te or tr:
            break
    assert info == {"t_s": SHORT.duration_s, "exit_status": "completed"}
    with pytest.raises(ValueError, match="info: unknown 'some'"):
        FlightEnv(SHORT, "ideal", info="some")


def test_lateral_and_engine_channels_where_the_plant_takes_them():
    """channels="all" on the JSBSim plant's native Aerosonde: elevator, throttle, aileron,
    rudder (one engine). Direct mode maps +1 onto the surface's travel; +aileron rolls
    right (phi grows), +rudder yaws left (r < 0): the sign convention of Command. The ideal
    model stays longitudinal; engine[i] must name every engine of the aircraft."""
    from gymnasium.utils.env_checker import check_env
    sc = scenario_of(PAPER, {"duration_s": 2.0, "faults": [], "reference.segments": []}, None)
    env = FlightEnv(sc, "jsbsim", mode="direct", channels="all")
    assert env.channels == ("elevator", "throttle", "aileron", "rudder")
    assert env.action_space.shape == (4,)
    check_env(env, skip_render_check=True)
    env.reset(seed=0)
    lo, hi = env.flight.plant.lateral_limits_rad["aileron"]
    assert hi == pytest.approx(math.radians(25.0), rel=1e-12) and lo == -hi
    for _ in range(30):
        env.step(np.array([0.0, 0.0, 0.5, 0.0]))
    rec = env.flight_record()
    assert (rec["aileron_cmd_rad"][:30] == 0.5 * hi).all()
    assert rec["phi_rad"][29] > math.radians(5.0) and np.all(np.diff(rec["phi_rad"][5:30]) > 0)
    env.reset(seed=0)
    for _ in range(30):
        env.step(np.array([0.0, 0.0, 0.0, 1.0]))
    rec = env.flight_record()
    assert (rec["rudder_cmd_rad"][:30] == hi).all() and rec["r_rad_s"][29] < -0.05
    with pytest.raises(ValueError, match="the ideal plant takes no aileron command"):
        FlightEnv(sc, "ideal", channels=("elevator", "aileron"))
    with pytest.raises(ValueError, match=r"'engine\[1\]'"):
        FlightEnv(sc, "jsbsim", channels=("elevator", "engine[1]"))
    with pytest.raises(ValueError, match="without 'throttle'"):
        FlightEnv(sc, "jsbsim", channels=("elevator", "throttle", "engine[0]"))
    # one engine: engine[0]'s residual is the throttle's, command for command
    runs = []
    for ch in (("elevator", "throttle"), ("elevator", "engine[0]")):
        e = FlightEnv(sc, "jsbsim", mode="residual", channels=ch)
        e.reset(seed=1)
        for a in (0.4, -0.2, 0.1):
            e.step(np.array([0.1, a]))
        runs.append(e.flight_record()["throttle_cmd"][:3])
    assert runs[0].tobytes() == runs[1].tobytes()


def test_the_reward_is_chosen_in_the_scenario_or_by_keyword(tmp_path):
    """A scenario's `reward:` section sets the weights (strict: an unknown key or a bad
    weight is an error naming its file:line); the `reward=` keyword replaces it; a
    scenario without the section hashes as before it existed."""
    from ftcbed.flight.reward import RewardTerms
    from ftcbed.scenario.config import ConfigError
    from ftcbed.scenario.schema import load_scenario
    base = Path(PAPER).read_text()
    f = tmp_path / "rw.yaml"
    f.write_text(base + "reward:\n  tracking: 2.0\n  effort: 0.5\n")
    sc = load_scenario(f)
    assert sc.reward == RewardTerms(tracking=2.0, effort=0.5)
    assert FlightEnv(sc, "ideal").terms == sc.reward
    assert FlightEnv(sc, "ideal", reward={"tracking": 3.0}).terms == RewardTerms(tracking=3.0)
    assert "reward" not in load_scenario(PAPER).to_dict()
    line = base.count("\n") + 3
    f.write_text(base + "reward:\n  tracking: 2.0\n  effortt: 0.5\n")
    with pytest.raises(ConfigError, match=rf"rw.yaml:{line}: reward.effortt: unknown key"):
        load_scenario(f)
    f.write_text(base + "reward:\n  tracking: 2.0\n  effort: -0.5\n")
    with pytest.raises(ConfigError, match=rf"rw.yaml:{line}: reward.effort: a finite weight"):
        load_scenario(f)
