"""The one reward-learning loop: SB3 PPO collects a rollout, the reward model relabels it, learns
from it, and PPO updates on the relabelled rollout. No copy of PPO; no per-method loop.

Order per rollout (DIDA Algorithm 1, lines 6-21): rewards from the current reward model for the
whole rollout in one batched call; then the reward model's update (it does not touch the rollout
buffer); SB3's bootstrap on truncation kept (terminations are not bootstrapped); returns and
advantages recomputed; then PPO's own update on the relabelled buffer.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, Callable, Literal, get_args

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Logger, configure as configure_logger
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.utils import LinearSchedule, obs_as_tensor
from stable_baselines3.common.vec_env import VecNormalize

from algorithms.context import RunContext, timed
from algorithms.core.fast_sb3 import FastPPO, ListDummyVecEnv
from algorithms.core.recorder import TransitionRecorder
from algorithms.core.reward_model import RewardModel
from algorithms.mlp import ACTIVATIONS
from algorithms.policy_io import from_ppo
from datasets.errors import NonFiniteError
from datasets.settings import Discount, NonNegativeFloat, PositiveFloat, PositiveInt, Probability, Range, Widths

PPO_KEYS = ("n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda", "clip_range", "ent_coef",
            "vf_coef", "max_grad_norm")

LearningRateSchedule = Literal["constant", "linear"]
ADAM_EPS = 1e-8  # PyTorch's default; see `policy_kwargs`


Activation = Literal["tanh", "relu"]  # algorithms/mlp.py's ACTIVATIONS


@dataclass(frozen=True)
class PPOHyperparameters:
    """What the methods' learner settings and an expert's (benchmark/expert.py) both must give."""

    n_envs: PositiveInt
    n_steps: PositiveInt
    batch_size: Annotated[int, Range(low=2)]  # SB3 refuses minibatches of one row
    n_epochs: PositiveInt
    learning_rate: PositiveFloat
    gamma: Discount
    gae_lambda: Probability
    clip_range: PositiveFloat
    ent_coef: float
    activation: Activation
    normalize_reward: bool  # scale rewards by the running std of the discounted return


@dataclass(frozen=True)
class LearnerSettings(PPOHyperparameters):
    """`algorithms/configs/ppo.yaml`, with a method's own `ppo:` section merged on top."""

    vf_coef: NonNegativeFloat
    max_grad_norm: PositiveFloat
    policy_hidden: Widths
    value_hidden: Widths
    learning_rate_schedule: LearningRateSchedule = "constant"
    # env steps over which `linear` reaches 0; None: the run's own budget. A fixed horizon makes a
    # shorter run the first part of a longer one (docs/tuning.md, "The learning rate's schedule")
    learning_rate_horizon: PositiveInt | None = None
    adam_fused: bool = False
    adam_eps: PositiveFloat = ADAM_EPS
    log_std_init: float | None = None  # set: no orthogonal init (RL-Zoo's HalfCheetah expert)

    def __post_init__(self):
        check_horizon(self.learning_rate_schedule, self.learning_rate_horizon)


def check_horizon(schedule: str, horizon: int | None) -> None:
    """A learning-rate horizon only shapes the linear decay: refused beside any other schedule."""
    if horizon is not None and schedule != "linear":
        raise ValueError(f"learning_rate_horizon applies to learning_rate_schedule linear only (it is {schedule!r})")


class ReturnScaler:
    """Divide rewards by the running std of the discounted return (VecNormalize's reward rule)."""

    def __init__(self, n_envs: int, gamma: float):
        self.stats = RunningMeanStd(shape=())
        self.ret = np.zeros(n_envs)
        self.gamma = gamma

    def __call__(self, rewards: np.ndarray, dones: np.ndarray) -> np.ndarray:
        """rewards, dones: (n_steps, n_envs), in time order."""
        returns = np.empty_like(rewards)
        for t in range(len(rewards)):
            self.ret = self.ret * self.gamma + rewards[t]
            returns[t] = self.ret
            self.ret[dones[t]] = 0.0
        self.stats.update(returns.reshape(-1))
        return rewards / np.sqrt(self.stats.var + 1e-8)


@dataclass(frozen=True)
class HorizonDecay:
    """A linear decay to 0 at `horizon` env steps, in SB3's terms (progress remaining over a
    `budget`-step run): rate * max(0, 1 - steps / horizon)."""

    rate: float
    budget: int
    horizon: int

    def __call__(self, progress_remaining: float) -> float:
        steps = (1.0 - progress_remaining) * self.budget
        return self.rate * max(0.0, 1.0 - steps / self.horizon)


def learning_rate(ppo_cfg: dict[str, Any], budget: int | None = None) -> float | LinearSchedule | HorizonDecay:
    """`learning_rate`, constant or (`learning_rate_schedule: linear`) decayed to 0 at the end of
    the budget, or at `learning_rate_horizon` env steps when that is set (then the budget is needed;
    a horizon equal to it gives the budget's decay itself, so such a run is the one made without it)."""
    schedule = ppo_cfg.get("learning_rate_schedule", "constant")
    if schedule not in get_args(LearningRateSchedule):  # a caller that skipped the spec's check
        valid = ", ".join(get_args(LearningRateSchedule))
        raise ValueError(f"unknown learning_rate_schedule {schedule!r}; valid: {valid}")
    rate, horizon = ppo_cfg["learning_rate"], ppo_cfg.get("learning_rate_horizon")
    check_horizon(schedule, horizon)
    if schedule == "constant":
        return rate
    if horizon is not None and budget is None:
        raise ValueError("learning_rate_horizon needs the run's budget (make_ppo's `budget`)")
    if horizon is None or horizon == budget:  # a horizon at the budget is the budget's decay, float for float
        return LinearSchedule(rate, 0.0, 1.0)
    return HorizonDecay(rate, budget, horizon)


def policy_kwargs(ppo_cfg: dict[str, Any]) -> dict[str, Any]:
    """SB3's `policy_kwargs` for an actor-critic with the settings' networks and Adam."""
    kwargs: dict[str, Any] = {
        "net_arch": {"pi": list(ppo_cfg["policy_hidden"]), "vf": list(ppo_cfg["value_hidden"])},
        "activation_fn": ACTIVATIONS[ppo_cfg["activation"]],
        # fused Adam: the same update in one kernel per step instead of a loop over parameters
        # (PPO's 320 small minibatch steps per rollout were overhead-bound). Passing any optimizer
        # keyword replaces SB3's own default ({"eps": 1e-5}), so eps is PyTorch's 1e-8 unless the
        # settings say otherwise: the shared learner has used 1e-8 since the fused-Adam change
        # (docs/tuning.md), the experts SB3's 1e-5.
        "optimizer_kwargs": {"fused": bool(ppo_cfg.get("adam_fused", False)),
                             "eps": float(ppo_cfg.get("adam_eps", ADAM_EPS))}}
    if ppo_cfg.get("log_std_init") is not None:  # RL-Zoo's HalfCheetah expert: a fixed initial std, no orthogonal init
        kwargs.update(log_std_init=ppo_cfg["log_std_init"], ortho_init=False)
    return kwargs


def make_ppo(env, ppo_cfg: dict[str, Any], seed: int, tensorboard_log: str | None = None,
             ppo_class: type[PPO] = FastPPO, budget: int | None = None) -> PPO:
    """SB3 PPO with the project's settings: the one factory for the methods' learner, `bench perf`'s
    bare PPO and the experts. Its update is `FastPPO`'s, SB3's numbers bit for bit
    (`algorithms/core/fast_sb3.py`). `budget`: the env steps `learn` will be given (needed by a
    learning-rate horizon)."""
    model = ppo_class("MlpPolicy", env, seed=seed, device="cpu", verbose=0, policy_kwargs=policy_kwargs(ppo_cfg),
                      tensorboard_log=tensorboard_log, learning_rate=learning_rate(ppo_cfg, budget),
                      **{k: ppo_cfg[k] for k in PPO_KEYS if k in ppo_cfg})
    if tensorboard_log is None:
        model.set_logger(silent_logger())
    return model


def silent_logger() -> Logger:
    """A logger that writes nothing: without one, each SB3 `learn()` leaves an empty
    /tmp/SB3-<time> folder behind (SB3's default logger makes a folder even at verbose 0)."""
    return Logger(folder=None, output_formats=[])


def make_vec_env(task, n_envs: int, seed: int) -> tuple[TransitionRecorder, VecNormalize]:
    venv = ListDummyVecEnv([task.make_env for _ in range(n_envs)])
    venv.seed(seed)
    recorder = TransitionRecorder(venv)
    return recorder, VecNormalize(recorder, norm_obs=True, norm_reward=False, clip_obs=10.0)


def segment_ids(dones: np.ndarray) -> np.ndarray:
    """For (n_steps, n_envs) end flags, the id of the episode segment each step belongs to:
    one id per episode piece of one env inside the rollout (a new one after each end)."""
    n_steps, n_envs = dones.shape
    starts = np.vstack([np.zeros((1, n_envs), dtype=np.int64), np.cumsum(dones[:-1], axis=0)])
    return starts + (np.arange(n_envs) * n_steps)[None, :]


class EvalSchedule:
    """The learning curve's sampling points: one evaluation when a rollout passes one or more."""

    def __init__(self, points: list[int], on_eval: Callable[[int, dict], None]):
        self.pending, self.on_eval = sorted(points), on_eval

    def evaluate_due(self, env_steps: int, diagnostics: dict, final: bool = False) -> None:
        due = [p for p in self.pending if final or env_steps >= p]
        if due:
            self.pending = self.pending[len(due):]
            self.on_eval(env_steps, dict(diagnostics))


def relabel_and_learn(reward_model: RewardModel, batch: dict[str, np.ndarray], env_steps: int,
                      budget: int, timings: dict[str, float]) -> tuple[np.ndarray, dict[str, float]]:
    """The reward model's two calls on one batch, the same for every learner: its rewards (which
    the policy then trains on), then its own update; returns the rewards and the diagnostics.
    Their wall seconds are added to `timings["reward_model"]` (the run's time split)."""
    with timed(timings, "reward_model"):
        learned = np.asarray(reward_model.rewards(batch), dtype=np.float64)
        if not np.isfinite(learned).all():
            raise NonFiniteError(f"non-finite learned reward at env step {env_steps}")
        update = reward_model.update(batch, progress=min(1.0, env_steps / budget))
    return learned, {**update, "learned_reward_mean": float(learned.mean())}


class RewardLearningCallback(BaseCallback):
    """Relabels each rollout with the reward model, updates it, and samples the learning curve."""

    def __init__(self, reward_model: RewardModel, recorder: TransitionRecorder, budget: int,
                 schedule: EvalSchedule, scaler: ReturnScaler | None, timings: dict[str, float]):
        super().__init__()
        self.reward_model, self.recorder, self.timings = reward_model, recorder, timings
        self.budget, self.scaler, self.schedule = budget, scaler, schedule
        self.diagnostics: dict[str, float] = {}

    def evaluate_due(self, final: bool = False) -> None:
        """Sample the curve once PPO has updated on the steps of every point reached."""
        self.schedule.evaluate_due(self.num_timesteps, self.diagnostics, final)

    def _on_rollout_start(self) -> None:  # SB3 calls this after the previous PPO update
        self.evaluate_due()

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        rollout = self.recorder.rollout()
        self.recorder.clear()
        n_steps, n_envs = rollout["dones"].shape
        rollout["segment_ids"] = segment_ids(rollout["dones"])
        rollout["env_ids"] = np.broadcast_to(np.arange(n_envs), (n_steps, n_envs))
        flat = {k: v.reshape(n_steps * n_envs, *v.shape[2:]) for k, v in rollout.items()}
        learned, diagnostics = relabel_and_learn(self.reward_model, flat, self.num_timesteps, self.budget,
                                                 self.timings)
        learned = learned.reshape(n_steps, n_envs)
        rewards = self.scaler(learned, rollout["dones"]) if self.scaler else learned
        # SB3 stored true reward + gamma * V(final state) at truncated steps (computed with the
        # observation statistics of that moment); keep its bootstrap term, swap the reward.
        buffer = self.model.rollout_buffer
        truncated = rollout["truncated"]
        buffer.rewards[:] = np.where(truncated, buffer.rewards + (rewards - rollout["true_rewards"]), rewards)
        policy = self.model.policy
        with torch.no_grad():
            last_values = policy.predict_values(obs_as_tensor(self.model._last_obs, policy.device))
        buffer.compute_returns_and_advantage(last_values=last_values, dones=self.model._last_episode_starts)
        self.diagnostics = {**diagnostics, **self.recorder.pop_episode_stats()}
        for key, value in self.diagnostics.items():  # dumped with SB3's own scalars after the rollout
            self.logger.record(f"reward_model/{key}", value)


def train_with_reward_model(ctx: RunContext, reward_model: RewardModel, ppo_class: type[FastPPO] = FastPPO,
                            warm_start: Callable[[PPO, VecNormalize], None] | None = None) -> None:
    """Train PPO on `reward_model`'s rewards for ctx.budget env steps, evaluating on the way.

    `ppo_class` may add to PPO's update (SAIL's regulariser) and `warm_start` may pretrain the
    fresh policy before the first rollout (SAIL); neither changes the loop.
    """
    cfg = ctx.config["ppo"]
    recorder, norm = make_vec_env(ctx.task, cfg["n_envs"], ctx.seed)
    model = make_ppo(norm, cfg, ctx.seed, ppo_class=ppo_class, budget=ctx.budget)
    model.set_logger(configure_logger(str(ctx.tensorboard_dir), ["tensorboard"]))  # SB3's losses per rollout
    if warm_start is not None:
        warm_start(model, norm)

    def act(obs: np.ndarray) -> np.ndarray:
        return model.predict_deterministic(norm.normalize_obs(obs))

    def on_eval(env_steps: int, diagnostics: dict) -> None:
        ctx.evaluate(act, env_steps=env_steps, **diagnostics)

    scaler = ReturnScaler(cfg["n_envs"], cfg["gamma"]) if cfg["normalize_reward"] else None
    callback = RewardLearningCallback(reward_model, recorder, ctx.budget,
                                      EvalSchedule(sorted(ctx.eval_points), on_eval), scaler, ctx.timings)
    model.learn(total_timesteps=ctx.budget, callback=callback)
    callback.evaluate_due(final=True)
    ctx.finish(act, from_ppo(model, norm))
