"""The reward-learning core: exact agreement with bare SB3 PPO on the true reward, the reward form,
and the GAIL discriminator's labels."""
from dataclasses import replace

import numpy as np
import pytest
import torch

from algorithms.base import shared_learner_settings
from algorithms.core.adversarial import discriminator_loss, interpolate_gradient_penalty, reward_from_logits
from algorithms.core.loop import EvalSchedule, RewardLearningCallback, make_ppo, make_vec_env
from algorithms.core.reward_model import TrueReward
from algorithms.gail import GailRewardModel
from datasets.tasks import get_task


def _short_hopper():
    """Hopper with a 30-step horizon: a random policy's episodes end by both termination and truncation."""
    return replace(get_task("hopper"), max_episode_steps=30)


def test_true_reward_through_the_loop_equals_bare_sb3_ppo():
    """Relabelling with the true reward (truncation bootstrap re-applied) must reproduce SB3 exactly."""
    cfg = {**shared_learner_settings("hopper"), "n_steps": 256, "batch_size": 64, "n_epochs": 2}
    task = _short_hopper()
    _, bare_env = make_vec_env(task, 1, seed=3)
    bare = make_ppo(bare_env, cfg, seed=3, budget=512)
    bare.learn(512)
    recorder, norm = make_vec_env(task, 1, seed=3)
    looped = make_ppo(norm, cfg, seed=3, budget=512)
    callback = RewardLearningCallback(TrueReward(), recorder, 512, EvalSchedule([], lambda *a: None), scaler=None,
                                      timings={})
    looped.learn(512, callback=callback)
    for (k, a), (_, b) in zip(bare.policy.state_dict().items(), looped.policy.state_dict().items()):
        torch.testing.assert_close(a, b, rtol=0, atol=0, msg=k)
    np.testing.assert_array_equal(bare.rollout_buffer.returns, looped.rollout_buffer.returns)


def test_learning_leaves_no_scratch_folder_behind(tmp_path, monkeypatch):
    """SB3's default logger makes an empty <tmp>/SB3-<time> folder per learn(); the factory's does not."""
    import tempfile
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    cfg = {**shared_learner_settings("hopper"), "n_steps": 64, "batch_size": 64, "n_epochs": 1}
    make_ppo(make_vec_env(_short_hopper(), 1, seed=0)[1], cfg, seed=0, budget=64).learn(64)
    assert list(tmp_path.glob("SB3-*")) == []


def test_rollout_has_both_kinds_of_episode_end():
    recorder, norm = make_vec_env(_short_hopper(), 1, seed=0)
    norm.reset()
    rng = np.random.default_rng(0)
    for _ in range(300):
        norm.step(rng.uniform(-1, 1, size=(1, 3)))
    roll = recorder.rollout()
    ends = roll["dones"].ravel()
    truncated = roll["truncated"].ravel()
    assert truncated.any() and (ends & ~truncated).any()
    # the recorded next state at an end is the real final state, not the reset state
    last = np.flatnonzero(ends)[0]
    assert not np.allclose(roll["next_observations"][last], roll["observations"][last + 1])


def test_reward_form_is_minus_log_one_minus_d():
    logits = torch.tensor([-30.0, -2.0, 0.0, 2.0, 30.0])
    d = torch.sigmoid(logits.double())[:4]  # at 30, 1 - d underflows in double: use the identity
    torch.testing.assert_close(reward_from_logits(logits[:4]).double(), -torch.log1p(-d), rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(reward_from_logits(logits).double(), torch.log1p(torch.exp(logits.double())),
                               rtol=1e-6, atol=1e-6)
    assert (reward_from_logits(logits) > 0).all()  # staying alive is rewarded


def test_discriminator_labels_expert_one_imitator_zero():
    big = torch.full((4,), 20.0)
    assert discriminator_loss(big, -big) < 1e-6  # expert scored 1, imitator 0: perfect
    assert discriminator_loss(-big, big) > 10  # swapped labels: terrible


def test_gail_discriminator_learns_to_separate_and_rewards_the_expert():
    rng = np.random.default_rng(0)
    expert = {"observations": rng.normal(1.0, 0.3, size=(2000, 4)), "actions": rng.normal(size=(2000, 2))}
    imitator = {"observations": rng.normal(-1.0, 0.3, size=(2000, 4)), "actions": rng.normal(size=(2000, 2))}
    cfg = {"hidden": [32, 32], "learning_rate": 1e-3, "updates_per_round": 50, "batch_size": 128,
           "gradient_penalty": 0.0}
    model = GailRewardModel(expert, cfg, seed=0)
    stats = model.update(imitator, progress=0.0)
    stats = model.update(imitator, progress=0.1)
    assert stats["disc_acc_expert"] > 0.95 and stats["disc_acc_imitator"] > 0.95
    assert model.rewards(expert).mean() > 5 * model.rewards(imitator).mean()


def test_interpolate_gradient_penalty_of_a_linear_function_is_exact():
    w = torch.tensor([3.0, 4.0])  # ||grad|| = 5 everywhere
    fn = lambda x: x @ w  # noqa: E731
    real, fake = torch.randn(64, 2), torch.randn(64, 2)
    for target, expected in ((1.0, 16.0), (0.0, 25.0)):  # WGAN-GP's (5 - 1)^2; zero-centred 5^2
        gp = interpolate_gradient_penalty(fn, real, fake, torch.Generator().manual_seed(0), target=target)
        assert gp.item() == pytest.approx(expected, rel=1e-6)


def test_gail_gradient_penalty_keeps_the_reward_from_vanishing_on_separable_data():
    """Without the penalty the discriminator drives the imitator's reward to ~0 (no signal back to
    the expert); with it, it still separates the two but the reward stays well above zero."""
    rng = np.random.default_rng(0)
    expert = {"observations": rng.normal(1.0, 0.3, size=(2000, 4)), "actions": rng.normal(size=(2000, 2))}
    imitator = {"observations": rng.normal(-1.0, 0.3, size=(2000, 4)), "actions": rng.normal(size=(2000, 2))}
    floors = {}
    for penalty in (0.0, 10.0):
        cfg = {"hidden": [32, 32], "learning_rate": 1e-3, "updates_per_round": 100, "batch_size": 128,
               "gradient_penalty": penalty}
        torch.manual_seed(0)
        model = GailRewardModel(expert, cfg, seed=0)
        for round_ in range(5):
            stats = model.update(imitator, progress=round_ / 5)
        assert stats["disc_acc_expert"] > 0.95 and stats["disc_acc_imitator"] > 0.95
        floors[penalty] = model.rewards(imitator).mean()
    assert floors[0.0] < 0.01
    assert floors[10.0] > 10 * floors[0.0] and floors[10.0] > 0.05


def test_a_method_file_can_override_the_shared_ppo_settings():
    """gwil.yaml's `ppo:` nulls unset the shared decay for GWIL alone; the rest is shared."""
    from algorithms import get_algorithm
    gwil, dida = get_algorithm("gwil").config("swimmer")["ppo"], get_algorithm("dida").config("swimmer")["ppo"]
    schedule = ("learning_rate_schedule", "learning_rate_horizon")
    assert not set(schedule) & set(gwil) and [dida[k] for k in schedule] == ["linear", 1_000_000]
    assert {k: v for k, v in gwil.items() if k not in schedule} == {k: v for k, v in dida.items() if k not in schedule}


def test_linear_learning_rate_schedule_decays_to_zero_at_the_budget():
    _, norm = make_vec_env(_short_hopper(), 1, seed=0)
    constant = {k: v for k, v in shared_learner_settings("swimmer").items()  # LearnerSettings' default rate
                if k not in ("learning_rate_schedule", "learning_rate_horizon")}
    cfg = {**constant, "learning_rate": 3e-4, "learning_rate_schedule": "linear"}
    model = make_ppo(norm, cfg, seed=0)
    assert [model.lr_schedule(p) for p in (1.0, 0.5, 0.0)] == pytest.approx([3e-4, 1.5e-4, 0.0])
    assert make_ppo(norm, constant, seed=0).lr_schedule(0.1) == pytest.approx(constant["learning_rate"])
    hopper = shared_learner_settings("hopper")  # the decay to 0 at 1M env steps (ppo.yaml)
    assert make_ppo(norm, hopper, seed=0, budget=300_000).lr_schedule(0.0) == pytest.approx(0.7 * hopper["learning_rate"])
    with pytest.raises(ValueError, match="learning_rate_schedule 'cosine'; valid: constant, linear"):
        make_ppo(norm, {**cfg, "learning_rate_schedule": "cosine"}, seed=0)


def test_a_learning_rate_horizon_makes_a_short_run_the_start_of_a_long_one():
    """`learning_rate_horizon`: the decay reaches 0 at that many env steps whatever the budget, so a
    300k run's rates are a 1M run's first 300k; SB3's optimiser really gets them."""
    _, norm = make_vec_env(_short_hopper(), 1, seed=0)
    cfg = {**shared_learner_settings("hopper"), "n_steps": 256, "batch_size": 64, "n_epochs": 1,
           "learning_rate": 3e-4, "learning_rate_schedule": "linear", "learning_rate_horizon": 1_000_000}
    short, long = (make_ppo(norm, cfg, seed=0, budget=b).lr_schedule for b in (300_000, 1_000_000))
    for steps in (0, 100_000, 299_999, 300_000):
        assert short(1 - steps / 300_000) == pytest.approx(long(1 - steps / 1_000_000))
    assert short(0.0) == pytest.approx(0.7 * 3e-4) and long(0.0) == 0.0
    assert make_ppo(norm, cfg, seed=0, budget=2_000_000).lr_schedule(0.25) == 0.0  # past the horizon
    model = make_ppo(norm, {**cfg, "learning_rate_horizon": 1024}, seed=0, budget=512)
    model.learn(512)  # two updates; the second at 512 of the horizon's 1,024 steps
    assert model.policy.optimizer.param_groups[0]["lr"] == pytest.approx(1.5e-4)
    with pytest.raises(ValueError, match="learning_rate_horizon needs the run's budget"):
        make_ppo(norm, cfg, seed=0)
    with pytest.raises(ValueError, match="learning_rate_horizon applies to learning_rate_schedule linear only"):
        make_ppo(norm, {**cfg, "learning_rate_schedule": "constant"}, seed=0, budget=512)


def test_the_shared_setting_steps_sixteen_envs_with_fused_adam():
    """The throughput setting (issue 14): 16 x 128 = the paper's 2,048 transitions per rollout."""
    cfg = shared_learner_settings("hopper")
    assert cfg["n_envs"] * cfg["n_steps"] == 2048 and cfg["batch_size"] == 64
    _, norm = make_vec_env(_short_hopper(), cfg["n_envs"], seed=0)
    model = make_ppo(norm, cfg, seed=0, budget=2048)
    assert model.n_envs == 16 and model.policy.optimizer.defaults["fused"] is True
    plain = make_ppo(norm, {**cfg, "adam_fused": False}, seed=0, budget=2048)
    assert not plain.policy.optimizer.defaults["fused"]
