"""PPO on the true reward through the very same loop: the sanity check when imitation fails.

If this does not learn on a task, no reward-learning method on the core can be expected to.
It ignores the demonstrations (and so the noise).
"""
from __future__ import annotations

from dataclasses import dataclass

from algorithms.base import Algorithm
from algorithms.context import RunContext
from algorithms.core.loop import LearnerSettings, train_with_reward_model
from algorithms.core.reward_model import TrueReward


@dataclass(frozen=True)
class TrueRewardSettings:
    """`algorithms/configs/ppo_true_reward.yaml`: nothing but the shared learner."""

    ppo: LearnerSettings


def train(ctx: RunContext) -> None:
    train_with_reward_model(ctx, TrueReward())


PPO_TRUE_REWARD = Algorithm("ppo", "PPO on the true env reward through the same loop (sanity check, not imitation)",
                            train, offline=False, config_file="ppo_true_reward.yaml",
                            settings=TrueRewardSettings, kind="sanity")
