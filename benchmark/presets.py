"""Named budgets (smoke, quick, paper), kept as data in `configs/presets.yaml`."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import yaml

from benchmark.errors import unknown
from benchmark.paths import CONFIG_DIR

# Measured on this project's 2-core machine, one torch thread (README, "Presets and their cost"):
# the single-core throughput behind the cost estimates of `bench list` and `bench run --dry-run`.
REFERENCE_ENV_STEPS_PER_S = 500.0  # `bench perf` on Hopper: bare PPO 525, GAIL 536, DIDA 478 env steps/s
REFERENCE_OFFLINE_UPDATES_PER_S = 300.0  # BC at `quick`: 20,000 updates with evaluation in 72-81 s


@dataclass(frozen=True)
class Preset:
    name: str
    description: str
    env_steps: int
    offline_updates: int
    evaluations: int
    eval_episodes: int
    final_eval_episodes: int

    def summary(self) -> str:
        online_min = self.env_steps / REFERENCE_ENV_STEPS_PER_S / 60
        offline_min = self.offline_updates / REFERENCE_OFFLINE_UPDATES_PER_S / 60
        return (f"{self.description}; {self.env_steps:,} env steps (~{online_min:.1f} core-min per "
                f"online run), {self.offline_updates:,} BC updates (~{offline_min:.1f} core-min), "
                f"{self.evaluations} evals x {self.eval_episodes} episodes, final {self.final_eval_episodes}")


@lru_cache(maxsize=None)
def presets() -> dict[str, Preset]:
    raw = yaml.safe_load((CONFIG_DIR / "presets.yaml").read_text())
    return {name: Preset(name=name, **rec) for name, rec in raw.items()}


PRESETS = presets()


def get_preset(name: str) -> Preset:
    if name not in PRESETS:
        raise unknown("preset", name, PRESETS)
    return PRESETS[name]
