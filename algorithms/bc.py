"""Behaviour cloning: regress the demonstrated action on the (noisy) demonstrated state.

BC never sees the clean env during training, so under multiplicative noise it imitates a policy
of the noisy states and collapses when evaluated on clean ones (paper Table 1: 76 on Hopper with
shuffle noise against an expert of 1814). Deterministic policy, MSE loss, standardised inputs.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from algorithms.base import Algorithm
from algorithms.context import RunContext
from algorithms.core.adversarial import Standardizer
from algorithms.mlp import mlp
from algorithms.policy_io import from_mlp
from datasets.settings import NonNegativeFloat, PositiveFloat, PositiveInt, Widths


@dataclass(frozen=True)
class BCSettings:
    """`algorithms/configs/bc.yaml` (offline: no learner section)."""

    hidden: Widths
    learning_rate: PositiveFloat
    batch_size: PositiveInt
    weight_decay: NonNegativeFloat


def train(ctx: RunContext) -> None:
    cfg = ctx.config
    rows = ctx.demos.transitions()
    obs = torch.as_tensor(rows["observations"], dtype=torch.float32)
    act = torch.as_tensor(rows["actions"], dtype=torch.float32)
    norm = Standardizer(rows["observations"])  # statistics of what BC is given: the noisy states
    net = mlp(obs.shape[1], cfg["hidden"], act.shape[1])
    opt = torch.optim.Adam(net.parameters(), lr=cfg["learning_rate"], weight_decay=cfg["weight_decay"])
    low, high = ctx.task_action_bounds

    def policy(state: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return np.clip(net(norm(torch.as_tensor(state, dtype=torch.float32))).numpy(), low, high)

    generator = torch.Generator().manual_seed(ctx.seed)
    losses = []
    for update in range(1, ctx.budget + 1):
        idx = torch.randint(len(obs), (cfg["batch_size"],), generator=generator)
        loss = torch.nn.functional.mse_loss(net(norm(obs[idx])), act[idx])
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
        if update in ctx.eval_points:
            ctx.evaluate(policy, updates=update, bc_loss=float(np.mean(losses)))
            losses = []
    ctx.finish(policy, from_mlp(net, norm.mean, norm.std, low, high))


BC = Algorithm("bc", "behaviour cloning: MLP regression of actions on noisy demo states (offline)",
               train, offline=True, config_file="bc.yaml", settings=BCSettings)
