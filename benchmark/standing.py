"""Telling a policy that only stands from one that moves forward.

On Hopper (1 per step alive, 1,000 steps) a policy that stays upright and still scores ~1,000,
about 0.29 of our expert: a learned reward that is positive but carries no information teaches
exactly that. Each env's reference is measured, not assumed: a hold-the-start-pose PD controller
(`standing_pose` in `datasets/configs/tasks.yaml`) is the standing policy, and its return and forward
velocity are stored beside the random policy's (`bench references --env NAME` remeasures them).

A run *stands still* when its final policy lives (mean episode length >= half the horizon) but
moves forward at less than `STANDING_FRACTION` of the way from the standing policy's velocity to
the expert's. A policy that falls at once is not standing; its score already says it is poor.
Half the horizon, not 90% as until session 23: a policy that stays in place and falls in some of
its episodes is the same failure (its return is the alive bonus, at the standing level), and 90%
let it through: GWIL's clean-Hopper seed 2 at `paper` (872 steps on average at -0.015 m/s, 0.25
normalised) and a twelve-seed GWIL run at 0.22 m/s (857 steps, 0.29) were not flagged. Runs in
place that fall before half the horizon (e.g. SAIL at 429 steps, 0.13) score under half the
standing return and are left to their score (docs/reproduction.md, "Stand-still flag").
"""
from __future__ import annotations

import numpy as np

from benchmark.evaluation import Act, evaluate
from datasets.tasks import Task

STANDING_FRACTION = 0.1  # of the standing -> expert velocity gap
LIVING_FRACTION = 0.5  # of the horizon (module docstring: 0.9 until session 23)
REFERENCE_SEED = 3_000_000  # start states of the reference measurements
REFERENCE_EPISODES = 20


def hold_pose_policy(task: Task) -> Act:
    """a = -kp * joint angle - kd * joint velocity, clipped to the action space: holds the pose."""
    pose = task.standing_pose
    if pose is None:
        raise ValueError(f"env {task.name!r} has no standing_pose in tasks.yaml")
    joints, velocities = list(pose["joint_obs"]), list(pose["joint_vel_obs"])
    space = task.make_env().action_space

    def act(obs: np.ndarray) -> np.ndarray:
        obs = np.atleast_2d(obs)
        return np.clip(-pose["kp"] * obs[:, joints] - pose["kd"] * obs[:, velocities], space.low, space.high)

    return act


def velocity_threshold(task: Task) -> float | None:
    """Forward velocity below which a living policy counts as standing (None: no references)."""
    if task.standing_velocity is None or task.expert_velocity is None:
        return None
    return task.standing_velocity + STANDING_FRACTION * (task.expert_velocity - task.standing_velocity)


def stands_still(task: Task, result: dict[str, float]) -> bool:
    """True when the evaluated policy lives through the episodes without moving forward."""
    threshold = velocity_threshold(task)
    if threshold is None or not np.isfinite(result.get("forward_velocity", np.nan)):
        return False
    lives = result["length_mean"] >= LIVING_FRACTION * task.max_episode_steps
    return bool(lives and result["forward_velocity"] < threshold)


def motion_references(task: Task, expert_act: Act | None,
                      episodes: int = REFERENCE_EPISODES) -> dict[str, float | None]:
    """The values stored in tasks.yaml: the standing policy's return and velocity, the expert's velocity."""
    standing = evaluate(hold_pose_policy(task), task, episodes, REFERENCE_SEED)
    expert = evaluate(expert_act, task, episodes, REFERENCE_SEED) if expert_act is not None else None
    return {"standing_return": round(standing["return_mean"], 2),
            "standing_velocity": round(standing["forward_velocity"], 4),
            "expert_velocity": round(expert["forward_velocity"], 4) if expert else None}
