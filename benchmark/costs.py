"""What runs cost, per method, from measured whole-run throughput (`configs/costs.yaml`).

`bench list` and `bench run --dry-run` price a run as its budget times its method's measured
core-seconds per unit; the numbers come from `bench perf --whole-run` (env steps, Hopper, the
`quick` evaluation protocol) and from BC's own runs, on this project's 2-core machine. A variant
without its own measurement is priced as the measured method that shares its settings file (an
ablation of DIDA costs what DIDA costs); anything else at the slowest measured method, so
estimates err high.
`cost_table` reports what the runs themselves paid, from their `cpu_s` (their `wall_s` before runs
recorded it), and `StorePrices` prices
a resumed campaign from what its own store's runs paid on this machine, where it has some.
"""
from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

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
    return (f"note: this machine ({here}) did not measure the prices in benchmark/configs/costs.yaml, so "
            "they are a rough guide here; `bench perf --whole-run --save-costs` measures its own")


UNITS = {"env_steps": ("100k env steps", "env_steps", 1e5), "updates": ("1k updates", "budget", 1e3)}  # unit, column, size


def cost_table(runs: pd.DataFrame, by: tuple[str, ...] = ("algo", "env", "machine")) -> pd.DataFrame:
    """What the runs paid (one core each): median core-seconds per 100k env steps (online methods)
    or per 1k updates (offline ones), per method, env and machine by default. `clock` says what was
    timed: "cpu", the run's own CPU time, which other work beside it does not inflate, or "wall" for
    runs made before they recorded it (beside other runs their wall time read up to 2x high); the
    two are never pooled. Machines stay apart, since a price carries over between CPUs only
    roughly; "" is a run made before config.json named its machine."""
    columns = [*by, "unit", "clock", "runs", "core_s"]
    # blank where a run did not record it (runs.csv is read with keep_default_na=False)
    cpu_s = pd.to_numeric(runs["cpu_s"], errors="coerce") if "cpu_s" in runs else pd.Series(float("nan"), runs.index)
    runs = runs.assign(machine=runs["machine"].fillna("") if "machine" in runs else "",
                       clock=cpu_s.notna().map({True: "cpu", False: "wall"}),
                       paid_s=cpu_s.fillna(runs["wall_s"].astype(float)))
    parts = []
    for budget_unit, (unit, spent, size) in UNITS.items():
        frame = runs[(runs.budget_unit == budget_unit) & (runs[spent] > 0)]
        if not frame.empty:
            parts.append(frame.assign(unit=unit, rate=frame.paid_s * size / frame[spent].astype(float)))
    if not parts:
        return pd.DataFrame(columns=columns)
    return (pd.concat(parts).groupby([*by, "unit", "clock"])
            .agg(runs=("rate", "size"), core_s=("rate", "median")).reset_index()[columns])


class Price(NamedTuple):
    """A run's estimated core-seconds, how many of this machine's finished runs it comes from (0:
    `configs/costs.yaml`), and the envs of those runs where they are not the run's own."""

    core_s: float
    runs: int = 0
    other_envs: str = ""


class StorePrices:
    """Prices for a sweep's pending runs. Where the store already holds finished runs of the same
    method, label, env and preset that this machine made, the median of what they paid per unit
    (`cost_table`; from their CPU time where any of them recorded it); else, where it holds such
    runs in other envs, their median (a DIDA `paper` run costs roughly the same on Swimmer as on
    Hopper: the learner and the reward model cost per env step in both; `configs/costs.yaml`'s
    price, measured at 100k steps with `quick`'s evaluation on the Intel Xeon VM, said 11 core-min
    for DIDA's Swimmer `paper` runs, where two took 45 and 47 on the AMD EPYC VM and its Hopper ones
    there 35); otherwise the measured price in `configs/costs.yaml`. A resumed campaign is thus
    priced from its own evidence: prices measured on another CPU carry over only roughly (on the AMD
    EPYC VM TPIL's `paper` runs took 4x the Intel Xeon VM's price)."""

    KEY = ("algo", "label", "env", "preset")
    ANY_ENV = ("algo", "label", "preset")

    def __init__(self, finished: list[dict]) -> None:
        """`finished`: the store's finished runs, each its result.json with the machine that made it."""
        from benchmark.machine import machine

        runs = pd.DataFrame([{"label": "", "machine": "", **result} for result in finished],
                            columns=[*self.KEY, "status", "machine", "budget_unit", "budget", "env_steps", "wall_s",
                                     "cpu_s"])
        here = runs[(runs.status == "ok") & (runs.machine == machine())]
        per_env = cost_table(here, by=self.KEY)
        self.rates = self._rates(per_env, self.KEY)
        self.other_env_rates = self._rates(cost_table(here, by=self.ANY_ENV), self.ANY_ENV)
        # the envs a pooled price comes from: those with CPU-timed runs where the group has any
        timed = per_env.groupby(list(self.ANY_ENV)).clock.transform(lambda clock: (clock == "cpu").any())
        counted = per_env[(per_env.clock == "cpu") == timed]
        self.envs = {key: ",".join(sorted(group.env)) for key, group in counted.groupby(list(self.ANY_ENV))}

    @staticmethod
    def _rates(paid: pd.DataFrame, by: tuple[str, ...]) -> dict[tuple, tuple[float, int]]:
        """Core-seconds per budget unit and the number of runs behind it, per `by` group of a
        `cost_table(..., by=by)`."""
        per_unit = {unit: size for unit, _, size in UNITS.values()}
        paid = paid.sort_values("clock", ascending=False)  # "wall" first: "cpu" wins
        return {tuple(row[k] for k in by): (row["core_s"] / per_unit[row["unit"]], int(row["runs"]))
                for _, row in paid.iterrows()}

    def price(self, spec) -> Price:
        """`spec`'s whole budget priced from this machine's runs of its kind, else from `configs/costs.yaml`."""
        local = self.rates.get(tuple(getattr(spec, k) for k in self.KEY))
        if local:
            return Price(spec.budget * local[0], local[1])
        any_env = tuple(getattr(spec, k) for k in self.ANY_ENV)
        elsewhere = self.other_env_rates.get(any_env)
        if elsewhere:
            return Price(spec.budget * elsewhere[0], elsewhere[1], self.envs[any_env])
        return Price(core_seconds(spec.algo, spec.budget, spec.budget_unit))
