"""One way to step a single gymnasium env with a policy, for every loop that needs whole episodes or a
stream of steps: the expert's demonstrations (`benchmark/expert.py`), random-policy anchors
(`datasets/anchor.py`), SAIL's first inverse-dynamics data (`algorithms/sail.py`) and `bench eval
--video` (`benchmark/playback.py`).

Two loops keep their own, on purpose: the evaluation protocol steps all its episodes side by side
with one batched forward pass per step (`benchmark/evaluation.py`), and `bench perf`'s raw-env row
times the bare env, which any helper around it would slow down.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium.spaces import Box

from datasets.demos import Episode

Act = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Step:
    obs: np.ndarray
    action: np.ndarray
    reward: float
    next_obs: np.ndarray
    terminated: bool
    truncated: bool
    info: dict[str, Any]


def steps(env, act: Act, reset_seeds: Iterable[int | None],
          on_reset: Callable[[np.ndarray], None] | None = None) -> Iterator[Step]:
    """The steps of consecutive episodes, episode k starting from `env.reset(seed=reset_seeds[k])`
    (None: no reseeding, the env's generator carries on); `on_reset(obs)` sees each start state."""
    for seed in reset_seeds:
        obs, _ = env.reset(seed=seed)
        if on_reset is not None:
            on_reset(obs)
        while True:
            action = act(obs)
            next_obs, reward, terminated, truncated, info = env.step(action)
            yield Step(obs, action, reward, next_obs, terminated, truncated, info)
            if terminated or truncated:
                break
            obs = next_obs


def episodes(env, act: Act, reset_seeds: Iterable[int | None]) -> Iterator[Episode]:
    """Whole episodes, one per reset seed (lazily: stop iterating when you have enough)."""
    for seed in reset_seeds:
        states: list[np.ndarray] = []
        actions: list[np.ndarray] = []
        rewards: list[float] = []
        for step in steps(env, act, [seed]):
            states.append(step.obs)
            actions.append(step.action)
            rewards.append(step.reward)
        states.append(step.next_obs)
        yield Episode(np.asarray(states), np.asarray(actions), np.asarray(rewards),
                      bool(step.terminated), bool(step.truncated))


def random_actions(env) -> Act:
    """Uniform random actions from the env's own action space (seed it with `env.action_space.seed`).

    For a bounded float Box (every task here) this is `Box.sample`'s own draw, `uniform(low, high)`
    on the space's generator, without its per-call interval masks: the same actions from the same
    seed (tests/test_datasets.py), 2.7 s for 50k draws against `Box.sample`'s 6.7 s on the EPYC VM
    (a 50k-step random anchor, TPIL's, takes 21-35 s there)."""
    space = env.action_space
    if isinstance(space, Box) and space.dtype.kind == "f" and space.is_bounded("both"):
        low, high = space.low.astype(np.float64), space.high.astype(np.float64)
        return lambda obs: space.np_random.uniform(low, high).astype(space.dtype)
    return lambda obs: space.sample()
