"""Gymnasium's MuJoCo envs with the Python around the physics trimmed, bit for bit the same numbers.

Why (issue 14): on Hopper-v5 a step spent ~45% of its time outside MuJoCo in a cProfile of a
GAIL run: `is_healthy` computed twice per step (once for the reward, once for termination), each
time concatenating the whole state and reducing it with `np.all(np.logical_and(...))`, `np.clip`'s
dispatch for the observation, `dt` recomputed from the model, the action's shape checked through `np.array`.
`FastHopper.step` does gymnasium's `HopperEnv.step` once: the same simulation calls, the same
floating-point operations on the same values, the same observation, reward, termination and info
(tests/test_fast_envs.py compares whole episodes with `==` against gymnasium's class). Reset,
rendering and every attribute are gymnasium's.

`make` builds the env of a gym id with its fast class where there is one (the spec, and so
`env.spec.id` and the wrappers `gym.make` adds, unchanged); `FAST_ENVS_ENABLED` off (what
`stock_code()` in algorithms/core/fast_sb3.py does for `bench perf --baseline`) builds gymnasium's own.
"""
from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
from gymnasium.envs.mujoco.hopper_v5 import HopperEnv


class FastHopper(HopperEnv):
    """Hopper-v5 whose `step` computes each quantity once (module docstring)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._step_dt = self.dt  # model.opt.timestep * frame_skip: the same float every step

    def step(self, action):
        qpos, qvel = self.data.qpos, self.data.qvel
        x_position_before = qpos[0]
        if np.shape(action) != (self.model.nu,):  # MujocoEnv.do_simulation's check
            raise ValueError(f"Action dimension mismatch. Expected {(self.model.nu,)}, found {np.shape(action)}")
        self._step_mujoco_simulation(action, self.frame_skip)  # gymnasium's own simulation step
        x_position_after = qpos[0]
        x_velocity = (x_position_after - x_position_before) / self._step_dt

        position = qpos[1:] if self._exclude_current_positions_from_observation else qpos
        # np.clip(qvel, -10, 10) for finite and NaN entries alike, without its dispatch
        observation = np.concatenate((position, np.minimum(np.maximum(qvel, -10.0), 10.0)))

        # HopperEnv.is_healthy, once: every state entry after the first two inside the open range
        # (the min and max do what np.all(np.logical_and(lo < s, s < hi)) does, NaN included), z and
        # the angle inside theirs
        z, angle = qpos[1], qpos[2]
        state = np.concatenate((qpos[2:], qvel))
        min_state, max_state = self._healthy_state_range
        min_z, max_z = self._healthy_z_range
        min_angle, max_angle = self._healthy_angle_range
        is_healthy = bool(min_state < state.min() and state.max() < max_state
                          and min_z < z < max_z and min_angle < angle < max_angle)

        forward_reward = self._forward_reward_weight * x_velocity
        healthy_reward = is_healthy * self._healthy_reward
        ctrl_cost = self._ctrl_cost_weight * np.sum(np.square(action))
        reward = forward_reward + healthy_reward - ctrl_cost
        terminated = (not is_healthy) and self._terminate_when_unhealthy
        info = {
            "x_position": x_position_after,
            "z_distance_from_origin": qpos[1] - self.init_qpos[1],
            "x_velocity": x_velocity,
            "reward_forward": forward_reward,
            "reward_ctrl": -ctrl_cost,
            "reward_survive": healthy_reward,
        }
        if self.render_mode == "human":
            self.render()
        return observation, reward, terminated, False, info


FAST_ENVS = {"Hopper-v5": FastHopper}
FAST_ENVS_ENABLED = True


def make(gym_id: str, **kwargs) -> gym.Env:
    """`gym.make(gym_id, **kwargs)`, with the fast class of `gym_id` as its entry point where there is one."""
    if FAST_ENVS_ENABLED and gym_id in FAST_ENVS:
        return gym.make(dataclasses.replace(gym.spec(gym_id), entry_point=FAST_ENVS[gym_id]), **kwargs)
    return gym.make(gym_id, **kwargs)
