"""Named budgets (smoke, quick, paper), kept as data in `configs/presets.yaml`."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import yaml

from benchmark.paths import CONFIG_DIR
from datasets.errors import UserError, unknown
from datasets.settings import PositiveInt, check_settings


@dataclass(frozen=True)
class Preset:
    name: str
    description: str
    env_steps: PositiveInt
    offline_updates: PositiveInt
    evaluations: PositiveInt
    eval_episodes: PositiveInt
    final_eval_episodes: PositiveInt

    def summary(self) -> str:
        """The budget and what a run costs, cheapest to dearest online method (benchmark/costs.py)."""
        from benchmark.costs import core_seconds, online_methods_measured

        online = sorted(core_seconds(a, self.env_steps, "env_steps") / 60 for a in online_methods_measured())
        offline_min = core_seconds("bc", self.offline_updates, "updates") / 60
        return (f"{self.description}; {self.env_steps:,} env steps (~{online[0]:.1f}-{online[-1]:.1f} core-min "
                f"per online run, by method), {self.offline_updates:,} BC updates (~{offline_min:.1f} core-min), "
                f"{self.evaluations} evals x {self.eval_episodes} episodes, final {self.final_eval_episodes}")


@lru_cache(maxsize=None)
def presets() -> dict[str, Preset]:
    raw = yaml.safe_load((CONFIG_DIR / "presets.yaml").read_text())
    try:
        return {name: check_settings(Preset, {"name": name, **rec}, f"presets.yaml, {name}")
                for name, rec in raw.items()}
    except ValueError as e:  # an edited presets file: one line, not a traceback
        raise UserError(str(e)) from None


PRESETS = presets()


def get_preset(name: str) -> Preset:
    if name not in PRESETS:
        raise unknown("preset", name, PRESETS)
    return PRESETS[name]
