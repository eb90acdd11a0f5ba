"""What a method may ask of a run, owned by the methods: the harness's runner implements it
(`benchmark.runner.RunContext`, and `bench perf`'s timing context), and no method reads the
harness's spec. Everything a method reports goes through `evaluate`, `finish` and `log`."""
from __future__ import annotations

import contextlib
import time
from pathlib import Path
from typing import Any, Callable, Iterator, Protocol

import numpy as np

from algorithms.policy_io import PolicySnapshot
from datasets.demos import Demonstrations
from datasets.tasks import Task

Act = Callable[[np.ndarray], np.ndarray]  # observations (n, obs_dim) -> actions (n, act_dim)

SNAPSHOT_DIR = "snapshots"  # a method's embedding snapshots inside `folder`, which the report reads


@contextlib.contextmanager
def timed(timings: dict[str, float], part: str) -> Iterator[None]:
    """Add the block's wall seconds to `timings[part]` (a run's time split, `RunContext.timings`)."""
    start = time.perf_counter()
    try:
        yield
    finally:
        timings[part] = timings.get(part, 0.0) + time.perf_counter() - start


class RunContext(Protocol):
    seed: int  # seeds the method's own generators (the runner has seeded torch, numpy and the env)
    noise: str  # the demonstrations' noise setting (the random anchor passes its rollouts through it)
    task: Task  # the clean env the imitator acts in
    config: dict[str, Any]  # the method's resolved settings (`ppo` for the shared learner)
    budget: int  # env steps (online methods) or gradient updates (offline)
    eval_points: set[int]  # budget values at which `evaluate` is due
    demos: Demonstrations  # the noisy demonstrations
    task_action_bounds: tuple[np.ndarray, np.ndarray]
    folder: Path  # the run's folder, for artefacts (embedding snapshots)
    tensorboard_dir: Path
    # wall seconds spent in named parts of the run, summed (the reward-learning loop adds
    # `reward_model`; the runner `evaluation`): result.json's `time_split_s`, bench perf's split
    timings: dict[str, float]

    def evaluate(self, act: Act, env_steps: int = 0, updates: int = 0, **diagnostics: float) -> Any: ...

    def finish(self, act: Act, policy: PolicySnapshot | None = None) -> None: ...

    def log(self, message: str) -> None: ...
