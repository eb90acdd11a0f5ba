"""`bench perf --json`: one object, every row measured, ratios to bare PPO."""
import json

from tests.conftest import assert_user_error, run_bench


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
    assert_user_error(run_bench("perf", "--algo", "gail", "--env", "ant", data_root=tiny_root), "unknown env")
