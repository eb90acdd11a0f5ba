"""ppo_backward's hand-derived gradients are autograd's, bit for bit, on one minibatch that holds
every branch of the clipped loss (rows clipped on either side, rows where the two terms tie)."""
import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO

from algorithms.core import ppo_backward
from algorithms.core.fast_sb3 import autograd_ppo_loss, gaussian_heads, gaussian_log_prob


def _policy(activation: type[torch.nn.Module], seed: int):
    env = gym.make("Hopper-v5")
    model = PPO("MlpPolicy", env, seed=seed, device="cpu",
                policy_kwargs={"net_arch": {"pi": [32, 32], "vf": [32, 32]}, "activation_fn": activation})
    with torch.no_grad():
        model.policy.log_std.add_(torch.randn(3, generator=torch.Generator().manual_seed(seed)) * 0.3)
    return model.policy


def _minibatch(policy, seed: int, n: int = 64):
    g = torch.Generator().manual_seed(seed)
    obs, actions = torch.randn(n, 11, generator=g), torch.randn(n, 3, generator=g)
    with torch.no_grad():
        mean, std, _ = gaussian_heads(policy, obs)
        old_log_prob = gaussian_log_prob(actions, mean, std) + torch.randn(n, generator=g) * 0.3
    advantages = torch.randn(n, generator=g)
    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
    return obs, actions, old_log_prob, advantages, torch.randn(n, generator=g)


@pytest.mark.parametrize("activation", [torch.nn.Tanh, torch.nn.ReLU])
@pytest.mark.parametrize("ent_coef", [0.0, 0.01])
@pytest.mark.parametrize("seed", [0, 1])
def test_hand_gradients_equal_autograds(activation, ent_coef, seed):
    policy = _policy(activation, seed)
    batch = _minibatch(policy, seed)
    by_hand = ppo_backward.PPOLoss(policy, 0.2, ent_coef, 0.5)(*batch)
    reference = autograd_ppo_loss(policy, *batch, clip_range=0.2, ent_coef=ent_coef, vf_coef=0.5)
    ratio = reference.ratio.numpy()
    assert (ratio > 1.2).any() and (ratio < 0.8).any() and ((ratio >= 0.8) & (ratio <= 1.2)).any()
    assert torch.equal(by_hand.loss(), reference.loss())
    for name in ("policy_loss", "value_loss", "entropy_loss", "log_prob", "ratio"):
        assert torch.equal(getattr(by_hand, name), getattr(reference, name)), name
    for name, parameter in policy.named_parameters():
        assert torch.equal(by_hand.grads[parameter], reference.grads[parameter]), name
    assert np.abs(by_hand.grads[policy.log_std].numpy()).min() > 0  # the std's gradient is not trivially zero


def test_applies_to_linear_tanh_and_relu_stacks_only():
    assert ppo_backward.applies(_policy(torch.nn.Tanh, 0)) and ppo_backward.applies(_policy(torch.nn.ReLU, 0))
    assert not ppo_backward.applies(_policy(torch.nn.ELU, 0))  # FastPPO then takes autograd's gradients
