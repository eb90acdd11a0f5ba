"""The task registry: one frozen record per environment, loaded from `datasets/configs/tasks.yaml`."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import gymnasium as gym
import yaml

from datasets import fast_envs
from datasets.errors import UserError, unknown
from datasets.paths import DATASETS_CONFIG_DIR
from datasets.settings import PositiveInt, check_settings


@dataclass(frozen=True)
class Task:
    name: str
    gym_id: str
    description: str
    max_episode_steps: PositiveInt
    paper_expert_return: float | None
    expert_return: float | None
    random_return: float | None
    standing_pose: dict | None = None  # hold-the-start-pose PD controller (benchmark/standing.py)
    standing_return: float | None = None  # that controller's mean return (20 episodes)
    standing_velocity: float | None = None  # and its mean forward velocity, m/s
    expert_velocity: float | None = None  # the shipped expert's mean forward velocity, m/s

    def make_env(self, **kwargs) -> gym.Env:
        """The gymnasium env, with the same numbers from less Python where `fast_envs` has its class."""
        return fast_envs.make(self.gym_id, max_episode_steps=self.max_episode_steps, **kwargs)

    def normalize(self, ret: float, expert_return: float | None = None) -> float:
        """(R - R_random) / (R_expert - R_random), with our expert unless `expert_return` is given
        (a user's recorded data); NaN when either reference is unknown."""
        expert = self.expert_return if expert_return is None else expert_return
        if expert is None or self.random_return is None:
            return float("nan")
        return (ret - self.random_return) / (expert - self.random_return)


@lru_cache(maxsize=None)
def tasks() -> dict[str, Task]:
    raw = yaml.safe_load((DATASETS_CONFIG_DIR / "tasks.yaml").read_text())
    try:
        return {name: check_settings(Task, {"name": name, **rec}, f"tasks.yaml, {name}") for name, rec in raw.items()}
    except ValueError as e:  # an edited registry: one line, not a traceback
        raise UserError(str(e)) from None


def get_task(name: str) -> Task:
    try:
        return tasks()[name]
    except KeyError:
        raise unknown("env", name, tasks()) from None
