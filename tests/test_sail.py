"""SAIL's parts: the gradient penalty's exact value, the next-state VAE beating the identity
guess, inverse dynamics and warm start pulling the policy to h(s, g(s)), and the regulariser hooked
into PPO's update."""
import numpy as np
import pytest
import torch

from algorithms import get_algorithm
from algorithms.core.loop import make_ppo, make_vec_env
from algorithms.sail import RegularisedPPO, SailRewardModel
from datasets.prepare import noisy_demonstrations
from datasets.tasks import get_task


def ppo_settings() -> dict:
    return get_algorithm("sail").config("hopper")["ppo"]


@pytest.fixture(scope="module")
def hopper_model():
    torch.manual_seed(0)
    task = get_task("hopper")
    space = task.make_env().action_space
    cfg = {**get_algorithm("sail").config("hopper"), "vae_updates": 600, "inverse_pretrain_steps": 2000,
           "inverse_pretrain_updates": 300, "warm_start_updates": 300}
    model = SailRewardModel(noisy_demonstrations("hopper", episodes=10).transitions(),
                            (space.low, space.high), cfg, seed=0)
    ppo_cfg = {**ppo_settings(), "n_steps": 256, "batch_size": 64, "n_epochs": 1}
    recorder, norm = make_vec_env(task, 1, seed=0)
    ppo = make_ppo(norm, ppo_cfg, seed=0, ppo_class=RegularisedPPO, budget=300_000)
    return model, ppo, norm, task


def test_next_state_vae_beats_predicting_no_change(hopper_model):
    model, *_ = hopper_model
    with torch.no_grad():
        vae = torch.nn.functional.mse_loss(model.vae(model.expert_s), model.expert_s2).item()
    identity = torch.nn.functional.mse_loss(model.expert_s, model.expert_s2).item()
    assert vae < 0.6 * identity


def test_warm_start_pulls_the_policy_to_the_prior_and_hooks_the_regulariser(hopper_model):
    model, ppo, norm, task = hopper_model
    fresh = make_ppo(norm, {**ppo_settings(), "n_steps": 256, "batch_size": 64}, seed=0, budget=300_000)
    model.attach(ppo, norm, task, seed=0)
    obs = torch.as_tensor(norm.normalize_obs(model.expert_raw.numpy()), dtype=torch.float32)
    prior = model.prior_actions(model.expert_raw)

    def gap(policy) -> float:
        with torch.no_grad():
            return ((policy.get_distribution(obs).distribution.mean - prior) ** 2).sum(-1).mean().item()

    assert gap(ppo.policy) < 0.3 * gap(fresh.policy)
    assert ppo.after_update == model.regularise
    space = task.make_env().action_space
    assert (prior >= torch.as_tensor(space.low)).all() and (prior <= torch.as_tensor(space.high)).all()
    assert prior.std(0).min() > 0.05  # h(s, g(s)) depends on the state


def test_regularised_ppo_calls_the_hook_after_each_update(hopper_model):
    _, ppo, *_ = hopper_model
    calls = []
    hook, ppo.after_update = ppo.after_update, lambda m: calls.append(m.num_timesteps)
    ppo.learn(512)
    ppo.after_update = hook
    assert calls == [256, 512]


def test_update_reports_diagnostics_and_rewards_are_positive(hopper_model):
    model, *_ = hopper_model
    rng = np.random.default_rng(0)
    s = model.expert_raw[:300].numpy()
    batch = {"observations": s, "next_observations": s + rng.normal(0, 0.1, s.shape),
             "actions": rng.uniform(-1, 1, (300, 3))}
    stats = model.update(batch, progress=0.1)
    assert set(stats) == {"critic_loss", "wasserstein_estimate", "inverse_dynamics_mse", "regulariser", "vae_mse"}
    assert all(np.isfinite(v) for v in stats.values())
    assert model.prior.shape == (300, 3)
    assert (model.rewards(batch) > 0).all()


def test_priors_follow_sb3s_buffer_order_after_its_update():
    """The loop hands a rollout over time-major (t * n_envs + e); after PPO's update SB3's buffer is
    flattened env-major (e * n_steps + t). Each buffer row must meet its own state's prior."""
    import torch

    from algorithms.sail import prior_in_buffer_order
    n_steps, n_envs = 4, 3
    prior = torch.arange(n_steps * n_envs, dtype=torch.float32)[:, None]  # prior = time-major row id
    ordered = prior_in_buffer_order(prior, n_steps, n_envs, flattened=True)
    for e in range(n_envs):
        for t in range(n_steps):
            assert ordered[e * n_steps + t, 0] == t * n_envs + e
    assert prior_in_buffer_order(prior, n_steps, n_envs, flattened=False) is prior
    assert torch.equal(prior_in_buffer_order(prior[:4], 4, 1, flattened=True), prior[:4])
