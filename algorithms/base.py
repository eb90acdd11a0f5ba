"""What an algorithm is to the harness: a name, its settings file, and a `train(ctx)` function.

`train` receives a `RunContext` (algorithms/context.py: the noisy demonstrations, the clean env's
task, the budget and an `evaluate` hook) and returns nothing: everything it reports goes through
the context, so the runner alone owns seeding, storage and evaluation.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import yaml

from algorithms.context import RunContext
from algorithms.core.loop import LearnerSettings
from datasets.settings import check_settings, with_defaults

CONFIG_DIR = Path(__file__).resolve().parent / "configs"


@dataclass(frozen=True)
class Algorithm:
    name: str
    description: str
    train: Callable[[RunContext], None]
    offline: bool  # budget in gradient updates (True) or env steps (False)
    config_file: str  # YAML in algorithms/configs: `default:` plus per-env overrides
    settings: type  # the file's frozen dataclass (datasets/settings.py checks a resolved config against it)
    overrides: tuple[tuple[str, Any], ...] = ()  # variant settings on top of the file
    kind: str = "method"  # "method" (in `--algo all`), "variant" (an ablation) or "sanity" (not imitation)

    def config(self, env: str) -> dict[str, Any]:
        """The resolved settings for `env`: defaults, then the env's overrides, then the variant's.

        Online methods also get the shared PPO settings for `env` under the key `ppo`, updated
        with the method's own `ppo:` section where its file has one (a per-method tuning); a null
        there unsets a shared setting, back to `LearnerSettings`' default (GWIL keeps the constant
        rate on Hopper, where ppo.yaml sets the decay), and the key leaves the config as if never set.
        """
        config = env_settings(self.config_file, env, self.settings)
        if not self.offline:
            learner = deep_merge(shared_learner_settings(env), config.get("ppo") or {})
            config["ppo"] = {key: value for key, value in learner.items() if value is not None}
        return deep_merge(config, dict(self.overrides))

    def reward_model_config(self, env: str, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
        """`config(env)` with a probe's `--set` reward-model settings (top-level, not sections) on
        top, checked as a run's are (an unknown key, a wrong type, a value out of range:
        ValueError), so a typo cannot quietly probe the defaults."""
        config = self.config(env)
        settable = with_defaults(self.settings, config)
        for key in overrides or {}:
            if key not in settable or isinstance(settable[key], dict):
                valid = ", ".join(sorted(k for k, v in settable.items() if not isinstance(v, dict)))
                raise ValueError(f"--set {key}: no such reward-model setting of {self.name}; valid: {valid}")
        config = {**config, **(overrides or {})}
        check_settings(self.settings, config, self.config_file)
        return config


def env_settings(file: str, env: str, schema: type | None = None) -> dict[str, Any]:
    """One settings file's `default:` section with its `env:` section merged on top at every depth
    (the env's section may only change settings `default:` has, keeping their types, and, given the
    file's `schema`, set one the schema defaults: that key then enters this env's configs alone,
    as a `--set` one does, so the other envs' run ids stay)."""
    raw = yaml.safe_load((CONFIG_DIR / file).read_text())
    section = raw.get(env) or {}
    settable = with_defaults(schema, raw["default"]) if schema is not None else raw["default"]
    check_section(settable, section, f"{file}, section {env}")
    return deep_merge(raw["default"], section)


def shared_learner_settings(env: str) -> dict[str, Any]:
    """ppo.yaml for `env`: the PPO learner every online method shares (checked by `LearnerSettings`)."""
    return env_settings("ppo.yaml", env, LearnerSettings)


def check_section(default: dict[str, Any], section: dict[str, Any], where: str) -> None:
    """A per-env section names only settings of `default` (the file's `default:`, with what its
    schema defaults) and gives each a value of its type (an integer where a float is expected is
    fine; a setting defaulting to None takes any, `check_settings` checks it later): a typo fails
    when the spec is made, not in a run."""
    for key, value in section.items():
        if key not in default:
            raise ValueError(f"{where}: unknown setting {key!r}; valid: {', '.join(sorted(default))}")
        expected = default[key]
        if isinstance(expected, dict) and isinstance(value, dict):
            check_section(expected, value, f"{where}.{key}")
        elif expected is not None and value is not None and not isinstance(value, type(expected)) \
                and not (isinstance(expected, float) and isinstance(value, int) and not isinstance(value, bool)):
            raise ValueError(f"{where}: {key} is {value!r}; expected a {type(expected).__name__} like {expected!r}")


def deep_merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    """`override` on top of `base` at every depth: a nested section keeps the keys it does not set
    (a `hopper: {ppo: {n_epochs: 5}}` section keeps the method's `learning_rate_schedule`).

    Eight lines rather than OmegaConf: its untyped configs check no types, so `--set`'s validation
    would be ours anyway, and the dependency list stays the one the project chose."""
    out = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = value
    return out
