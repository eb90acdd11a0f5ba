"""`bench run --set KEY=VALUE`: change a method or learner setting for one sweep, checked first.

A key is a dotted path into an algorithm's resolved settings (`lambda0`, `ppo.n_epochs`); only
settings that exist can be set, and a value must have the type the setting has (an integer
setting takes an integer, a float setting any finite number, a list a list); its range is checked
with the rest of the resolved settings when the spec is made (datasets/settings.py). The overridden
settings are part of the spec, so they change the run id and are recorded in `config.json`.
"""
from __future__ import annotations

import math
import re
from typing import Any

import yaml

from datasets.errors import UserError

LABEL_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,39}")


Overrides = dict[str, tuple[str, Any]]  # dotted key -> (the text given, its YAML value)


def parse_overrides(items: list[str] | None) -> Overrides:
    """['ppo.n_epochs=5', 'anchor=random'] -> {'ppo.n_epochs': ('5', 5), 'anchor': ('random', 'random')}."""
    out: Overrides = {}
    for item in items or []:
        key, sep, text = item.partition("=")
        if not sep or not key.strip() or not text.strip():
            raise UserError(f"--set {item!r}: expected KEY=VALUE, e.g. --set ppo.n_epochs=5")
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            raise UserError(f"--set {item!r}: {text!r} is not a value "
                            "(a number, true/false, a word or [a, b])") from None
        out[key.strip()] = (text, value)
    return out


def check_label(label: str | None) -> str:
    if label is None or label == "":
        return ""
    if not LABEL_PATTERN.fullmatch(label):
        raise UserError(f"--label {label!r}: use 1-40 letters, digits, '-', '_' or '.', "
                        "starting with a letter or digit")
    return label


def flatten(config: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Every leaf setting under its dotted key: {'ppo': {'n_epochs': 10}} -> {'ppo.n_epochs': 10}."""
    out: dict[str, Any] = {}
    for key, value in config.items():
        out.update(flatten(value, f"{prefix}{key}.") if isinstance(value, dict) else {f"{prefix}{key}": value})
    return out


def has_setting(config: dict[str, Any], key: str) -> bool:
    node: Any = config
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return False
        node = node[part]
    return not isinstance(node, dict)


def apply_overrides(config: dict[str, Any], overrides: Overrides, algo: str,
                    settable: dict[str, Any] | None = None) -> dict[str, Any]:
    """A copy of `config` with the overrides this algorithm has applied (type-checked); keys it
    lacks are left to the other algorithms of the sweep (`check_overrides` makes sure one has it).
    `settable`: `config` with its settings' defaults filled in (`datasets.settings.with_defaults`),
    so a setting the file leaves at its default (`ppo.learning_rate_schedule`) can be set too."""
    out, settable = _copy(config), settable or config
    for key, (text, value) in overrides.items():
        if not has_setting(settable, key):
            continue
        *path, leaf = key.split(".")
        node, default = out, settable
        for part in path:
            node, default = node[part], default[part]
        node[leaf] = _typed(key, text, value, node.get(leaf, default[leaf]), algo)
    return out


def check_overrides(configs: dict[str, dict[str, Any]], overrides: Overrides) -> list[str]:
    """Every key must be a setting of at least one algorithm of the sweep; returns notes naming the
    algorithms a key does not apply to (BC has no `ppo.*`)."""
    notes = []
    for key in overrides:
        having = [algo for algo, config in configs.items() if has_setting(config, key)]
        if not having:
            valid = sorted({k for config in configs.values() for k in flatten(config)})
            raise UserError(f"--set {key}: no such setting of {', '.join(configs)}; valid keys: {', '.join(valid)}")
        lacking = [algo for algo in configs if algo not in having]
        if lacking:
            notes.append(f"--set {key} applies to {', '.join(having)}; {', '.join(lacking)} "
                         f"{'has' if len(lacking) == 1 else 'have'} no such setting and run unchanged")
    return notes


def _typed(key: str, text: str, value: Any, current: Any, algo: str) -> Any:
    """`value` as the type of the setting's `current` value, or a one-line error."""
    def fail(expected: str):
        raise UserError(f"--set {key}={text}: {algo}'s {key} takes {expected} (now {current!r})")

    if current is None:
        return value
    if isinstance(current, bool):
        if not isinstance(value, bool):
            fail("true or false")
        return value
    if isinstance(current, int):
        if isinstance(value, bool) or not isinstance(value, int):
            fail("an integer")
        return value
    if isinstance(current, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            fail("a finite number")
        return float(value)
    if isinstance(current, str):  # a choice ("auto"), where some settings also take a number (SAC's ent_coef)
        number = isinstance(value, (int, float)) and not isinstance(value, bool)
        return value if number else text.strip()  # the settings' check then says which it may be
    if isinstance(current, list):
        if not isinstance(value, list):
            fail("a list like [64, 64]")
        kinds = {type(v) for v in current}
        if kinds and not all(type(v) in kinds or (float in kinds and type(v) is int) for v in value):
            fail(f"a list of {' or '.join(sorted(k.__name__ for k in kinds))}")
        return [float(v) for v in value] if kinds == {float} else value
    fail(type(current).__name__)


def _copy(config: dict[str, Any]) -> dict[str, Any]:
    return {k: _copy(v) if isinstance(v, dict) else v for k, v in config.items()}
