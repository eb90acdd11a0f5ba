"""GWIL with SB3 SAC, as in the original: an episode's rewards are known only once it has ended.

SAC trains once per finished episode (`train_freq = (1, "episode")`, as many gradient steps as
the episode had env steps). Before that update, the callback overwrites the episode's rewards in
the replay buffer (stored by SB3 with the true reward, which SAC never trains on) with the GW
rewards. Observations are raw (no VecNormalize: SAC's replay buffer would hold stale statistics).
"""
from __future__ import annotations

import numpy as np
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import configure as configure_logger
from stable_baselines3.common.vec_env import DummyVecEnv

from algorithms.context import RunContext
from algorithms.core.loop import EvalSchedule, relabel_and_learn
from algorithms.core.reward_model import RewardModel
from algorithms.mlp import ACTIVATIONS
from algorithms.policy_io import from_sac

SAC_KEYS = ("learning_rate", "buffer_size", "batch_size", "tau", "gamma", "ent_coef")


class EpisodeRelabelCallback(BaseCallback):
    def __init__(self, reward_model: RewardModel, budget: int, schedule: EvalSchedule, timings: dict[str, float]):
        super().__init__()
        self.reward_model, self.budget, self.schedule, self.timings = reward_model, budget, schedule, timings
        self.start = 0
        self.diagnostics: dict[str, float] = {}

    def _on_rollout_start(self) -> None:  # after the previous episode's SAC update
        self.schedule.evaluate_due(self.num_timesteps, self.diagnostics)
        self.start = self.model.replay_buffer.pos

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        buffer = self.model.replay_buffer
        n = (buffer.pos - self.start) % buffer.buffer_size or buffer.buffer_size
        rows = (self.start + np.arange(n)) % buffer.buffer_size
        episode = {"observations": buffer.observations[rows, 0], "actions": buffer.actions[rows, 0],
                   "next_observations": buffer.next_observations[rows, 0],
                   "true_rewards": buffer.rewards[rows, 0].astype(np.float64),
                   "dones": buffer.dones[rows, 0].astype(bool), "truncated": buffer.timeouts[rows, 0].astype(bool),
                   "segment_ids": np.zeros(n, dtype=np.int64)}
        learned, diagnostics = relabel_and_learn(self.reward_model, episode, self.num_timesteps, self.budget,
                                                 self.timings)
        buffer.rewards[rows, 0] = learned
        self.diagnostics = {**diagnostics, "train_true_return": float(episode["true_rewards"].sum()),
                            "episode_length": float(n)}


def train_gwil_sac(ctx: RunContext, reward_model: RewardModel) -> None:
    cfg = ctx.config["sac"]
    env = DummyVecEnv([ctx.task.make_env])
    env.seed(ctx.seed)
    policy_kwargs = {"net_arch": list(cfg["hidden"]), "activation_fn": ACTIVATIONS[cfg["activation"]]}
    model = SAC("MlpPolicy", env, seed=ctx.seed, device="cpu", verbose=0, policy_kwargs=policy_kwargs,
                train_freq=(1, "episode"), gradient_steps=-1,
                learning_starts=min(cfg["learning_starts"], ctx.budget // 4),
                **{**{k: cfg[k] for k in SAC_KEYS}, "buffer_size": min(cfg["buffer_size"], ctx.budget)})
    model.set_logger(configure_logger(str(ctx.tensorboard_dir), ["tensorboard"]))  # SAC's losses, as PPO's in the loop

    def act(obs: np.ndarray) -> np.ndarray:
        return model.predict(obs, deterministic=True)[0]

    def on_eval(env_steps: int, diagnostics: dict) -> None:
        ctx.evaluate(act, env_steps=env_steps, **diagnostics)

    callback = EpisodeRelabelCallback(reward_model, ctx.budget, EvalSchedule(sorted(ctx.eval_points), on_eval),
                                      ctx.timings)
    model.learn(total_timesteps=ctx.budget, callback=callback)
    callback.schedule.evaluate_due(model.num_timesteps, callback.diagnostics, final=True)
    ctx.finish(act, from_sac(model))
