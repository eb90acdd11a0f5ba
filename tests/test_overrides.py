"""`bench run --set KEY=VALUE` and `--label`: checked overrides that change the run id, are
recorded, reach the method; per-env settings merged at every depth."""
import itertools
import json

import pandas as pd
import pytest

from algorithms.base import deep_merge
from algorithms.core.loop import make_ppo, make_vec_env
from benchmark.overrides import check_overrides, parse_overrides
from benchmark.spec import make_spec
from datasets.errors import UserError
from datasets.tasks import get_task
from tests.conftest import assert_user_error, bench_in_process


def test_deep_merge_keeps_sibling_keys():
    base = {"lr": 1.0, "ppo": {"n_epochs": 10, "learning_rate_schedule": "linear"}, "hidden": [64]}
    merged = deep_merge(base, {"ppo": {"n_epochs": 5}, "hidden": [32, 32]})
    assert merged == {"lr": 1.0, "ppo": {"n_epochs": 5, "learning_rate_schedule": "linear"}, "hidden": [32, 32]}
    assert base["ppo"]["n_epochs"] == 10  # the input is not modified


def test_per_env_sections_merge_at_every_depth():
    swimmer = make_spec("gwil-sac", "swimmer", "none", 0, "smoke").config["sac"]
    hopper = make_spec("gwil-sac", "hopper", "none", 0, "smoke").config["sac"]
    assert swimmer["gamma"] == 0.9999 and hopper["gamma"] == 0.99  # gwil.yaml's swimmer sets only gamma
    assert {k: v for k, v in swimmer.items() if k != "gamma"} == {k: v for k, v in hopper.items() if k != "gamma"}


def test_an_override_changes_the_id_and_the_config_and_types_are_kept():
    plain = make_spec("gail", "hopper", "none", 0, "smoke")
    short = make_spec("gail", "hopper", "none", 0, "smoke", overrides=parse_overrides(["ppo.n_epochs=5"]))
    assert short.config["ppo"]["n_epochs"] == 5 and short.overrides == {"ppo.n_epochs": 5}
    assert short.run_id != plain.run_id and short.config_id != plain.config_id
    assert short.config["ppo"]["learning_rate_schedule"] == "linear"  # a sibling key survives
    labelled = make_spec("gail", "hopper", "none", 0, "smoke", label="short")
    assert labelled.run_id != plain.run_id and labelled.config_id == plain.config_id  # a name, not a setting
    floats = make_spec("gail", "hopper", "none", 0, "smoke", overrides=parse_overrides(["learning_rate=1"]))
    assert floats.config["learning_rate"] == 1.0 and isinstance(floats.config["learning_rate"], float)
    # what a run of this spec trains with
    recorder, venv = make_vec_env(get_task("hopper"), 1, 0)
    assert make_ppo(venv, short.config["ppo"], 0, budget=short.budget).n_epochs == 5


def test_a_setting_left_at_its_default_can_be_set_and_only_then_enters_the_config():
    """gwil.yaml leaves ppo.learning_rate_schedule at LearnerSettings' default (constant): --set
    may change it; the plain spec does not gain the key, so committed run ids stay."""
    plain = make_spec("gwil", "swimmer", "shuffle", 0, "smoke")
    assert "learning_rate_schedule" not in plain.config["ppo"]
    linear = make_spec("gwil", "swimmer", "shuffle", 0, "smoke",
                       overrides=parse_overrides(["ppo.learning_rate_schedule=linear"]))
    assert linear.config["ppo"]["learning_rate_schedule"] == "linear"
    assert linear.overrides == {"ppo.learning_rate_schedule": "linear"} and linear.run_id != plain.run_id
    with pytest.raises(UserError, match="learning_rate_schedule is 'cosine'; valid: constant, linear"):
        make_spec("gwil", "swimmer", "shuffle", 0, "smoke",
                  overrides=parse_overrides(["ppo.learning_rate_schedule=cosine"]))
    horizon = make_spec("gwil", "swimmer", "shuffle", 0, "smoke", overrides=parse_overrides(
        ["ppo.learning_rate_schedule=linear", "ppo.learning_rate_horizon=1000000"]))
    assert horizon.config["ppo"]["learning_rate_horizon"] == 1_000_000 and horizon.run_id != linear.run_id
    with pytest.raises(UserError, match="with --set ppo.learning_rate_horizon=1000000: .*applies to "
                                        "learning_rate_schedule linear only \\(it is 'constant'\\)"):
        make_spec("gwil", "swimmer", "shuffle", 0, "smoke",
                  overrides=parse_overrides(["ppo.learning_rate_horizon=1000000"]))


@pytest.mark.parametrize("item, fragment", [
    ("ppo.n_epochs=2.5", "takes an integer"),
    ("ppo.n_epochs=true", "takes an integer"),
    ("learning_rate=fast", "takes a finite number"),
    ("learning_rate=.nan", "takes a finite number"),
    ("ppo.normalize_reward=1", "takes true or false"),
    ("hidden=64", "takes a list"),
])
def test_a_value_of_the_wrong_type_is_refused(item, fragment):
    with pytest.raises(UserError, match=fragment):
        make_spec("gail", "hopper", "none", 0, "smoke", overrides=parse_overrides([item]))


def test_keys_must_exist_in_one_algorithm_of_the_sweep():
    configs = {a: make_spec(a, "hopper", "none", 0, "smoke").config for a in ("gail", "bc")}
    notes = check_overrides(configs, parse_overrides(["ppo.n_epochs=5"]))
    assert notes == ["--set ppo.n_epochs applies to gail; bc has no such setting and run unchanged"]
    with pytest.raises(UserError, match=r"no such setting of gail, bc; valid keys: .*ppo\.n_epochs"):
        check_overrides(configs, parse_overrides(["ppo.n_epoch=5"]))


def test_set_and_label_on_the_command_line(tiny_root, use_root, tmp_path):
    out = tmp_path / "store"
    args = ["run", "--algo", "gail", "--env", "hopper", "--noise", "none", "--seeds", "1", "--preset", "smoke",
            "--workers", "1", "--out", str(out)]
    for bad, fragment in [(["--set", "ppo.n_epoch=5"], "no such setting of gail; valid keys:"),
                          (["--set", "ppo.n_epochs=five"], "takes an integer"),
                          (["--set", "ppo.n_epochs"], "expected KEY=VALUE"),
                          (["--set", "ppo.n_envs=0"],  # a type that fits, a value that cannot run
                           "gail on hopper with --set ppo.n_envs=0: gail.yaml: ppo: n_envs is 0; "
                           "expected an integer >= 1"),
                          (["--label", "a b"], "--label 'a b'")]:
        assert_user_error(bench_in_process(*args, *bad, data_root=tiny_root), fragment)
    assert not out.exists()  # refused before anything was created
    bench_in_process(*args, "--set", "ppo.n_epochs=5", "--label", "short", data_root=tiny_root, check=True)
    runs = pd.read_csv(out / "runs.csv", keep_default_na=False)
    assert list(runs.label) == ["short"] and runs.status.item() == "ok"
    config = json.loads((out / "runs" / runs.run_id.item() / "config.json").read_text())["spec"]
    assert config["config"]["ppo"]["n_epochs"] == 5 and config["overrides"] == {"ppo.n_epochs": 5}
    use_root(tiny_root)  # the spec of the run: its dataset is the tiny root's
    assert runs.config_id.item() == make_spec("gail", "hopper", "none", 0, "smoke",
                                              overrides=parse_overrides(["ppo.n_epochs=5"])).config_id


def test_learner_settings_are_checked_when_the_spec_is_made():
    from algorithms.core.loop import LearnerSettings
    from datasets.settings import check_settings

    with pytest.raises(ValueError, match="unknown setting n_epoch; valid: activation"):
        check_settings(LearnerSettings, {"n_epoch": 5}, "ppo.yaml")
    with pytest.raises(UserError, match="gail on hopper with --set ppo.learning_rate_schedule=cosine: gail.yaml: ppo: "
                                        "learning_rate_schedule is 'cosine'; valid: constant, linear"):
        make_spec("gail", "hopper", "none", 0, "smoke",
                  overrides=parse_overrides(["ppo.learning_rate_schedule=cosine"]))


def test_a_per_env_section_may_only_change_existing_settings_keeping_their_types(tmp_path, monkeypatch):
    import algorithms.base as base

    monkeypatch.setattr(base, "CONFIG_DIR", tmp_path)
    (tmp_path / "x.yaml").write_text("default: {lr: 0.1, sac: {gamma: 0.99, hidden: [64]}}\n"
                                     "hopper: {lr: 1, sac: {gamma: 0.9}}\n"  # an int for a float: fine
                                     "swimmer: {sac: {gama: 0.9}}\n"
                                     "walker2d: {sac: {hidden: 64}}\n")
    assert base.env_settings("x.yaml", "hopper") == {"lr": 1, "sac": {"gamma": 0.9, "hidden": [64]}}
    with pytest.raises(ValueError, match=r"x.yaml, section swimmer.sac: unknown setting 'gama'; valid: gamma, hidden"):
        base.env_settings("x.yaml", "swimmer")
    with pytest.raises(ValueError, match=r"section walker2d.sac: hidden is 64; expected a list like \[64\]"):
        base.env_settings("x.yaml", "walker2d")


def test_the_shared_section_may_set_what_the_schema_defaults_as_set_would(tmp_path, monkeypatch):
    """ppo.yaml's `default:` sets two settings that LearnerSettings leaves at their defaults (the
    learning-rate horizon of the Table 1 campaign, docs/tuning.md; on Hopper since session 29, on
    Swimmer since session 36). Each env's specs equal those of the runs made with the same `--set`
    before (config, config id and, without the label, run id: `bench relabel` moves them), and a
    typo in the section is refused by name."""
    import shutil

    import algorithms.base as base

    horizon = parse_overrides(["ppo.learning_rate_schedule=linear", "ppo.learning_rate_horizon=1000000"])
    for (algo, noise), env in itertools.product([("gail", "none"), ("dida", "shuffle"), ("ppo", "none")],
                                                ("hopper", "swimmer")):
        plain, with_set = (make_spec(algo, env, noise, 0, "quick", overrides=o) for o in ({}, horizon))
        assert plain.config == with_set.config and with_set.overrides == {}  # the --set changes nothing now
        assert plain.config_id == with_set.config_id and plain.run_id == with_set.run_id
        assert plain.config["ppo"]["learning_rate_horizon"] == 1_000_000
    for path in base.CONFIG_DIR.glob("*.yaml"):
        shutil.copy(path, tmp_path)
    (tmp_path / "ppo.yaml").write_text((tmp_path / "ppo.yaml").read_text().replace("rate_horizon:", "rate_horison:"))
    monkeypatch.setattr(base, "CONFIG_DIR", tmp_path)
    with pytest.raises(UserError, match="gail on hopper: .*unknown setting learning_rate_horison; valid: .*"
                                        "learning_rate_horizon"):
        make_spec("gail", "hopper", "none", 0, "quick")
