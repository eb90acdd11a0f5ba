"""`bench run --backend local|ray|slurm`: the same store, byte for byte (but wall_s and cpu_s), on every
backend; resume across backends; a worker that dies; a preempted job; missing extras; bad input.
The slurm backend runs on submitit's local executor (BENCH_SUBMITIT_CLUSTER=local)."""
import json
import os
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

import algorithms
from algorithms.base import Algorithm
from algorithms.bc import BCSettings
from benchmark.cli import main
from benchmark.runner import run_one
from benchmark.spec import make_spec
from benchmark.sweep import run_sweep

GRID = ["--algo", "bc,gail", "--env", "hopper", "--noise", "none,shuffle", "--seeds", "1", "--preset", "smoke"]
RUN_KEYS_FAILED = {"run_id", "algo", "label", "config_id", "env", "noise", "seed", "preset", "budget", "budget_unit",
                   "status", "error", "wall_s"}


def _specs() -> list:
    """Three cheap runs: online GAIL (env steps; the longest, so first) and offline BC on two noises."""
    return [make_spec(a, "hopper", n, 0, "smoke") for a, n in (("gail", "shuffle"), ("bc", "none"), ("bc", "shuffle"))]


def _doomed():
    """A fourth run, whose worker the tests kill."""
    return make_spec("bc", "hopper", "normal", 0, "smoke")


def _store(out: Path, run_ids: list[str]) -> tuple[pd.DataFrame, dict, dict]:
    """runs.csv rows as text, result.json per run (both without wall_s and cpu_s, result.json without its time
    split) and metrics.csv bytes per run."""
    runs = pd.read_csv(out / "runs.csv", dtype=str, keep_default_na=False).drop(columns=["wall_s", "cpu_s"])
    runs = runs[runs.run_id.isin(run_ids)].reset_index(drop=True)
    results, metrics = {}, {}
    for run_id in run_ids:
        results[run_id] = json.loads((out / "runs" / run_id / "result.json").read_text())
        results[run_id].pop("wall_s"), results[run_id].pop("cpu_s"), results[run_id].pop("time_split_s", None)
        metrics[run_id] = (out / "runs" / run_id / "metrics.csv").read_bytes()
    return runs, results, metrics


def assert_same_runs(out: Path, reference: Path) -> None:
    run_ids = [s.run_id for s in _specs()]
    runs, results, metrics = _store(out, run_ids)
    ref_runs, ref_results, ref_metrics = _store(reference, run_ids)
    pd.testing.assert_frame_equal(runs, ref_runs)
    assert results == ref_results and metrics == ref_metrics
    assert set(runs.status) == {"ok"} and len(runs) == 3
    assert not (out / ".staging").exists()


def assert_recorded_failed(out: Path, fragment: str) -> None:
    """The killed run is in the store as failed, with the keys `run_one` writes for a failed run."""
    folder = out / "runs" / _doomed().run_id
    result = json.loads((folder / "result.json").read_text())
    assert result["status"] == "failed" and fragment in result["error"], result
    assert set(result) == RUN_KEYS_FAILED
    assert json.loads((folder / "config.json").read_text())["run_id"] == result["run_id"]
    runs = pd.read_csv(out / "runs.csv", keep_default_na=False).set_index("run_id")
    assert runs.loc[result["run_id"], "status"] == "failed"


@pytest.fixture(scope="module")
def local_store(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("local") / "store"
    assert run_sweep(_specs(), out, workers=1) == 0
    return out


def test_run_one_writes_these_keys_for_a_failed_run(tmp_path, monkeypatch):
    def boom(ctx):
        raise RuntimeError("deliberate failure")
    monkeypatch.setitem(algorithms.ALGORITHMS, "boom", Algorithm("boom", "test", boom, True, "bc.yaml", BCSettings))
    result = run_one(make_spec("boom", "hopper", "none", 0, "smoke"), tmp_path)
    assert result["status"] == "failed" and set(result) == RUN_KEYS_FAILED


def test_ray_finishes_a_sweep_begun_locally_identically_and_records_a_dead_worker(
        local_store, tmp_path, monkeypatch, capsys):
    ray_executor = pytest.importorskip("benchmark.ray_executor")  # needs the ray extra
    run_remote = ray_executor._run_remote
    out, doomed, attempts, niceness = tmp_path / "ray", _doomed(), tmp_path / "attempts", tmp_path / "niceness"
    attempts.mkdir(), niceness.mkdir()

    def crash_the_doomed(spec):
        (niceness / spec.run_id).write_text(str(os.nice(0)))
        if spec.run_id == doomed.run_id:
            (attempts / str(os.getpid())).touch()
            os._exit(1)
        return run_remote(spec)

    monkeypatch.setattr(ray_executor, "_run_remote", crash_the_doomed)
    monkeypatch.setattr(ray_executor, "MAX_RETRIES", 1)
    assert run_sweep(_specs()[1:2], out, workers=1) == 0  # begun on the local backend
    assert run_sweep([*_specs(), doomed], out, workers=2, backend="ray") == 1
    err = capsys.readouterr().err
    assert "1 already finished (skipped), 3 to run; 2 workers (ray)" in err and "2 ok, 1 failed" in err
    assert_same_runs(out, local_store)
    assert_recorded_failed(out, "WorkerCrashedError")
    assert len(list(attempts.iterdir())) == 2  # tried, retried once (MAX_RETRIES), given up
    # the runs had the priority the local backend's would have (with Ray's default, nice 15, this
    # test took 500 s beside two other runs instead of 45 s)
    assert {p.read_text() for p in niceness.iterdir()} == {str(os.nice(0))}
    # the CLI resumes it: only the failed run is left
    assert main(["run", *GRID, "--backend", "ray", "--out", str(out), "--dry-run"]) == 0
    assert "3 already finished, 1 would start" in capsys.readouterr().out


def test_submitit_local_jobs_give_identical_results_and_record_a_dead_job(
        local_store, tmp_path, monkeypatch, capsys):
    slurm_executor = pytest.importorskip("benchmark.slurm_executor")  # needs the slurm extra
    out, doomed = tmp_path / "slurm", _doomed()

    def die_on_the_doomed(spec, out_dir):
        if spec.run_id == doomed.run_id:
            os._exit(3)
        return run_one(spec, out_dir)

    monkeypatch.setenv("BENCH_SUBMITIT_CLUSTER", "local")
    monkeypatch.setattr(slurm_executor, "RunJob", lambda: die_on_the_doomed)
    # submitit waits 15 s for a dead job's result file to show up on a slow shared filesystem
    monkeypatch.setattr(slurm_executor.submitit.Job, "_results_timeout_s", 1)
    assert run_sweep([doomed, *_specs()], out, workers=2, backend="slurm", options={"time_limit": 30}) == 1
    err = capsys.readouterr().err
    assert "0 already finished (skipped), 4 to run; 2 workers (slurm)" in err and "3 ok, 1 failed" in err
    assert_same_runs(out, local_store)
    assert_recorded_failed(out, "died")
    # through the CLI, with the slurm flags: these two cells are done, so nothing runs
    assert main(["run", "--algo", "bc", "--env", "hopper", "--noise", "none,shuffle", "--seeds", "1",
                 "--preset", "smoke", "--backend", "slurm", "--time-limit", "30", "--cpus-per-task", "1",
                 "--out", str(out)]) == 0
    assert "2 already finished (skipped), 0 to run; 1 worker (slurm)" in capsys.readouterr().err


def test_a_preempted_submitit_job_is_requeued_and_its_run_starts_over(tmp_path, monkeypatch):
    pytest.importorskip("submitit")
    from submitit.local.local import LocalJobEnvironment

    from benchmark.slurm_executor import RunJob, SlurmExecutor

    monkeypatch.setenv("BENCH_SUBMITIT_CLUSTER", "local")
    out = tmp_path / "store"
    spec = make_spec("bc", "hopper", "none", 0, "smoke", steps=1000)
    job = SlurmExecutor(1)._executor(out).submit(RunJob(), spec, out)
    deadline = time.time() + 120
    while not list((out / ".staging").glob(f"{spec.run_id}.*")) and time.time() < deadline:
        time.sleep(0.05)
    # the run has started: preempt it as Slurm would, signalling the job's task (the controller's child)
    controller = int(job.job_id)
    [task] = Path(f"/proc/{controller}/task/{controller}/children").read_text().split()
    os.kill(int(task), LocalJobEnvironment._usr_sig())
    assert job.result()["status"] == "ok"
    log = Path(job.paths.stderr).read_text() + Path(job.paths.stdout).read_text()
    assert "this job is preempted" in log and "Requeued" in log, log
    assert log.count("Loading pickle") == 2  # ran again from the start
    assert json.loads((out / "runs" / spec.run_id / "result.json").read_text())["status"] == "ok"


@pytest.mark.parametrize("backend,module,fragment", [
    ("ray", "ray", "--backend ray needs Ray: pip install -e '.[ray]'"),
    ("slurm", "submitit", "--backend slurm needs submitit: pip install -e '.[slurm]'"),
])
def test_a_missing_extra_is_a_one_line_error(tmp_path, monkeypatch, capsys, backend, module, fragment):
    monkeypatch.setitem(sys.modules, module, None)  # makes `import <module>` fail
    out = tmp_path / "never"
    assert main(["run", "--algo", "bc", "--env", "hopper", "--preset", "smoke", "--backend", backend,
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and fragment in err[0]
    assert not out.exists()


@pytest.mark.parametrize("args,env,fragment", [
    (["--backend", "dask"], {}, "unknown backend 'dask'; valid choices: local, ray, slurm"),
    (["--address", "auto"], {}, "--address works with --backend ray only, not --backend local"),
    (["--backend", "ray", "--partition", "gpu"], {}, "--partition works with --backend slurm only"),
    (["--backend", "slurm", "--time-limit", "0"], {}, "--time-limit must be at least 1, got 0"),
    (["--backend", "slurm", "--array-parallelism", "0", "--dry-run"], {}, "--array-parallelism must be at least 1"),
    (["--backend", "slurm"], {"BENCH_SUBMITIT_CLUSTER": "pbs"}, "valid choices: local, slurm"),
    (["--backend", "slurm"], {"PATH": os.path.dirname(sys.executable)}, "found no Slurm"),
])
def test_bad_backend_input_exits_2_and_creates_nothing(tmp_path, monkeypatch, capsys, args, env, fragment):
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    out = tmp_path / "never"
    assert main(["run", "--algo", "bc", "--env", "hopper", "--preset", "smoke", "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and fragment in err[0], err
    assert not out.exists()


def test_dry_run_takes_the_backend_flags_and_starts_nothing(tmp_path, capsys):
    out = tmp_path / "store"
    assert main(["run", *GRID, "--backend", "slurm", "--partition", "cpu", "--time-limit", "60",
                 "--cpus-per-task", "2", "--array-parallelism", "3", "--out", str(out), "--dry-run"]) == 0
    stdout = capsys.readouterr().out
    assert "4 runs, 0 already finished, 4 would start" in stdout and "on 3 workers" in stdout
    assert main(["run", *GRID, "--backend", "ray", "--address", "10.0.0.1:6379", "--out", str(out),
                 "--dry-run"]) == 0
    assert "4 would start" in capsys.readouterr().out and not out.exists()
