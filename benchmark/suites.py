"""Suites: named grids of runs kept as YAML files in `configs/suites/`."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import yaml

from benchmark.paths import CONFIG_DIR
from datasets.errors import unknown


@dataclass(frozen=True)
class Suite:
    name: str
    description: str
    algos: str | tuple[str, ...]  # "all" or names
    envs: tuple[str, ...]
    noises: tuple[str, ...]
    seeds: int
    dataset: str | None = None  # demonstrations instead of the shipped ones (a one-env suite)

    def summary(self) -> str:
        algos = self.algos if isinstance(self.algos, str) else ",".join(self.algos)
        return (f"{self.description} [algos {algos}; envs {','.join(self.envs)}; "
                f"{len(self.noises)} noises; {self.seeds} seeds]")


@lru_cache(maxsize=None)
def suites() -> dict[str, Suite]:
    out = {}
    for path in sorted((CONFIG_DIR / "suites").glob("*.yaml")):
        raw = yaml.safe_load(path.read_text())
        algos = raw["algos"] if isinstance(raw["algos"], str) else tuple(raw["algos"])
        out[path.stem] = Suite(path.stem, raw["description"], algos, tuple(raw["envs"]),
                               tuple(raw["noises"]), int(raw["seeds"]), raw.get("dataset"))
    return out


def get_suite(name: str) -> Suite:
    if name not in suites():
        raise unknown("suite", name, suites())
    return suites()[name]
