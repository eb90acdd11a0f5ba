"""Shared fixtures: a throw-away data root with a tiny expert, and a CLI runner."""
from __future__ import annotations

import io
import os
import subprocess
import sys
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path
from unittest import mock

import pytest
import torch
from threadpoolctl import threadpool_limits

os.environ.setdefault("MPLBACKEND", "Agg")
# Every run computes on one thread (benchmark/runner.py), so a test that compares numbers computed
# here with a run's must too, whatever ran before it in this process (pytest-xdist's workers run the
# tests in another order than a plain `pytest`): float sums differ in the last digits across threads.
torch.set_num_threads(1)
threadpool_limits(1)


# SAIL's fixed start-up cut to a tenth for smoke-sized runs (the VAE fit, the inverse-model
# pretraining and the warm start: 22 s of a 24 s smoke run at the shipped counts); every code path runs
SAIL_SMOKE_START = {"vae_updates": 100, "inverse_pretrain_steps": 500, "inverse_pretrain_updates": 50,
                    "warm_start_updates": 50}
# The smoke sweep's settings (tests/test_smoke_sweep.py): every method's code runs as at the defaults,
# with its repeated steps cut down: 1 PPO epoch over the rollout instead of 10, 2 G_f + D_p and 2 D_n
# steps per round instead of 32 and 20 (DIDA, TPIL), SAIL's start-up as above. Measured on the EPYC VM
# (session 33, one process, Hopper): GAIL's smoke run 5.3 s -> 3.0 s, DIDA's 7.3-9.3 s -> 3.7-4.2 s.
SMOKE_SETTINGS = {"ppo.n_epochs": 1, "policy_updates_per_round": 2, "noise_disc_updates": 2, **SAIL_SMOKE_START}


def run_bench(*args: str, data_root: Path | None = None, check: bool = False,
              timeout: float = 600, extra_env: dict | None = None) -> subprocess.CompletedProcess:
    """Run the real `bench` CLI in a subprocess (so exit codes and stderr are what users see)."""
    env = dict(os.environ)
    if data_root is not None:
        env["BENCH_DATA_ROOT"] = str(data_root)
    env.update(extra_env or {})
    proc = subprocess.run([sys.executable, "-m", "benchmark.cli", *args], capture_output=True,
                          text=True, env=env, timeout=timeout)
    if check and proc.returncode != 0:
        raise AssertionError(f"bench {' '.join(args)} exited {proc.returncode}:\n{proc.stderr}")
    return proc


def bench_in_process(*args: str, data_root: Path | None = None, check: bool = False,
                     extra_env: dict | None = None) -> subprocess.CompletedProcess:
    """`bench ARGS` through `benchmark.cli.main` in this process, as `run_bench` reports it (exit code,
    stdout, stderr), without the ~6 s of imports a fresh interpreter pays (torch, SB3, MuJoCo): for
    bad input, dry runs and reports. Runs that start worker processes, time themselves or are killed
    stay in `run_bench`, and so does one refusal per command family, so the real entry point is tested."""
    from benchmark.cli import main

    env = dict(extra_env or {})
    if data_root is not None:
        env["BENCH_DATA_ROOT"] = str(data_root)
    out, err = io.StringIO(), io.StringIO()
    with mock.patch.dict(os.environ, env), redirect_stdout(out), redirect_stderr(err):
        try:
            code = main([str(a) for a in args])
        except SystemExit as e:  # argparse's own errors and --version
            code = e.code
    proc = subprocess.CompletedProcess(["bench", *args], code, out.getvalue(), err.getvalue())
    if check and code != 0:
        raise AssertionError(f"bench {' '.join(args)} exited {code}:\n{proc.stderr}")
    return proc


def assert_user_error(proc: subprocess.CompletedProcess, *fragments: str) -> None:
    """Bad input: exit 2, exactly one line on stderr naming the problem, no traceback."""
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


@pytest.fixture(scope="session")
def tiny_root(tmp_path_factory) -> Path:
    """A data root holding a barely trained Hopper expert and its 50 demos, made by `bench expert`."""
    root = tmp_path_factory.mktemp("data_root")
    run_bench("expert", "--env", "hopper", "--steps", "512", "--quiet", data_root=root, check=True)
    return root


@pytest.fixture
def use_root(monkeypatch):
    """Point the library (in this process) at a data root."""
    def _use(root: Path) -> Path:
        monkeypatch.setenv("BENCH_DATA_ROOT", str(root))
        return root
    return _use
