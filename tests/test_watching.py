"""Following a run: one progress line per evaluation when not on a terminal, and TensorBoard
events under a readable name with SB3's learner scalars and the reward model's diagnostics."""
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from benchmark.progress import Progress, format_duration
from tests.conftest import bench_in_process, run_bench


def test_progress_lines_and_their_numbers(capsys, monkeypatch):
    monkeypatch.setenv("BENCH_PROGRESS", "lines")
    progress = Progress("gail hopper none seed0", 300_000, "env_steps")
    progress.start -= 10.0  # 10 s ago
    progress.update(100_000, 1234.56)
    line = capsys.readouterr().err
    assert line.startswith("  gail hopper none seed0: 100,000/300,000 env steps (33%), ")
    assert "ETA 0m20s, last return 1234.6\n" in line  # 10,000/s: 200,000 steps left
    monkeypatch.setenv("BENCH_PROGRESS", "off")
    Progress("x", 10, "updates").update(5, 0.0)
    assert capsys.readouterr().err == ""
    assert format_duration(3725) == "1h02m" and format_duration(65) == "1m05s"


def test_a_run_reports_progress_and_writes_readable_tensorboard(tiny_root, tmp_path):
    out = tmp_path / "store"
    proc = bench_in_process("run", "--algo", "gail", "--env", "hopper", "--noise", "gaussian:sigma=0.5", "--seeds", "1",
                            "--preset", "smoke", "--steps", "6144", "--workers", "1", "--out", str(out),
                            data_root=tiny_root, check=True)
    lines = [l for l in proc.stderr.splitlines() if l.startswith("  gail hopper gaussian:sigma=0.5 seed0: ")]
    assert len(lines) == 1 and "6,144/6,144 env steps (100%)" in lines[0], proc.stderr  # smoke: 1 evaluation
    run_dir = next((out / "runs").iterdir())
    events = run_dir / "tb" / "gail" / "hopper" / "gaussian_sigma_0.5" / "seed0"
    accumulator = EventAccumulator(str(events))
    accumulator.Reload()
    tags = set(accumulator.Tags()["scalars"])
    assert {"train/policy_gradient_loss", "train/value_loss", "train/entropy_loss"} <= tags, tags
    assert {"reward_model/disc_loss", "reward_model/learned_reward_mean", "eval/return_mean"} <= tags, tags


def test_bench_version():
    proc = run_bench("--version", check=True)
    assert proc.stdout.strip() == "bench (dida-bench) 0.1.0"
