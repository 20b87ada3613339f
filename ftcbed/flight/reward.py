"""The reward of ftcbed.gym's environments: a weighted sum of documented terms per step,
chosen in the scenario's `reward:` section (strict: an unknown key is an error naming its
file:line) or by the environment's `reward=` keyword (which replaces the section).

Per control period of length dt = 1 / control_rate_hz, after the step (the new tick):
    tracking    -w_t (e / e_scale)^2 dt   e = gamma - gamma_cmd (rad), the truth against the
                                          scenario's raw reference y_d; e_scale 1 deg
    effort      -w_e |u|^2 dt             u: the action in [-1, 1] (residual mode: the residual)
    variation   -w_v sum |u - u_prev|     the action's total variation over the step
    termination -w_x                      once, when the Envelope (or a non-finite command)
                                          ends the episode (not at truncation)
A non-finite tracking error (a diverged state) contributes nothing but the termination
penalty; so does a non-finite action (NaN or inf in any channel): its effort and its
variation (also at the step after it) count as 0, so the reward stays finite. In a scenario:
    reward: {tracking: 1.0, effort: 0.01, variation: 0.0, termination: 100.0,
             tracking_scale_rad: 0.0174532925199}
(every key optional: the defaults of RewardTerms); by keyword: reward={"tracking": 1, ...}.
Gymnasium-free (the scenario schema reads it without the optional extra).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Mapping

import numpy as np


@dataclass(frozen=True, slots=True)
class RewardTerms:
    """Weights of the reward's terms (see the module docstring); tracking_scale_rad: the
    tracking error that costs w_t per second."""

    tracking: float = 1.0
    effort: float = 0.0
    variation: float = 0.0
    termination: float = 100.0
    tracking_scale_rad: float = math.radians(1.0)

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{f.name}: a finite weight >= 0, got {v!r}")
        if not self.tracking_scale_rad > 0:
            raise ValueError("tracking_scale_rad: must be > 0")

    def terms(self, gamma_rad, gamma_cmd_rad, u, u_prev, control_rate_hz: float,
              terminated) -> dict:
        """The terms (weighted and signed) for the state after a step: gamma_rad and
        gamma_cmd_rad the new tick's flight-path angle and raw command, u and u_prev the
        action and the one before (last axis: the channels). Scalars for one environment,
        arrays (n,) for n (ftcbed.gym.batch): the same arithmetic."""
        dt = 1.0 / control_rate_hz
        e = (np.asarray(gamma_rad) - gamma_cmd_rad) / self.tracking_scale_rad
        e2 = np.where(np.isfinite(e), e * e, 0.0)
        # a term of weight 0 is 0 (the action's terms are not computed: its arithmetic is
        # most of this function's cost per step); +0.0, one array each (a caller may add to
        # one in place)
        effort, variation = np.zeros(np.shape(e)), np.zeros(np.shape(e))
        if self.effort or self.variation:
            u, u_prev = np.asarray(u), np.asarray(u_prev)
            u_ok = np.all(np.isfinite(u), axis=-1)   # a non-finite action: no effort term
            with np.errstate(invalid="ignore", over="ignore"):  # 0 * inf: dropped by the where
                if self.effort:
                    effort = np.where(u_ok, -self.effort * np.sum(u * u, axis=-1) * dt, 0.0)
                if self.variation:
                    both_ok = u_ok & np.all(np.isfinite(u_prev), axis=-1)
                    variation = np.where(both_ok, -self.variation
                                         * np.sum(np.abs(u - u_prev), axis=-1), 0.0)
        return {"tracking": -self.tracking * e2 * dt,
                "effort": effort, "variation": variation,
                "termination": np.where(terminated, -self.termination, 0.0)}


def reward_terms(spec: RewardTerms | Mapping | None) -> RewardTerms:
    """RewardTerms from None (the defaults), itself or a mapping of its fields (an unknown
    key: ValueError naming it)."""
    if spec is None:
        return RewardTerms()
    if isinstance(spec, RewardTerms):
        return spec
    names = {f.name for f in fields(RewardTerms)}
    for k in spec:
        if k not in names:
            raise ValueError(f"reward.{k}: unknown term ({', '.join(sorted(names))})")
    try:
        return RewardTerms(**{k: float(v) for k, v in spec.items()})
    except ValueError as e:
        raise ValueError(f"reward.{e}") from None
