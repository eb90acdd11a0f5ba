"""Run prices come from each method's measured whole-run cost (benchmark/configs/costs.yaml), or from
what a store's own runs paid on this machine, and the report's cost table from the runs' own wall time."""
from types import SimpleNamespace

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


def test_cost_table_from_wall_time_per_machine():
    runs = pd.DataFrame({"algo": ["gail", "gail", "gail", "bc"], "env": ["hopper"] * 4,
                         "machine": ["CPU A", "CPU A", "CPU B", "CPU A"],
                         "budget_unit": ["env_steps"] * 3 + ["updates"], "env_steps": [300_000, 200_000, 100_000, 0],
                         "budget": [300_000, 200_000, 100_000, 20_000], "wall_s": [120.0, 100.0, 90.0, 60.0]})
    assert cost_table(runs).to_dict("records") == [
        {"algo": "bc", "env": "hopper", "machine": "CPU A", "unit": "1k updates", "clock": "wall", "runs": 1,
         "core_s": 3.0},
        {"algo": "gail", "env": "hopper", "machine": "CPU A", "unit": "100k env steps", "clock": "wall", "runs": 2,
         "core_s": 45.0},
        {"algo": "gail", "env": "hopper", "machine": "CPU B", "unit": "100k env steps", "clock": "wall", "runs": 1,
         "core_s": 90.0}]
    assert cost_table(runs.drop(columns="machine")).machine.tolist() == ["", ""]
    # a run's CPU time where it recorded one, never pooled with the wall time of runs that did not
    # (as runs.csv reads with keep_default_na=False: blank where a run did not record it)
    timed = cost_table(runs.assign(cpu_s=["60", "", "", "30"])).to_dict("records")
    assert [(r["algo"], r["machine"], r["clock"], r["runs"], r["core_s"]) for r in timed] == [
        ("bc", "CPU A", "cpu", 1, 1.5), ("gail", "CPU A", "cpu", 1, 20.0), ("gail", "CPU A", "wall", 1, 50.0),
        ("gail", "CPU B", "wall", 1, 90.0)]


def test_estimates_on_another_machine_say_so(monkeypatch):
    import benchmark.machine
    from benchmark.costs import measured_on, other_machine_note
    monkeypatch.setattr(benchmark.machine, "machine", lambda: measured_on())
    assert other_machine_note() is None
    monkeypatch.setattr(benchmark.machine, "machine", lambda: "Some CPU, 64 cores, Linux, torch 2.13.0+cpu, 1 thread")
    assert other_machine_note().startswith("note: this machine (Some CPU, 64 cores, Linux, torch 2.13.0+cpu, 1 thread) "
                                           "did not measure the prices in benchmark/configs/costs.yaml")


def test_the_machine_names_the_cpu_generation():
    """Two VMs that call their CPU "AMD EPYC" (a Zen 1 and a Zen 5) price runs apart."""
    from benchmark.machine import cpu_model
    block = "processor\t: {n}\nvendor_id\t: AuthenticAMD\ncpu family\t: {f}\nmodel\t\t: {m}\nmodel name\t: AMD EPYC\n"
    zen5 = block.format(n=0, f=26, m=2) + "\n" + block.format(n=1, f=26, m=2)
    assert cpu_model(zen5) == "AMD EPYC (family 26, model 2)"
    assert cpu_model(block.format(n=0, f=23, m=1)) == "AMD EPYC (family 23, model 1)"
    assert cpu_model("processor\t: 0\nmodel name\t: Some CPU\n") == "Some CPU"
    assert cpu_model("processor\t: 0\nBogoMIPS\t: 100\n") is None  # no model name (an ARM board): platform's


def test_a_resumed_store_is_priced_from_its_own_runs_on_this_machine():
    """The median of what the store's runs of one kind paid per unit here; runs another machine
    made, other presets, labels and failed runs do not count; a run with none of its env is priced
    from its method's runs in the others, and anything else as costs.yaml."""
    from benchmark.costs import StorePrices
    from benchmark.machine import machine

    here = machine()

    def run(**result):
        return {"status": "ok", "label": "", "preset": "paper", "budget_unit": "env_steps", "algo": "tpil",
                "env": "hopper", "env_steps": 1_000_000, "budget": 1_000_000, "machine": here, **result}

    finished = [run(wall_s=wall) for wall in (500.0, 600.0, 900.0)]  # per 1M env steps: median 600 s
    finished += [run(wall_s=50.0, machine="Another CPU, 2 cores"), run(wall_s=1.0, status="failed"),
                 run(wall_s=1.0, preset="quick"), run(wall_s=1.0, label="short"),
                 run(algo="bc", budget_unit="updates", env_steps=0, budget=100_000, wall_s=300.0)]
    prices = StorePrices(finished)

    def spec(**kw):
        return SimpleNamespace(**{"algo": "tpil", "label": "", "env": "hopper", "preset": "paper",
                                  "budget": 1_000_000, "budget_unit": "env_steps", **kw})

    assert prices.price(spec()) == (pytest.approx(600.0), 3, "")
    assert prices.price(spec(budget=300_000)) == (pytest.approx(180.0), 3, "")
    assert prices.price(spec(algo="bc", budget=20_000, budget_unit="updates")) == (pytest.approx(60.0), 1, "")
    assert prices.price(spec(preset="quick")) == (pytest.approx(1.0), 1, "")  # each preset its own
    assert prices.price(spec(env="swimmer")) == (pytest.approx(600.0), 3, "hopper")
    for other in (spec(algo="gail"), spec(label="long"), spec(env="swimmer", preset="smoke")):
        assert prices.price(other) == (pytest.approx(core_seconds(other.algo, other.budget, "env_steps")), 0, "")
    assert StorePrices([]).rates == {}
    # where some of them recorded their CPU time, that is the price (never a median mixing the two)
    timed = StorePrices([*finished, run(wall_s=2000.0, cpu_s=400.0)])
    assert timed.price(spec()) == (pytest.approx(400.0), 1, "")
    # in another env too, and its envs are those of the timed runs only
    timed = StorePrices([*finished, run(env="walker2d", wall_s=2000.0, cpu_s=400.0),
                         run(env="walker2d", wall_s=2000.0, cpu_s=800.0)])
    assert timed.price(spec(env="swimmer")) == (pytest.approx(600.0), 2, "walker2d")
    assert timed.price(spec()) == (pytest.approx(600.0), 3, "")  # its own env's runs first
