"""FastHopper steps exactly as gymnasium's HopperEnv (issue 14: a faster implementation counts only
if it changes no number): the same observations, rewards, ends and info, value and type."""
import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.mujoco.hopper_v5 import HopperEnv

from algorithms.core.fast_sb3 import stock_code
from datasets import fast_envs
from datasets.fast_envs import FastHopper
from datasets.tasks import get_task


def _same(x, y) -> bool:
    if isinstance(x, (tuple, list)):
        return type(x) is type(y) and len(x) == len(y) and all(_same(u, v) for u, v in zip(x, y))
    if isinstance(x, dict):
        return x.keys() == y.keys() and all(_same(x[k], y[k]) for k in x)
    if isinstance(x, np.ndarray):
        return x.dtype == y.dtype and x.shape == y.shape and np.array_equal(x, y, equal_nan=True)
    return type(x) is type(y) and (x == y or (isinstance(x, float) and np.isnan(x) and np.isnan(y)))  # NaN == NaN


def _trace(env: gym.Env, actions: np.ndarray, seed: int) -> list:
    out = [env.reset(seed=seed)]
    for action in actions:
        step = env.step(action)
        out.append(step)
        if step[2] or step[3]:
            out.append(env.reset())
    return out


@pytest.mark.parametrize("scale", [0.3, 1.0, 3.0])  # standing-ish, random, saturated actions
def test_fast_hopper_steps_as_gymnasium(scale):
    actions = np.random.default_rng(0).normal(0.0, scale, size=(3000, 3)).astype(np.float32)
    gym_trace = _trace(gym.make("Hopper-v5", max_episode_steps=200), actions, seed=3)
    fast_env = fast_envs.make("Hopper-v5", max_episode_steps=200)
    assert type(fast_env.unwrapped) is FastHopper and fast_env.spec.id == "Hopper-v5"
    fast_trace = _trace(fast_env, actions, seed=3)
    assert _same(gym_trace, fast_trace)
    ends = [s for s in gym_trace[1:] if len(s) == 5 and (s[2] or s[3])]
    assert any(s[2] for s in ends) and len(ends) > 5  # terminations (falls) were exercised


def test_fast_hopper_keeps_gymnasiums_options_and_checks():
    kwargs = {"terminate_when_unhealthy": False, "healthy_z_range": (0.9, 2.0),
              "exclude_current_positions_from_observation": False, "ctrl_cost_weight": 0.1}
    actions = np.random.default_rng(1).uniform(-1, 1, size=(500, 3))
    assert _same(_trace(gym.make("Hopper-v5", **kwargs), actions, seed=0),
                 _trace(fast_envs.make("Hopper-v5", **kwargs), actions, seed=0))
    env = fast_envs.make("Hopper-v5").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="Action dimension mismatch"):
        env.step(np.zeros(2))


def test_tasks_build_the_fast_class_and_stock_code_gymnasiums():
    assert type(get_task("hopper").make_env().unwrapped) is FastHopper
    with stock_code():
        assert type(get_task("hopper").make_env().unwrapped) is HopperEnv
    assert type(get_task("swimmer").make_env().unwrapped).__module__.startswith("gymnasium")  # no fast class
