"""The wiring of examples/rl/train_residual_es.py, on a few hundred aircraft-steps: the ES
scores its members on the batched ideal model exactly as Residual-v0 scores the same
policy on the same case, the learning curve starts at the base law, and the evaluation
covers both plants."""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("gymnasium")

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "examples" / "rl" / "train_residual_es.py"


def _example():
    spec = importlib.util.spec_from_file_location("train_residual_es", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_es_example_wiring(tmp_path):
    ex = _example()
    args = ["--generations", "2", "--pairs", "2", "--cases", "1", "--duration", "1.0",
            "--eval-seeds", "1", "--threads", "1", "--out", str(tmp_path), "--no-figure"]
    assert ex.main(args) == 0
    res = json.loads((tmp_path / "result.json").read_text())
    curve = res["train"]["curve"]
    assert [c["generation"] for c in curve] == [0, 1, 2]
    assert curve[0]["theta"] == [0.0, 0.0, 0.0]
    # 2 generations x 5 aircraft (2 pairs + the centre, 1 case) x 100 ticks
    assert res["train"]["aircraft_steps"] == 2 * 5 * 100
    assert set(res["eval"]) == {"ideal", "jsbsim"}
    for ev in res["eval"].values():
        assert set(ev) == {"base_law", "residual"} and all(
            np.isfinite(v["mean_return"]) for v in ev.values())
    # generation 0's centre (theta = 0) is the base law on training case 0: the batch's
    # score equals Residual-v0's return for the same policy on the same case
    from ftcbed.gym.env import FlightEnv
    sc = ex.task(1.0, 100.0)
    env = FlightEnv(sc, "ideal", mode="residual", faults=ex.faults(1.0), reward=ex.REWARD)
    env.reset(seed=0)
    obs, _ = env._start(ex.TRAIN_SEED0)
    total = 0.0
    while True:
        obs, r, te, tr, _ = env.step(ex.act(obs, np.zeros(3)))
        total += r
        if te or tr:
            break
    assert curve[0]["centre_return"] == total
    # and a trained theta scored both ways agrees too
    th = np.asarray(curve[-1]["theta"])
    from ftcbed.flight.batch import IdealBatch
    b = IdealBatch(sc, 1)
    case = b.prepare(env.episode_scenario(ex.TRAIN_SEED0))
    batch_ret = ex.batch_returns(b, [case], th[None, :], env.terms, sc.control_rate_hz)[0]
    obs, _ = env._start(ex.TRAIN_SEED0)
    total = 0.0
    while True:
        obs, r, te, tr, _ = env.step(ex.act(obs, th))
        total += r
        if te or tr:
            break
    assert batch_ret == total


@pytest.mark.parametrize("bad", [["--pairs", "0"], ["--duration", "0"], ["--plants", "foo"],
                                 ["--out", "/proc/x"], ["--generations", "-1"],
                                 ["--sigma", "nan"], ["--duration", "inf"], ["--lr", "-1"],
                                 ["--eval-seeds", "0"], ["--pairs", "two"]])
def test_es_example_refuses_bad_arguments_in_one_line(tmp_path, capsys, bad):
    """Before: --pairs 0, --duration 0, --plants foo and --out /proc/x ended in a traceback
    (exit 1) after training; --generations -1 and --sigma nan were accepted."""
    ex = _example()
    argv = ["--out", str(tmp_path / "o")] + bad
    try:
        code = ex.main(argv)
    except SystemExit as e:           # argparse's own refusal (not a number)
        code = e.code
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error: " in err and "Traceback" not in err
    assert not (tmp_path / "o" / "result.json").exists()


def test_es_example_keeps_a_non_empty_out_unless_forced(tmp_path, capsys):
    """Before: a result.json (or anything else) in --out was replaced silently."""
    ex = _example()
    (tmp_path / "result.json").write_text("earlier result")
    assert ex.main(["--out", str(tmp_path), "--pairs", "0", "--force"]) == 2   # args first
    assert ex.main(["--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.splitlines()[-1]
    assert "not empty" in err and "--force" in err
    assert (tmp_path / "result.json").read_text() == "earlier result"
