"""GWIL (Fickinger et al. 2021, Gromov-Wasserstein imitation learning) on the shared core.

Per imitator episode, the Gromov-Wasserstein coupling T between the episode's states and one
expert episode's (noisy) states, each side's Euclidean distance matrix divided by its maximum,
uniform marginals, square loss (POT's `ot.gromov.gromov_wasserstein`). GW only compares
distances *within* each domain, so it never needs the two state spaces to match: a permutation of
the state's coordinates (shuffle noise) leaves it exactly unchanged, a general matrix does not.

Step reward (the paper's Eq. 5 up to a constant): the step's share of the GW distance,
c_i = sum_j T_ij sum_kl (Da_ik - De_jl)^2 T_kl, as r_i = 1 - n c_i.

Where this follows the original and where it deviates, and why:
- follows: distances normalised by their max, uniform marginals, coupling per episode against
  one expert trajectory (episode `expert_episode` of the noisy demonstrations), reward from the
  coupling's per-step cost, on states only.
- deviates: the reward is shifted by +1 (the paper uses -n c_i). With the distances in [0, 1],
  n c_i is in [0, 1], so r is in [0, 1]: positive like the core's adversarial reward, so on envs
  that end early (Hopper) surviving is not penalised; an episode's ranking of steps is unchanged.
- deviates: the learner is the core's PPO, not SAC, so every method shares one learner and one
  budget; `gwil-sac` follows the original with SB3 SAC.
- deviates: an episode cut by the end of a PPO rollout is coupled on its part inside the rollout.
- cost: episodes longer than `max_points` (100) and the expert trajectory beyond
  `expert_points` (50) are subsampled at a fixed stride in time; each step gets its stride
  representative's reward. Early Hopper rollouts hold ~80 short episodes, each one GW solve
  (about 10 exact-EMD iterations), so the expert side sets the cost: at 250 points GWIL ran at
  0.2x bare PPO (docs/tuning.md).
"""
from __future__ import annotations

import numpy as np
import ot
from scipy.spatial.distance import cdist

from algorithms.base import Algorithm
from algorithms.core.loop import train_with_reward_model
from algorithms.core.reward_model import Batch


def normalised_distances(states: np.ndarray) -> np.ndarray:
    """Euclidean distances within one domain, divided by their maximum (all-zero stays zero)."""
    d = cdist(states, states)
    top = d.max()
    return d / top if top > 0 else d


def gw_coupling(da: np.ndarray, de: np.ndarray) -> np.ndarray:
    """The GW coupling between two sets of points given their distance matrices, uniform marginals."""
    p, q = ot.unif(len(da)), ot.unif(len(de))
    return ot.gromov.gromov_wasserstein(da, de, p, q, loss_fun="square_loss")


def gw_step_costs(da: np.ndarray, de: np.ndarray, coupling: np.ndarray) -> np.ndarray:
    """c_i = sum_j T_ij sum_kl (da_ik - de_jl)^2 T_kl: each agent point's share (sums to GW)."""
    p, q = coupling.sum(1), coupling.sum(0)
    pair_cost = (da ** 2 @ p)[:, None] + (de ** 2 @ q)[None, :] - 2 * da @ coupling @ de.T
    return (coupling * pair_cost).sum(1)


def stride_for(n: int, max_points: int) -> int:
    return int(np.ceil(n / max_points))


def gw_rewards(states: np.ndarray, expert_distances: np.ndarray, max_points: int) -> tuple[np.ndarray, float]:
    """Rewards 1 - n c_i of one episode's states against the expert's, and the GW distance."""
    stride = stride_for(len(states), max_points)
    kept = states[::stride]
    da = normalised_distances(kept)
    coupling = gw_coupling(da, expert_distances)
    costs = gw_step_costs(da, expert_distances, coupling)
    rewards = 1.0 - len(kept) * costs
    return np.repeat(rewards, stride)[:len(states)], float(costs.sum())


class GwilRewardModel:
    """No learned parameters: the reward of a rollout is a function of its episodes alone."""

    def __init__(self, expert_states: np.ndarray, cfg: dict):
        self.max_points = cfg["max_points"]
        kept = expert_states[::stride_for(len(expert_states), cfg["expert_points"])]
        self.expert_distances = normalised_distances(kept)
        self.last_gw: list[float] = []

    def rewards(self, batch: Batch) -> np.ndarray:
        out = np.empty(len(batch["next_observations"]))
        self.last_gw = []
        for segment in np.unique(batch["segment_ids"]):
            rows = np.flatnonzero(batch["segment_ids"] == segment)  # in time order
            out[rows], gw = gw_rewards(batch["next_observations"][rows], self.expert_distances,
                                       self.max_points)
            self.last_gw.append(gw)
        return out

    def update(self, batch: Batch, progress: float) -> dict[str, float]:
        return {"gw_distance": float(np.mean(self.last_gw)), "gw_segments": float(len(self.last_gw))}


def expert_trajectory(ctx) -> np.ndarray:
    """The (noisy) states s_1..s_T of the one expert episode GWIL imitates."""
    return ctx.demos.episodes[ctx.config["expert_episode"]].states[1:]


def train(ctx) -> None:
    train_with_reward_model(ctx, GwilRewardModel(expert_trajectory(ctx), ctx.config))


def train_sac(ctx) -> None:
    from algorithms.gwil_sac import train_gwil_sac
    train_gwil_sac(ctx, GwilRewardModel(expert_trajectory(ctx), ctx.config))


GWIL_VARIANTS = [
    Algorithm("gwil", "GWIL: Gromov-Wasserstein coupling of each episode with an expert trajectory, PPO learner",
              train, offline=False, config_file="gwil.yaml"),
    Algorithm("gwil-sac", "GWIL with SB3 SAC as in the original (rewards set when an episode ends)",
              train_sac, False, "gwil.yaml", kind="variant"),
]
