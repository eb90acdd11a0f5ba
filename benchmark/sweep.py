"""A sweep: expand a grid into specs, skip what is finished, run the rest, keep runs.csv current."""
from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from algorithms import ALGORITHMS, METHODS
from benchmark.executors import make_executor
from benchmark.overrides import Overrides, check_overrides
from benchmark.paths import check_outside_store, writable_folder
from benchmark.progress import counted, format_duration, progress_mode
from benchmark.spec import RunSpec, make_spec
from benchmark.store import finished_results, is_ok, remove_stale_staging, run_dir, run_identity, write_runs_csv
from datasets.errors import UserError, unknown
from datasets.noise import PAPER_NOISES, parse_noise, split_noises
from datasets.settings import with_defaults
from datasets.tasks import tasks

if TYPE_CHECKING:
    from benchmark.costs import Price  # pandas: imported by the commands that price runs


@dataclass(frozen=True)
class Grid:
    algos: tuple[str, ...]
    envs: tuple[str, ...]
    noises: tuple[str, ...]
    seeds: int


def expand(value: str | tuple[str, ...], every: tuple[str, ...], kind: str, registry) -> tuple[str, ...]:
    """'a,b' or 'all' (or a list from a suite) -> names, each checked against its registry."""
    if isinstance(value, str):
        names = split_noises(value) if kind == "noise" else value.split(",")
    else:
        names = list(value)
    if names == ["all"]:
        return every
    for name in names:
        if kind == "noise":
            parse_noise(name)
        elif name not in registry:
            raise unknown(kind, name, registry)
    return tuple(dict.fromkeys(names))


MAX_SEEDS = 1000  # a grid is built in memory before anything runs: 10^8 seeds would hang --dry-run


def make_grid(algos, envs, noises, seeds: int) -> Grid:
    if not 1 <= seeds <= MAX_SEEDS:
        raise UserError(f"--seeds must be between 1 and {MAX_SEEDS}, got {seeds}")
    return Grid(expand(algos, METHODS, "algorithm", ALGORITHMS),
                expand(envs, tuple(tasks()), "env", tasks()),
                expand(noises, PAPER_NOISES, "noise", None), seeds)


def check_algorithm_overrides(algos: list[str] | tuple[str, ...], env: str, overrides: Overrides | None,
                              command: str) -> None:
    """`--set`: refuse a key none of `algos` has (with the valid keys); say on stderr which of them
    have no such setting and run unchanged (BC has no `ppo.*`)."""
    if overrides:
        settable = {a: with_defaults(ALGORITHMS[a].settings, ALGORITHMS[a].config(env)) for a in algos}
        for note in check_overrides(settable, overrides):
            print(f"{command}: {note}", file=sys.stderr)


def grid_specs(grid: Grid, preset: str, steps: int | None, overrides: Overrides | None = None,
               label: str = "", dataset: str | None = None) -> list[RunSpec]:
    """Every run of the grid; `overrides` (`--set`, checked against the grid's algorithms first)
    and `label` (`--label`) make the sweep a named variant; `dataset` replaces the shipped
    demonstrations (one env only: a dataset is recorded in one env)."""
    check_algorithm_overrides(grid.algos, grid.envs[0], overrides, "bench run")
    if dataset is not None and len(grid.envs) != 1:
        raise UserError(f"--dataset holds demonstrations of one env; got --env {','.join(grid.envs)}")
    return [make_spec(a, e, n, s, preset, steps, dataset=dataset, overrides=overrides, label=label)
            for a in grid.algos for e in grid.envs for n in grid.noises for s in range(grid.seeds)]


def check_datasets(specs: list[RunSpec]) -> None:
    """Load and validate every dataset of the sweep (checksum, shapes, finite values, the env)
    before anything is created: a bad dataset is one line and exit 2, not N failed runs."""
    from datasets.prepare import noisy_demonstrations

    for env, dataset in dict.fromkeys((s.env, s.dataset) for s in specs):
        noisy_demonstrations(env, "none", 0, None, dataset)


def price_origin(price: Price) -> str:
    """' (from 3 here)', ' (from 3 hopper here)' (its method's runs in another env) or '' (costs.yaml)."""
    if not price.runs:
        return ""
    return f" (from {price.runs} {price.other_envs} here)" if price.other_envs else f" (from {price.runs} here)"


def dry_run(specs: list[RunSpec], out_dir: Path, workers: int) -> tuple[str, bool]:
    """What a sweep would run and what it would cost, and whether any price came from another
    machine. A run is priced from the store's own finished runs of its kind made on this machine
    where there are some (in its env, else in another), else from its method's measured whole-run
    throughput (`benchmark/costs.py`; `bench perf --whole-run` measures yours)."""
    from benchmark.costs import StorePrices, measured_on

    unique = list({s.run_id: s for s in specs}.values())
    done = finished_results(out_dir) if out_dir.exists() else {}
    pending = [s for s in unique if not is_ok(done.get(s.run_id, {}))]
    env_steps = sum(s.budget for s in pending if s.budget_unit == "env_steps")
    updates = sum(s.budget for s in pending if s.budget_unit == "updates")
    prices = StorePrices([{**result, "machine": run_identity(run_dir(out_dir, run_id))["machine"]}
                          for run_id, result in done.items()])
    priced = {s.run_id: prices.price(s) for s in pending}
    cost = {run_id: price.core_s for run_id, price in priced.items()}
    lines = [f"  {s.run_id}  {s.title}  {s.budget:,} {s.budget_unit}  ~{cost[s.run_id] / 60:.0f} core-min"
             + price_origin(priced[s.run_id]) for s in pending]
    per_algo: dict[str, float] = {}
    for s in pending:
        per_algo[s.algo] = per_algo.get(s.algo, 0.0) + cost[s.run_id]
    if per_algo:
        lines.append("  per method: " + ", ".join(f"{a} {c / 3600:.1f} core-h" for a, c in sorted(per_algo.items())))
    n_local = sum(1 for price in priced.values() if price.runs)
    n_other_env = sum(1 for price in priced.values() if price.other_envs)
    core_h = sum(cost.values()) / 3600
    origin = f"method from whole runs measured on {measured_on()}"
    if n_local:
        origin = (f"run from this store's finished runs of its method, label, env and preset made on this machine "
                  f"({n_local} of {len(pending)}, marked 'from N here'"
                  + (f"; {n_other_env} from its method's runs in another env, 'from N ENV here'" if n_other_env else "")
                  + ")" + (f", else per {origin}" if n_local < len(pending) else ""))
    lines.append(f"bench run --dry-run: {len(unique)} runs, {len(unique) - len(pending)} already finished, "
                 f"{len(pending)} would start: {env_steps:,} env steps + {updates:,} BC updates, about "
                 f"{core_h:,.1f} core-hours ({core_h / max(1, workers):,.1f} h on {counted(workers, 'worker')}), "
                 f"priced per {origin}; store {out_dir}")
    return "\n".join(lines), n_local < len(pending)


def check_writable(out_dir: Path) -> None:
    """Fail before anything is created if `out_dir` cannot be made or written, or lies inside the
    dataset store (writing there would break a dataset's checksum and every later run on it)."""
    too_long = [part for part in out_dir.parts if len(part.encode()) > 255]
    if too_long:
        raise UserError(f"output folder name {too_long[0][:40]}... is {len(too_long[0].encode())} bytes; the "
                        "file system allows 255")
    check_outside_store(out_dir)
    probe = out_dir
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir() or not writable_folder(probe):
        raise UserError(f"output folder {out_dir} is not writable ({probe} is not a writable folder)")


def check_workers(workers: int) -> None:
    """One check for the CLI (before --dry-run prints a plan) and for library callers of run_sweep."""
    if workers < 1:
        raise UserError(f"--workers must be at least 1, got {workers}")


def run_sweep(specs: list[RunSpec], out_dir: Path, workers: int, backend: str = "local",
              options: dict | None = None) -> int:
    """Run what is missing on `backend` (with its `options`, e.g. {"address": "auto"} for ray);
    returns the exit code (0 all ok, 1 some failed)."""
    check_workers(workers)
    check_writable(out_dir)
    unique = list({s.run_id: s for s in specs}.values())
    done = finished_results(out_dir) if out_dir.exists() else {}
    ok_ids = {rid for rid, r in done.items() if is_ok(r)}
    pending = [s for s in unique if s.run_id not in ok_ids]
    retried = sum(1 for s in pending if s.run_id in done)
    executor = make_executor(backend, min(workers, max(len(pending), 1)), options)
    os.environ.setdefault("BENCH_PROGRESS", progress_mode(executor.workers))  # inherited by the workers
    print(f"bench run: {len(unique)} runs, {len(unique) - len(pending)} already finished (skipped), "
          f"{len(pending)} to run{f' ({retried} failed before, retried)' if retried else ''}; "
          f"{counted(executor.workers, 'worker')} ({backend}); store {out_dir}", file=sys.stderr)
    out_dir.mkdir(parents=True, exist_ok=True)
    remove_stale_staging(out_dir)
    failures: list[dict] = []
    start, finished, run_seconds = time.time(), 0, 0.0
    for result in executor.run(pending, out_dir):
        finished += 1
        write_runs_csv(out_dir)
        if result["status"] != "ok":
            failures.append(result)
        run_seconds += result["wall_s"]
        eta = run_seconds / finished * (len(pending) - finished) / executor.workers
        running = min(executor.workers, len(pending) - finished)
        outcome = (f"return {result['return_mean']:.1f} (norm {result['normalized_return']:.2f})"
                   if result["status"] == "ok" else f"FAILED: {result['error']}")
        print(f"[{finished}/{len(pending)} done, {running} running, {len(failures)} failed, "
              f"ETA {format_duration(eta)}] {result['algo']} {result['env']} {result['noise']} "
              f"seed{result['seed']}: {outcome} ({result['wall_s']:.0f}s)", file=sys.stderr)
    csv_path = write_runs_csv(out_dir)
    remove_stale_staging(out_dir)
    print(f"bench run: {len(pending) - len(failures)} ok, {len(failures)} failed in "
          f"{format_duration(time.time() - start)}; results in {csv_path}", file=sys.stderr)
    for r in failures:
        print(f"  failed: {r['algo']} {r['env']} {r['noise']} seed{r['seed']} ({r['run_id']}): "
              f"{r['error']}", file=sys.stderr)
    return 1 if failures else 0
