"""GAIL (Ho & Ermon 2016) on the shared core: a discriminator on (s, a), noisy expert against the
imitator, and the core's reward form. Under LTI noise it matches the occupancy of the noisy
expert, which is not the clean expert's (paper Proposition 4.1): it degrades as noise grows.
"""
from __future__ import annotations

import numpy as np
import torch

from algorithms.base import Algorithm
from algorithms.core.adversarial import (Discriminator, Standardizer, accuracy, as_tensor,
                                         discriminator_loss, reward_from_logits, sample_rows)
from algorithms.core.loop import train_with_reward_model
from algorithms.core.reward_model import Batch


class GailRewardModel:
    def __init__(self, expert: dict[str, np.ndarray], cfg: dict, seed: int):
        self.expert_x = self._inputs(expert)
        self.norm = Standardizer(self.expert_x)
        self.disc = Discriminator(self.expert_x.shape[1], cfg["hidden"])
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
        imitator_x = self._inputs(batch)
        stats = {"disc_loss": 0.0, "disc_acc_expert": 0.0, "disc_acc_imitator": 0.0}
        n = self.cfg["updates_per_round"]
        for _ in range(n):
            e = self.logits(self.expert_x[sample_rows(len(self.expert_x), self.cfg["batch_size"], self.generator)])
            i = self.logits(imitator_x[sample_rows(len(imitator_x), self.cfg["batch_size"], self.generator)])
            loss = discriminator_loss(e, i)
            self.opt.zero_grad()
            loss.backward()
            self.opt.step()
            stats["disc_loss"] += loss.item() / n
            stats["disc_acc_expert"] += accuracy(e, 1) / n
            stats["disc_acc_imitator"] += accuracy(i, 0) / n
        return stats


def train(ctx) -> None:
    expert = ctx.demos.transitions()
    train_with_reward_model(ctx, GailRewardModel(expert, ctx.config, ctx.spec.seed))


GAIL = Algorithm("gail", "GAIL: discriminator on (s, a), noisy expert vs imitator, PPO learner",
                 train, offline=False, config_file="gail.yaml")
