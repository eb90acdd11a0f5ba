"""The CI smoke sweep on the shipped experts' demonstrations, through the real CLI: every method
x both paper envs x six noises x 1 seed, the PPO sanity check on both envs without noise (it never
reads the demonstrations), and every ablation variant on one cell (the variants share their
method's code and differ in settings only; the full cross would triple CI time for no extra code
covered).

Every run takes `SMOKE_SETTINGS` (tests/conftest.py) through `--set`, as a user would: each
setting applies to the methods that have it, every code path runs, and the repeated steps are cut
(1 PPO epoch instead of 10, 2 instead of 32 and 20 domain-adversarial steps per round, a tenth of
SAIL's fixed start-up): at the defaults this was the longest test (686 s of a 1,682 s default run
on the EPYC VM, session 33; 461 s after), and a 2,048-step budget does nothing to shrink per-round work."""
import json

import pandas as pd
import pytest

from algorithms import ALGORITHMS, METHODS
from benchmark.overrides import has_setting
from datasets.noise import PAPER_NOISES
from datasets.paths import data_root
from datasets.tasks import get_task
from tests.conftest import SAIL_SMOKE_START, SMOKE_SETTINGS, bench_in_process, run_bench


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
    calls = [(methods, "hopper,swimmer", "all"), (sanity, "hopper,swimmer", "none"), (variants, "hopper", "shuffle")]
    for algos, envs, noises in calls:
        settings = [arg for key, value in SMOKE_SETTINGS.items() for arg in ("--set", f"{key}={value}")
                    if any(has_setting(ALGORITHMS[a].config("hopper"), key) for a in algos)]  # else: refused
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
    taken: dict[str, set] = {}  # per method, the smoke settings its runs took: those it has, and only those
    for run_id, algo in zip(runs.run_id, runs.algo):
        spec = json.loads((out / "runs" / run_id / "config.json").read_text())["spec"]
        assert all(SMOKE_SETTINGS[key] == value for key, value in spec["overrides"].items())
        taken.setdefault(algo, set()).add(frozenset(spec["overrides"]))
    adversarial = frozenset({"ppo.n_epochs", "policy_updates_per_round", "noise_disc_updates"})
    assert taken["bc"] == {frozenset()}
    assert taken["gail"] == taken["gwil"] == taken["ppo"] == {frozenset({"ppo.n_epochs"})}
    assert taken["dida"] == taken["tpil"] == taken["dida-no-das"] == {adversarial}
    assert taken["sail"] == {frozenset({"ppo.n_epochs", *SAIL_SMOKE_START})}
    assert runs.return_mean.astype(float).notna().all()
    assert runs.normalized_return.astype(float).notna().all()
    # GW sees only distances within each domain, so GWIL cannot tell shuffled data from clean data:
    # the same seed gives the same run (rewards agree to ~1e-12: the distances' sums run in another order)
    gwil = runs[runs.algo == "gwil"].set_index(["env", "noise"]).return_mean.astype(float)
    for env in ("hopper", "swimmer"):
        assert gwil[(env, "shuffle")] == pytest.approx(gwil[(env, "none")], rel=1e-6)
        assert gwil[(env, "normal")] != pytest.approx(gwil[(env, "none")], rel=1e-6)
    report = bench_in_process("report", "--in", str(out), "--no-state-tsne", check=True)
    table = (out / "report" / "table1.md").read_text()
    # every method of the paper on its 2 envs x 6 noises: all 72 cells (variants ran one row each)
    assert "Coverage of the paper's Table 1: 72 of 72 cells (dida 12 of 12, gwil 12 of 12" in table
    assert all(f"| {v} |" in table or f" {v} |" in table for v in variants)
    assert (out / "report" / "index.html").exists()
    assert (out / "report" / "figures" / "learning_curves.png").exists() and "stats.md" in report.stdout
