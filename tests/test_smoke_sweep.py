"""The CI smoke sweep on the shipped experts' demonstrations, through the real CLI: every method
x both paper envs x six noises x 1 seed, the PPO sanity check on both envs without noise (it never
reads the demonstrations), and every ablation variant on one cell (the variants share their
method's code and differ in settings only; the full cross would triple CI time for no extra code
covered).

SAIL's cells run with a tenth of its fixed start-up (`SAIL_SMOKE_START`: the VAE fit, the
inverse-model pretraining and the warm start), through `--set` as a user would: every code path
runs, and its start-up was 41% of the sweep's time at the shipped counts, which a 2,048-step
budget does nothing to shrink."""
import json

import pandas as pd
import pytest

from algorithms import ALGORITHMS, METHODS
from datasets.noise import PAPER_NOISES
from datasets.paths import data_root
from datasets.tasks import get_task
from tests.conftest import SAIL_SMOKE_START, run_bench


def test_shipped_experts_meet_the_paper():
    for env in ("hopper", "swimmer"):
        meta = json.loads((data_root() / "experts" / env / "expert.json").read_text())
        task = get_task(env)
        assert meta["evaluation"]["episodes"] == 100
        assert meta["evaluation"]["return_mean"] >= task.paper_expert_return
        assert round(meta["evaluation"]["return_mean"], 1) == task.expert_return


def test_smoke_sweep_of_every_algorithm(tmp_path):
    out = tmp_path / "smoke"
    methods = list(METHODS)
    sanity = [a for a, alg in ALGORITHMS.items() if alg.kind == "sanity"]
    variants = [a for a, alg in ALGORITHMS.items() if alg.kind == "variant"]
    assert "sail" in methods and sanity == ["ppo"]
    sail_start = [arg for key, value in SAIL_SMOKE_START.items() for arg in ("--set", f"{key}={value}")]
    calls = [([m for m in methods if m != "sail"], "hopper,swimmer", "all", []),
             (["sail"], "hopper,swimmer", "all", sail_start),
             (sanity, "hopper,swimmer", "none", []),
             (variants, "hopper", "shuffle", [])]
    for algos, envs, noises, settings in calls:
        proc = run_bench("run", "--algo", ",".join(algos), "--env", envs, "--noise", noises, *settings,
                         "--seeds", "1", "--preset", "smoke", "--workers", "2", "--out", str(out),
                         timeout=1800)  # a hang guard: the whole sweep takes 3-6 minutes on 2 idle cores
        assert proc.returncode == 0, proc.stderr
    runs = pd.read_csv(out / "runs.csv", keep_default_na=False)
    expected = {(a, e, n) for a in methods for e in ("hopper", "swimmer") for n in PAPER_NOISES}
    expected |= {("ppo", e, "none") for e in ("hopper", "swimmer")}
    expected |= {(a, "hopper", "shuffle") for a in variants}
    assert set(zip(runs.algo, runs.env, runs.noise)) == expected and len(runs) == len(expected)
    assert set(runs.status) == {"ok"} and runs.run_id.is_unique
    for run_id in runs[runs.algo == "sail"].run_id:  # the start-up really was the smaller one
        config = json.loads((out / "runs" / run_id / "config.json").read_text())
        assert {k: config["spec"]["config"][k] for k in SAIL_SMOKE_START} == SAIL_SMOKE_START
    assert runs.return_mean.astype(float).notna().all()
    assert runs.normalized_return.astype(float).notna().all()
    # GW sees only distances within each domain, so GWIL cannot tell shuffled data from clean data:
    # the same seed gives the same run (rewards agree to ~1e-12: the distances' sums run in another order)
    gwil = runs[runs.algo == "gwil"].set_index(["env", "noise"]).return_mean.astype(float)
    for env in ("hopper", "swimmer"):
        assert gwil[(env, "shuffle")] == pytest.approx(gwil[(env, "none")], rel=1e-6)
        assert gwil[(env, "normal")] != pytest.approx(gwil[(env, "none")], rel=1e-6)
    report = run_bench("report", "--in", str(out), "--no-state-tsne", check=True)
    table = (out / "report" / "table1.md").read_text()
    # every method of the paper on its 2 envs x 6 noises: all 72 cells (variants ran one row each)
    assert "Coverage of the paper's Table 1: 72 of 72 cells (dida 12 of 12, gwil 12 of 12" in table
    assert all(f"| {v} |" in table or f" {v} |" in table for v in variants)
    assert (out / "report" / "index.html").exists()
    assert (out / "report" / "figures" / "learning_curves.png").exists() and "stats.md" in report.stdout
