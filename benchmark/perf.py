"""`bench perf`: training throughput side by side in one process, as ratios to bare SB3 PPO.

Rows: raw env steps/s with random actions; bare SB3 PPO with the project's PPO settings for the
env (same VecNormalize, no callback); then each algorithm's own training, with evaluation
excluded (the harness's evaluation costs the same for every method). Construction of the env
and the learner is timed for PPO and the algorithms alike; loading the demonstrations is not.
"""
from __future__ import annotations

import platform
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from algorithms import get_algorithm
from algorithms.base import env_settings
from benchmark.runner import RunContext, seed_everything
from benchmark.spec import make_spec
from benchmark.tasks import get_task
from datasets.anchor import random_episodes


class _TimingContext(RunContext):
    """A RunContext whose evaluations are skipped, so only training is timed."""

    def evaluate(self, act, env_steps: int = 0, updates: int = 0, **diagnostics):
        return {}

    def finish(self, act) -> None:
        self.final = {}


def raw_env_steps_per_s(env: str, steps: int) -> float:
    gym_env = get_task(env).make_env()
    gym_env.reset(seed=0)
    gym_env.action_space.seed(0)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = gym_env.step(gym_env.action_space.sample())
        if terminated or truncated:
            gym_env.reset()
    return steps / (time.perf_counter() - start)


def bare_ppo_steps_per_s(env: str, steps: int) -> float:
    from algorithms.core.loop import make_ppo, make_vec_env

    cfg = env_settings("ppo.yaml", env)
    start = time.perf_counter()  # construction counted, as it is for the algorithms
    _, norm = make_vec_env(get_task(env), cfg["n_envs"], 0)
    model = make_ppo(norm, cfg, seed=0)
    model.learn(total_timesteps=steps)
    return steps / (time.perf_counter() - start)


def algorithm_steps_per_s(algo: str, env: str, steps: int) -> float:
    """Budget units (env steps, or updates for offline methods) per second of training."""
    spec = make_spec(algo, env, "none", 0, "smoke", steps=steps)
    random_episodes.cache_clear()  # time a standalone run: TPIL collects its anchor every time
    with tempfile.TemporaryDirectory() as folder:
        seed_everything(0)
        ctx = _TimingContext(spec, Path(folder))
        start = time.perf_counter()
        get_algorithm(algo).train(ctx)
        elapsed = time.perf_counter() - start
        ctx.close()
    return steps / elapsed


def measure(algos: list[str], env: str, steps: int, repeats: int = 3) -> dict[str, dict[str, float]]:
    """Median over `repeats` interleaved rounds (after a warm-up), so drift and warm-up effects hit
    every row alike; ratios are taken to bare PPO's median."""
    torch.set_num_threads(1)
    np.random.seed(0)
    ppo_cfg = env_settings("ppo.yaml", env)
    rollout = ppo_cfg["n_steps"] * ppo_cfg["n_envs"]
    steps = -(-steps // rollout) * rollout  # PPO learns in whole rollouts: time whole rollouts
    bare_ppo_steps_per_s(env, 512)  # warm-up: imports, allocator, MuJoCo model load
    rows = {"env_random_actions": lambda: raw_env_steps_per_s(env, steps),
            "sb3_ppo": lambda: bare_ppo_steps_per_s(env, steps),
            **{algo: (lambda a=algo: algorithm_steps_per_s(a, env, steps)) for algo in algos}}
    samples: dict[str, list[float]] = {name: [] for name in rows}
    for _ in range(repeats):
        for name, fn in rows.items():
            samples[name].append(fn())
    ppo = float(np.median(samples["sb3_ppo"]))
    return {name: {"steps_per_s": float(np.median(v)), "ratio_to_ppo": float(np.median(v)) / ppo,
                   "samples": [round(x, 1) for x in v]} for name, v in samples.items()}


def machine() -> str:
    return f"{platform.processor() or platform.machine()}, {platform.system()}, torch {torch.__version__}, 1 thread"
