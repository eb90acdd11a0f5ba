"""Evaluation protocol: a deterministic policy on the clean env, scored with the true reward.

Episodes run side by side: every step, one batched call of the policy on the observations of all
episodes still running (a policy's forward pass at batch size 1 per step was most of the cost).
Each episode keeps its own env and start state, so the protocol is the sequential one's.

Every episode also records how far the agent moved forward (gymnasium's `x_position` in `info`,
reported by the v5 locomotion envs), so a policy that only stands (Hopper pays 1 per step alive)
is told apart from one that imitates (`benchmark.standing.stands_still`).
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from datasets.tasks import Task

Act = Callable[[np.ndarray], np.ndarray]  # observations (n, obs_dim) -> actions (n, act_dim)


def evaluate(act: Act, task: Task, episodes: int, seed: int, side_by_side: bool = True) -> dict[str, float]:
    """Mean and std of the true return of `act` over `episodes` clean episodes, with episode
    length and forward motion (displacement in metres, mean velocity in m/s).

    Episode k starts from `env.reset(seed=seed + k)`, so every policy evaluated with the same seed
    faces the same start states (paired comparisons). `side_by_side=False` runs the episodes one
    after another at batch size 1 (the previous protocol's cost, for `bench perf --baseline`).
    """
    if not side_by_side:
        parts = [_episodes(act, task, seed + k, 1) for k in range(episodes)]
        returns, lengths, displacement = (np.concatenate([p[i] for p in parts]) for i in range(3))
        return _summary(returns, lengths, displacement, parts[0][3])
    return _summary(*_episodes(act, task, seed, episodes))


def _summary(returns: np.ndarray, lengths: np.ndarray, displacement: np.ndarray, dt: float) -> dict[str, float]:
    return {"return_mean": float(np.mean(returns)), "return_std": float(np.std(returns)),
            "length_mean": float(np.mean(lengths)), "episodes": len(returns),
            "forward_displacement": float(np.mean(displacement)),
            "forward_velocity": float(np.mean(displacement / (lengths * dt)))}


def _episodes(act: Act, task: Task, seed: int, episodes: int):
    """Returns, lengths and forward displacements of episodes seed..seed+episodes-1, and the env's dt."""
    envs = [task.make_env() for _ in range(episodes)]
    obs, start_x = [], np.full(episodes, np.nan)
    for k, env in enumerate(envs):
        o, info = env.reset(seed=seed + k)
        obs.append(o)
        start_x[k] = info.get("x_position", np.nan)
    obs = np.asarray(obs)
    returns, lengths = np.zeros(episodes), np.zeros(episodes, dtype=np.int64)
    end_x = start_x.copy()
    running = np.arange(episodes)
    while len(running):
        actions = np.asarray(act(obs[running]))
        if actions.ndim != 2 or len(actions) != len(running):
            raise ValueError(f"a policy maps a batch of observations {obs[running].shape} to a batch of "
                             f"actions (n, action_dim); it returned shape {actions.shape}")
        still = []
        for k, action in zip(running, actions):
            obs[k], reward, terminated, truncated, info = envs[k].step(action)
            returns[k] += float(reward)
            lengths[k] += 1
            end_x[k] = info.get("x_position", np.nan)
            if not (terminated or truncated):
                still.append(k)
        running = np.asarray(still, dtype=np.int64)
    dt = envs[0].unwrapped.dt if episodes else 1.0
    for env in envs:
        env.close()
    return returns, lengths, end_x - start_x, dt
