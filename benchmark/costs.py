"""What runs cost, per method, from measured whole-run throughput (`configs/costs.yaml`).

`bench list` and `bench run --dry-run` price a run as its budget times its method's measured
core-seconds per unit; the numbers come from `bench perf --whole-run` (env steps, Hopper, the
`quick` evaluation protocol) and from BC's own runs, on this project's 2-core machine. A variant
without its own measurement is priced as the measured method that shares its settings file (an
ablation of DIDA costs what DIDA costs); anything else at the slowest measured method, so
estimates err high.
`cost_table` reports what the runs themselves paid, from their `wall_s`.
"""
from __future__ import annotations

from functools import lru_cache

import pandas as pd
import yaml

from benchmark.paths import CONFIG_DIR


@lru_cache(maxsize=None)
def _measured() -> dict:
    return yaml.safe_load((CONFIG_DIR / "costs.yaml").read_text())


def core_seconds_per_unit(algo: str, budget_unit: str) -> float:
    """Measured core-seconds per env step (online) or per update (offline) of `algo`."""
    table = _measured()
    measured, scale = ((table["offline_core_s_per_1k_updates"], 1e3) if budget_unit == "updates"
                       else (table["core_s_per_100k_env_steps"], 1e5))
    return _lookup(algo, measured) / scale


def _lookup(algo: str, measured: dict[str, float]) -> float:
    from algorithms import ALGORITHMS

    if algo in measured:
        return measured[algo]
    siblings = [measured[name] for name, a in ALGORITHMS.items()
                if name in measured and algo in ALGORITHMS and a.config_file == ALGORITHMS[algo].config_file]
    return siblings[0] if siblings else max(measured.values())


def online_methods_measured() -> list[str]:
    return list(_measured()["core_s_per_100k_env_steps"])


def core_seconds(algo: str, budget: int, budget_unit: str) -> float:
    return budget * core_seconds_per_unit(algo, budget_unit)


def measured_on() -> str:
    return _measured()["machine"]


def other_machine_note() -> str | None:
    """A line for estimates made on a machine other than the one that measured the prices: a price
    carries over between CPUs only roughly (DIDA at `quick`, two runs side by side, took 3-4x its
    price on an AMD EPYC VM against the Intel Xeon VM that measured it: docs/tuning.md)."""
    from benchmark.machine import machine

    here = machine()
    if here == measured_on():
        return None
    return (f"note: this machine ({here}) did not measure these prices, so they are a rough guide here; "
            "`bench perf --whole-run --save-costs` measures its own")


def cost_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Core-seconds per 100k env steps per method, from the runs' own wall time (one core each)."""
    online = runs[(runs.budget_unit == "env_steps") & (runs.env_steps > 0)]
    if online.empty:
        return pd.DataFrame(columns=["algo", "env", "runs", "core_s_per_100k_env_steps"])
    per_run = online.assign(rate=online.wall_s.astype(float) * 1e5 / online.env_steps.astype(float))
    return (per_run.groupby(["algo", "env"]).agg(runs=("rate", "size"), core_s_per_100k_env_steps=("rate", "median"))
            .reset_index())
