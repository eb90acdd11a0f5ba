"""Executors run specs and yield their results as they finish. The runner never changes with them.

`LocalExecutor` is a process pool of W workers with one torch thread each (W = 1 runs in-process).
A cluster engine is another class with the same `run` method.
"""
from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Iterator, Protocol

from benchmark.runner import run_one
from benchmark.spec import RunSpec


class Executor(Protocol):
    workers: int

    def run(self, specs: list[RunSpec], out_dir: Path) -> Iterator[dict]:
        """Run every spec (in any order), yielding each result when it is published."""
        ...


def _init_worker() -> None:
    import torch
    torch.set_num_threads(1)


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


BACKENDS = {"local": LocalExecutor}
