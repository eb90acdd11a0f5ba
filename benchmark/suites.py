"""Suites: named grids of runs kept as YAML files in `configs/suites/`."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import yaml

from benchmark.paths import CONFIG_DIR
from datasets.errors import UserError, unknown
from datasets.settings import PositiveInt, check_settings


@dataclass(frozen=True)
class Suite:
    name: str
    description: str
    algos: str | tuple[str, ...]  # "all" or names
    envs: tuple[str, ...]
    noises: tuple[str, ...]
    seeds: PositiveInt
    dataset: str | None = None  # demonstrations instead of the shipped ones (a one-env suite)

    def summary(self) -> str:
        algos = self.algos if isinstance(self.algos, str) else ",".join(self.algos)
        return (f"{self.description} [algos {algos}; envs {','.join(self.envs)}; "
                f"{len(self.noises)} noises; {self.seeds} seeds]")


@lru_cache(maxsize=None)
def suites() -> dict[str, Suite]:
    """Every suite file, checked as the other settings files are (an unknown or missing key, a
    wrong type, seeds below 1: one line naming the file, not a traceback)."""
    out = {}
    for path in sorted((CONFIG_DIR / "suites").glob("*.yaml")):
        raw = yaml.safe_load(path.read_text())
        try:
            out[path.stem] = check_settings(Suite, {"name": path.stem, **raw} if isinstance(raw, dict) else raw,
                                            f"suites/{path.name}")
        except ValueError as e:
            raise UserError(str(e)) from None
    return out


def get_suite(name: str) -> Suite:
    if name not in suites():
        raise unknown("suite", name, suites())
    return suites()[name]
