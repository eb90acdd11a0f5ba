"""A run is a pure function of its resolved spec; its id is a hash of that spec.

Its config id hashes the same spec without seed, env and noise (and the variant's name): runs
that share it were made with the same method and learner settings, budget and protocol, so the
report may pool them in one cell; runs that do not are never averaged together.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field
from typing import Any

from algorithms import get_algorithm
from datasets.settings import check_settings, with_defaults
from benchmark.overrides import Overrides, apply_overrides, flatten, has_setting
from benchmark.presets import get_preset
from datasets.errors import UserError
from datasets.noise import canonical_noise
from datasets.store import DEMO_EPISODES, dataset_fingerprint, default_dataset_id
from datasets.tasks import get_task


@dataclass(frozen=True)
class RunSpec:
    algo: str
    env: str
    noise: str  # canonical spelling, e.g. "gaussian:sigma=0.5"
    seed: int  # seeds torch, numpy, the env, and draws the noise operator
    preset: str
    budget: int  # env steps (online methods) or gradient updates (offline methods)
    budget_unit: str  # "env_steps" or "updates"
    evaluations: int
    eval_episodes: int
    final_eval_episodes: int
    demo_episodes: int
    dataset: str
    dataset_sha256: str
    config: dict[str, Any] = field(hash=False)
    label: str = ""  # `--label`: names a variant in runs.csv, tables and figures ("" = the defaults)
    overrides: dict[str, Any] = field(default_factory=dict, hash=False)  # `--set`, already in `config`

    @property
    def run_id(self) -> str:
        return run_id_of(asdict(self))

    @property
    def config_id(self) -> str:
        return config_id_of(asdict(self))

    @property
    def title(self) -> str:
        return f"{self.algo}{f'[{self.label}]' if self.label else ''} {self.env} {self.noise} seed{self.seed}"

    def eval_points(self) -> list[int]:
        """Budget values at which the learning curve is sampled (evenly spaced, ending at budget)."""
        return sorted({max(1, round(self.budget * (k + 1) / self.evaluations))
                       for k in range(self.evaluations)})


def _digest(fields: dict[str, Any]) -> str:
    blob = json.dumps(fields, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def run_id_of(spec: dict[str, Any]) -> str:
    """The run id of a spec (as in config.json). `overrides` is left out (its values are in
    `config`), and an empty label too, so runs made before labels existed keep their ids."""
    return _digest({k: v for k, v in spec.items() if k != "overrides" and not (k == "label" and not v)})


def config_id_of(spec: dict[str, Any]) -> str:
    """What runs pooled in one report cell must share: the spec without seed, env, noise, label."""
    return _digest({k: v for k, v in spec.items() if k not in ("seed", "env", "noise", "label", "overrides")})[:8]


def canonical_schedule(config: dict[str, Any], budget: int) -> dict[str, Any]:
    """One spelling per learning-rate schedule: a linear decay whose horizon is the run's budget is
    the decay over the budget (`learning_rate` builds the same schedule for both), so the horizon
    is left out and such a run keeps the id of the one made without it (a `paper` run under the
    1M-step horizon is the run made with `learning_rate_schedule: linear` alone)."""
    ppo = config.get("ppo")
    if not isinstance(ppo, dict) or ppo.get("learning_rate_horizon") != budget:
        return config
    return {**config, "ppo": {k: v for k, v in ppo.items() if k != "learning_rate_horizon"}}


def make_spec(algo: str, env: str, noise: str, seed: int, preset: str, steps: int | None = None,
              dataset: str | None = None, overrides: Overrides | None = None, label: str = "") -> RunSpec:
    """The resolved spec; `overrides` ({key: (text, value)}, `bench run --set`) change the settings
    the algorithm has (see benchmark/overrides.py)."""
    algorithm, task, budget = get_algorithm(algo), get_task(env), get_preset(preset)
    if seed < 0:
        raise UserError(f"seed must be >= 0, got {seed}")
    if steps is not None and steps < 1:
        raise UserError(f"--steps must be a positive number, got {steps}")
    dataset = dataset or default_dataset_id(task.name)
    try:
        base = algorithm.config(task.name)
    except ValueError as e:  # a settings file that does not check (algorithms/base.py)
        raise UserError(f"{algorithm.name}: {e}") from None
    config = apply_overrides(base, overrides or {}, algorithm.name, with_defaults(algorithm.settings, base))
    try:  # every key, type, choice and range of the resolved settings, before any run starts
        check_settings(algorithm.settings, config, algorithm.config_file)
    except ValueError as e:
        given = [f"--set {key}={text}" for key, (text, _) in (overrides or {}).items() if has_setting(config, key)]
        raise UserError(f"{algorithm.name} on {task.name}{' with ' + ' '.join(given) if given else ''}: {e}") from None
    total = steps if steps is not None else (budget.offline_updates if algorithm.offline else budget.env_steps)
    config = canonical_schedule(config, int(total))
    before = flatten(base)
    applied = {k: v for k, v in flatten(config).items() if k not in before or before[k] != v}
    return RunSpec(
        algo=algorithm.name, env=task.name, noise=canonical_noise(noise), seed=seed, preset=budget.name,
        budget=int(total), budget_unit="updates" if algorithm.offline else "env_steps",
        evaluations=budget.evaluations, eval_episodes=budget.eval_episodes,
        final_eval_episodes=budget.final_eval_episodes, demo_episodes=DEMO_EPISODES,
        dataset=dataset, dataset_sha256=dataset_fingerprint(dataset), config=config, label=label,
        overrides=applied)


def remade_spec(recorded: dict[str, Any], as_default: bool = False) -> RunSpec:
    """The spec today's code gives the command that made a recorded run (config.json's spec: its
    algo, env, noise, seed, preset, budget, dataset, `--set`s and label); `as_default`: the same
    command without the `--set`s and the label (what `bench relabel` compares a variant with)."""
    recorded_sets = {} if as_default else recorded.get("overrides") or {}
    overrides = {key: (str(value), value) for key, value in recorded_sets.items()}
    return make_spec(recorded["algo"], recorded["env"], recorded["noise"], recorded["seed"], recorded["preset"],
                     steps=recorded["budget"], dataset=recorded["dataset"], overrides=overrides,
                     label="" if as_default else recorded.get("label", ""))


def remade_run_id(recorded: dict[str, Any]) -> str | None:
    """`remade_spec`'s run id; None where the recorded command is no longer valid. A run is stale
    where this differs from its spec's own id (`run_id_of`): its settings are not what the
    command runs now (a default changed since), so it is rerun, or relabelled (`bench relabel`)."""
    try:
        return remade_spec(recorded).run_id
    except (UserError, KeyError, TypeError, ValueError):
        return None
