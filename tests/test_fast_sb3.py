"""FastPPO and ListDummyVecEnv compute exactly what SB3's own code computes (issue 14: a faster
implementation counts only if it changes no number), and whole runs through them are identical."""
import json
from contextlib import nullcontext
from dataclasses import replace

import numpy as np
import pytest
import torch
from stable_baselines3.common.vec_env import DummyVecEnv

from algorithms.base import shared_learner_settings
from algorithms.core.fast_sb3 import FastPPO, ListDummyVecEnv, direct_fused_adam_step, stock_code
from algorithms.core.loop import make_ppo, make_vec_env
from datasets.tasks import get_task
from tests.conftest import SAIL_SMOKE_START


def _short_hopper():
    """Hopper with a 30-step horizon: episodes end by termination and by truncation in a rollout."""
    return replace(get_task("hopper"), max_episode_steps=30)


def _trained(cfg: dict, steps: int, stock: bool) -> FastPPO:
    with stock_code() if stock else nullcontext():
        _, norm = make_vec_env(_short_hopper(), cfg["n_envs"], seed=5)
        model = make_ppo(norm, cfg, seed=5, budget=steps)
        model.learn(steps)
    return model


@pytest.mark.parametrize("hand_backward", [True, False])
@pytest.mark.parametrize("overrides", [{}, {"ent_coef": 0.01, "learning_rate_schedule": "linear"},
                                       {"adam_fused": False}, {"activation": "relu", "ent_coef": 0.01}])
def test_fast_ppo_update_is_sb3s_bit_for_bit(overrides, hand_backward, monkeypatch):
    """Both FastPPO gradients, ppo_backward's by hand and autograd's, give SB3's parameters exactly."""
    monkeypatch.setattr(FastPPO, "hand_backward", hand_backward)
    cfg = {**shared_learner_settings("hopper"), "n_envs": 4, "n_steps": 64, "batch_size": 32, "n_epochs": 3,
           **overrides}
    fast, stock = _trained(cfg, 3 * 256, stock=False), _trained(cfg, 3 * 256, stock=True)
    for (name, a), (_, b) in zip(fast.policy.state_dict().items(), stock.policy.state_dict().items()):
        assert torch.equal(a, b), name
    for name in ("observations", "actions", "advantages", "returns"):  # the buffer's layout after the update
        np.testing.assert_array_equal(getattr(fast.rollout_buffer, name), getattr(stock.rollout_buffer, name))
    for key in ("train/loss", "train/std", "train/explained_variance", "train/n_updates"):
        assert fast.logger.name_to_value[key] == stock.logger.name_to_value[key], key
    for key in ("train/value_loss", "train/policy_gradient_loss", "train/approx_kl", "train/clip_fraction"):
        assert fast.logger.name_to_value[key] == pytest.approx(stock.logger.name_to_value[key], rel=1e-6, abs=1e-9)


def test_the_direct_adam_step_applies_to_the_shared_setting_only():
    cfg = {**shared_learner_settings("hopper"), "n_envs": 2, "n_steps": 32, "batch_size": 32, "n_epochs": 1}
    fused, plain = _trained(cfg, 64, stock=False), _trained({**cfg, "adam_fused": False}, 64, stock=False)
    assert cfg["adam_fused"] and direct_fused_adam_step(fused.policy.optimizer) is not None  # what runs use
    assert direct_fused_adam_step(plain.policy.optimizer) is None  # plain Adam: its own step()
    fresh = make_ppo(make_vec_env(_short_hopper(), 2, seed=0)[1], cfg, seed=0, budget=64)
    assert direct_fused_adam_step(fresh.policy.optimizer) is None  # no state yet: step() creates it


def test_the_deterministic_action_is_sb3s_predict_bit_for_bit():
    cfg = {**shared_learner_settings("hopper"), "n_envs": 2, "n_steps": 32, "batch_size": 32, "n_epochs": 1}
    model = _trained(cfg, 128, stock=False)
    rng = np.random.default_rng(0)
    for gain in (1.0, 1000.0):  # 1000: most actions beyond the action space, clipped
        with torch.no_grad():
            model.policy.action_net.weight.mul_(gain)
        for obs in (rng.normal(size=(7, 11)), rng.normal(scale=3, size=(64, 11)).astype(np.float32), np.zeros((1, 11))):
            np.testing.assert_array_equal(model.predict_deterministic(obs), model.predict(obs, deterministic=True)[0])
    assert (np.abs(model.predict_deterministic(rng.normal(size=(64, 11)))) == 1).any()
    calls, predict = [], model.predict
    model.predict = lambda *args, **kwargs: (calls.append(1), predict(*args, **kwargs))[1]
    with stock_code():  # the baseline times SB3's own predict
        np.testing.assert_array_equal(model.predict_deterministic(obs), predict(obs, deterministic=True)[0])
    assert calls == [1]


def test_the_rollout_forward_is_sb3s_bit_for_bit():
    """`FastActorCriticPolicy.forward` (once per env step in collect_rollouts): the same actions,
    values and log-probabilities as SB3's forward from the same draw, and it leaves torch's
    generator where SB3's leaves it."""
    cfg = {**shared_learner_settings("hopper"), "n_envs": 2, "n_steps": 32, "batch_size": 32, "n_epochs": 1}
    model = _trained(cfg, 128, stock=False)
    policy = model.policy
    assert type(policy).__name__ == "FastActorCriticPolicy"
    rng = np.random.default_rng(1)
    for obs in (rng.normal(size=(16, 11)), rng.normal(scale=3, size=(1, 11)).astype(np.float32)):
        obs = torch.as_tensor(obs)
        for deterministic in (False, True):
            with torch.no_grad():
                torch.manual_seed(3)
                fast = (*policy(obs, deterministic), torch.rand(1))
                torch.manual_seed(3)
                with stock_code():
                    stock = (*policy(obs, deterministic), torch.rand(1))
            assert all(torch.equal(a, b) for a, b in zip(fast, stock)), deterministic
            assert fast[0].shape == (len(obs), 3) and fast[1].shape == (len(obs), 1) and fast[2].shape == (len(obs),)


def test_settings_outside_the_fast_path_use_sb3s_update(monkeypatch):
    cfg = {**shared_learner_settings("hopper"), "n_envs": 2, "n_steps": 32, "batch_size": 32, "n_epochs": 1}
    _, norm = make_vec_env(_short_hopper(), 2, seed=0)
    model = make_ppo(norm, cfg, seed=0, budget=64)
    model.target_kl = 0.01  # SB3's early stop: not reimplemented
    calls = []
    monkeypatch.setattr("stable_baselines3.PPO.train", lambda self: calls.append(1))
    model.learn(64)
    assert calls == [1]


def test_list_dummy_vec_env_steps_like_dummy_vec_env():
    task = _short_hopper()
    fast, stock = ListDummyVecEnv([task.make_env] * 3), DummyVecEnv([task.make_env] * 3)
    for venv in (fast, stock):
        venv.seed(1)
    np.testing.assert_array_equal(fast.reset(), stock.reset())
    actions = np.random.default_rng(0).uniform(-1, 1, size=(80, 3, 3)).astype(np.float32)
    ends = 0
    for a in actions:
        (o1, r1, d1, i1), (o2, r2, d2, i2) = fast.step(a), stock.step(a)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(d1, d2)
        assert [sorted(i) for i in i1] == [sorted(i) for i in i2]
        for x, y in zip(i1, i2):
            for key in x:
                np.testing.assert_array_equal(x[key], y[key])
        ends += int(d1.sum())
    assert ends > 3  # resets (and terminal observations) were exercised


@pytest.mark.parametrize("algo", ["gail", "sail"])
def test_whole_runs_are_identical_with_sb3s_own_code(tiny_root, use_root, tmp_path, algo):
    """A smoke run of a method through the core, once with the fast code and once with SB3's: the
    same learning curve and final return to the last digit."""
    from benchmark.runner import run_one
    from benchmark.overrides import parse_overrides
    from benchmark.spec import make_spec

    use_root(tiny_root)
    start = parse_overrides([f"{k}={v}" for k, v in SAIL_SMOKE_START.items()]) if algo == "sail" else None  # as the smoke sweep's
    spec = make_spec(algo, "hopper", "none", 0, "smoke", steps=3 * 2048, overrides=start)  # three PPO updates
    curves = []
    for stock in (False, True):
        out = tmp_path / ("stock" if stock else "fast")
        with stock_code() if stock else nullcontext():
            result = run_one(spec, out)
        assert result["status"] == "ok", result.get("error")
        run = out / "runs" / spec.run_id
        result = json.loads((run / "result.json").read_text())
        curves.append(((run / "metrics.csv").read_text(), result["return_mean"], result["forward_velocity"]))
    assert curves[0] == curves[1]
    assert len(curves[0][0].splitlines()) >= 2  # a header and at least one evaluation
