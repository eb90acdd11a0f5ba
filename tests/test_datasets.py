"""Experts, the Minari store with its checksum, npz exports, and the `bench data` CLI."""
import json
import shutil

import numpy as np
import pytest
import torch

from benchmark.evaluation import evaluate
from benchmark.expert import load_expert
from datasets.demos import from_npz
from datasets.errors import UserError
from datasets.noise import draw_noise
from datasets.store import DEMO_EPISODES, load_demonstrations, write_minari
from datasets.tasks import get_task
from tests.conftest import assert_user_error, bench_in_process, run_bench


def test_expert_is_stored_without_pickle_and_reproduces_its_evaluation(tiny_root, use_root):
    use_root(tiny_root)
    folder = tiny_root / "experts" / "hopper"
    state = torch.load(folder / "policy.pt", weights_only=True)
    assert {"obs_mean", "obs_var"} <= set(state) and any(k.startswith("policy.") for k in state)
    meta = json.loads((folder / "expert.json").read_text())
    assert meta["evaluation"]["episodes"] == 100 and meta["settings"]["steps"] == 512
    expert = load_expert("hopper")
    again = evaluate(expert.act, get_task("hopper"), 100, seed=10_000 + meta["seed"])
    assert again["return_mean"] == meta["evaluation"]["return_mean"]


def test_demonstrations_carry_provenance(tiny_root, use_root):
    use_root(tiny_root)
    demos = load_demonstrations("bench/hopper/expert-v0")
    assert len(demos.episodes) == DEMO_EPISODES
    meta = demos.meta
    expert_meta = json.loads((tiny_root / "experts/hopper/expert.json").read_text())
    assert meta["expert_return"] == expert_meta["evaluation"]["return_mean"]
    assert meta["env"] == "hopper" and len(meta["sha256"]) == 64 and "torch" in meta["versions"]
    assert meta["demo_return_mean"] == pytest.approx(np.mean([ep.true_return for ep in demos.episodes]))
    for ep in demos.episodes:
        assert ep.states.shape == (len(ep) + 1, 11) and ep.actions.shape == (len(ep), 3)
        assert ep.terminated or ep.truncated


def test_checksum_mismatch_is_refused(tiny_root, use_root, tmp_path):
    use_root(tiny_root)
    copy = tmp_path / "copy"
    shutil.copytree(tiny_root / "minari/bench/hopper/expert-v0", copy)
    data = copy / "data" / "main_data.hdf5"
    raw = bytearray(data.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    data.write_bytes(bytes(raw))
    with pytest.raises(UserError, match="fails its checksum"):
        load_demonstrations(str(copy))
    proc = bench_in_process("data", "--env", "hopper", "--source", str(copy), data_root=tiny_root)
    assert_user_error(proc, "fails its checksum")
    data.write_bytes(bytes(raw[: len(raw) // 3]))  # truncated
    assert_user_error(bench_in_process("data", "--env", "hopper", "--source", str(copy), data_root=tiny_root),
                      "checksum")


def test_npz_round_trip_and_truncation(tiny_root, use_root, tmp_path):
    use_root(tiny_root)
    demos = load_demonstrations("bench/hopper/expert-v0")
    path = tmp_path / "demos.npz"
    demos.save_npz(path)
    back = from_npz(path)
    a, b = demos.transitions(), back.transitions()
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(UserError, match="unreadable or truncated"):
        from_npz(path)


def test_noisy_exports_line_up_row_for_row(tiny_root, tmp_path):
    clean, noisy = tmp_path / "clean.npz", tmp_path / "shuffle.npz"
    bench_in_process("data", "--env", "hopper", "--format", "npz", "--out", str(clean), data_root=tiny_root, check=True)
    proc = bench_in_process("data", "--env", "hopper", "--noise", "shuffle", "--seed", "4", "--format", "npz",
                            "--out", str(noisy), data_root=tiny_root, check=True)
    assert proc.stdout.strip() == str(noisy)
    c, n = np.load(clean), np.load(noisy)
    assert set(c.files) == {"observations", "actions", "next_observations", "rewards", "terminals",
                            "timeouts", "episode_ids"}
    A = draw_noise("shuffle", "hopper", 11, 4).A
    for key in ("actions", "rewards", "terminals", "timeouts", "episode_ids"):
        np.testing.assert_array_equal(c[key], n[key])
    np.testing.assert_array_equal(n["observations"], c["observations"] @ A.T)
    np.testing.assert_array_equal(n["next_observations"], c["next_observations"] @ A.T)


def test_noisy_minari_dataset_is_built_once(tiny_root):
    first = bench_in_process("data", "--env", "hopper", "--noise", "gaussian:sigma=0.5", "--episodes", "10",
                             data_root=tiny_root, check=True).stdout.strip()
    folder = __import__("pathlib").Path(first)
    stamp = (folder / "provenance.json").stat().st_mtime_ns
    again = bench_in_process("data", "--env", "hopper", "--noise", "gaussian:sigma=0.5", "--episodes", "10",
                             data_root=tiny_root, check=True).stdout.strip()
    assert again == first and (folder / "provenance.json").stat().st_mtime_ns == stamp
    demos = load_demonstrations(first)
    assert len(demos.episodes) == 10 and demos.meta["noise"] == "gaussian:sigma=0.5"


def test_source_can_be_a_users_minari_id(tiny_root, use_root, tmp_path):
    use_root(tiny_root)
    user_root = tmp_path / "user_minari"
    demos = load_demonstrations("bench/hopper/expert-v0").take(3)
    write_minari(demos, "mujoco/hopper/expert-v0", root=user_root)
    out = tmp_path / "x.npz"
    run_bench("data", "--env", "hopper", "--source", "mujoco/hopper/expert-v0", "--format", "npz",
              "--out", str(out), data_root=tiny_root, check=True,
              extra_env={"MINARI_DATASETS_PATH": str(user_root)})
    assert len(np.unique(np.load(out)["episode_ids"])) == 3


@pytest.mark.parametrize("args,fragment", [
    (["--env", "ant"], "unknown env 'ant'; valid choices: halfcheetah, hopper, swimmer, walker2d"),
    (["--env", "hopper", "--noise", "salt"], "unknown noise 'salt'; valid choices:"),
    (["--env", "hopper", "--episodes", "-1"], "--episodes must be a positive number"),
    (["--env", "hopper", "--episodes", "51"], "--episodes must be between 1 and 50"),
    (["--env", "hopper", "--source", "/no/such/file.npz"], "does not exist"),
    (["--env", "hopper", "--source", "mujoco/ant/expert-v9"], "not found"),
    (["--env", "walker2d"], "bench expert --env walker2d"),
    (["--env", "hopper", "--format", "npz"], "--format npz needs --out"),
    (["--env", "hopper", "--format", "parquet"], "invalid choice"),
])
def test_bad_input_is_one_line_exit_2(tiny_root, args, fragment):
    assert_user_error(bench_in_process("data", *args, data_root=tiny_root), fragment)


def test_existing_output_is_not_overwritten(tiny_root, tmp_path):
    out = tmp_path / "keep.npz"
    out.write_bytes(b"precious")
    assert_user_error(bench_in_process("data", "--env", "hopper", "--format", "npz", "--out", str(out),
                                       data_root=tiny_root), "already exists")
    assert out.read_bytes() == b"precious"
    assert_user_error(bench_in_process("data", "--env", "hopper", "--noise", "bogus", "--format", "npz",
                                       "--out", str(out), "--force", data_root=tiny_root), "unknown noise")
    assert out.read_bytes() == b"precious"


def test_expert_refuses_to_replace_without_force(tiny_root):
    stamp = (tiny_root / "experts/hopper/policy.pt").stat().st_mtime_ns
    assert_user_error(run_bench("expert", "--env", "hopper", "--steps", "64", data_root=tiny_root),
                      "already exists")
    assert_user_error(bench_in_process("expert", "--env", "ant", data_root=tiny_root), "unknown env")
    assert (tiny_root / "experts/hopper/policy.pt").stat().st_mtime_ns == stamp


@pytest.mark.parametrize("env", ["hopper", "swimmer"])
def test_random_actions_are_the_action_spaces_own_samples(env):
    """The fast path of `rollout.random_actions` draws what `Box.sample` draws, seed for seed, so
    random anchors and every run built on them are unchanged by it."""
    from datasets.rollout import random_actions

    spaces = [get_task(env).make_env().action_space for _ in range(2)]
    for space in spaces:
        space.seed(3)
    act = random_actions(type("Env", (), {"action_space": spaces[0]})())
    for _ in range(500):
        fast, reference = act(None), spaces[1].sample()
        assert fast.dtype == reference.dtype and fast.tobytes() == reference.tobytes()
    spaces[0].seed(4), spaces[1].seed(4)  # reseeding the space reseeds the fast path too
    assert act(None).tobytes() == spaces[1].sample().tobytes()


def test_bench_list_names_everything():
    out = bench_in_process("list", check=True).stdout
    for name in ("hopper", "swimmer", "walker2d", "halfcheetah", "Hopper-v5", "shuffle",
                 "doubly-stochastic", "normal", "gaussian", "combined", "time-varying", "nonlinear",
                 "dropout", "bc", "smoke", "quick", "paper", "table1"):
        assert name in out, name
