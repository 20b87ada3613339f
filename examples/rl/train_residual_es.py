"""Train a residual policy over the paper's law under elevator effectiveness loss, with an
evolution strategy on numpy alone, on the batched ideal model; evaluate it on held-out
seeds on both plants (docs/rl.md).

    .venv/bin/python examples/rl/train_residual_es.py [--generations 40] [--out DIR] [--force]

Task: light-turbulence's air (steady wind, light Dryden turbulence, a gust) at 100 Hz
(the ideal model in fast mode for training), a 3 deg flight-path step at 2 s, and an
elevator effectiveness loss drawn per episode (remaining 0.2-0.5, onset 1-6 s) by
ftcbed.gym's fault distribution. Reward: ftcbed.flight.reward's tracking term (the squared
error of gamma against the raw command, per second, in units of 1 deg) plus a small
effort term.
Policy: the elevator residual a = tanh(w0 e / 0.05 + w1 q / 0.3 + w2), e = gamma - gamma_cmd
(rad), q (rad/s); theta = (w0, w1, w2), zero at the start (the base law alone).
Learner: OpenAI-style ES with antithetic pairs and centred ranks, common random numbers
(the same training cases for every member of a generation), plain gradient ascent. Each
generation is one batch (2 x pairs x cases aircraft + the centre on the same cases) of
ftcbed.flight.batch.IdealBatch, one compiled call per control tick.
Evaluation: Residual-v0 (ftcbed.gym.FlightEnv) on seeds not used for training, on the
ideal plant at the scenario's 1 kHz and on JSBSim, base law (theta = 0) against the learnt
policy: mean return, RMS tracking error, exits. Writes DIR/result.json and
DIR/learning_curve.png (matplotlib).
Stable-Baselines3 (optional, pip install stable-baselines3) trains on the same environments
(gymnasium.make("ftcbed/Residual-v0", ...)); it is not needed here.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent.parent


def faults(duration_s: float) -> dict:
    """The fault distribution: effectiveness 0.2-0.5 from an onset in [1/12, 1/2] of the
    episode (1-6 s of 12 s)."""
    return {"onset_s": [duration_s / 12, duration_s / 2],
            "kinds": [{"kind": "effectiveness", "magnitude": [0.2, 0.5]}]}

TRAIN_SEED0, EVAL_SEED0 = 1000, 9000          # training cases and held-out cases


def task(duration_s: float, sim_rate_hz: float):
    """The scenario: light-turbulence on the ideal model, no faults of its own (the
    distribution draws them), a 3 deg step at 2 s (or at a quarter of a short run)."""
    from ftcbed.flight.fly import scenario_of
    step_s = min(2.0, duration_s / 4)
    return scenario_of(str(ROOT / "scenarios" / "light-turbulence.yaml"), {
        "duration_s": duration_s, "sim_rate_hz": sim_rate_hz, "plant.name": "ideal",
        "faults": [], "wind.gusts": [{"start_s": duration_s / 2, "amplitude_mps": -2.0,
                                      "axis": "w", "duration_s": min(2.0, duration_s / 4)}],
        "reference.segments": [{"kind": "step", "start_s": step_s, "value_deg": 3.0}]}, None)


def act(obs: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """The residual (..., 1) for observations (..., 9) (Residual-v0's default columns) and
    parameters theta (..., 3)."""
    e = (obs[..., 0] - obs[..., 7]) / 0.05
    q = obs[..., 2] / 0.3
    return np.tanh(theta[..., 0] * e + theta[..., 1] * q + theta[..., 2])[..., None]


def batch_returns(batch, cases, thetas, terms, rate) -> np.ndarray:
    """Episode return of each aircraft (thetas (n, 3); aircraft i flies cases[i % len])."""
    n = thetas.shape[0]
    for i in range(n):
        batch.start(i, cases[i % len(cases)])
    ret = np.zeros(n)
    prev = np.zeros((n, 1))
    res = np.zeros((n, 2))
    from ftcbed.gym.batch import observation
    live = batch.alive.astype(bool)
    while live.any():
        obs = observation(batch)
        a = act(obs, thetas)
        res[:, :1] = a
        batch.tick(res)
        k = np.minimum(batch.k, batch.n_ticks)
        term = batch.code != 0
        parts = terms.terms(batch.obs[:, 0], batch.gamma_cmd[k], a, prev, rate, term)
        r = parts["tracking"] + parts["effort"] + parts["variation"] + parts["termination"]
        ret += np.where(live, r, 0.0)
        prev = a
        live = batch.alive.astype(bool)
    return ret


def train(args) -> dict:
    from ftcbed.flight.batch import IdealBatch
    from ftcbed.gym.env import FlightEnv
    sc = task(args.duration, 100.0)
    proto = FlightEnv(sc, "ideal", mode="residual", faults=faults(args.duration),
                      reward=REWARD)
    cases_sc = [proto.episode_scenario(TRAIN_SEED0 + j) for j in range(args.cases)]
    P, C = args.pairs, args.cases
    n = (2 * P + 1) * C
    batch = IdealBatch(sc, n, threads=args.threads)
    cases = [batch.prepare(c) for c in cases_sc]
    rng = np.random.default_rng(args.seed)
    theta = np.zeros(3)
    curve = []
    t0 = time.perf_counter()
    steps = 0
    for g in range(args.generations):
        eps = rng.standard_normal((P, 3))
        members = np.concatenate([theta + args.sigma * eps, theta - args.sigma * eps,
                                  theta[None, :]])
        thetas = np.repeat(members, C, axis=0)        # member m flies cases 0..C-1
        ret = batch_returns(batch, cases, thetas, proto.terms, sc.control_rate_hz)
        steps += int(batch.k.sum())
        fit = ret.reshape(2 * P + 1, C).mean(axis=1)
        centre = float(fit[-1])
        curve.append({"generation": g, "centre_return": centre, "theta": theta.tolist(),
                      "best_member_return": float(fit[:-1].max())})
        print(f"generation {g:3d}: centre return {centre:9.4f}  theta {np.round(theta, 4)}",
              flush=True)
        ranks = np.argsort(np.argsort(fit[:-1])).astype(float)
        u = ranks / (2 * P - 1) - 0.5                  # centred ranks in [-0.5, 0.5]
        grad = ((u[:P] - u[P:])[:, None] * eps).sum(axis=0) / (2 * P * args.sigma)
        theta = theta + args.lr * grad
    wall = time.perf_counter() - t0
    # the last update's theta, scored on the training cases too
    final = batch_returns(batch, cases, np.repeat(theta[None, :], n, axis=0), proto.terms,
                          sc.control_rate_hz)[:C].mean()
    curve.append({"generation": args.generations, "centre_return": float(final),
                  "theta": theta.tolist()})
    return {"theta": theta.tolist(), "curve": curve, "train_wall_s": wall,
            "aircraft_steps": steps, "aircraft_steps_per_s": steps / wall,
            "batch_aircraft": n}


REWARD = {"tracking": 1.0, "effort": 0.01, "variation": 0.0, "termination": 100.0}


def evaluate(theta, plant: str, args) -> dict:
    """Base law and learnt residual on held-out seeds with Residual-v0 (FlightEnv)."""
    from ftcbed.gym.env import FlightEnv
    sc = task(args.duration, 100.0 if plant == "ideal-fast" else 1000.0)
    name = "ideal" if plant.startswith("ideal") else plant
    out = {}
    for label, th in (("base_law", np.zeros(3)), ("residual", np.asarray(theta))):
        rets, rms, exits = [], [], []
        for s in range(args.eval_seeds):
            env = FlightEnv(sc, name, mode="residual", faults=faults(args.duration),
                            reward=REWARD)
            obs, _ = env.reset(seed=EVAL_SEED0 + s)
            total, err2, n = 0.0, 0.0, 0
            while True:
                obs, r, te, tr, info = env.step(act(obs, th))
                total += r
                e = info["tracking_error_rad"]
                err2 += e * e if np.isfinite(e) else 0.0
                n += 1
                if te or tr:
                    break
            rets.append(total)
            rms.append(float(np.degrees(np.sqrt(err2 / n))))
            exits.append(info.get("exit_status"))
        out[label] = {"mean_return": float(np.mean(rets)), "returns": rets,
                      "rms_tracking_error_deg": float(np.mean(rms)),
                      "exits": {x: exits.count(x) for x in set(exits)}}
    return out


PLANTS = ("ideal", "ideal-fast", "jsbsim")     # --plants: where the policy is evaluated


class _Parser(argparse.ArgumentParser):
    """Bad input is exit 2 and one line (as ftcbed's commands), not argparse's usage block."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def check_args(args) -> str | None:
    """The first thing wrong with the arguments (one line), None if they are usable."""
    for name in ("generations", "pairs", "cases", "threads", "eval_seeds"):
        if getattr(args, name) < 1:
            return f"--{name.replace('_', '-')} {getattr(args, name)}: must be >= 1"
    for name, low in (("duration", 0.1), ("sigma", 0.0), ("lr", 0.0)):
        v = getattr(args, name)
        if not (np.isfinite(v) and v > low):
            return f"--{name} {v}: must be a finite number > {low:g}"
    plants = [p for p in args.plants.split(",") if p]
    bad = [p for p in plants if p not in PLANTS]
    if not plants or bad:
        return f"--plants {args.plants}: one or more of {', '.join(PLANTS)}"
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        return f"--out {out}: exists and is not a folder"
    if out.is_dir() and any(out.iterdir()) and not args.force:
        return f"--out {out}: not empty (its result.json would be replaced): --force to do so"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        return f"--out {out}: cannot be created ({e.strerror or e})"
    if not os.access(out, os.W_OK):
        return f"--out {out}: not writable"
    return None


def main(argv=None) -> int:
    ap = _Parser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--generations", type=int, default=40)
    ap.add_argument("--pairs", type=int, default=8, help="antithetic pairs per generation")
    ap.add_argument("--cases", type=int, default=8, help="training cases per member")
    ap.add_argument("--duration", type=float, default=12.0, help="episode length, s (>= 0.1)")
    ap.add_argument("--sigma", type=float, default=0.1)
    ap.add_argument("--lr", type=float, default=0.5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--eval-seeds", type=int, default=10)
    ap.add_argument("--plants", default="ideal,jsbsim", help=f"of {', '.join(PLANTS)}")
    ap.add_argument("--out", default=str(ROOT / "out" / "rl"))
    ap.add_argument("--force", action="store_true",
                    help="replace the result in a non-empty --out")
    ap.add_argument("--no-figure", action="store_true")
    args = ap.parse_args(argv)
    problem = check_args(args)
    if problem:
        print(f"{ap.prog}: error: {problem}", file=sys.stderr)
        return 2
    sys.path.insert(0, str(ROOT))
    result = {"settings": vars(args), "faults": faults(args.duration), "reward": REWARD}
    result["train"] = train(args)
    result["eval"] = {p: evaluate(result["train"]["theta"], p, args)
                      for p in args.plants.split(",") if p}
    out = Path(args.out)                     # created by check_args
    (out / "result.json").write_text(json.dumps(result, indent=2) + "\n")
    if not args.no_figure:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        c = result["train"]["curve"]
        fig, ax = plt.subplots(figsize=(6, 3.5))
        ax.plot([p["generation"] for p in c], [p["centre_return"] for p in c], marker=".")
        ax.set_xlabel("generation")
        ax.set_ylabel("mean return, training cases")
        ax.set_title("ES residual over the paper's law (batched ideal model)")
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        fig.savefig(out / "learning_curve.png", dpi=120)
    for p, ev in result["eval"].items():
        print(f"{p}: base law return {ev['base_law']['mean_return']:.4f} "
              f"(rms {ev['base_law']['rms_tracking_error_deg']:.3f} deg), residual "
              f"{ev['residual']['mean_return']:.4f} "
              f"(rms {ev['residual']['rms_tracking_error_deg']:.3f} deg)")
    print(f"wrote {out / 'result.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
