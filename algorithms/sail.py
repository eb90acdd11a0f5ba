"""SAIL (Liu et al. 2019, State Alignment-based Imitation Learning) on the shared core.

Parts, all on states (SAIL imitates state sequences, so it needs no expert actions):
- next-state model g(s) -> s': a beta-VAE fit on the (noisy) demonstrations before training;
- inverse dynamics h(s, s') -> a: fit on the imitator's own transitions (random actions before
  training, then every rollout, refit on a growing FIFO buffer);
- warm start: the policy's mean regressed onto h(s, g(s)) on the demonstration states;
- global alignment: a Wasserstein critic phi on states with gradient penalty, expert against
  imitator; the reward of (s, s') comes from phi(s');
- local alignment: after PPO's own update, steps on coef * ||mu(s) - h(s, g(s))||^2 (the KL to
  the prior policy N(h(s, g(s)), sigma) with the policy's sigma), via `RegularisedPPO`.

Where this follows the original and where it deviates, and why (the public code is pre-release):
- follows: the beta-VAE next-state predictor, inverse dynamics refit on the imitator's data, the
  warm start, WGAN-GP state critic, PPO with a regulariser towards h(s, g(s)).
- deviates: reward softplus(phi(s') - E_expert phi(s)) instead of the paper's linear
  phi(s') - E_expert phi(s). The linear form is negative on imitator states, which on envs that
  end early (Hopper) rewards falling; softplus keeps the critic's order and makes it positive,
  the core's rule for every adversarial reward.
- deviates: the regulariser takes its own gradient steps after PPO's clipped update instead of
  being summed into PPO's minibatch loss, so SB3's `PPO.train` is not copied; both use PPO's
  optimiser on the same rollout.
- deviates: one fixed standardisation of every state input, from the demonstration states (as in
  GAIL and DIDA here), instead of running statistics.
- the warm-start random transitions (`inverse_pretrain_steps`) are not counted in the env-step
  budget, like TPIL's random anchor.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Callable

import numpy as np
import torch
import torch.nn.functional as F
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize
from torch import nn

from algorithms.base import Algorithm
from algorithms.context import RunContext
from algorithms.core.adversarial import (Discriminator, Standardizer, as_tensor, interpolate_gradient_penalty,
                                         sample_rows)
from algorithms.core.fast_sb3 import FastPPO
from algorithms.core.loop import LearnerSettings, train_with_reward_model
from algorithms.core.reward_model import Batch
from algorithms.mlp import mlp
from datasets import rollout
from datasets.settings import NonNegativeFloat, PositiveFloat, PositiveInt, Widths


@dataclass(frozen=True)
class SailSettings:
    """`algorithms/configs/sail.yaml`."""

    hidden: Widths
    batch_size: PositiveInt
    model_learning_rate: PositiveFloat
    vae_latent: PositiveInt
    vae_beta: NonNegativeFloat
    vae_updates: PositiveInt
    inverse_pretrain_steps: PositiveInt
    inverse_pretrain_updates: PositiveInt
    inverse_updates_per_round: PositiveInt
    inverse_buffer: PositiveInt
    warm_start_updates: PositiveInt
    critic_learning_rate: PositiveFloat
    critic_updates_per_round: PositiveInt
    gradient_penalty: NonNegativeFloat
    regulariser_coef: NonNegativeFloat
    regulariser_epochs: PositiveInt
    ppo: LearnerSettings


class RegularisedPPO(FastPPO):
    """The shared PPO whose update is followed by steps on an extra policy loss; PPO itself untouched."""

    after_update: Callable[[PPO], None] | None = None

    def train(self) -> None:
        super().train()
        if self.after_update is not None:
            self.after_update(self)


class NextStateVAE(nn.Module):
    """beta-VAE from s to s': encoder q(z | s), decoder p(s' | z); the prediction uses z's mean."""

    def __init__(self, obs_dim: int, hidden, latent: int):
        super().__init__()
        self.encoder = mlp(obs_dim, hidden, 2 * latent)
        self.decoder = mlp(latent, hidden, obs_dim)

    def loss(self, s: torch.Tensor, s_next: torch.Tensor, beta: float, generator) -> tuple[torch.Tensor, float]:
        mean, log_var = self.encoder(s).chunk(2, dim=-1)
        z = mean + torch.randn(mean.shape, generator=generator) * (0.5 * log_var).exp()
        reconstruction = F.mse_loss(self.decoder(z), s_next)
        kl = 0.5 * (mean ** 2 + log_var.exp() - 1 - log_var).sum(-1).mean()
        return reconstruction + beta * kl, reconstruction.item()

    def forward(self, s: torch.Tensor) -> torch.Tensor:
        return self.decoder(self.encoder(s).chunk(2, dim=-1)[0])


class SailRewardModel:
    def __init__(self, expert: dict[str, np.ndarray], action_bounds: tuple[np.ndarray, np.ndarray],
                 cfg: dict, seed: int):
        self.cfg = cfg
        self.action_bounds = action_bounds
        self.generator = torch.Generator().manual_seed(seed)
        self.norm = Standardizer(expert["observations"])
        self.expert_raw = as_tensor(expert["observations"])
        self.expert_s = self.norm(as_tensor(expert["observations"]))
        self.expert_s2 = self.norm(as_tensor(expert["next_observations"]))
        obs_dim = self.expert_s.shape[1]
        self.vae = NextStateVAE(obs_dim, cfg["hidden"], cfg["vae_latent"])
        self.vae_error = self._fit_vae()
        self.inverse = mlp(2 * obs_dim, cfg["hidden"], len(action_bounds[0]))
        self.inverse_opt = torch.optim.Adam(self.inverse.parameters(), lr=cfg["model_learning_rate"])
        self.buffer: dict[str, torch.Tensor] = {}
        self.critic = Discriminator(obs_dim, cfg["hidden"])
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=cfg["critic_learning_rate"],
                                           betas=(0.5, 0.9))
        self.prior: torch.Tensor | None = None  # h(s, g(s)) on the latest rollout, for the regulariser
        self.regulariser_size = 0.0

    # --- pretrained parts ------------------------------------------------------------------
    def _fit_vae(self) -> float:
        opt = torch.optim.Adam(self.vae.parameters(), lr=self.cfg["model_learning_rate"])
        errors = []
        for _ in range(self.cfg["vae_updates"]):
            rows = sample_rows(len(self.expert_s), self.cfg["batch_size"], self.generator)
            loss, error = self.vae.loss(self.expert_s[rows], self.expert_s2[rows], self.cfg["vae_beta"],
                                        self.generator)
            opt.zero_grad()
            loss.backward()
            opt.step()
            errors.append(error)
        return float(np.mean(errors[-100:]))

    def prior_actions(self, states: torch.Tensor) -> torch.Tensor:
        """h(s, g(s)) for raw states, clipped to the action bounds: the action SAIL's prior takes."""
        with torch.no_grad():
            s = self.norm(states)
            a = self.inverse(torch.cat([s, self.vae(s)], dim=-1))
        low, high = self.action_bounds
        return torch.clamp(a, as_tensor(low), as_tensor(high))

    def _add_to_buffer(self, batch: Batch) -> None:
        new = {"s": self.norm(as_tensor(batch["observations"])), "a": as_tensor(batch["actions"]),
               "s2": self.norm(as_tensor(batch["next_observations"]))}
        cap = self.cfg["inverse_buffer"]
        self.buffer = {k: torch.cat([self.buffer[k], v])[-cap:] if self.buffer else v for k, v in new.items()}

    def _inverse_error(self, s, a, s2) -> torch.Tensor:
        return F.mse_loss(self.inverse(torch.cat([s, s2], dim=-1)), a)

    def fit_inverse(self, updates: int) -> None:
        b = self.buffer
        for _ in range(updates):
            rows = sample_rows(len(b["s"]), self.cfg["batch_size"], self.generator)
            loss = self._inverse_error(b["s"][rows], b["a"][rows], b["s2"][rows])
            self.inverse_opt.zero_grad()
            loss.backward()
            self.inverse_opt.step()

    # --- the reward model interface --------------------------------------------------------
    def rewards(self, batch: Batch) -> np.ndarray:
        with torch.no_grad():
            phi_next = self.critic(self.norm(as_tensor(batch["next_observations"])))
            phi_expert = self.critic(self.expert_s2).mean()
            return F.softplus(phi_next - phi_expert).numpy()

    def update(self, batch: Batch, progress: float) -> dict[str, float]:
        cfg = self.cfg
        imitator = self.norm(as_tensor(batch["next_observations"]))
        critic_loss = distance = 0.0
        for _ in range(cfg["critic_updates_per_round"]):
            e = self.expert_s2[sample_rows(len(self.expert_s2), cfg["batch_size"], self.generator)]
            i = imitator[sample_rows(len(imitator), cfg["batch_size"], self.generator)]
            gap = self.critic(e).mean() - self.critic(i).mean()
            loss = -gap + cfg["gradient_penalty"] * interpolate_gradient_penalty(
                self.critic, e, i, self.generator, target=1.0)
            self.critic_opt.zero_grad()
            loss.backward()
            self.critic_opt.step()
            critic_loss += loss.item() / cfg["critic_updates_per_round"]
            distance += gap.item() / cfg["critic_updates_per_round"]
        with torch.no_grad():  # on data h has not been fit on yet: its generalisation error
            inverse_error = self._inverse_error(self.norm(as_tensor(batch["observations"])),
                                                as_tensor(batch["actions"]), imitator).item()
        self._add_to_buffer(batch)
        self.fit_inverse(cfg["inverse_updates_per_round"])
        self.prior = self.prior_actions(as_tensor(batch["observations"]))
        return {"critic_loss": critic_loss, "wasserstein_estimate": distance,
                "inverse_dynamics_mse": inverse_error, "regulariser": self.regulariser_size,
                "vae_mse": self.vae_error}

    # --- hooks into the learner ------------------------------------------------------------
    def attach(self, model: RegularisedPPO, norm: VecNormalize, task, seed: int) -> None:
        """Pretrain h on random-action transitions, warm-start the policy on h(s, g(s)), and
        hook the local-alignment regulariser into PPO's update."""
        random = random_transitions(task, self.cfg["inverse_pretrain_steps"], seed)
        self._add_to_buffer(random)
        self.fit_inverse(self.cfg["inverse_pretrain_updates"])
        norm.obs_rms.update(random["observations"])  # the policy's input scale, from its own env
        self.prior = self.prior_actions(self.expert_raw)
        warm_opt = torch.optim.Adam(model.policy.parameters(), lr=self.cfg["model_learning_rate"])
        self._regress_policy(model, norm.normalize_obs(self.expert_raw.numpy()), self.prior,
                             self.cfg["warm_start_updates"], coef=1.0, optimizer=warm_opt)
        model.after_update = self.regularise

    def regularise(self, model: PPO) -> None:
        """Local alignment: pull the policy's mean towards h(s, g(s)) on the rollout's states."""
        buffer = model.rollout_buffer
        obs = buffer.observations.reshape(-1, buffer.obs_shape[0])
        prior = prior_in_buffer_order(self.prior, buffer.buffer_size, buffer.n_envs, buffer.generator_ready)
        self.regulariser_size = self._regress_policy(model, obs, prior, self.cfg["regulariser_epochs"] * len(obs)
                                                     // model.batch_size, self.cfg["regulariser_coef"],
                                                     model.policy.optimizer, model.max_grad_norm)

    def _regress_policy(self, model: PPO, obs: np.ndarray, prior: torch.Tensor, updates: int, coef: float,
                        optimizer, max_grad_norm: float | None = None) -> float:
        """Minimise coef * ||mu(obs) - prior||^2 by minibatch steps (prior row i belongs to obs
        row i); returns the mean squared gap."""
        policy, obs_t, gaps = model.policy, torch.as_tensor(obs, dtype=torch.float32), []
        size = min(model.batch_size, len(obs_t))
        for _ in range(updates):
            rows = sample_rows(len(obs_t), size, self.generator)
            mean = policy.get_distribution(obs_t[rows]).distribution.mean
            gap = ((mean - prior[rows]) ** 2).sum(-1).mean()
            optimizer.zero_grad()
            (coef * gap).backward()
            if max_grad_norm is not None:
                torch.nn.utils.clip_grad_norm_(policy.parameters(), max_grad_norm)
            optimizer.step()
            gaps.append(gap.item())
        return float(np.mean(gaps)) if gaps else 0.0


def prior_in_buffer_order(prior: torch.Tensor, n_steps: int, n_envs: int, flattened: bool) -> torch.Tensor:
    """The rollout's priors (time-major, row t * n_envs + e, as the loop hands the rollout over) in
    the order of SB3's rollout buffer: after PPO's update SB3 has flattened it env-major (row
    e * n_steps + t). With one env both orders agree; with several, pairing the rows as they come
    pulled each state's policy towards another state's prior (SAIL scored 0.02 at 16 envs)."""
    if not flattened or n_envs == 1:
        return prior
    return prior.reshape(n_steps, n_envs, -1).transpose(0, 1).reshape(n_steps * n_envs, -1)


def random_transitions(task, steps: int, seed: int) -> dict[str, np.ndarray]:
    """Uniform random actions in the clean env: the first data for the inverse dynamics model."""
    env = task.make_env()
    env.action_space.seed(seed)
    rows: dict[str, list] = {"observations": [], "actions": [], "next_observations": []}
    resets = itertools.chain([seed], itertools.repeat(None))  # seeded once, then the env's generator
    for step in itertools.islice(rollout.steps(env, rollout.random_actions(env), resets), steps):
        for key, value in (("observations", step.obs), ("actions", step.action),
                           ("next_observations", step.next_obs)):
            rows[key].append(value)
    return {k: np.asarray(v, dtype=np.float32) for k, v in rows.items()}


def train(ctx: RunContext) -> None:
    model = SailRewardModel(ctx.demos.transitions(), ctx.task_action_bounds, ctx.config, ctx.seed)
    train_with_reward_model(ctx, model, ppo_class=RegularisedPPO,
                            warm_start=lambda ppo, norm: model.attach(ppo, norm, ctx.task, ctx.seed))


SAIL = Algorithm("sail", "SAIL: beta-VAE next state + inverse dynamics prior, Wasserstein state critic, "
                 "regularised PPO", train, offline=False, config_file="sail.yaml", settings=SailSettings)
