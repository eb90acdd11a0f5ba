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
            generator: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    """Z_mix: round(alpha N) anchor rows replaced, at random positions, by imitator rows drawn
    without replacement with probabilities `p_das` (uniformly when None: DIDA without DAS).

    Returns the mix and the indices of the imitator rows used (for diagnostics and tests).
    """
    n = len(anchor)
    k = int(round(alpha * n))
    weights = torch.ones(len(imitator)) if p_das is None else p_das
    chosen = torch.multinomial(weights, k, replacement=False, generator=generator)
    positions = torch.randperm(n, generator=generator)[:k]
    mix = anchor.clone()
    mix[positions] = imitator[chosen]
    return mix, chosen
