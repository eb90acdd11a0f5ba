"""Run prices come from each method's measured whole-run cost (benchmark/configs/costs.yaml), and the
report's cost table from the runs' own wall time."""
import pandas as pd
import pytest
import yaml

from benchmark.costs import core_seconds, cost_table
from benchmark.paths import CONFIG_DIR

MEASURED = yaml.safe_load((CONFIG_DIR / "costs.yaml").read_text())


def test_each_method_is_priced_from_its_own_measurement():
    online = MEASURED["core_s_per_100k_env_steps"]
    for algo in ("gail", "dida", "sail", "gwil"):
        assert core_seconds(algo, 300_000, "env_steps") == pytest.approx(3 * online[algo])
    assert len({online[a] for a in ("gail", "dida", "sail", "gwil")}) == 4  # not one flat rate
    assert core_seconds("bc", 20_000, "updates") == pytest.approx(20 * MEASURED["offline_core_s_per_1k_updates"]["bc"])


def test_an_unmeasured_variant_costs_what_its_method_costs():
    online = MEASURED["core_s_per_100k_env_steps"]
    assert "dida-no-sar" not in online
    assert core_seconds("dida-no-sar", 100_000, "env_steps") == pytest.approx(online["dida"])


def test_cost_table_from_wall_time():
    runs = pd.DataFrame({"algo": ["gail", "gail", "bc"], "env": ["hopper"] * 3,
                         "budget_unit": ["env_steps"] * 2 + ["updates"], "env_steps": [300_000, 200_000, 0],
                         "wall_s": [120.0, 100.0, 60.0]})
    table = cost_table(runs)
    assert table.to_dict("records") == [{"algo": "gail", "env": "hopper", "runs": 2, "core_s_per_100k_env_steps": 45.0}]


def test_estimates_on_another_machine_say_so(monkeypatch):
    import benchmark.machine
    from benchmark.costs import measured_on, other_machine_note
    monkeypatch.setattr(benchmark.machine, "machine", lambda: measured_on())
    assert other_machine_note() is None
    monkeypatch.setattr(benchmark.machine, "machine", lambda: "Some CPU, 64 cores, Linux, torch 2.13.0+cpu, 1 thread")
    assert other_machine_note().startswith("note: this machine (Some CPU, 64 cores, Linux, torch 2.13.0+cpu, 1 thread) "
                                           "did not measure these prices")
