"""`--backend ray`: one Ray core task per run, each asking for one CPU.

Workers need the package and the data root (experts and demos) but no shared filesystem: a task
runs `run_one` into a private temporary store and returns the result with the run folder's files;
the driver writes them into the store and publishes `runs/<id>/` in one rename, as `run_one`
would. A worker that dies is retried by Ray (`MAX_RETRIES`); after that the run is recorded as
failed, so a rerun retries it. Without `--address` a private local Ray with `workers` CPUs is
started and stopped; with one (`auto` or `host:port`) the tasks join that cluster, which schedules
them on its CPUs (then `--workers` only sizes the ETA).
"""
from __future__ import annotations

import logging
import os
import tempfile
import time
from pathlib import Path
from typing import Any, Iterator

import ray

from benchmark.runner import run_one
from benchmark.spec import RunSpec
from benchmark.store import publish_files, record_failure, run_dir
from datasets.errors import UserError

MAX_RETRIES = 2  # extra attempts after a worker process dies (exceptions are results: not retried)


def _run_remote(spec: RunSpec) -> tuple[dict[str, Any], dict[str, bytes]]:
    """On a worker: run into a private store; return the result and {relative path: bytes}."""
    with tempfile.TemporaryDirectory(prefix="bench-ray-") as tmp:
        result = run_one(spec, Path(tmp))
        folder = run_dir(tmp, spec.run_id)
        files = {p.relative_to(folder).as_posix(): p.read_bytes()
                 for p in sorted(folder.rglob("*")) if p.is_file()}
    return result, files


class RayExecutor:
    def __init__(self, workers: int, address: str | None = None):
        self.workers = workers
        self.address = address

    def _connect(self) -> bool:
        """Start or join Ray; True when this executor owns the connection (and must close it)."""
        if ray.is_initialized():  # called from a program that already runs inside Ray
            return False
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # no usage reports unless asked for
        try:
            if self.address:
                ray.init(address=self.address, log_to_driver=False, logging_level=logging.WARNING)
            else:
                # Ray starts its workers at nice 15; beside other work (a second sweep, the tests) a
                # run then gets a sliver of a core (an import of torch took 94 s instead of 5), so
                # its wall_s would not mean what a local run's does.
                os.environ.setdefault("RAY_worker_niceness", "0")
                ray.init(num_cpus=self.workers, include_dashboard=False, log_to_driver=False,
                         logging_level=logging.WARNING)
        except (ConnectionError, RuntimeError, ValueError) as e:
            where = f"--address {self.address}" if self.address else "a local Ray"
            raise UserError(f"could not start or join {where}: {str(e).splitlines()[0]}") from None
        return True

    def run(self, specs: list[RunSpec], out_dir: Path) -> Iterator[dict]:
        if not specs:
            return
        owned = self._connect()
        try:
            task = ray.remote(num_cpus=1, max_retries=MAX_RETRIES, retry_exceptions=False)(_run_remote)
            start = time.time()
            pending = {task.remote(spec): spec for spec in specs}
            while pending:
                [ref], _ = ray.wait(list(pending), num_returns=1)
                spec = pending.pop(ref)
                try:
                    result, files = ray.get(ref)
                except ray.exceptions.RayError as e:
                    reason = str(e).strip().splitlines()[0] if str(e).strip() else ""
                    yield record_failure(spec, out_dir, f"ray worker lost after {MAX_RETRIES} retries: "
                                         f"{type(e).__name__}: {reason}", time.time() - start)
                    continue
                publish_files(spec, out_dir, files)
                yield result
        finally:
            if owned:
                ray.shutdown()
