"""Evaluation protocol: a deterministic policy on the clean env, scored with the true reward."""
from __future__ import annotations

from typing import Callable

import numpy as np

from benchmark.tasks import Task

Act = Callable[[np.ndarray], np.ndarray]


def evaluate(act: Act, task: Task, episodes: int, seed: int) -> dict[str, float]:
    """Mean and std of the true return of `act` over `episodes` clean episodes.

    Episode k starts from `env.reset(seed=seed + k)`, so every policy evaluated with the same seed
    faces the same start states (paired comparisons).
    """
    env = task.make_env()
    returns, lengths = [], []
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed + ep)
        done, total, steps = False, 0.0, 0
        while not done:
            obs, reward, terminated, truncated, _ = env.step(act(obs))
            total += float(reward)
            steps += 1
            done = terminated or truncated
        returns.append(total)
        lengths.append(steps)
    env.close()
    return {"return_mean": float(np.mean(returns)), "return_std": float(np.std(returns)),
            "length_mean": float(np.mean(lengths)), "episodes": episodes}
