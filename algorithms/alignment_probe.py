"""The domain-adversarial reward model alone, against a fixed imitator: does it align the domains
and does its reward transfer across them?

No policy, no PPO: each round the model gets a batch of N transitions drawn from a fixed pool
(clean random-policy rollouts; the clean expert's own transitions, a perfect imitator; or
`mixed`, as many of each, an imitator half way there, the case training meets), then
`update`, as the loop would call it. Reported per round: p_acc (the model's), p_acc on the fresh
embeddings before D_n's update, alpha, the embedding-norm ratio imitator / noisy expert; at chosen
rounds the AUC with which the reward ranks held-out clean expert transitions above held-out clean
random-policy ones (both in the clean domain, as the imitator's), and the mean reward of each and
of the expert's states held still (what standing there is paid). The held-out expert episodes
are the last `holdout_episodes` of the dataset; the model's noisy expert buffer holds only the
others.

    python -m algorithms.alignment_probe --noise shuffle --seeds 0,1 --imitator random,expert \
        --rounds 300 --set input_scaling=fixed
"""
from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass

import numpy as np
import torch
import yaml
from sklearn.metrics import roc_auc_score

from algorithms import ALGORITHMS
from algorithms.domain_adversarial import DomainAdversarialRewardModel
from datasets.anchor import random_anchor, random_episodes, shuffle_anchor
from datasets.demos import Demonstrations
from datasets.prepare import noisy_demonstrations

QUICK_ROUNDS = 147  # rollouts of 2048 env steps in the `quick` preset: the lambda ramp's horizon


@dataclass
class ProbeData:
    expert: dict[str, np.ndarray]  # noisy expert transitions (training episodes)
    anchor: dict[str, np.ndarray]
    imitator: dict[str, np.ndarray]  # the fixed imitator pool (clean domain)
    heldout_expert: dict[str, np.ndarray]  # clean expert transitions of held-out episodes
    heldout_random: dict[str, np.ndarray]  # clean random-policy transitions of held-out episodes


def _split(demos: Demonstrations, n_first: int) -> tuple[dict, dict]:
    first = Demonstrations(demos.episodes[:n_first], demos.meta).transitions()
    rest = Demonstrations(demos.episodes[n_first:], demos.meta).transitions()
    return first, rest


def _half_and_half(a: dict, b: dict, seed: int) -> dict:
    """As many rows of `a` as `b` has (drawn without replacement), then all of `b`'s."""
    n = min(len(a["observations"]), len(b["observations"]))
    rows = np.random.default_rng([seed, 11]).choice(len(a["observations"]), n, replace=False)
    keys = ("observations", "next_observations", "actions")
    return {k: np.concatenate([a[k][rows], b[k][:n]]) for k in keys}


def probe_data(env: str, noise: str, seed: int, imitator: str, holdout_episodes: int = 10,
               random_transitions: int = 12_000, anchor: str = "shuffle") -> ProbeData:
    noisy = noisy_demonstrations(env, noise, seed)
    clean = noisy_demonstrations(env, "none", seed)
    n_train = len(noisy.episodes) - holdout_episodes
    expert, _ = _split(noisy, n_train)
    clean_train, heldout_expert = _split(clean, n_train)
    rand = random_episodes(env, seed, random_transitions)
    n_rand = int(0.8 * len(rand.episodes))
    random_train, heldout_random = _split(rand, n_rand)
    if anchor == "shuffle":
        anchor_rows = shuffle_anchor(expert, seed)
    else:  # TPIL's: random-policy rollouts through the expert's operator, as many rows
        anchor_rows = random_anchor(env, noise, seed, len(expert["observations"]))
    pools = {"random": random_train, "expert": clean_train, "mixed": _half_and_half(clean_train, random_train, seed)}
    if imitator not in pools:
        raise ValueError(f"unknown imitator {imitator!r}; valid: {', '.join(pools)}")
    return ProbeData(expert, anchor_rows, pools[imitator], heldout_expert, heldout_random)


def ranking_auc(model: DomainAdversarialRewardModel, data: ProbeData) -> float:
    """P(reward of a held-out clean expert transition > that of a held-out clean random one)."""
    r_e = model.rewards(data.heldout_expert, domain="imitator")
    r_r = model.rewards(data.heldout_random, domain="imitator")
    return float(roc_auc_score(np.r_[np.ones(len(r_e)), np.zeros(len(r_r))], np.r_[r_e, r_r]))


def reward_levels(model: DomainAdversarialRewardModel, data: ProbeData) -> dict[str, float]:
    """Mean reward per step of held-out clean expert transitions, of the same states held still
    (s, s): what a policy that stops there is paid, and of held-out clean random transitions."""
    e, r = data.heldout_expert, data.heldout_random
    still = {"observations": e["observations"], "next_observations": e["observations"]}
    return {name: round(float(model.rewards(rows, domain="imitator").mean()), 3)
            for name, rows in (("expert", e), ("still", still), ("random", r))}


def make_model(env: str, data: ProbeData, seed: int, algo: str = "dida", overrides: dict | None = None
               ) -> DomainAdversarialRewardModel:
    cfg = ALGORITHMS[algo].reward_model_config(env, overrides)
    return DomainAdversarialRewardModel(data.expert, data.anchor, cfg, seed)


def run_probe(env: str, noise: str, seed: int, imitator: str, rounds: int,
              auc_rounds: tuple[int, ...] = (), overrides: dict | None = None, algo: str = "dida",
              horizon: int = QUICK_ROUNDS, data: ProbeData | None = None) -> dict:
    """Train the reward model alone for `rounds` rounds; progress q = round / horizon (capped at 1)."""
    torch.manual_seed(seed)
    data = data or probe_data(env, noise, seed, imitator,
                              anchor=ALGORITHMS[algo].config(env)["anchor"] if overrides is None
                              else {**ALGORITHMS[algo].config(env), **overrides}["anchor"])
    model = make_model(env, data, seed, algo, overrides)
    rng = np.random.default_rng([seed, 7])
    pool, n = data.imitator, model.cfg["batch_size"]
    trajectory, aucs, levels = [], {}, {}
    for r in range(1, rounds + 1):
        rows = rng.integers(len(pool["observations"]), size=n)
        batch = {k: pool[k][rows] for k in ("observations", "next_observations")}
        stats = model.update(batch, progress=min(1.0, (r - 1) / horizon))
        # D_p's accuracy on imitator rows is absent on rounds without any (alpha 0)
        trajectory.append({k: stats.get(k, float("nan")) for k in (
            "p_acc", "p_acc_before_update", "alpha", "embedding_norm_ratio", "imitator_reward_mean",
            "imitator_reward_std", "policy_disc_acc_imitator")})
        if r in auc_rounds:
            aucs[r], levels[r] = ranking_auc(model, data), reward_levels(model, data)
    return {"env": env, "noise": noise, "seed": seed, "imitator": imitator, "rounds": rounds,
            "trajectory": trajectory, "auc": aucs, "reward": levels, "model": model}


def summary(result: dict, at: tuple[int, ...]) -> dict:
    traj = result["trajectory"]
    out = {k: result[k] for k in ("noise", "seed", "imitator")}
    for r in at:
        t = traj[r - 1]
        out[r] = {"p_acc": round(t["p_acc_before_update"], 3), "p_acc_model": round(t["p_acc"], 3),
                  "alpha": round(t["alpha"], 3),
                  "norm_ratio": round(t["embedding_norm_ratio"], 2),
                  "auc": round(result["auc"][r], 3) if r in result["auc"] else None,
                  "reward": result["reward"].get(r)}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="hopper")
    parser.add_argument("--algo", default="dida")
    parser.add_argument("--noise", default="shuffle,none")
    parser.add_argument("--seeds", default="0,1")
    parser.add_argument("--imitator", default="random,expert")
    parser.add_argument("--rounds", type=int, default=300)
    parser.add_argument("--at", default="1,13,50,150,300", help="rounds to report (AUC measured there)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="a reward-model setting (YAML value), repeatable")
    args = parser.parse_args()
    torch.set_num_threads(1)
    if any("=" not in item for item in args.set):
        parser.error(f"--set takes KEY=VALUE, got {next(i for i in args.set if '=' not in i)!r}")
    overrides = {k: yaml.safe_load(v) for k, v in (s.split("=", 1) for s in args.set)}
    try:
        ALGORITHMS[args.algo].reward_model_config(args.env, overrides)
    except ValueError as e:
        parser.error(str(e))
    at = tuple(int(r) for r in args.at.split(",") if int(r) <= args.rounds)
    for noise in args.noise.split(","):
        for seed in (int(s) for s in args.seeds.split(",")):
            for imitator in args.imitator.split(","):
                t0 = time.time()
                res = run_probe(args.env, noise, seed, imitator, args.rounds, at, overrides or None, args.algo)
                print(json.dumps({**summary(res, at), "settings": overrides,
                                  "seconds": round(time.time() - t0, 1)}), flush=True)


if __name__ == "__main__":
    main()
