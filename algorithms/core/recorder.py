"""A VecEnv wrapper that records every transition of a rollout with the true reward and end flags.

It sits under VecNormalize, so it sees raw states: reward models learn on what the env emits,
and at an episode end it records the real final state (SB3's `terminal_observation`), never the
reset state. The true reward passes through untouched; the loop replaces PPO's rewards afterwards.
"""
from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper


class TransitionRecorder(VecEnvWrapper):
    def __init__(self, venv):
        super().__init__(venv)
        self._obs: np.ndarray | None = None
        self._actions: np.ndarray | None = None
        self.clear()
        self.finished_returns: list[float] = []
        self.finished_lengths: list[int] = []
        self._ep_return = np.zeros(self.num_envs)
        self._ep_length = np.zeros(self.num_envs, dtype=np.int64)

    def clear(self) -> None:
        self.steps: dict[str, list[np.ndarray]] = {k: [] for k in (
            "observations", "actions", "next_observations", "true_rewards", "dones", "truncated")}

    def reset(self):
        self._obs = self.venv.reset()
        return self._obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)
        self.venv.step_async(actions)

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        next_obs = obs.copy()
        truncated = np.zeros(self.num_envs, dtype=bool)
        for i, done in enumerate(dones):
            if done:
                next_obs[i] = infos[i]["terminal_observation"]
                truncated[i] = infos[i].get("TimeLimit.truncated", False)
        for key, value in (("observations", self._obs), ("actions", self._actions),
                           ("next_observations", next_obs), ("true_rewards", rewards),
                           ("dones", dones), ("truncated", truncated)):
            self.steps[key].append(np.array(value, copy=True))
        self._ep_return += rewards
        self._ep_length += 1
        for i in np.flatnonzero(dones):
            self.finished_returns.append(float(self._ep_return[i]))
            self.finished_lengths.append(int(self._ep_length[i]))
            self._ep_return[i], self._ep_length[i] = 0.0, 0
        self._obs = obs
        return obs, rewards, dones, infos

    def rollout(self) -> dict[str, np.ndarray]:
        """The recorded steps as arrays of shape (n_steps, n_envs, ...)."""
        return {k: np.stack(v) for k, v in self.steps.items()}

    def pop_episode_stats(self) -> dict[str, float]:
        stats = {}
        if self.finished_returns:
            stats = {"train_true_return": float(np.mean(self.finished_returns)),
                     "episode_length": float(np.mean(self.finished_lengths))}
        self.finished_returns, self.finished_lengths = [], []
        return stats
