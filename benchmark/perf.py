"""`bench perf`: throughput side by side in one process, on one core.

Default rows: raw env steps/s with random actions (gymnasium's own class); bare SB3 PPO with the project's PPO settings
for the env (same VecNormalize, no callback); then each algorithm's own training, with evaluation
excluded. Construction of the env and the learner is timed for PPO and the algorithms alike;
loading the demonstrations is not.

`--whole-run` times what a sweep pays: `run_one` end to end (data, training, reward model,
evaluation at the preset's protocol, result), as env steps per core-second and as a ratio to the
raw env; `--baseline` also times each method under the previous shared setting (`PREVIOUS_SETTING`)
in the same process, so the speed-up is one side-by-side number.
"""
from __future__ import annotations

import contextlib
import dataclasses
import tempfile
import time
from pathlib import Path
from typing import Iterator

import numpy as np
import torch
import yaml

from algorithms import get_algorithm
from algorithms.base import shared_learner_settings
from algorithms.core.fast_sb3 import stock_code
from benchmark.machine import machine
from benchmark.overrides import Overrides
from benchmark.presets import get_preset
from benchmark.runner import RunContext, run_one, seed_everything
from benchmark.spec import make_spec
from datasets.anchor import random_episodes
from datasets.tasks import get_task


class _TimingContext(RunContext):
    """A RunContext whose evaluations are skipped, so only training is timed."""

    def evaluate(self, act, env_steps: int = 0, updates: int = 0, **diagnostics):
        return {}

    def finish(self, act, policy=None) -> None:
        self.final = {}


def raw_env_steps_per_s(env: str, steps: int) -> float:
    """Random-action steps per second of gymnasium's own env class (the simulator as shipped: the
    reference the ratios are taken to, whatever `datasets/fast_envs.py` makes of it)."""
    with stock_code():
        gym_env = get_task(env).make_env()
    gym_env.reset(seed=0)
    gym_env.action_space.seed(0)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = gym_env.step(gym_env.action_space.sample())
        if terminated or truncated:
            gym_env.reset()
    return steps / (time.perf_counter() - start)


def bare_ppo_steps_per_s(env: str, steps: int) -> float:
    from algorithms.core.loop import make_ppo, make_vec_env

    cfg = shared_learner_settings(env)
    start = time.perf_counter()  # construction counted, as it is for the algorithms
    _, norm = make_vec_env(get_task(env), cfg["n_envs"], 0)
    model = make_ppo(norm, cfg, seed=0, budget=steps)
    model.learn(total_timesteps=steps)
    return steps / (time.perf_counter() - start)


@contextlib.contextmanager
def standalone_run_folder() -> Iterator[Path]:
    """A throwaway folder for one timed run, timed as a run of its own: TPIL's per-process anchor
    cache is emptied, so it collects its anchor as a standalone run does."""
    random_episodes.cache_clear()
    with tempfile.TemporaryDirectory() as folder:
        yield Path(folder)


def algorithm_steps_per_s(algo: str, env: str, steps: int) -> float:
    """Budget units (env steps, or updates for offline methods) per second of training."""
    spec = make_spec(algo, env, "none", 0, "smoke", steps=steps)
    with standalone_run_folder() as folder:
        seed_everything(0)
        ctx = _TimingContext(spec, folder)
        start = time.perf_counter()
        get_algorithm(algo).train(ctx)
        elapsed = time.perf_counter() - start
        ctx.close()
    return steps / elapsed


def measure(algos: list[str], env: str, steps: int, repeats: int = 3) -> dict[str, dict[str, float]]:
    """Median over `repeats` interleaved rounds (after a warm-up), so drift and warm-up effects hit
    every row alike; ratios are taken to bare PPO's median."""
    torch.set_num_threads(1)
    np.random.seed(0)
    ppo_cfg = shared_learner_settings(env)
    rollout = ppo_cfg["n_steps"] * ppo_cfg["n_envs"]
    steps = -(-steps // rollout) * rollout  # PPO learns in whole rollouts: time whole rollouts
    bare_ppo_steps_per_s(env, 512)  # warm-up: imports, allocator, MuJoCo model load
    rows = {"env_random_actions": lambda: raw_env_steps_per_s(env, steps),
            "sb3_ppo": lambda: bare_ppo_steps_per_s(env, steps),
            **{algo: (lambda a=algo: algorithm_steps_per_s(a, env, steps)) for algo in algos}}
    samples: dict[str, list[float]] = {name: [] for name in rows}
    for _ in range(repeats):
        for name, fn in rows.items():
            samples[name].append(fn())
    ppo = float(np.median(samples["sb3_ppo"]))
    return {name: {"steps_per_s": float(np.median(v)), "ratio_to_ppo": float(np.median(v)) / ppo,
                   "samples": [round(x, 1) for x in v]} for name, v in samples.items()}


# The shared learner setting before issue 14 (one env, minibatches of 64, learning rate 3e-4, plain
# Adam, episodes evaluated one after another at batch size 1, SB3's own PPO update and
# DummyVecEnv): what `--baseline` times.
PREVIOUS_SETTING = {"ppo": {"n_envs": 1, "n_steps": 2048, "batch_size": 64, "learning_rate": 3.0e-4,
                            "adam_fused": False},  # n_envs, n_steps, adam_fused changed; the rest pinned
                    "side_by_side_eval": False}


def whole_run_seconds(algo: str, env: str, noise: str, steps: int | None, preset: str,
                      baseline: bool, overrides: Overrides | None = None) -> tuple[float, dict[str, float]]:
    """Wall seconds of one complete run (`run_one`, evaluation included) on one thread, and its
    time split (seconds in the reward model and in evaluation); `steps` None: the preset's budget
    (what an offline method is timed at); `overrides`: `--set`, applied before the baseline's PPO
    setting."""
    spec = make_spec(algo, env, noise, 0, preset, steps=steps, overrides=overrides)
    if baseline:
        spec = dataclasses.replace(spec, config={**spec.config, "ppo": {**spec.config["ppo"],
                                                                        **PREVIOUS_SETTING["ppo"]}})
    with standalone_run_folder() as folder, (stock_code() if baseline else contextlib.nullcontext()):
        start = time.perf_counter()
        result = run_one(spec, folder,
                         side_by_side_eval=PREVIOUS_SETTING["side_by_side_eval"] if baseline else True)
        elapsed = time.perf_counter() - start
    if result["status"] != "ok":
        raise RuntimeError(f"{algo} failed during bench perf: {result['error']}")
    return elapsed, result["time_split_s"]


def warm_up(env: str) -> None:
    """Pay the one-time costs of a process (imports, torch's lazy optimiser imports, MuJoCo's model
    load) before timing, so the first measured row is not charged for them."""
    bare_ppo_steps_per_s(env, 512)


def measure_whole_runs(algos: list[str], env: str, noise: str, steps: int, preset: str,
                       baseline: bool, overrides: Overrides | None = None,
                       repeats: int = 1) -> dict[str, dict[str, float]]:
    """Per method (and per method under the previous setting, and with `overrides`, `--set`, as
    `<algo>[set]` with its speed-up over the defaults beside them): wall seconds, budget units per
    core-second, ratio to the raw env, core-seconds per 100k env steps (per 1k updates offline),
    the seconds spent in the reward model and in evaluation, and the speed-up over the baseline,
    whole and without the reward model's seconds (which the learner setting does not change, so
    they bound a method's whole-run speed-up: docs/tuning.md).

    With `repeats` > 1 every run is timed once per round, the rounds interleaved (each round runs
    the rows in the order opposite to the round before, so a machine that drifts during the call
    charges old and new settings alike): each figure is the median over the rounds, and a speed-up
    is the median of the rounds' own ratios (the two runs of a ratio are neighbours in time),
    with each round's value in `*_samples`. Where GAIL is measured, every online row's cost as a
    multiple of GAIL's (`cost_x_gail`, the median of the rounds' ratios; a baseline row against
    GAIL's baseline)."""
    torch.set_num_threads(1)
    warm_up(env)
    plan: list[tuple[str, str, bool, Overrides | None]] = []  # (row, algo, previous setting, --set)
    for algo in algos:
        plan.append((algo, algo, False, None))
        if baseline and not get_algorithm(algo).offline:
            plan.append((algo + "@baseline", algo, True, None))
        if overrides and make_spec(algo, env, noise, 0, preset, overrides=overrides).overrides:
            plan.append((algo + "[set]", algo, False, overrides))  # only where a key is one of the method's settings
    raws: list[float] = []
    timed: dict[str, list[tuple[float, dict[str, float]]]] = {name: [] for name, *_ in plan}
    for round_index in range(repeats):
        raws.append(raw_env_steps_per_s(env, 20_000))
        for name, algo, previous, changed in (plan if round_index % 2 == 0 else plan[::-1]):
            run_steps = None if get_algorithm(algo).offline else steps  # offline: the preset's budget
            timed[name].append(whole_run_seconds(algo, env, noise, run_steps, preset, previous, changed))
    raw = float(np.median(raws))
    rows: dict[str, dict[str, float]] = {"env_random_actions": {"steps_per_s": raw, "ratio_to_env": 1.0}}
    if repeats > 1:
        rows["env_random_actions"]["steps_per_s_samples"] = [round(x) for x in raws]
    median = lambda values: float(np.median(values))
    for name, algo, _, _ in plan:
        offline = get_algorithm(algo).offline
        budget = get_preset(preset).offline_updates if offline else steps
        walls = [wall for wall, _ in timed[name]]
        wall = median(walls)
        row = {"wall_s": wall, "steps_per_s": budget / wall, "unit": "updates" if offline else "env_steps",
               "reward_model_s": median([split.get("reward_model", 0.0) for _, split in timed[name]]),
               "evaluation_s": median([split.get("evaluation", 0.0) for _, split in timed[name]])}
        if repeats > 1:
            row["wall_s_samples"] = [round(w, 1) for w in walls]
        if offline:
            row["core_s_per_1k_updates"] = wall * 1_000 / budget
        else:
            row.update(ratio_to_env=budget / wall / raw, core_s_per_100k=wall * 100_000 / budget)
        rows[name] = row

    def per_round(numerator: str, denominator: str, outside_reward_model: bool = False) -> list[float]:
        seconds = lambda wall, split: wall - (split.get("reward_model", 0.0) if outside_reward_model else 0.0)
        return [seconds(*old) / seconds(*new) for old, new in zip(timed[numerator], timed[denominator])]

    for algo in algos:
        if algo + "@baseline" in rows:
            ratios = per_round(algo + "@baseline", algo)
            rows[algo]["speedup"] = median(ratios)
            rows[algo]["speedup_outside_reward_model"] = median(per_round(algo + "@baseline", algo, True))
            if repeats > 1:
                rows[algo]["speedup_samples"] = [round(r, 3) for r in ratios]
        if algo + "[set]" in rows:
            ratios = per_round(algo, algo + "[set]")
            rows[algo + "[set]"]["speedup_over_defaults"] = median(ratios)
            if repeats > 1:
                rows[algo + "[set]"]["speedup_samples"] = [round(r, 3) for r in ratios]
    if "ppo" in rows:  # PPO on the true reward through the core: the whole-run bare-PPO reference
        for name, row in rows.items():
            if row.get("unit") == "env_steps":
                reference = rows["ppo@baseline" if name.endswith("@baseline") and "ppo@baseline" in rows else "ppo"]
                row["ratio_to_ppo"] = row["steps_per_s"] / reference["steps_per_s"]
    if "gail" in rows:  # issue 14's yardstick for SAIL and GWIL: a run's cost as a multiple of GAIL's
        for name, row in rows.items():
            reference = "gail@baseline" if name.endswith("@baseline") else "gail"
            if row.get("unit") == "env_steps" and reference in rows:
                row["cost_x_gail"] = median([wall / gail_wall for (wall, _), (gail_wall, _)
                                             in zip(timed[name], timed[reference])])
    return rows


def costs_yaml(rows: dict[str, dict[str, float]], env: str, steps: int, preset: str,
               previous: dict | None = None) -> str:
    """`benchmark/configs/costs.yaml` from a whole-run measurement (`bench perf --save-costs`):
    the measured methods' entries replace those in `previous`, the others are kept."""
    previous = previous or {}
    online = {**previous.get("core_s_per_100k_env_steps", {}),
              **{k: round(v["core_s_per_100k"], 1) for k, v in rows.items()
                 if "core_s_per_100k" in v and not k.endswith("@baseline")}}
    offline = {**previous.get("offline_core_s_per_1k_updates", {}),
               **{k: round(v["core_s_per_1k_updates"], 2) for k, v in rows.items() if "core_s_per_1k_updates" in v}}
    header = (f"# Measured by `bench perf --whole-run --save-costs` (last: {env}, {steps:,} env steps per online run, "
              f"{preset}'s evaluation protocol; offline methods at {preset}'s budget), one thread.\n"
              "# Read by benchmark/costs.py: `bench list` and `bench run --dry-run` price runs from it.\n")
    return header + yaml.safe_dump({"machine": machine(), "core_s_per_100k_env_steps": online,
                                    "offline_core_s_per_1k_updates": offline}, sort_keys=False)
