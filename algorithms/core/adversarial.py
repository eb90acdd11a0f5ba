"""Parts of adversarial reward models: input standardisation, discriminator, loss, reward form.

Reward form, one for every adversarial method: r = -log(1 - D(x)) = softplus(logit(x)), with
D(x) = sigmoid(logit) the probability that x is expert data. It is positive, so on envs that end
early (Hopper) it rewards staying alive; log D would reward dying.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from algorithms.mlp import mlp


def reward_from_logits(logits: torch.Tensor) -> torch.Tensor:
    """-log(1 - sigmoid(l)), computed stably."""
    return F.softplus(logits)


def discriminator_loss(expert_logits: torch.Tensor, imitator_logits: torch.Tensor) -> torch.Tensor:
    """Binary cross-entropy with expert = 1 and imitator = 0, each side weighted equally."""
    return 0.5 * (F.binary_cross_entropy_with_logits(expert_logits, torch.ones_like(expert_logits))
                  + F.binary_cross_entropy_with_logits(imitator_logits, torch.zeros_like(imitator_logits)))


def interpolate_gradient_penalty(fn: nn.Module, real: torch.Tensor, fake: torch.Tensor,
                                 generator: torch.Generator, target: float) -> torch.Tensor:
    """E[(||grad fn(x)|| - target)^2] at random points x between paired rows of the two batches.

    target 1 is WGAN-GP's penalty (Gulrajani et al. 2017, SAIL's critic); target 0 keeps a
    classifier's logits from growing steep between expert and imitator data (Thanh-Tung et al.
    2019), so the GAIL reward -log(1 - D) cannot vanish on states the expert did not visit.
    """
    t = torch.rand(len(real), 1, generator=generator)
    x = (t * real + (1 - t) * fake).requires_grad_(True)
    grad, = torch.autograd.grad(fn(x).sum(), x, create_graph=True)
    return ((grad.norm(dim=-1) - target) ** 2).mean()


def accuracy(logits: torch.Tensor, label: int) -> float:
    return float(((logits > 0) == bool(label)).float().mean())


class Standardizer(nn.Module):
    """Fixed (x - mean) / std from a reference sample: one transform for every input domain."""

    def __init__(self, reference: np.ndarray):
        super().__init__()
        ref = torch.as_tensor(reference, dtype=torch.float32)
        self.register_buffer("mean", ref.mean(0))
        self.register_buffer("std", ref.std(0) + 1e-6)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std


class Discriminator(nn.Module):
    """An MLP from an input vector to one logit."""

    def __init__(self, in_dim: int, hidden: Sequence[int]):
        super().__init__()
        self.net = mlp(in_dim, hidden, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x).squeeze(-1)


def as_tensor(x: np.ndarray) -> torch.Tensor:
    return torch.as_tensor(x, dtype=torch.float32)


def sample_rows(n: int, size: int, generator: torch.Generator) -> torch.Tensor:
    return torch.randint(n, (size,), generator=generator)
