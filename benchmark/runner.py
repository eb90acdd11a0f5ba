"""`run_one(spec)`: the only place that seeds, builds, trains and evaluates a run.

It writes into a private staging folder and publishes it as `runs/<id>/` in one rename when the
run has finished (ok or failed), so a crash or kill -9 never leaves a half-written run that counts
as done. The algorithm talks to the harness only through `RunContext`.
"""
from __future__ import annotations

import csv
import math
import random
import re
import time
import traceback
from pathlib import Path
from typing import Any, Callable

import numpy as np
import torch
from threadpoolctl import threadpool_limits

from algorithms import get_algorithm
from algorithms.context import timed
from algorithms.policy_io import PolicySnapshot
from benchmark.evaluation import evaluate
from benchmark.progress import Progress
from benchmark.spec import RunSpec
from benchmark.standing import stands_still
from benchmark.store import CONFIG, METRICS, RESULT, base_result, publish_run, run_config, run_dir, staging_folder
from datasets.atomic import write_json
from datasets.errors import NonFiniteError, exception_line
from datasets.prepare import noisy_demonstrations
from datasets.tasks import get_task

EVAL_SEED = 1_000_000  # learning-curve episodes start from reset(seed=EVAL_SEED + 1000*seed + k)
FINAL_EVAL_SEED = 2_000_000  # final-result episodes, disjoint from the curve's


def expert_reference(task, demos, noise: str) -> dict[str, Any]:
    """The expert return that normalised scores divide by: the registry's (our expert, 100 clean
    episodes) unless the demonstrations are the user's own as recorded (`--noise recorded`), whose
    expert we do not know: then their own mean episode return. result.json says which."""
    if noise == "recorded":
        return {"source": "dataset", "return": float(np.mean([ep.true_return for ep in demos.episodes]))}
    return {"source": "registry", "return": task.expert_return}


class RunContext:
    """The harness's implementation of what a method may ask of a run (algorithms/context.py):
    data, budget, settings, and hooks to evaluate, finish and log."""

    def __init__(self, spec: RunSpec, folder: Path, side_by_side_eval: bool = True):
        self.spec = spec
        self.seed, self.noise = spec.seed, spec.noise
        self.side_by_side_eval = side_by_side_eval
        self.folder = folder
        self.task = get_task(spec.env)
        self.config: dict[str, Any] = spec.config
        self.budget = spec.budget
        self.eval_points = set(spec.eval_points())
        self.demos = noisy_demonstrations(spec.env, spec.noise, spec.seed, spec.demo_episodes, spec.dataset)
        self.expert_reference = expert_reference(self.task, self.demos, spec.noise)
        space = self.task.make_env().action_space
        self.task_action_bounds = (space.low, space.high)
        self.rows: list[dict[str, float]] = []
        self._log = open(folder / "log.txt", "a", buffering=1)
        self._tb = None
        self.final: dict[str, float] | None = None
        self.timings: dict[str, float] = {}  # seconds per part of the run (algorithms/context.py)
        self.progress = Progress(spec.title, spec.budget, spec.budget_unit)

    @property
    def tensorboard_dir(self) -> Path:
        """Where this run's TensorBoard events go: a readable name inside the hashed run folder
        (`tensorboard --logdir DIR/runs` lists runs as <run_id>/tb/<algo>/<env>/<noise>/seed<k>)."""
        algo = self.spec.algo + (f"[{self.spec.label}]" if self.spec.label else "")
        noise = re.sub(r"[^A-Za-z0-9.-]+", "_", self.spec.noise)
        return self.folder / "tb" / algo / self.spec.env / noise / f"seed{self.spec.seed}"

    # --- reporting ---------------------------------------------------------------------------
    def log(self, message: str) -> None:
        self._log.write(f"{time.strftime('%H:%M:%S')} {message}\n")

    @property
    def tensorboard(self):
        if self._tb is None:
            from torch.utils.tensorboard import SummaryWriter
            self._tb = SummaryWriter(str(self.tensorboard_dir))
        return self._tb

    def evaluate(self, act: Callable[[np.ndarray], np.ndarray], env_steps: int = 0, updates: int = 0,
                 **diagnostics: float) -> dict[str, float]:
        """One point of the learning curve: evaluate `act` and record it with the diagnostics."""
        seed = EVAL_SEED + 1000 * self.spec.seed
        result = self._timed_evaluation(act, self.spec.eval_episodes, seed)
        row = {"env_steps": env_steps, "updates": updates, "return_mean": result["return_mean"],
               "return_std": result["return_std"], "length_mean": result["length_mean"],
               "forward_displacement": result["forward_displacement"],
               "forward_velocity": result["forward_velocity"], **diagnostics}
        motion = ("forward_displacement", "forward_velocity")  # NaN where an env reports no x_position
        bad = [k for k, v in row.items() if not math.isfinite(float(v)) and k not in motion]
        if bad:
            raise NonFiniteError(f"non-finite {', '.join(bad)} at {self.spec.budget_unit} "
                                 f"{env_steps or updates}")
        self.rows.append(row)
        x = env_steps if self.spec.budget_unit == "env_steps" else updates
        for key, value in row.items():
            if key not in ("env_steps", "updates"):
                self.tensorboard.add_scalar(f"eval/{key}", value, x)
        self.progress.update(x, row["return_mean"])
        self.log(f"{self.spec.budget_unit} {x}: return {row['return_mean']:.1f} +- {row['return_std']:.1f} "
                 + " ".join(f"{k}={v:.4g}" for k, v in diagnostics.items()))
        self._write_metrics()
        return row

    def finish(self, act: Callable[[np.ndarray], np.ndarray], policy: PolicySnapshot | None = None) -> None:
        """The final result: the trained policy evaluated on more episodes, on unseen start states.
        `policy`, the same policy as a pickle-free snapshot, is saved beside the result for
        `bench eval`, once it is checked to act exactly as `act` on the demonstrations' states."""
        self.final = self._timed_evaluation(act, self.spec.final_eval_episodes, FINAL_EVAL_SEED + 1000 * self.spec.seed)
        if not math.isfinite(self.final["return_mean"]):
            raise NonFiniteError("non-finite final return")
        if policy is not None:
            probe = self.demos.episodes[0].states[:256]
            if np.array_equal(policy.act(probe), act(probe)):
                policy.save(self.folder)
            else:
                self.log("final policy not saved: its snapshot does not act exactly as the trained policy")

    def _timed_evaluation(self, act: Callable[[np.ndarray], np.ndarray], episodes: int, seed: int) -> dict[str, float]:
        with timed(self.timings, "evaluation"):
            return evaluate(act, self.task, episodes, seed, self.side_by_side_eval)

    def _write_metrics(self) -> None:
        keys = list(dict.fromkeys(k for row in self.rows for k in row))
        with open(self.folder / METRICS, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=keys)
            writer.writeheader()
            writer.writerows(self.rows)

    def close(self) -> None:
        self._log.close()
        if self._tb is not None:
            self._tb.close()


def seed_everything(seed: int) -> None:
    """Seeds every generator and pins one thread for torch and for numpy's BLAS: parallel runs
    share the cores, and oversubscribed BLAS threads slowed GWIL's GW solves up to tenfold."""
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
    torch.set_num_threads(1)
    threadpool_limits(1)


def run_one(spec: RunSpec, out_dir: Path, side_by_side_eval: bool = True) -> dict[str, Any]:
    """Train and evaluate one run, publish `out_dir/runs/<id>/`, and return its result row.
    (`side_by_side_eval=False`: the previous evaluation's cost, for `bench perf --baseline` only.)"""
    staging = staging_folder(spec, out_dir)
    write_json(staging / CONFIG, run_config(spec))
    start, cpu_start = time.time(), time.process_time()
    seed_everything(spec.seed)
    ctx = None
    result = base_result(spec)
    try:
        ctx = RunContext(spec, staging, side_by_side_eval)
        ctx.log(f"start {spec.title} ({spec.preset}, {spec.budget} {spec.budget_unit})")
        get_algorithm(spec.algo).train(ctx)
        if ctx.final is None:
            raise RuntimeError(f"algorithm {spec.algo!r} returned without calling ctx.finish(policy)")
        task = ctx.task
        best = max((r["return_mean"] for r in ctx.rows), default=ctx.final["return_mean"])
        env_steps = max((r["env_steps"] for r in ctx.rows), default=0)
        expert = ctx.expert_reference["return"]
        result.update(status="ok", error="", return_mean=ctx.final["return_mean"],
                      return_std=ctx.final["return_std"], length_mean=ctx.final["length_mean"],
                      best_return=best, normalized_return=task.normalize(ctx.final["return_mean"], expert),
                      best_normalized_return=task.normalize(best, expert), env_steps=int(env_steps),
                      expert_reference=ctx.expert_reference["source"],
                      expert_reference_return=ctx.expert_reference["return"],
                      forward_displacement=ctx.final["forward_displacement"],
                      forward_velocity=ctx.final["forward_velocity"],
                      stands_still=stands_still(task, ctx.final))
        ctx.log(f"done: final return {result['return_mean']:.1f} +- {result['return_std']:.1f}, forward "
                f"velocity {result['forward_velocity']:.3f} m/s"
                + (" (stands still)" if result["stands_still"] else ""))
    except Exception as e:  # a failed run is a result, not a crash of the sweep
        message = exception_line(e)
        result.update(status="failed", error=message)
        (staging / "log.txt").open("a").write(traceback.format_exc())
    finally:
        if ctx is not None:
            ctx.close()
    result["wall_s"] = round(time.time() - start, 2)
    if result["status"] == "ok":
        # what the run paid in core-seconds whatever ran beside it (one thread: cpu_s <= wall_s)
        result["cpu_s"] = round(time.process_time() - cpu_start, 2)
        # where the wall time went: reward model, evaluation (bench perf --whole-run)
        result["time_split_s"] = {k: round(v, 2) for k, v in sorted(ctx.timings.items())}
    write_json(staging / RESULT, result)
    return publish_run(staging, run_dir(out_dir, spec.run_id), result)

