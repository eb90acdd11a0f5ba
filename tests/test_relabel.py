"""`bench relabel` and stale runs: a variant whose settings became the defaults joins them under
the defaults' run id; a run whose command now runs other settings is named as stale."""
import json

import pandas as pd

from benchmark.spec import make_spec, remade_run_id, run_id_of
from tests.conftest import assert_user_error, bench_in_process, run_bench

BC = ["run", "--algo", "bc", "--env", "hopper", "--noise", "none", "--seeds", "1", "--preset", "smoke", "--workers", "1"]


def test_a_variant_at_the_defaults_settings_is_relabelled_and_a_sweep_then_skips_it(tmp_path):
    store = tmp_path / "store"
    # the default's value
    bench_in_process(*BC, "--set", "weight_decay=0.0", "--label", "same", "--out", str(store), check=True)
    bench_in_process(*BC, "--set", "weight_decay=0.001", "--label", "decay", "--out", str(store), check=True)
    labelled = pd.read_csv(store / "runs.csv", dtype=str, keep_default_na=False).set_index("label").run_id
    default_id = make_spec("bc", "hopper", "none", 0, "smoke").run_id
    assert default_id not in set(labelled)

    dry = bench_in_process("relabel", "--in", str(store), "--label", "same", "--dry-run", check=True)
    assert dry.stdout.strip() == f"{store / 'runs' / labelled['same']} -> {store / 'runs' / default_id}"
    assert (store / "runs" / labelled["same"]).is_dir()  # a dry run moves nothing

    proc = bench_in_process("relabel", "--in", str(store), "--label", "same", check=True)
    assert proc.stdout.split() == [str(store / "runs" / default_id)]
    assert not (store / "runs" / labelled["same"]).exists()  # renamed, not copied
    runs = pd.read_csv(store / "runs.csv", dtype=str, keep_default_na=False).set_index("run_id")
    assert set(runs.index) == {default_id, labelled["decay"]}
    assert runs.loc[default_id, "label"] == "" and runs.loc[default_id, "config_id"] == \
        make_spec("bc", "hopper", "none", 0, "smoke").config_id
    config = json.loads((store / "runs" / default_id / "config.json").read_text())
    assert config["run_id"] == default_id and config["spec"]["label"] == "" and config["spec"]["overrides"] == {}
    assert config["relabelled_from"] == {"run_id": labelled["same"], "label": "same", "store": str(store)}
    assert remade_run_id(config["spec"]) == default_id
    assert json.loads((store / "runs" / default_id / "result.json").read_text())["run_id"] == default_id

    again = bench_in_process(*BC, "--out", str(store), check=True)  # the defaults' sweep finds its run done
    assert "1 already finished (skipped), 0 to run" in again.stderr + again.stdout

    kept = bench_in_process("relabel", "--in", str(store), "--label", "decay", check=True)
    assert kept.stdout == "" and "differs from today's defaults in config.weight_decay" in kept.stderr
    assert (store / "runs" / labelled["decay"]).is_dir()


def test_relabel_bad_input(tmp_path):
    assert_user_error(run_bench("relabel", "--in", str(tmp_path), "--label", "x"), "not a results folder")
    store = tmp_path / "store"
    bench_in_process(*BC, "--set", "weight_decay=0.001", "--label", "decay", "--out", str(store), check=True)
    assert_user_error(bench_in_process("relabel", "--in", str(store), "--label", "typo"),
                      "no finished runs labelled 'typo'", "labels there: decay")


def test_a_horizon_at_the_budget_is_written_as_the_budgets_decay():
    """The shared learner decays to 0 at 1M env steps: at `paper` (1M) that is the linear decay
    over the budget, spelt without the horizon, so the runs made with
    `--set ppo.learning_rate_schedule=linear` before the change are the defaults' runs now."""
    from algorithms.core.loop import HorizonDecay, learning_rate

    paper, quick = (make_spec("dida", "hopper", "none", 0, p).config["ppo"] for p in ("paper", "quick"))
    assert paper["learning_rate_schedule"] == "linear" and "learning_rate_horizon" not in paper
    assert quick["learning_rate_schedule"] == "linear" and quick["learning_rate_horizon"] == 1_000_000
    assert make_spec("dida", "swimmer", "none", 0, "paper").config["ppo"] == {**paper, "gamma": 0.9999}
    at_budget = learning_rate({**paper, "learning_rate_horizon": 1_000_000}, budget=1_000_000)
    assert not isinstance(at_budget, HorizonDecay) and type(at_budget) is type(learning_rate(paper, 1_000_000))
    assert [at_budget(p) for p in (1.0, 0.37, 0.0)] == [learning_rate(paper)(p) for p in (1.0, 0.37, 0.0)]
    assert isinstance(learning_rate(quick, budget=300_000), HorizonDecay)


def test_gwil_keeps_the_constant_rate_on_hopper_with_the_config_it_had():
    """gwil.yaml's nulls unset ppo.yaml's decay: GWIL's Hopper learner settings are its Swimmer
    ones but for gamma, with neither schedule key (so its committed run ids stay)."""
    hopper, swimmer = (make_spec("gwil", e, "none", 0, "quick").config["ppo"] for e in ("hopper", "swimmer"))
    assert "learning_rate_schedule" not in hopper and "learning_rate_horizon" not in hopper
    assert {k: v for k, v in hopper.items() if k != "gamma"} == {k: v for k, v in swimmer.items() if k != "gamma"}


def test_a_run_made_before_a_default_changed_is_named_stale(tmp_path):
    store = tmp_path / "store"
    bench_in_process(*BC, "--out", str(store), check=True)
    run_id = pd.read_csv(store / "runs.csv", dtype=str).run_id.item()
    path = store / "runs" / run_id / "config.json"
    config = json.loads(path.read_text())
    assert remade_run_id(config["spec"]) == run_id
    proc = bench_in_process("report", "--in", str(store), "--no-state-tsne", check=True)
    assert "stale" not in proc.stderr and "stale" not in (store / "report" / "README.md").read_text()

    config["spec"]["config"]["weight_decay"] = 0.01  # as if made when the default was 0.01
    path.write_text(json.dumps(config))
    assert remade_run_id(config["spec"]) != run_id_of(config["spec"])
    proc = bench_in_process("report", "--in", str(store), "--no-state-tsne", check=True)
    line = "stale runs: 1 of 1 were made with settings their command no longer runs"
    assert line in proc.stderr and "bc hopper/none (1)" in proc.stderr
    assert line in (store / "report" / "README.md").read_text()


def test_every_run_in_the_committed_report_is_what_its_command_runs_now():
    """A default changed without its runs rerun or relabelled fails here, not in a reader's table:
    each run the committed report reads is remade, by today's code, under its own run id."""
    from benchmark.paths import PROJECT_ROOT
    from benchmark.report.build import report_sources

    stores = report_sources(PROJECT_ROOT / "results" / "report")
    stale = []
    for store in stores:
        for run_id in pd.read_csv(store / "runs.csv", dtype=str).run_id:
            spec = json.loads((store / "runs" / run_id / "config.json").read_text())["spec"]
            if not remade_run_id(spec) == run_id_of(spec) == run_id:
                stale.append(f"{store.name}: {spec['algo']} {spec['env']} {spec['noise']} seed{spec['seed']}")
    assert len(stores) > 10 and stale == []
