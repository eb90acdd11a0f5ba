"""Executors run specs and yield their results as they finish. The runner never changes with them.

`LocalExecutor` is a process pool of W workers with one torch thread each (W = 1 runs in-process).
`--backend ray` (benchmark/ray_executor.py) and `--backend slurm` (benchmark/slurm_executor.py)
are the same `run` over a cluster; they are imported only when chosen, so a missing optional
extra fails only then, with one line saying what to install.
"""
from __future__ import annotations

import multiprocessing
import os
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any, Callable, Iterator, Protocol

from benchmark.runner import run_one
from benchmark.spec import RunSpec
from datasets.errors import UserError, unknown


class Executor(Protocol):
    workers: int

    def run(self, specs: list[RunSpec], out_dir: Path) -> Iterator[dict]:
        """Run every spec (in any order), yielding each result when it is published."""
        ...


def _init_worker() -> None:
    import torch
    torch.set_num_threads(1)
    threading.Thread(target=_exit_with_parent, args=(os.getppid(),), daemon=True).start()


def _exit_with_parent(parent: int, poll_s: float = 0.5) -> None:
    """End this worker once the sweep that started it is gone (killed, say, with SIGKILL): else it
    would finish its run and take the runs still queued, racing the sweep that resumes the store."""
    while os.getppid() == parent:
        time.sleep(poll_s)
    os._exit(1)


class LocalExecutor:
    def __init__(self, workers: int):
        self.workers = workers

    def run(self, specs: list[RunSpec], out_dir: Path) -> Iterator[dict]:
        if self.workers == 1:
            for spec in specs:
                yield run_one(spec, out_dir)
            return
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(self.workers, mp_context=ctx, initializer=_init_worker) as pool:
            futures = [pool.submit(run_one, spec, out_dir) for spec in specs]
            for future in as_completed(futures):
                yield future.result()


# --- the registry --------------------------------------------------------------------------------

def _ray(workers: int, **options: Any) -> Executor:
    try:
        import ray  # noqa: F401
    except ImportError:
        raise UserError("--backend ray needs Ray: pip install -e '.[ray]'") from None
    from benchmark.ray_executor import RayExecutor
    return RayExecutor(workers, **options)


def _slurm(workers: int, **options: Any) -> Executor:
    try:
        import submitit  # noqa: F401
    except ImportError:
        raise UserError("--backend slurm needs submitit: pip install -e '.[slurm]'") from None
    from benchmark.slurm_executor import SlurmExecutor
    return SlurmExecutor(workers, **options)


BACKENDS: dict[str, Callable[..., Executor]] = {"local": LocalExecutor, "ray": _ray, "slurm": _slurm}

# the `bench run` options each backend takes (flag --a-b is option a_b)
BACKEND_OPTIONS: dict[str, tuple[str, ...]] = {
    "local": (),
    "ray": ("address",),
    "slurm": ("partition", "time_limit", "cpus_per_task", "array_parallelism"),
}


def check_backend(backend: str, options: dict[str, Any]) -> None:
    """Reject an unknown backend, or another backend's option, before anything is created."""
    if backend not in BACKENDS:
        raise unknown("backend", backend, BACKENDS)
    for name, value in options.items():
        flag = "--" + name.replace("_", "-")
        if name not in BACKEND_OPTIONS[backend]:
            owner = next(b for b, names in BACKEND_OPTIONS.items() if name in names)
            raise UserError(f"{flag} works with --backend {owner} only, not --backend {backend}")
        if isinstance(value, int) and value < 1:
            raise UserError(f"{flag} must be at least 1, got {value}")
        if isinstance(value, str) and not value.strip():
            raise UserError(f"{flag} must not be empty")


def make_executor(backend: str, workers: int, options: dict[str, Any] | None = None) -> Executor:
    options = {k: v for k, v in (options or {}).items() if v is not None}
    check_backend(backend, options)
    return BACKENDS[backend](workers, **options)
