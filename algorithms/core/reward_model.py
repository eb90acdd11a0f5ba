"""The reward-model interface every reward-learning method implements.

A reward model scores batches of imitator transitions (s, a, s') and learns from batches of them;
it owns its own (noisy) expert data. The loop calls `rewards` once per rollout on the whole
rollout (batched, not one forward pass per env step), then `update` with the same rollout.
"""
from __future__ import annotations

from typing import Protocol

import numpy as np

# observations, actions, next_observations, true_rewards, dones, truncated (each step's flags),
# segment_ids (one id per episode piece in the rollout) and env_ids (which of the vec env's envs),
# flattened from (n_steps, n_envs) in time-major order: row t * n_envs + e.
Batch = dict[str, np.ndarray]


class RewardModel(Protocol):
    def rewards(self, batch: Batch) -> np.ndarray:
        """The learned reward of each transition, shape (len(batch),)."""
        ...

    def update(self, batch: Batch, progress: float) -> dict[str, float]:
        """Learn from one rollout of imitator transitions; returns diagnostics for metrics.csv.

        `progress` is the fraction of the run's budget spent (q in DIDA's lambda schedule).
        """
        ...


class TrueReward:
    """The environment's own reward through the same loop: PPO's sanity check for imitation."""

    def rewards(self, batch: Batch) -> np.ndarray:
        return batch["true_rewards"]

    def update(self, batch: Batch, progress: float) -> dict[str, float]:
        return {}
