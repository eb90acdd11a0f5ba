"""`bench run`: specs and ids, the store, resume after kill -9, failures, bad input, determinism."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

import algorithms
from algorithms.base import Algorithm
from algorithms.bc import BCSettings
from benchmark.machine import machine
from benchmark.spec import make_spec
from benchmark.store import RUNS_CSV_COLUMNS
from benchmark.sweep import run_sweep
from datasets.errors import UserError
from datasets.tasks import get_task
from tests.conftest import assert_user_error, bench_in_process, run_bench

SMOKE = ["--preset", "smoke", "--workers", "1"]


def test_run_id_is_a_hash_of_the_resolved_spec(tiny_root, use_root):
    use_root(tiny_root)
    a = make_spec("bc", "hopper", "shuffle", 0, "smoke")
    assert a.run_id == make_spec("bc", "hopper", "shuffle", 0, "smoke").run_id
    assert len({a.run_id, make_spec("bc", "hopper", "shuffle", 1, "smoke").run_id,
                make_spec("bc", "hopper", "none", 0, "smoke").run_id,
                make_spec("bc", "hopper", "shuffle", 0, "quick").run_id,
                make_spec("bc", "hopper", "shuffle", 0, "smoke", steps=300).run_id}) == 5
    assert make_spec("bc", "hopper", "gaussian:sigma=0.1", 0, "smoke").run_id == \
        make_spec("bc", "hopper", "gaussian", 0, "smoke").run_id
    assert a.budget == 200 and a.budget_unit == "updates" and a.eval_points() == [200]
    assert make_spec("bc", "hopper", "none", 0, "quick").eval_points()[:2] == [1667, 3333]


def test_normalised_score():
    task = get_task("hopper")
    assert task.normalize(task.random_return) == 0.0
    assert task.normalize(task.expert_return) == 1.0


def test_sweep_store_and_resume(tiny_root, tmp_path):
    out = tmp_path / "store"
    args = ["run", "--algo", "bc", "--env", "hopper", "--noise", "none,shuffle", "--seeds", "2",
            "--out", str(out), "--preset", "smoke", "--workers", "2"]
    first = run_bench(*args, data_root=tiny_root, check=True)
    assert "4 to run" in first.stderr and "ETA" in first.stderr
    runs = pd.read_csv(out / "runs.csv")
    assert list(runs.columns) == RUNS_CSV_COLUMNS and len(runs) == 4
    assert set(runs.status) == {"ok"} and runs.run_id.is_unique
    assert sorted(zip(runs.noise, runs.seed)) == [("none", 0), ("none", 1), ("shuffle", 0), ("shuffle", 1)]
    for run_id in runs.run_id:
        folder = out / "runs" / run_id
        config = json.loads((folder / "config.json").read_text())
        assert config["run_id"] == run_id and "torch" in config["versions"] and config["git_commit"]
        assert config["machine"] == machine()  # the CPU model that made it: another can give another run
        metrics = pd.read_csv(folder / "metrics.csv")
        assert list(metrics.updates) == [200] and "bc_loss" in metrics
        result = json.loads((folder / "result.json").read_text())
        assert result["best_return"] == metrics.return_mean.max()
        assert any((folder / "tb").iterdir()) and (folder / "log.txt").read_text()
    again = run_bench(*args, data_root=tiny_root, check=True)
    assert "4 already finished (skipped), 0 to run" in again.stderr
    pd.testing.assert_frame_equal(pd.read_csv(out / "runs.csv"), runs)


def test_kill_9_mid_sweep_then_rerun_completes_exactly_the_missing(tiny_root, tmp_path):
    out = tmp_path / "store"
    args = [sys.executable, "-m", "benchmark.cli", "run", "--algo", "bc", "--env", "hopper",
            "--noise", "none,shuffle,normal", "--seeds", "2", "--out", str(out), "--steps", "1500",
            *SMOKE]
    env = {**os.environ, "BENCH_DATA_ROOT": str(tiny_root)}
    proc = subprocess.Popen(args, env=env, stderr=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and not (out / "runs.csv").exists():
        time.sleep(0.05)
    time.sleep(0.3)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done_before = len(pd.read_csv(out / "runs.csv"))
    assert 1 <= done_before < 6, "the kill should land mid-sweep"
    rerun = run_bench(*args[3:], data_root=tiny_root, check=True)
    assert f"{done_before} already finished (skipped), {6 - done_before} to run" in rerun.stderr
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 6 and runs.run_id.is_unique and set(runs.status) == {"ok"}
    assert sorted(p.name for p in (out / "runs").iterdir()) == sorted(runs.run_id)
    assert not (out / ".staging").exists()


def _children(pid: int) -> list[int]:
    kids = []
    for stat in os.listdir("/proc"):
        if stat.isdigit():
            try:
                fields = open(f"/proc/{stat}/stat").read().rpartition(")")[2].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                kids.append(int(stat))
    return kids


def _running(pid: int) -> bool:
    """Alive and not a zombie (a container's init may never reap an orphan)."""
    try:
        return open(f"/proc/{pid}/stat").read().rpartition(")")[2].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads the process table from /proc")
def test_pool_workers_exit_when_their_sweep_is_killed(tiny_root, tmp_path):
    out = tmp_path / "store"
    args = [sys.executable, "-m", "benchmark.cli", "run", "--algo", "bc", "--env", "hopper",
            "--noise", "none,shuffle,normal", "--seeds", "4", "--out", str(out), "--steps", "1500",
            "--preset", "smoke", "--workers", "2"]
    env = {**os.environ, "BENCH_DATA_ROOT": str(tiny_root)}
    proc = subprocess.Popen(args, env=env, stderr=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and not (out / "runs.csv").exists():
        time.sleep(0.05)
    workers = [pid for pid in _children(proc.pid) if _running(pid)]
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert len(workers) >= 2, "the pool's workers should have been running"
    deadline = time.time() + 10
    while time.time() < deadline and any(_running(pid) for pid in workers):
        time.sleep(0.1)
    assert not any(_running(pid) for pid in workers), "workers outlived their sweep"
    published = sorted(p.name for p in (out / "runs").iterdir())
    time.sleep(2)  # nothing left to publish the queued runs
    assert sorted(p.name for p in (out / "runs").iterdir()) == published and len(published) < 12


def _boom(ctx):
    raise RuntimeError("deliberate failure")


def _nan(ctx):
    ctx.evaluate(lambda obs: np.zeros((len(obs), 3)), updates=1, bc_loss=float("nan"))


def test_failed_and_nan_runs_are_recorded_and_the_sweep_goes_on(tiny_root, use_root, tmp_path, monkeypatch, capsys):
    use_root(tiny_root)
    for name, fn in (("boom", _boom), ("nanloss", _nan)):
        monkeypatch.setitem(algorithms.ALGORITHMS, name, Algorithm(name, "test", fn, True, "bc.yaml", BCSettings))
    specs = [make_spec(a, "hopper", "none", 0, "smoke") for a in ("boom", "bc", "nanloss")]
    assert run_sweep(specs, tmp_path / "s", workers=1) == 1
    runs = pd.read_csv(tmp_path / "s" / "runs.csv").set_index("algo")
    assert runs.loc["bc", "status"] == "ok"
    assert runs.loc["boom", "status"] == "failed" and "deliberate failure" in runs.loc["boom", "error"]
    assert runs.loc["nanloss", "status"] == "failed" and "non-finite bc_loss" in runs.loc["nanloss", "error"]
    err = capsys.readouterr().err
    assert "1 ok, 2 failed" in err and "deliberate failure" in err
    # a rerun retries the failed runs only
    assert run_sweep(specs, tmp_path / "s", workers=1) == 1
    assert "1 already finished (skipped), 2 to run (2 failed before, retried)" in capsys.readouterr().err


@pytest.mark.parametrize("args,fragment", [
    (["--algo", "dagger", "--env", "hopper"], "unknown algorithm 'dagger'; valid choices: bc"),
    (["--algo", "bc", "--env", "ant"], "unknown env 'ant'"),
    (["--algo", "bc", "--env", "hopper", "--noise", "salt"], "unknown noise 'salt'"),
    (["--algo", "bc", "--env", "hopper", "--preset", "huge"],
     "unknown preset 'huge'; valid choices: paper, quick, smoke"),
    (["--suite", "table9"], "unknown suite 'table9'"),
    (["--algo", "bc", "--env", "hopper", "--seeds", "0"], "--seeds must be between 1 and 1000"),
    (["--algo", "bc", "--env", "hopper", "--workers", "0"], "--workers must be at least 1"),
    (["--algo", "bc", "--env", "hopper", "--workers", "0", "--dry-run"], "--workers must be at least 1, got 0"),
    (["--algo", "bc", "--env", "hopper", "--steps", "-5"], "--steps must be a positive number"),
    (["--algo", "bc"], "give --algo and --env"),
])
def test_bad_input_exits_2_and_creates_nothing(tiny_root, tmp_path, args, fragment):
    out = tmp_path / "never"
    assert_user_error(bench_in_process("run", *args, "--out", str(out), data_root=tiny_root), fragment)
    assert not out.exists()


def test_unwritable_out_dir(tiny_root, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert_user_error(run_bench("run", "--algo", "bc", "--env", "hopper", "--out", str(blocker / "sub"),
                                data_root=tiny_root), "not writable")
    assert blocker.read_text() == "x"


def test_same_spec_same_result(tiny_root, use_root, tmp_path):
    use_root(tiny_root)
    spec = make_spec("bc", "hopper", "normal", 1, "smoke")
    for name in ("a", "b"):
        assert run_sweep([spec], tmp_path / name, workers=1) == 0
    ra, rb = (json.loads((tmp_path / n / "runs" / spec.run_id / "result.json").read_text()) for n in "ab")
    for r in (ra, rb):
        assert 0 < r.pop("cpu_s") <= r["wall_s"] + 0.01  # one thread: no more CPU time than wall time
        r.pop("wall_s"), r.pop("time_split_s")
    assert ra == rb
    ma, mb = ((tmp_path / n / "runs" / spec.run_id / "metrics.csv").read_text() for n in "ab")
    assert ma == mb


def test_every_suite_names_registered_things():
    from algorithms import ALGORITHMS
    from benchmark.suites import suites
    from benchmark.sweep import make_grid

    assert {"table1", "ablation-components", "ablation-anchor", "ablation-p", "gail-gaussian-scale"} <= set(suites())
    for suite in suites().values():
        grid = make_grid(suite.algos, suite.envs, suite.noises, suite.seeds)
        assert set(grid.algos) <= set(ALGORITHMS)


@pytest.mark.parametrize("text, message", [
    ("description: x\nalgos: [gail]\nenvs: [hopper]\nnoises: [none]\nseeds: 0\n",
     "suites/broken.yaml: seeds is 0; expected an integer >= 1"),
    ("description: x\nalgos: [gail]\nenv: [hopper]\nnoises: [none]\nseeds: 3\n",
     "suites/broken.yaml: unknown setting env; valid: algos, dataset, description, envs, name, noises, seeds"),
    ("- gail\n", "suites/broken.yaml: expected a section of settings, got ['gail']"),
])
def test_a_broken_suite_file_is_one_line_naming_it(tmp_path, monkeypatch, text, message):
    import benchmark.suites as suite_registry

    (tmp_path / "suites").mkdir()
    (tmp_path / "suites" / "broken.yaml").write_text(text)
    monkeypatch.setattr(suite_registry, "CONFIG_DIR", tmp_path)
    suite_registry.suites.cache_clear()
    try:
        with pytest.raises(UserError) as error:
            suite_registry.suites()
        assert str(error.value) == message
    finally:
        monkeypatch.undo()
        suite_registry.suites.cache_clear()


def test_dry_run_lists_pending_runs_and_cost_and_creates_nothing(tiny_root, tmp_path):
    out = tmp_path / "store"
    proc = bench_in_process("run", "--algo", "bc,gail", "--env", "hopper", "--noise", "none,shuffle", "--seeds", "2",
                            "--preset", "quick", "--out", str(out), "--dry-run", data_root=tiny_root, check=True)
    lines = proc.stdout.strip().splitlines()
    last = lines[-1]
    assert "8 runs, 0 already finished, 8 would start: 1,200,000 env steps + 80,000 BC updates" in last
    assert "core-hours" in last and len(lines) == 10
    # each method priced from its own measured whole-run cost (benchmark/configs/costs.yaml)
    from benchmark.costs import core_seconds
    gail_h = 4 * core_seconds("gail", 300_000, "env_steps") / 3600
    bc_h = 4 * core_seconds("bc", 20_000, "updates") / 3600
    assert lines[-2] == f"  per method: bc {bc_h:.1f} core-h, gail {gail_h:.1f} core-h"
    assert f"about {gail_h + bc_h:.1f} core-hours" in last
    assert not out.exists()


def test_dry_run_prices_a_resumed_store_from_its_own_runs_here(tiny_root, tmp_path):
    """A store that already holds BC `quick` runs made on this machine prices the pending ones from
    them (60 s per 20k updates here), says so per run, and needs no other-machine note."""
    import json

    from benchmark.machine import machine

    out = tmp_path / "store"
    folder = out / "runs" / "0123456789abcdef"
    folder.mkdir(parents=True)
    (folder / "config.json").write_text(json.dumps({"machine": machine(), "spec": {"label": ""}}))
    (folder / "result.json").write_text(json.dumps({"algo": "bc", "env": "hopper", "preset": "quick", "label": "",
                                                    "status": "ok", "budget_unit": "updates", "budget": 20_000,
                                                    "env_steps": 0, "wall_s": 60.0}))
    proc = bench_in_process("run", "--algo", "bc", "--env", "hopper", "--noise", "none,shuffle", "--seeds", "1",
                            "--preset", "quick", "--out", str(out), "--dry-run", data_root=tiny_root, check=True)
    lines = proc.stdout.strip().splitlines()
    assert [line.split("  ")[-1] for line in lines[:2]] == ["~1 core-min (from 1 here)"] * 2
    assert lines[-2] == "  per method: bc 0.0 core-h"
    assert "2 would start" in lines[-1] and "this machine (2 of 2, marked 'from N here'); store" in lines[-1]
    assert "note:" not in proc.stderr


def test_seeds_overrides_a_suites_seed_count(tmp_path):
    """`--suite gail-gaussian-scale` has 3 seeds x 3 sigmas; `--seeds 1` keeps the grid, one seed."""
    base = ["run", "--suite", "gail-gaussian-scale", "--preset", "smoke", "--out", str(tmp_path / "s"), "--dry-run"]
    assert "9 runs, 0 already finished, 9 would start" in bench_in_process(*base, check=True).stdout
    assert "3 runs, 0 already finished, 3 would start" in bench_in_process(*base, "--seeds", "1", check=True).stdout


def test_the_cli_imports_pot_and_scikit_learn_only_when_it_needs_them():
    """`bench run` checks its arguments with the registry and the sweep loaded; POT (GWIL's GW
    solver) and scikit-learn, which it pulls in, cost ~1.7 s that every other command would pay."""
    code = "import sys, algorithms, benchmark.sweep; print(sorted({'ot', 'sklearn'} & set(sys.modules)))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == "[]"
