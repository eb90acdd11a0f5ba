"""`--backend slurm`: one submitit job per run, submitted as one Slurm job array.

Jobs call `run_one` on the store itself, which must be on a filesystem the nodes share (their
staging and one-rename publish make a job killed at any moment harmless). A preempted or timed-out
job is requeued (`RunJob.checkpoint`) and reruns from the start, up to submitit's max_num_timeout
(3) times. A job that dies otherwise is recorded as a failed run, so a rerun retries it.

`BENCH_SUBMITIT_CLUSTER=local` runs the same jobs as local processes with submitit's local
executor (for tests, and machines without Slurm); at most `--array-parallelism` run at once.
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any, Iterator

import submitit
from submitit.helpers import Checkpointable, DelayedSubmission

from benchmark.runner import run_one
from benchmark.spec import RunSpec
from benchmark.store import RESULT, record_failure, run_dir
from datasets.errors import UserError, unknown

CLUSTER_ENV = "BENCH_SUBMITIT_CLUSTER"
CLUSTERS = ("local", "slurm")
POLL_S = 0.5  # job.done() looks for the result file; submitit throttles its sacct calls itself


class RunJob(Checkpointable):
    """One run as a job. On preemption or timeout submitit calls `checkpoint`, whose answer is
    the same call to requeue: the run starts over, as it keeps no state worth resuming."""

    def __call__(self, spec: RunSpec, out_dir: Path) -> dict[str, Any]:
        return run_one(spec, out_dir)

    def checkpoint(self, spec: RunSpec, out_dir: Path) -> DelayedSubmission:
        return DelayedSubmission(RunJob(), spec, out_dir)


class SlurmExecutor:
    def __init__(self, workers: int, partition: str | None = None, time_limit: int = 240,
                 cpus_per_task: int = 1, array_parallelism: int | None = None):
        self.cluster = os.environ.get(CLUSTER_ENV, "slurm")
        if self.cluster not in CLUSTERS:
            raise unknown(f"{CLUSTER_ENV} cluster", self.cluster, CLUSTERS)
        if self.cluster == "slurm" and submitit.SlurmExecutor.affinity() <= 0:
            raise UserError(f"--backend slurm found no Slurm here (srun is not on PATH); "
                            f"{CLUSTER_ENV}=local runs the jobs as local processes")
        self.workers = array_parallelism or workers
        self.partition, self.time_limit, self.cpus_per_task = partition, time_limit, cpus_per_task

    def _executor(self, out_dir: Path) -> submitit.AutoExecutor:
        executor = submitit.AutoExecutor(folder=out_dir / ".submitit", cluster=self.cluster)
        slurm = {"slurm_array_parallelism": self.workers}  # the slurm_ ones are ignored by local
        if self.partition:
            slurm["slurm_partition"] = self.partition
        executor.update_parameters(name="bench", timeout_min=self.time_limit,
                                   cpus_per_task=self.cpus_per_task, **slurm)
        return executor

    def run(self, specs: list[RunSpec], out_dir: Path) -> Iterator[dict]:
        if not specs:
            return
        executor, fn, start = self._executor(out_dir), RunJob(), time.time()
        queue = list(specs)
        jobs: list[tuple[submitit.Job, RunSpec]] = []
        if self.cluster == "slurm":  # one array; Slurm keeps at most array_parallelism running
            jobs = list(zip(executor.map_array(fn, queue, [out_dir] * len(queue)), queue))
            queue = []
        while jobs or queue:
            while queue and len(jobs) < self.workers:  # local processes: throttle here
                spec = queue.pop(0)
                jobs.append((executor.submit(fn, spec, out_dir), spec))
            finished = [(job, spec) for job, spec in jobs if job.done()]
            for item in finished:
                jobs.remove(item)
                yield self._result(*item, out_dir, time.time() - start)
            if not finished:
                time.sleep(POLL_S)

    @staticmethod
    def _result(job: submitit.Job, spec: RunSpec, out_dir: Path, wall_s: float) -> dict[str, Any]:
        try:
            return job.result()
        except Exception as e:  # the job died (killed, out of memory, out of requeues)
            published = run_dir(out_dir, spec.run_id) / RESULT
            if published.is_file() and json.loads(published.read_text()).get("status") == "ok":
                return json.loads(published.read_text())  # it died after publishing its run
            reason = str(e).strip().splitlines()[0] if str(e).strip() else ""
            return record_failure(spec, out_dir, f"submitit job {job.job_id} died: {type(e).__name__}: "
                                  f"{reason} (log: {job.paths.stderr})", wall_s)
