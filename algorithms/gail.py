"""GAIL (Ho & Ermon 2016) on the shared core: a discriminator on (s, a), noisy expert against the
imitator, and the core's reward form. Under LTI noise it matches the occupancy of the noisy
expert, which is not the clean expert's (paper Proposition 4.1): it degrades as noise grows.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from algorithms.base import Algorithm
from algorithms.context import RunContext
from algorithms.core.adversarial import (Discriminator, Standardizer, accuracy, as_tensor, discriminator_loss,
                                         interpolate_gradient_penalty, reward_from_logits, sample_rows)
from algorithms.core.loop import LearnerSettings, train_with_reward_model
from algorithms.core.reward_model import Batch
from datasets.settings import NonNegativeFloat, PositiveFloat, PositiveInt, Widths


@dataclass(frozen=True)
class GailSettings:
    """`algorithms/configs/gail.yaml`."""

    hidden: Widths
    learning_rate: PositiveFloat
    updates_per_round: PositiveInt
    batch_size: PositiveInt
    gradient_penalty: NonNegativeFloat
    ppo: LearnerSettings


class GailRewardModel:
    def __init__(self, expert: dict[str, np.ndarray], cfg: dict, seed: int):
        expert_x = self._inputs(expert)
        self.norm = Standardizer(expert_x)
        self.expert_z = self.norm(expert_x)  # standardised once: the discriminator's input space
        self.disc = Discriminator(expert_x.shape[1], cfg["hidden"])
        self.opt = torch.optim.Adam(self.disc.parameters(), lr=cfg["learning_rate"])
        self.cfg = cfg
        self.generator = torch.Generator().manual_seed(seed)

    @staticmethod
    def _inputs(batch) -> torch.Tensor:
        return torch.cat([as_tensor(batch["observations"]), as_tensor(batch["actions"])], dim=1)

    def logits(self, x: torch.Tensor) -> torch.Tensor:
        return self.disc(self.norm(x))

    def rewards(self, batch: Batch) -> np.ndarray:
        with torch.no_grad():
            return reward_from_logits(self.logits(self._inputs(batch))).numpy()

    def update(self, batch: Batch, progress: float) -> dict[str, float]:
        imitator_x = self.norm(self._inputs(batch))
        keys = ("disc_loss", "disc_acc_expert", "disc_acc_imitator", "disc_grad_penalty")
        stats = dict.fromkeys(keys, 0.0)
        n = self.cfg["updates_per_round"]
        for _ in range(n):
            e_x = self.expert_z[sample_rows(len(self.expert_z), self.cfg["batch_size"], self.generator)]
            i_x = imitator_x[sample_rows(len(imitator_x), self.cfg["batch_size"], self.generator)]
            e, i = self.disc(e_x), self.disc(i_x)
            loss = discriminator_loss(e, i)
            penalty = interpolate_gradient_penalty(self.disc, e_x, i_x, self.generator, target=0.0)
            self.opt.zero_grad()
            (loss + self.cfg["gradient_penalty"] * penalty).backward()
            self.opt.step()
            for key, value in zip(keys, (loss.item(), accuracy(e, 1), accuracy(i, 0), penalty.item())):
                stats[key] += value / n
        return stats


def train(ctx: RunContext) -> None:
    expert = ctx.demos.transitions()
    train_with_reward_model(ctx, GailRewardModel(expert, ctx.config, ctx.seed))


GAIL = Algorithm("gail", "GAIL: discriminator on (s, a), noisy expert vs imitator, PPO learner",
                 train, offline=False, config_file="gail.yaml", settings=GailSettings)
