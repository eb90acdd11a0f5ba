"""Anchor buffers: non-expert data in the noisy domain (paper §4.2).

`shuffle` (DIDA's anchor-buffer-shuffle): the noisy expert's states and next states permuted
independently, so every (s, s') pair is broken and no longer follows the dynamics, while each state
keeps the noisy domain. `random` (TPIL's anchor-buffer-random): random-policy rollouts in the clean
env passed through the very same noise operator as the expert data.
"""
from __future__ import annotations

import itertools
from dataclasses import replace
from functools import lru_cache

import numpy as np

from datasets import rollout
from datasets.demos import Demonstrations
from datasets.noise import draw_noise
from datasets.tasks import get_task

ANCHORS = {
    "shuffle": "noisy expert transitions with s and s' permuted independently (DIDA)",
    "random": "random-policy rollouts in the clean env, through the same noise operator (TPIL)",
}


def broken_pairing(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Two permutations of range(n) that never pair an index with itself (n >= 2)."""
    first = rng.permutation(n)
    shift = rng.integers(1, n)  # a cyclic shift by 1..n-1 is a derangement
    second = first[(np.arange(n) + shift) % n]
    return first, second


def shuffle_anchor(noisy: dict[str, np.ndarray], seed: int) -> dict[str, np.ndarray]:
    """From noisy transitions, an anchor buffer of the same size with (s, s') pairs broken."""
    rng = np.random.default_rng([seed, 0xA7C4])
    first, second = broken_pairing(len(noisy["observations"]), rng)
    return {"observations": noisy["observations"][first],
            "next_observations": noisy["next_observations"][second],
            "actions": noisy["actions"][first]}


@lru_cache(maxsize=4)
def random_episodes(env: str, seed: int, n_transitions: int) -> Demonstrations:
    """Clean random-policy episodes with at least `n_transitions` steps. Cached per process: a
    sweep worker runs TPIL under many noises with the same (env, seed), and the rollouts (about
    17 s for 50k Hopper steps) do not depend on the noise. Treat the result as read-only."""
    gym_env = get_task(env).make_env()
    gym_env.action_space.seed(seed)
    episodes, total = [], 0
    for episode in rollout.episodes(gym_env, rollout.random_actions(gym_env),
                                    (seed * 100_003 + i for i in itertools.count())):
        episodes.append(replace(episode, rewards=np.zeros(len(episode))))  # rewards are not kept
        total += len(episode)
        if total >= n_transitions:
            break
    return Demonstrations(tuple(episodes), {"env": env})


def random_anchor(env: str, noise: str, seed: int, n_transitions: int) -> dict[str, np.ndarray]:
    """At least `n_transitions` random-policy transitions, noised like the expert data, cut to size."""
    demos = random_episodes(env, seed, n_transitions)
    operator = draw_noise(noise, env, demos.obs_dim, seed)
    rows = demos.with_states(operator(demos.states())).transitions()
    return {k: rows[k][:n_transitions] for k in ("observations", "next_observations", "actions")}
