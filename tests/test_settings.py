"""Typed settings (issue 18): every settings file has a frozen dataclass, and a resolved config
that does not fit it fails when the spec is made, as one line naming the file, the key and the
valid choices."""
import dataclasses
import shutil
import typing
from typing import get_args

import pytest

import algorithms.base as base
from algorithms import ALGORITHMS
from algorithms.core.loop import LearnerSettings
from algorithms.domain_adversarial import Anchor, DomainAdversarialSettings
from algorithms.mlp import ACTIVATIONS
from benchmark.overrides import parse_overrides
from datasets.settings import Range, check_settings
from benchmark.spec import make_spec
from datasets.anchor import ANCHORS
from datasets.errors import UserError
from datasets.tasks import tasks
from tests.conftest import assert_user_error, bench_in_process


@pytest.mark.parametrize("algo", sorted(ALGORITHMS))
def test_every_resolved_config_fits_its_schema_exactly(algo):
    algorithm = ALGORITHMS[algo]
    for env in tasks():
        config = algorithm.config(env)
        settings = check_settings(algorithm.settings, config, algorithm.config_file)
        assert dataclasses.is_dataclass(settings) and type(settings).__dataclass_params__.frozen
        required = {f.name for f in dataclasses.fields(algorithm.settings) if f.default is dataclasses.MISSING}
        assert required <= set(config), (env, required - set(config))


def test_choices_are_the_ones_the_code_has():
    hints = typing.get_type_hints(LearnerSettings)
    assert set(get_args(hints["activation"])) == set(ACTIVATIONS)
    assert set(get_args(Anchor)) == set(ANCHORS)
    assert typing.get_type_hints(DomainAdversarialSettings)["anchor"] == Anchor


@pytest.fixture
def config_copy(tmp_path, monkeypatch):
    """The algorithms' settings files copied where a test may break them."""
    folder = tmp_path / "configs"
    shutil.copytree(base.CONFIG_DIR, folder)
    monkeypatch.setattr(base, "CONFIG_DIR", folder)
    return folder


def test_a_typo_in_a_settings_file_fails_when_the_spec_is_made(config_copy):
    path = config_copy / "gail.yaml"
    path.write_text(path.read_text().replace("  updates_per_round: 8", "  updates_per_rund: 8"))
    with pytest.raises(UserError) as error:
        make_spec("gail", "hopper", "none", 0, "smoke")
    assert str(error.value).startswith("gail on hopper: gail.yaml: unknown setting updates_per_rund; valid: ")
    assert "updates_per_round" in str(error.value) and "\n" not in str(error.value)


def test_a_missing_setting_fails_when_the_spec_is_made(config_copy):
    path = config_copy / "ppo.yaml"
    path.write_text(path.read_text().replace("  max_grad_norm: 0.5\n", ""))
    with pytest.raises(UserError, match="dida on hopper: dida.yaml: ppo: missing setting 'max_grad_norm'"):
        make_spec("dida", "hopper", "shuffle", 0, "smoke")


def test_an_ill_typed_setting_fails_when_the_spec_is_made(config_copy):
    path = config_copy / "sail.yaml"
    path.write_text(path.read_text().replace("  vae_updates: 1000", "  vae_updates: many"))
    with pytest.raises(UserError, match="sail on hopper: sail.yaml: vae_updates is 'many'; expected an integer"):
        make_spec("sail", "hopper", "none", 0, "smoke")


def test_a_range_says_what_it_holds():
    assert (str(Range(low=1)), str(Range(low=0, low_open=True)), str(Range(0, 1)), str(Range(0, 1, low_open=True)),
            str(Range(0, 1, low_open=True, high_open=True)), str(Range(high=2.5))) == (
        ">= 1", "> 0", "in [0, 1]", "in (0, 1]", "in (0, 1)", "<= 2.5")
    assert 1 in Range(low=1) and 0 not in Range(low=1) and 0 not in Range(low=0, low_open=True)
    assert 1 in Range(0, 1, low_open=True) and 1 not in Range(0, 1, high_open=True) and 0 in Range(0, 1)


@pytest.mark.parametrize("algo, item, message", [
    ("gail", "ppo.n_envs=0", "ppo: n_envs is 0; expected an integer >= 1"),
    ("gail", "ppo.batch_size=1", "ppo: batch_size is 1; expected an integer >= 2"),
    ("gail", "ppo.gamma=1.5", "ppo: gamma is 1.5; expected a number in (0, 1]"),
    ("gail", "ppo.gamma=0", "ppo: gamma is 0.0; expected a number in (0, 1]"),
    ("gail", "ppo.policy_hidden=[64, 0]", "ppo: policy_hidden[1] is 0; expected an integer >= 1"),
    ("gail", "learning_rate=0", "learning_rate is 0.0; expected a number > 0"),
    ("bc", "batch_size=-5", "batch_size is -5; expected an integer >= 1"),
    ("dida", "sar_p=1", "sar_p is 1.0; expected a number in (0, 1)"),
    ("dida", "policy_minibatch_size=0", "policy_minibatch_size is 0; expected an integer >= 1 or null"),
    ("dida", "alpha_clip=[0, 2]", "alpha_clip[1] is 2.0; expected a number in [0, 1]"),
    ("gwil", "max_points=1", "max_points is 1; expected an integer >= 2"),
    ("gwil-sac", "sac.ent_coef=-1", "sac: ent_coef is -1; expected 'auto' or a number > 0"),
])
def test_a_value_outside_its_range_fails_when_the_spec_is_made(algo, item, message):
    """A value of the right type that no run can use (a batch of no rows, a discount above 1) is
    refused with the --set that gave it, as one line, before any run starts."""
    with pytest.raises(UserError) as error:
        make_spec(algo, "hopper", "none", 0, "smoke", overrides=parse_overrides([item]))
    assert str(error.value) == f"{algo} on hopper with --set {item}: {ALGORITHMS[algo].config_file}: {message}"


def test_values_at_the_ends_of_their_ranges_are_taken():
    spec = make_spec("gail", "hopper", "none", 0, "smoke", overrides=parse_overrides(["ppo.gamma=1"]))
    assert spec.config["ppo"]["gamma"] == 1.0
    spec = make_spec("dida", "hopper", "none", 0, "smoke",
                     overrides=parse_overrides(["noise_disc_updates=0", "lambda0=0"]))
    assert (spec.config["noise_disc_updates"], spec.config["lambda0"]) == (0, 0.0)
    spec = make_spec("gwil-sac", "hopper", "none", 0, "smoke", overrides=parse_overrides(["sac.ent_coef=0.1"]))
    assert spec.config["sac"]["ent_coef"] == 0.1  # a number where the file has the word "auto"


def test_a_settings_file_value_outside_its_range_fails_too(config_copy):
    path = config_copy / "ppo.yaml"
    path.write_text(path.read_text().replace("  n_steps: 128\n", "  n_steps: 0\n"))
    with pytest.raises(UserError, match=r"^dida on hopper: dida.yaml: ppo: n_steps is 0; expected an integer >= 1$"):
        make_spec("dida", "hopper", "shuffle", 0, "smoke")


def test_bench_run_refuses_a_value_outside_the_choices_before_running(tmp_path):
    out = tmp_path / "out"
    proc = bench_in_process("run", "--algo", "dida", "--env", "hopper", "--noise", "shuffle", "--preset", "smoke",
                            "--set", "input_scaling=per_dimension", "--out", str(out))
    assert_user_error(proc, "input_scaling is 'per_dimension'; valid: global, per_buffer, fixed")
    assert not out.exists()


def test_the_registries_and_expert_settings_are_typed_too(tmp_path, monkeypatch):
    import benchmark.expert as expert
    import datasets.tasks as task_registry

    shutil.copy(task_registry.DATASETS_CONFIG_DIR / "tasks.yaml", tmp_path / "tasks.yaml")
    text = (tmp_path / "tasks.yaml").read_text()
    (tmp_path / "tasks.yaml").write_text(text.replace("  max_episode_steps: 1000\n", "  max_episode_steps: long\n", 1))
    monkeypatch.setattr(task_registry, "DATASETS_CONFIG_DIR", tmp_path)
    task_registry.tasks.cache_clear()
    try:
        with pytest.raises(UserError, match="tasks.yaml, hopper: max_episode_steps is 'long'; expected an integer"):
            task_registry.tasks()
    finally:
        monkeypatch.undo()
        task_registry.tasks.cache_clear()
    assert task_registry.get_task("hopper").max_episode_steps == 1000

    shutil.copy(expert.CONFIG_DIR / "expert_ppo.yaml", tmp_path / "expert_ppo.yaml")
    text = (tmp_path / "expert_ppo.yaml").read_text()
    (tmp_path / "expert_ppo.yaml").write_text(text.replace("  net_arch: [64, 64]\n", "  net_arch: 64\n", 1))
    monkeypatch.setattr(expert, "CONFIG_DIR", tmp_path)
    with pytest.raises(UserError, match=r"expert_ppo.yaml, hopper: net_arch is 64; expected a list"):
        expert.expert_settings("hopper")
