"""Domain-adaptation parts for DIDA and TPIL: gradient reversal, SAR, the lambda schedule, DAS.

Small pure functions with exact answers (tests/test_domain.py). Equation numbers refer to the
DIDA paper (ICML 2024); see docs/dida.md for every choice the paper leaves open.
"""
from __future__ import annotations

import math

import torch


class _ReverseGradient(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x: torch.Tensor, scale: float) -> torch.Tensor:
        ctx.scale = scale
        return x.view_as(x)

    @staticmethod
    def backward(ctx, grad: torch.Tensor):
        return -ctx.scale * grad, None


def reverse_gradient(x: torch.Tensor, scale: float) -> torch.Tensor:
    """R in the paper (Ganin & Lempitsky 2015): identity forward, gradient times -scale backward."""
    return _ReverseGradient.apply(x, scale)


def adaptive_rate(p_acc: float, p: float = 2 / 3, clip: tuple[float, float] = (0.01, 0.99)) -> float:
    """SAR, Eq. (e-adaptive): alpha = p_acc/p below p, (1-p_acc)/(1-p) above, clipped."""
    alpha = (1 - p_acc) / (1 - p) if p_acc > p else p_acc / p
    return min(max(alpha, clip[0]), clip[1])


def domain_weight(lambda0: float, progress: float) -> float:
    """lambda = lambda0 (2 / (1 + exp(-10 q)) - 1), q the training progress in [0, 1] (Algorithm 1)."""
    return lambda0 * (2.0 / (1.0 + math.exp(-10.0 * progress)) - 1.0)


def confusion_distribution(p_noisy: torch.Tensor, clip: tuple[float, float] = (0.1, 0.9)) -> torch.Tensor:
    """P_das over imitator embeddings: D_n's p(noisy), clipped, normalised to sum to 1 (§5.2)."""
    p = p_noisy.clamp(clip[0], clip[1])
    return p / p.sum()


def das_mix(anchor: torch.Tensor, imitator: torch.Tensor, p_das: torch.Tensor | None, alpha: float,
            generator: torch.Generator, return_positions: bool = False):
    """Z_mix: round(alpha N) anchor rows replaced, at random positions, by imitator rows drawn
    without replacement with probabilities `p_das` (uniformly when None: DIDA without DAS).

    Returns the mix and the indices of the imitator rows used (for diagnostics and tests), and
    with `return_positions` also the positions in the mix that hold them.
    """
    n = len(anchor)
    k = int(round(alpha * n))
    weights = torch.ones(len(imitator)) if p_das is None else p_das
    chosen = (torch.multinomial(weights, k, replacement=False, generator=generator) if k > 0
              else torch.zeros(0, dtype=torch.long))  # alpha 0: the anchor alone
    positions = torch.randperm(n, generator=generator)[:k]
    mix = anchor.clone()
    mix[positions] = imitator[chosen]
    return (mix, chosen, positions) if return_positions else (mix, chosen)


class RunningStandardizer:
    """(x - mean) / std with the running mean and variance of every batch seen so far (parallel
    Welford merge, float64). Before the first batch it standardises a batch by its own statistics.

    DIDA's imitator buffer under `input_scaling: per_buffer`: the imitator's states are scaled by
    the statistics of its own rollouts, the noisy buffers by the noisy expert's (docs/dida.md).
    """

    def __init__(self, dim: int, eps: float = 1e-6):
        self.count = 0
        self.mean = torch.zeros(dim, dtype=torch.float64)
        self.m2 = torch.zeros(dim, dtype=torch.float64)
        self.eps = eps

    def update(self, x: torch.Tensor) -> None:
        x = x.detach().to(torch.float64)
        n = len(x)
        if n == 0:
            return
        mean, m2 = x.mean(0), ((x - x.mean(0)) ** 2).sum(0)
        total = self.count + n
        delta = mean - self.mean
        self.mean = self.mean + delta * n / total
        self.m2 = self.m2 + m2 + delta ** 2 * self.count * n / total
        self.count = total

    def stats(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        if self.count < 2:
            return x.mean(0).detach(), x.std(0).detach() + self.eps
        return self.mean.float(), (self.m2 / (self.count - 1)).sqrt().float() + self.eps

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        mean, std = self.stats(x)
        return (x - mean) / std


def noise_accuracy(logits: torch.Tensor, labels: torch.Tensor) -> float:
    """D_n's accuracy (logit > 0 means noisy, label 1). A D_n that calls everything noisy scores
    the share of noisy rows: 2/3 on DIDA's six state sets (4 noisy of 6)."""
    return float(((logits > 0).float() == labels).float().mean())


class ScalarStandardizer(torch.nn.Module):
    """(x - m) / s with one mean m and one std s over all entries of a reference sample: the same
    numbers for any permutation of its dimensions, so shuffle noise leaves the transform as it is."""

    def __init__(self, reference):
        super().__init__()
        ref = torch.as_tensor(reference, dtype=torch.float32)
        self.register_buffer("mean", ref.mean())
        self.register_buffer("std", ref.std() + 1e-6)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std
