"""SB3's PPO update and DummyVecEnv with their Python overhead removed, bit for bit the same numbers.

Why: on Hopper PPO's update was over half of a GAIL run (issue 14): 10 epochs of minibatches of
64 are 320 small steps per 2,048-step rollout, and most of each step was Python around tiny
tensors, not arithmetic: a `torch.distributions.Normal` built and argument-checked per
minibatch, six numpy -> tensor copies per minibatch, `policy.parameters()` walked three times
per step (zero_grad, clip, step), five `.item()` calls for the logs, and around the two kernels that
clip the gradients and the one fused Adam kernel, torch's per-call grouping, checks, hooks and
profiler records (`clip_grad_norm`, `direct_fused_adam_step`), and six index gathers per minibatch
where one per epoch and slices do (`shuffled`). `FastPPO.train` does the
same operations in the same order on the same random permutation, so the parameters after each
update are identical to SB3's (tests/test_fast_sb3.py checks them with `torch.equal` over whole
runs); it only moves the overhead out of the inner loop. The minibatch's gradients come from
`ppo_backward` (autograd's formulas written out, without the graph: 1.4-1.5x cheaper updates,
the same numbers); `autograd_ppo_loss` is the same loss through autograd, for policies of another
form and for comparison (`FastPPO.hand_backward = False`). Only what this project's learner uses is
supported (a Box action space, a diagonal Gaussian without gSDE, no value clipping, no
target_kl); anything else falls back to SB3's own `train`.

`FastActorCriticPolicy` is SB3's MlpPolicy whose `forward`, called once per env step while PPO
collects a rollout (6,250 calls per 100k env steps at 16 envs), skips four module calls, the
`Normal` distribution object and its argument handling: the same actions, values and
log-probabilities from the same draw of torch's generator. A whole GAIL run at 100k env steps:
75.2-76.1 s against 82.1-84.2 s with SB3's forward, interleaved in one process (AMD EPYC VM,
session 15; docs/tuning.md).

`ListDummyVecEnv` is SB3's DummyVecEnv without the `deepcopy` of every step's info dicts (~5% of
a run): each env step returns fresh dicts, so a shallow copy of the list hands out the same values.

`stock_code()` switches all three back to SB3's own code, and the envs to gymnasium's own classes
(`datasets/fast_envs.py`): what `bench perf --whole-run --baseline` times as the implementation
before issue 14, and what the bit-for-bit tests compare against.
"""
from __future__ import annotations

import contextlib
import functools
from typing import Callable, ClassVar, Iterator

import numpy as np
import torch
import torch.nn.functional as F
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.distributions import DiagGaussianDistribution
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import FlattenExtractor
from stable_baselines3.common.utils import explained_variance
from stable_baselines3.common.vec_env import DummyVecEnv
from torch import nn

from algorithms.core import ppo_backward
from datasets import fast_envs

BUFFER_FIELDS = ("observations", "actions", "values", "log_probs", "advantages", "returns")


def mlp_forward(net: nn.Sequential, x: torch.Tensor) -> torch.Tensor:
    """`net(x)` for a Sequential of Linear layers and activations, without the module-call overhead."""
    for layer in net:
        x = F.linear(x, layer.weight, layer.bias) if isinstance(layer, nn.Linear) else layer(x)
    return x


def gaussian_heads(policy: ActorCriticPolicy, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """SB3's actor-critic up to its diagonal Gaussian, for a flat Box observation: the mean and std
    of the actions and the value, (n, act_dim), (n, act_dim), (n, 1), SB3's operations on its values."""
    features = obs.float().flatten(1)  # preprocess_obs (a flat Box: a float cast), FlattenExtractor
    latent_pi = mlp_forward(policy.mlp_extractor.policy_net, features)
    latent_vf = mlp_forward(policy.mlp_extractor.value_net, features)
    mean_actions = F.linear(latent_pi, policy.action_net.weight, policy.action_net.bias)
    action_std = torch.ones_like(mean_actions) * policy.log_std.exp()  # DiagGaussian.proba_distribution
    values = F.linear(latent_vf, policy.value_net.weight, policy.value_net.bias)
    return mean_actions, action_std, values


def gaussian_log_prob(actions: torch.Tensor, mean_actions: torch.Tensor, action_std: torch.Tensor) -> torch.Tensor:
    """`Normal(mean_actions, action_std).log_prob(actions)` summed over the action dims, as SB3 does."""
    log_density = -((actions - mean_actions) ** 2) / (2 * action_std**2) - action_std.log() - ppo_backward.LOG_SQRT_2PI
    return log_density.sum(dim=1)


def autograd_ppo_loss(policy: ActorCriticPolicy, obs: torch.Tensor, actions: torch.Tensor,
                      old_log_prob: torch.Tensor, advantages: torch.Tensor, returns: torch.Tensor,
                      clip_range: float, ent_coef: float, vf_coef: float) -> ppo_backward.MinibatchLoss:
    """SB3 PPO.train's loss on one minibatch (advantages already normalised), its operations in its
    order, and the gradients autograd gives it (the parameters' `.grad`, set afresh)."""
    mean_actions, action_std, values = gaussian_heads(policy, obs)
    values = values.flatten()
    log_prob = gaussian_log_prob(actions, mean_actions, action_std)
    entropy = (ppo_backward.ENTROPY_OFFSET + torch.log(action_std)).sum(dim=1)
    ratio = torch.exp(log_prob - old_log_prob)
    policy_loss_1 = advantages * ratio
    policy_loss_2 = advantages * torch.clamp(ratio, 1 - clip_range, 1 + clip_range)
    policy_loss = -torch.min(policy_loss_1, policy_loss_2).mean()
    value_loss = F.mse_loss(returns, values)
    entropy_loss = -torch.mean(entropy)
    loss = policy_loss + ent_coef * entropy_loss + vf_coef * value_loss
    params = list(policy.parameters())
    for p in params:  # optimizer.zero_grad(set_to_none=True)
        p.grad = None
    loss.backward()
    return ppo_backward.MinibatchLoss(policy_loss.detach(), value_loss.detach(), entropy_loss.detach(),
                                      log_prob.detach(), ratio.detach(), {p: p.grad for p in params}, ent_coef, vf_coef)


@torch.no_grad()
def clip_grad_norm(params: list[nn.Parameter], max_norm: float) -> None:
    """`torch.nn.utils.clip_grad_norm_(params, max_norm)` for CPU float tensors of one dtype, its
    operations in its order (foreach norms, the norm of their stack, one foreach multiply by the
    clamped coefficient), without its per-call grouping and checks."""
    grads = [p.grad for p in params if p.grad is not None]
    if not grads:
        return
    total_norm = torch.linalg.vector_norm(torch.stack(torch._foreach_norm(grads, 2.0)), 2.0)
    torch._foreach_mul_(grads, torch.clamp(max_norm / (total_norm + 1e-6), max=1.0))


def direct_fused_adam_step(optimizer: torch.optim.Optimizer) -> Callable[[], None] | None:
    """For a fused CPU Adam whose state exists (one parameter group, no amsgrad, maximize,
    capturable, differentiable or decoupled weight decay), a function doing what its `step()`
    does (the steps counted up, then the one fused kernel over all parameters), without the
    per-call wrappers, hooks and regrouping; None where that does not apply (then `optimizer.step` is used). A parameter
    without a gradient falls back to `optimizer.step()` for that step."""
    if type(optimizer) is not torch.optim.Adam or len(optimizer.param_groups) != 1:
        return None
    group = optimizer.param_groups[0]
    params = list(group["params"])
    if (not group["fused"] or group["amsgrad"] or group["maximize"] or group["capturable"]
            or group["differentiable"] or group.get("decoupled_weight_decay", False)
            or torch.is_tensor(group["lr"])
            or any(p.device.type != "cpu" or len(optimizer.state[p]) == 0 for p in params)
            or len({p.dtype for p in params}) != 1):
        return None
    states = [optimizer.state[p] for p in params]
    exp_avgs, exp_avg_sqs, steps = ([s[k] for s in states] for k in ("exp_avg", "exp_avg_sq", "step"))
    beta1, beta2 = (float(b) for b in group["betas"])
    lr, eps, weight_decay = group["lr"], group["eps"], group["weight_decay"]

    @torch.no_grad()
    def step() -> None:
        grads = [p.grad for p in params]
        if any(g is None for g in grads):
            optimizer.step()
            return
        torch._foreach_add_(steps, 1)
        torch._fused_adam_(params, grads, exp_avgs, exp_avg_sqs, [], steps, amsgrad=False, lr=lr, beta1=beta1,
                           beta2=beta2, weight_decay=weight_decay, eps=eps, maximize=False,
                           grad_scale=None, found_inf=None)

    return step


def lean_policy_applies(policy: ActorCriticPolicy) -> bool:
    """What the fast paths support: a flat Box observation, a diagonal Gaussian without gSDE, one
    flattening feature extractor shared by the actor and the critic."""
    return (isinstance(policy.action_space, spaces.Box) and isinstance(policy.observation_space, spaces.Box)
            and len(policy.observation_space.shape) == 1 and not policy.use_sde
            and isinstance(policy.action_dist, DiagGaussianDistribution)
            and policy.share_features_extractor and type(policy.features_extractor) is FlattenExtractor)


class FastActorCriticPolicy(ActorCriticPolicy):
    """SB3's MlpPolicy whose `forward`, which `collect_rollouts` calls once per env step, does the
    same operations on the same values without the module calls and the `Normal` object: the same
    actions, values and log-probabilities from the same draw of torch's generator
    (tests/test_fast_sb3.py compares them bit for bit). Anything else is SB3's own."""

    def forward(self, obs: torch.Tensor, deterministic: bool = False):
        if not (FastPPO.enabled and lean_policy_applies(self)):
            return super().forward(obs, deterministic)
        mean_actions, action_std, values = gaussian_heads(self, obs)
        if deterministic:
            actions = mean_actions
        else:  # Normal.rsample: loc + eps * scale, eps drawn as torch's _standard_normal draws it
            actions = mean_actions + torch.empty(mean_actions.shape, dtype=mean_actions.dtype).normal_() * action_std
        log_prob = gaussian_log_prob(actions, mean_actions, action_std)
        return actions.reshape((-1, *self.action_space.shape)), values, log_prob


class FastPPO(PPO):
    """PPO whose `train` is SB3's, minus the per-minibatch Python overhead (module docstring), and
    whose "MlpPolicy" is `FastActorCriticPolicy`."""

    enabled: ClassVar[bool] = True
    hand_backward: ClassVar[bool] = True  # ppo_backward's gradients; False: autograd's (the same numbers)
    policy_aliases: ClassVar[dict] = {**PPO.policy_aliases, "MlpPolicy": FastActorCriticPolicy}

    def _fast_path_applies(self) -> bool:
        return (self.enabled and self.clip_range_vf is None and self.target_kl is None
                and lean_policy_applies(self.policy))

    def _flattened_buffer(self) -> dict[str, torch.Tensor]:
        """The rollout as (n_steps * n_envs, ...) tensors, flattened exactly as `RolloutBuffer.get`
        does (in place, env-major), so code that reads the buffer after the update sees SB3's layout."""
        buffer = self.rollout_buffer
        if not buffer.generator_ready:
            for name in BUFFER_FIELDS:
                buffer.__dict__[name] = buffer.swap_and_flatten(buffer.__dict__[name])
            buffer.generator_ready = True
        tensors = {name: torch.as_tensor(buffer.__dict__[name]) for name in BUFFER_FIELDS}
        for name in ("values", "log_probs", "advantages", "returns"):
            tensors[name] = tensors[name].flatten()
        return tensors

    def predict_deterministic(self, observations: np.ndarray) -> np.ndarray:
        """`predict(observations, deterministic=True)[0]` for a batch (n, obs_dim): the same numbers
        (the Gaussian's mean, clipped to the action space) without SB3's per-call switch of every
        module's training mode, its shape checks and its distribution object. Evaluation calls this
        once per env step (tests/test_fast_sb3.py compares it with `predict` bit for bit)."""
        if not self._fast_path_applies():
            return self.predict(observations, deterministic=True)[0]
        policy = self.policy
        with torch.no_grad():
            features = torch.as_tensor(observations).float().flatten(1)  # obs_to_tensor, preprocess_obs
            mean_actions = F.linear(mlp_forward(policy.mlp_extractor.policy_net, features),
                                    policy.action_net.weight, policy.action_net.bias)
        actions = mean_actions.numpy().reshape((-1, *self.action_space.shape))
        return np.clip(actions, self.action_space.low, self.action_space.high)

    def train(self) -> None:
        if not self._fast_path_applies():
            return super().train()
        policy = self.policy
        policy.set_training_mode(True)
        self._update_learning_rate(policy.optimizer)
        clip_range = self.clip_range(self._current_progress_remaining)  # type: ignore[operator]
        params = [p for group in policy.optimizer.param_groups for p in group["params"]]
        clipped_params = list(policy.parameters())
        data = self._flattened_buffer()
        size = len(data["advantages"])
        logs: dict[str, list[torch.Tensor]] = {"pg": [], "clip": [], "value": [], "entropy": [], "kl": []}

        optimizer_step = direct_fused_adam_step(policy.optimizer) or policy.optimizer.step
        by_hand = self.hand_backward and ppo_backward.applies(policy)
        loss_and_gradients = (ppo_backward.PPOLoss(policy, clip_range, self.ent_coef, self.vf_coef) if by_hand
                              else functools.partial(autograd_ppo_loss, policy, clip_range=clip_range,
                                                     ent_coef=self.ent_coef, vf_coef=self.vf_coef))
        for epoch in range(self.n_epochs):
            indices = torch.from_numpy(np.random.permutation(size))  # the permutation RolloutBuffer.get draws
            shuffled = {name: tensor[indices] for name, tensor in data.items()}  # minibatches are slices of it
            for start in range(0, size, self.batch_size):
                batch = slice(start, start + self.batch_size)
                obs, actions = shuffled["observations"][batch], shuffled["actions"][batch]
                old_log_prob, advantages = shuffled["log_probs"][batch], shuffled["advantages"][batch]
                if self.normalize_advantage and len(advantages) > 1:
                    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
                terms = loss_and_gradients(obs, actions, old_log_prob, advantages, shuffled["returns"][batch])
                policy_loss, value_loss, entropy_loss = terms.policy_loss, terms.value_loss, terms.entropy_loss
                log_prob, ratio = terms.log_prob, terms.ratio
                for p in params:
                    p.grad = terms.grads[p]
                with torch.no_grad():
                    if epoch == self.n_epochs - 1:  # SB3 logs the last epoch's approximate KL only
                        log_ratio = log_prob - old_log_prob
                        logs["kl"].append(torch.mean((torch.exp(log_ratio) - 1) - log_ratio))
                    logs["clip"].append(torch.mean((torch.abs(ratio - 1) > clip_range).float()))
                    logs["pg"].append(policy_loss)
                    logs["value"].append(value_loss)
                    logs["entropy"].append(entropy_loss)
                clip_grad_norm(clipped_params, self.max_grad_norm)
                optimizer_step()
            self._n_updates += 1

        def mean(name: str) -> float:  # SB3 averages the per-minibatch float32 values as Python floats
            return float(np.mean(torch.stack(logs[name]).numpy()))

        buffer = self.rollout_buffer
        self.logger.record("train/entropy_loss", mean("entropy"))
        self.logger.record("train/policy_gradient_loss", mean("pg"))
        self.logger.record("train/value_loss", mean("value"))
        self.logger.record("train/approx_kl", mean("kl"))
        self.logger.record("train/clip_fraction", mean("clip"))
        self.logger.record("train/loss", terms.loss().item())
        self.logger.record("train/explained_variance",
                           explained_variance(buffer.values.flatten(), buffer.returns.flatten()))
        self.logger.record("train/std", torch.exp(policy.log_std).mean().item())
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/clip_range", clip_range)


class ListDummyVecEnv(DummyVecEnv):
    """DummyVecEnv whose step hands out the step's info dicts without deep-copying them."""

    enabled: ClassVar[bool] = True

    def step_wait(self):
        if not self.enabled:
            return super().step_wait()
        for i, env in enumerate(self.envs):  # DummyVecEnv.step_wait, line for line
            obs, self.buf_rews[i], terminated, truncated, self.buf_infos[i] = env.step(self.actions[i])
            self.buf_dones[i] = terminated or truncated
            self.buf_infos[i]["TimeLimit.truncated"] = truncated and not terminated
            if self.buf_dones[i]:
                self.buf_infos[i]["terminal_observation"] = obs
                obs, self.reset_infos[i] = env.reset()
            self._save_obs(i, obs)
        return self._obs_from_buf(), np.copy(self.buf_rews), np.copy(self.buf_dones), list(self.buf_infos)


@contextlib.contextmanager
def stock_code() -> Iterator[None]:
    """Run SB3's own PPO.train, policy forward and DummyVecEnv.step_wait, and build gymnasium's own env classes
    (`datasets/fast_envs.py`), inside this block: the same numbers, slower."""
    saved = FastPPO.enabled, ListDummyVecEnv.enabled, fast_envs.FAST_ENVS_ENABLED
    FastPPO.enabled = ListDummyVecEnv.enabled = fast_envs.FAST_ENVS_ENABLED = False
    try:
        yield
    finally:
        FastPPO.enabled, ListDummyVecEnv.enabled, fast_envs.FAST_ENVS_ENABLED = saved
