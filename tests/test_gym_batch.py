"""The batched ideal model (ftcbed.flight.batch, ftcbed/IdealBatch-v0): every aircraft of a
batch is bit for bit the same case flown alone, by `simulate` (zero residual) and by
Residual-v0 on the ideal plant (any residual), with its own seed, Dryden turbulence and
faults."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import ftcbed  # noqa: E402
import ftcbed.gym  # noqa: E402,F401
from ftcbed.flight.fly import scenario_of  # noqa: E402
from ftcbed.gym.env import FlightEnv  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
FAULTS = {"onset_s": [0.5, 3.0], "kinds": [
    {"kind": "effectiveness", "magnitude": [0.3, 0.6]},
    {"kind": "bias", "magnitude": [0.02, 0.05], "signed": True},
    {"kind": "stuck"}]}


def _scenario(sim_rate_hz):
    """light-turbulence (5 m/s steady wind, light Dryden turbulence, a gust) on the ideal
    model, 4 s, the step at 1 s."""
    return scenario_of(str(ROOT / "scenarios" / "light-turbulence.yaml"), {
        "duration_s": 4.0, "sim_rate_hz": sim_rate_hz, "plant.name": "ideal", "faults": [],
        "wind.gusts": [{"start_s": 2.0, "amplitude_mps": -3.0, "axis": "w", "duration_s": 1.0}],
        "reference.segments": [{"kind": "step", "start_s": 1.0, "value_deg": 3.0}]}, None)


@pytest.mark.parametrize("sim_rate_hz", [100.0, 1000.0])
def test_each_aircraft_of_the_batch_is_its_case_flown_alone(sim_rate_hz):
    sc = _scenario(sim_rate_hz)
    n, seeds = 3, [5, 6, 7]
    venv = gymnasium.make_vec("ftcbed/IdealBatch-v0", num_envs=n, scenario=sc, faults=FAULTS,
                              threads=2 if sim_rate_hz == 100.0 else 1)
    obs, info = venv.reset(seed=seeds)
    rng = np.random.default_rng(0)
    steps = int(sc.duration_s * sc.control_rate_hz) + 3       # into the second episode
    acts = rng.uniform(-0.5, 0.5, (steps, n, 1))
    got = [[obs[i]] for i in range(n)]
    ends = [None] * n
    for s in range(steps):
        obs, r, te, tr, inf = venv.step(acts[s])
        for i in range(n):
            got[i].append(np.append(obs[i], [r[i], te[i], tr[i]]))
            if (te[i] or tr[i]) and ends[i] is None:
                ends[i] = s
    for i in range(n):
        env = FlightEnv(sc, "ideal", mode="residual", faults=FAULTS)
        o, _ = env.reset(seed=seeds[i])
        want = [o]
        for s in range(steps):
            if s == ends[i] + 1:             # the batch's autoreset: the next episode
                o, _ = env.reset()
                want.append(np.append(o, [0.0, False, False]))
                continue
            o, r, te, tr, _ = env.step(acts[s, i])
            want.append(np.append(o, [r, te, tr]))
        assert ends[i] is not None
        assert np.concatenate(got[i]).tobytes() == np.concatenate(want).tobytes(), i
    venv.close()


def test_zero_residual_is_simulate_for_every_aircraft():
    from ftcbed.flight.batch import IdealBatch
    sc = _scenario(100.0)
    proto = FlightEnv(sc, "ideal", mode="residual", faults=FAULTS)
    cases = [proto.episode_scenario(s) for s in (11, 12, 13, 14)]
    b = IdealBatch(sc, len(cases))
    for i, c in enumerate(cases):
        b.start(i, c)
    gam, cmd = [b.obs[:, 0].copy()], []
    while b.alive.any():
        b.tick()
        gam.append(b.obs[:, 0].copy())
        cmd.append(b.cmd[:, 0].copy())
    for i, c in enumerate(cases):
        rec = ftcbed.fly(c, plant="ideal")
        assert rec.meta.exit_status == "completed" and b.status(i).value == "completed"
        assert np.array(gam)[:, i].tobytes() == rec["gamma_rad"].tobytes()
        assert np.array(cmd)[:, i].tobytes() == rec["elevator_cmd_rad"][:-1].tobytes()
        assert rec.meta.fault_events and dataclasses.asdict(c)["faults"]


def test_the_batch_refuses_what_it_cannot_fly():
    from ftcbed.flight.batch import IdealBatch
    sc = _scenario(100.0)
    b = IdealBatch(sc, 1)
    ramp = scenario_of(sc, {"faults": [{"target": "elevator", "kind": "bias",
                                         "start_s": 1.0, "ramp_s": 1.0, "magnitude": 0.02}]},
                        None)
    with pytest.raises(ValueError, match="faults: the batch holds step faults"):
        b.start(0, ramp)


@pytest.mark.parametrize("threads", [1, 2])
def test_run_is_the_ticks_and_each_log_is_simulate(threads):
    """`IdealBatch.run` (many ticks in one compiled call per block of aircraft) flies what
    `tick` flies, bit for bit, and its log holds each aircraft's record columns as
    `ftcbed.fly` records them (the observation of every tick, the commands flown)."""
    from ftcbed.flight.batch import OBS_COLUMNS, IdealBatch
    sc = _scenario(100.0)
    proto = FlightEnv(sc, "ideal", mode="residual", faults=FAULTS)
    cases = [proto.episode_scenario(s) for s in (21, 22, 23, 24, 25)]
    a, b = IdealBatch(sc, len(cases)), IdealBatch(sc, len(cases), threads=threads)
    for i, c in enumerate(cases):
        a.start(i, c)
        b.start(i, c)
    while a.alive.any():
        a.tick()
    log = b.run(log=True)
    for name in ("st", "flt", "obs", "cmd", "k", "code", "alive"):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name
    assert repr(list(a.lst)) == repr(list(b.lst))      # the law's states (either form)
    for i, c in enumerate(cases):
        rec = ftcbed.fly(c, plant="ideal")
        rows = len(rec["gamma_rad"])
        assert rows == b.k[i] + 1 and np.isnan(log[i, rows:]).all()
        for j, col in enumerate(OBS_COLUMNS):
            if col == "rho_kgm3":            # not a record column: the plant's constant
                assert (log[i, :rows, j] == b.par[i, 0]).all()
                continue
            assert log[i, :rows, j].tobytes() == rec[col].tobytes(), (i, col)
        assert log[i, :rows - 1, 9].tobytes() == rec["elevator_cmd_rad"][:-1].tobytes()
        assert log[i, :rows - 1, 10].tobytes() == rec["throttle_cmd"][:-1].tobytes()
