"""PPO experts: train with Stable-Baselines3, evaluate on the clean env, store without pickle.

An expert is stored as `experts/<env>/policy.pt` (a dict of tensors: the SB3 policy weights and the
observation-normalisation statistics, loadable with `torch.load(weights_only=True)`) and
`experts/<env>/expert.json` (settings, the 100-episode evaluation, seeds, versions).
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml

from algorithms.core.loop import PPOHyperparameters
from benchmark.evaluation import evaluate
from benchmark.paths import CONFIG_DIR
from datasets.atomic import publish_dir, staging_dir, write_json
from datasets import rollout
from datasets.demos import Demonstrations
from datasets.errors import UserError, unknown
from datasets.paths import data_root
from datasets.settings import NonNegativeFloat, PositiveFloat, PositiveInt, Widths, check_settings
from datasets.store import COLLECT_SEED, DEMO_EPISODES, default_dataset_id
from datasets.tasks import Task, get_task
from datasets.versions import git_commit, package_versions

OBS_CLIP = 10.0  # VecNormalize's default clip_obs, applied identically at inference
EVAL_EPISODES = 100  # the paper's protocol for the expert's return


@dataclass(frozen=True)
class ExpertSettings(PPOHyperparameters):
    """One env's section of `benchmark/configs/expert_ppo.yaml` (PPO keywords, plus the budget);
    its rewards are scaled by VecNormalize."""

    steps: PositiveInt
    net_arch: Widths  # policy and value alike
    vf_coef: NonNegativeFloat = 0.5  # SB3's defaults where a section says nothing
    max_grad_norm: PositiveFloat = 0.5
    log_std_init: float | None = None


def expert_settings(env: str) -> dict[str, Any]:
    """The env's section as written (what expert.json records), checked against `ExpertSettings`."""
    table = yaml.safe_load((CONFIG_DIR / "expert_ppo.yaml").read_text())
    if env not in table:
        raise unknown("env for expert training", env, table)
    try:
        check_settings(ExpertSettings, table[env], f"expert_ppo.yaml, {env}")
    except ValueError as e:
        raise UserError(str(e)) from None
    return dict(table[env])


def expert_dir(env: str) -> Path:
    return data_root() / "experts" / env


def learner_settings(settings: dict[str, Any]) -> dict[str, Any]:
    """An expert's settings (`expert_ppo.yaml`) as the shared PPO factory reads them: one net_arch
    for policy and value, and SB3's own Adam eps (1e-5), which the shipped experts were trained with."""
    cfg = {k: v for k, v in settings.items() if k not in ("steps", "net_arch")}
    return {**cfg, "policy_hidden": settings["net_arch"], "value_hidden": settings["net_arch"],
            "activation": settings.get("activation", "tanh"), "adam_eps": 1e-5}


@dataclass
class ExpertPolicy:
    """A deterministic expert: normalise the observation with stored statistics, take the mean action."""

    policy: Any  # stable_baselines3 ActorCriticPolicy
    obs_mean: np.ndarray
    obs_var: np.ndarray
    meta: dict[str, Any]

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        return np.clip((obs - self.obs_mean) / np.sqrt(self.obs_var + 1e-8), -OBS_CLIP, OBS_CLIP)

    def act(self, obs: np.ndarray) -> np.ndarray:
        action, _ = self.policy.predict(self.normalize(obs).astype(np.float32), deterministic=True)
        return action

    @property
    def return_mean(self) -> float:
        return float(self.meta["evaluation"]["return_mean"])


def random_return(task: Task, episodes: int = EVAL_EPISODES, seed: int = 0) -> dict[str, float]:
    """The uniform-random policy's return, the zero point of normalised scores."""
    space = task.make_env().action_space
    space.seed(seed)
    return evaluate(lambda obs: np.stack([space.sample() for _ in obs]), task, episodes, seed)


def train_expert(env: str, steps: int | None = None, seed: int = 0, progress: bool = True,
                 eval_episodes: int = EVAL_EPISODES, force: bool = False) -> Path:
    """Train, evaluate and store an expert for `env`; returns its folder."""
    from stable_baselines3.common.vec_env import VecNormalize

    from algorithms.core.fast_sb3 import ListDummyVecEnv
    from algorithms.core.loop import make_ppo

    task = get_task(env)
    settings = expert_settings(env)
    if steps is not None:
        if steps < 1:
            raise UserError(f"--steps must be a positive number of env steps, got {steps}")
        settings["steps"] = steps
    final = expert_dir(env)
    if final.exists() and not force:
        raise UserError(f"an expert for {env!r} already exists at {final}; pass --force to replace it")

    torch.set_num_threads(1)
    vec = ListDummyVecEnv([task.make_env for _ in range(settings["n_envs"])])
    vec.seed(seed)
    vec = VecNormalize(vec, norm_obs=True, norm_reward=settings["normalize_reward"], clip_obs=OBS_CLIP)
    model = make_ppo(vec, learner_settings(settings), seed, budget=int(settings["steps"]))
    start = time.time()
    model.learn(total_timesteps=int(settings["steps"]), progress_bar=progress)
    train_s = time.time() - start

    state = {f"policy.{k}": v for k, v in model.policy.state_dict().items()}
    state["obs_mean"] = torch.as_tensor(vec.obs_rms.mean)
    state["obs_var"] = torch.as_tensor(vec.obs_rms.var)
    tmp = staging_dir(final)
    torch.save(state, tmp / "policy.pt")
    meta = {"env": env, "gym_id": task.gym_id, "seed": seed, "settings": settings,
            "train_seconds": round(train_s, 1), "git_commit": git_commit(),
            "versions": package_versions()}
    write_json(tmp / "expert.json", meta)
    expert = _load_from(tmp)
    meta["evaluation"] = evaluate(expert.act, task, eval_episodes, seed=10_000 + seed)
    write_json(tmp / "expert.json", meta)
    publish_dir(tmp, final)
    return final


def _load_from(folder: Path) -> ExpertPolicy:
    from stable_baselines3.common.policies import ActorCriticPolicy

    from algorithms.core.loop import policy_kwargs

    meta = json.loads((folder / "expert.json").read_text())
    task = get_task(meta["env"])
    env = task.make_env()
    state = torch.load(folder / "policy.pt", weights_only=True, map_location="cpu")
    policy = ActorCriticPolicy(env.observation_space, env.action_space, lambda _: 0.0,
                               **policy_kwargs(learner_settings(meta["settings"])))
    policy.load_state_dict({k[len("policy."):]: v for k, v in state.items() if k.startswith("policy.")})
    policy.eval()
    return ExpertPolicy(policy, state["obs_mean"].numpy(), state["obs_var"].numpy(), meta)


def load_expert(env: str) -> ExpertPolicy:
    get_task(env)
    folder = expert_dir(env)
    if not (folder / "policy.pt").exists():
        raise UserError(f"no expert for {env!r} at {folder}; train one with `bench expert --env {env}`")
    return _load_from(folder)


def collect(env: str, episodes: int = DEMO_EPISODES, seed: int = COLLECT_SEED) -> Demonstrations:
    """Roll out the stored expert deterministically for `episodes` clean episodes."""
    task, expert = get_task(env), load_expert(env)
    out = list(rollout.episodes(task.make_env(), expert.act, range(seed, seed + episodes)))
    returns = [ep.true_return for ep in out]
    meta = {"env": env, "source": default_dataset_id(env), "episodes": episodes,
            "reset_seeds": [seed, seed + episodes - 1], "expert_return": expert.return_mean,
            "expert_seed": expert.meta["seed"], "demo_return_mean": float(np.mean(returns)),
            "demo_return_std": float(np.std(returns))}
    return Demonstrations(tuple(out), meta)
