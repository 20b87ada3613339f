"""Gymnasium environments of ftcbed (the optional extra `gym`: pip install 'ftcbed[gym]').

Importing this package registers:
    ftcbed/Flight-v0        FlightEnv, mode "direct": the agent commands the surfaces
    ftcbed/Residual-v0      FlightEnv, mode "residual": the agent adds to the paper's law
                            (both: gymnasium.make_vec(id, num_envs, ...) gives Gymnasium's
                            SyncVectorEnv; with workers=W a WorkerVectorEnv, W processes
                            stepping num_envs / W envs each: ftcbed.gym.workers;
                            vectorization_mode "sync" / "async": Gymnasium's)
    ftcbed/IdealBatch-v0    gymnasium.make_vec only: BatchIdealEnv, N aircraft of the ideal
                            model in one compiled call per control tick (ftcbed.gym.batch)
Keywords as FlightEnv's (scenario=..., plant=..., faults=..., reward=...); docs/rl.md.
"""
from __future__ import annotations

try:
    import gymnasium
except ImportError as e:      # the optional extra is not installed
    raise ImportError("ftcbed.gym needs Gymnasium: pip install 'ftcbed[gym]' "
                      "(make install installs it)") from e

from ftcbed.gym.env import OBSERVATION_DEFAULT, FlightEnv, fault_distribution
from ftcbed.flight.reward import RewardTerms


def _register() -> None:
    """Register the environments once (importing the package again is harmless)."""
    reg = gymnasium.envs.registration.registry
    if "ftcbed/Flight-v0" not in reg:
        gymnasium.register("ftcbed/Flight-v0", entry_point="ftcbed.gym.env:FlightEnv",
                           vector_entry_point="ftcbed.gym.workers:make_flight_vector",
                           kwargs={"mode": "direct"})
    if "ftcbed/Residual-v0" not in reg:
        gymnasium.register("ftcbed/Residual-v0", entry_point="ftcbed.gym.env:FlightEnv",
                           vector_entry_point="ftcbed.gym.workers:make_residual_vector",
                           kwargs={"mode": "residual"})
    if "ftcbed/IdealBatch-v0" not in reg:
        gymnasium.register("ftcbed/IdealBatch-v0",
                           vector_entry_point="ftcbed.gym.batch:BatchIdealEnv")


_register()

__all__ = ["FlightEnv", "RewardTerms", "OBSERVATION_DEFAULT", "fault_distribution"]
