"""`bench perf --json`: one object, every row measured, ratios to bare PPO."""
import json

import numpy as np

from tests.conftest import assert_user_error, bench_in_process, run_bench


def test_perf_json_contract(tiny_root):
    proc = run_bench("perf", "--algo", "gail,dida", "--env", "hopper", "--steps", "100", "--repeats", "1",
                     "--json", data_root=tiny_root, check=True)
    result = json.loads(proc.stdout)
    assert list(result) == ["env_random_actions", "sb3_ppo", "gail", "dida"]
    assert result["sb3_ppo"]["ratio_to_ppo"] == 1.0
    for row in result.values():
        assert row["steps_per_s"] > 0
        assert abs(row["ratio_to_ppo"] - row["steps_per_s"] / result["sb3_ppo"]["steps_per_s"]) < 1e-9


def test_perf_bad_input(tiny_root):
    assert_user_error(run_bench("perf", "--algo", "bc", data_root=tiny_root), "offline")
    assert_user_error(bench_in_process("perf", "--algo", "gail", "--env", "ant", data_root=tiny_root), "unknown env")


def test_whole_run_times_complete_runs_beside_the_previous_setting(tiny_root):
    proc = run_bench("perf", "--whole-run", "--baseline", "--algo", "gail", "--env", "hopper", "--steps", "2048",
                     "--preset", "smoke", "--json", data_root=tiny_root, check=True)
    rows = json.loads(proc.stdout)
    assert list(rows) == ["env_random_actions", "gail", "gail@baseline"]
    raw = rows["env_random_actions"]["steps_per_s"]
    for name in ("gail", "gail@baseline"):
        row = rows[name]
        assert abs(row["steps_per_s"] - 2048 / row["wall_s"]) < 1e-6
        assert abs(row["ratio_to_env"] - row["steps_per_s"] / raw) < 1e-9
        assert abs(row["core_s_per_100k"] - row["wall_s"] * 100_000 / 2048) < 1e-6
        assert 0 < row["reward_model_s"] < row["wall_s"] and 0 < row["evaluation_s"] < row["wall_s"]
        assert row["reward_model_s"] + row["evaluation_s"] < row["wall_s"]
    new, old = rows["gail"], rows["gail@baseline"]
    assert abs(new["speedup"] - old["wall_s"] / new["wall_s"]) < 1e-9
    assert abs(new["speedup_outside_reward_model"] - (old["wall_s"] - old["reward_model_s"])
               / (new["wall_s"] - new["reward_model_s"])) < 1e-9


def test_baseline_needs_whole_run(tiny_root):
    assert_user_error(bench_in_process("perf", "--algo", "gail", "--baseline", data_root=tiny_root), "--whole-run")


def test_whole_run_times_the_settings_set_on_the_command_line(monkeypatch):
    """`--set` reaches the spec that is timed (under the baseline's PPO setting too), as a row of
    its own beside the defaults', only for the methods that have the setting."""
    from benchmark import perf
    seen = []

    def fake_run_one(spec, folder, side_by_side_eval):
        seen.append((spec.algo, spec.config.get("noise_disc_minibatch_size"), spec.config["ppo"]["n_envs"],
                     spec.overrides))
        return {"status": "ok", "time_split_s": {}}

    monkeypatch.setattr(perf, "run_one", fake_run_one)
    overrides = {"noise_disc_minibatch_size": ("2048", 2048)}
    perf.whole_run_seconds("dida", "hopper", "none", 2048, "smoke", True, overrides)
    assert seen.pop() == ("dida", 2048, perf.PREVIOUS_SETTING["ppo"]["n_envs"], {"noise_disc_minibatch_size": 2048})
    rows = perf.measure_whole_runs(["dida", "gail"], "hopper", "none", 2048, "smoke", False, overrides)
    assert list(rows) == ["env_random_actions", "dida", "dida[set]", "gail"]
    assert [s[:2] for s in seen] == [("dida", None), ("dida", 2048), ("gail", None)]
    assert rows["dida[set]"]["speedup_over_defaults"] == rows["dida"]["wall_s"] / rows["dida[set]"]["wall_s"]


def test_perf_set_bad_input(tiny_root):
    assert_user_error(bench_in_process("perf", "--algo", "dida", "--set", "lambda0=1", data_root=tiny_root),
                      "--set needs --whole-run")
    assert_user_error(bench_in_process("perf", "--algo", "dida", "--whole-run", "--save-costs", "--set", "lambda0=1",
                                       data_root=tiny_root), "--save-costs records the default settings' costs")
    assert_user_error(bench_in_process("perf", "--algo", "gail", "--whole-run", "--set", "lambda0=1",
                                       data_root=tiny_root),
                      "--set lambda0: no such setting of gail")


def test_whole_run_repeats_interleave_rounds_and_take_medians(monkeypatch):
    """Each round times every row, in the opposite order to the round before; a row's figures are
    the rounds' medians and a speed-up is the median of the rounds' own old / new ratios."""
    from benchmark import perf
    walls = {("gail", False): [10.0, 30.0, 12.0], ("gail", True): [31.0, 60.0, 33.0],
             ("sail", False): [20.0, 30.0, 12.0], ("sail", True): [31.0, 90.0, 66.0]}
    order = []

    def fake_whole_run_seconds(algo, env, noise, steps, preset, baseline, overrides=None):
        order.append((algo, baseline))
        wall = walls[(algo, baseline)].pop(0)
        return wall, {"reward_model": 1.0, "evaluation": 2.0}

    monkeypatch.setattr(perf, "whole_run_seconds", fake_whole_run_seconds)
    monkeypatch.setattr(perf, "warm_up", lambda env: None)
    raws = iter([900.0, 1000.0, 1100.0])
    monkeypatch.setattr(perf, "raw_env_steps_per_s", lambda env, steps: next(raws))
    rows = perf.measure_whole_runs(["gail", "sail"], "hopper", "none", 1000, "smoke", True, repeats=3)
    one_round = [("gail", False), ("gail", True), ("sail", False), ("sail", True)]
    assert order == one_round + one_round[::-1] + one_round
    new, old = rows["gail"], rows["gail@baseline"]
    assert new["wall_s"] == 12.0 and old["wall_s"] == 33.0 and new["wall_s_samples"] == [10.0, 30.0, 12.0]
    assert new["speedup_samples"] == [3.1, 2.0, 2.75] and new["speedup"] == 2.75  # not 33 / 12
    assert new["speedup_outside_reward_model"] == np.median([30 / 9, 59 / 29, 32 / 11])
    assert rows["env_random_actions"]["steps_per_s"] == 1000.0
    assert new["ratio_to_env"] == 1000 / 12.0 / 1000.0
    # SAIL's cost over GAIL's per round: 2, 1, 1; their baselines': 1, 1.5, 2
    assert rows["sail"]["cost_x_gail"] == 1.0 and rows["sail@baseline"]["cost_x_gail"] == 1.5
    assert new["cost_x_gail"] == 1.0 and "speedup_samples" in rows["sail"]
