"""Saved policies: pickle-free, reloaded they act bit for bit like the trained policy, and
`bench eval` reproduces a run's final result from them."""
import json
import os

import numpy as np
import pytest
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.vec_env import DummyVecEnv

from algorithms.base import shared_learner_settings
from algorithms.core.adversarial import Standardizer
from algorithms.core.loop import make_ppo, make_vec_env
from algorithms.mlp import mlp
from algorithms.policy_io import PolicySnapshot, from_mlp, from_ppo, from_sac
from datasets.tasks import get_task
from tests.conftest import assert_user_error, bench_in_process, run_bench


def _states(n: int = 64) -> np.ndarray:
    return np.random.default_rng(0).normal(scale=3.0, size=(n, 11))


def _reloaded(snapshot: PolicySnapshot, tmp_path) -> PolicySnapshot:
    snapshot.save(tmp_path)
    assert set(torch.load(tmp_path / "policy.pt", weights_only=True)) >= {"net.0.weight", "action_low"}
    return PolicySnapshot.load(tmp_path)


def test_ppo_policy_round_trip_is_exact(tmp_path):
    cfg = shared_learner_settings("hopper")
    _, norm = make_vec_env(get_task("hopper"), 2, 0)
    model = make_ppo(norm, cfg, 0, budget=2048)
    norm.obs_rms.update(_states(500))  # statistics away from their start
    obs = _states()
    expected = model.predict(norm.normalize_obs(obs), deterministic=True)[0]
    assert np.array_equal(_reloaded(from_ppo(model, norm), tmp_path).act(obs), expected)


def test_sac_policy_round_trip_is_exact(tmp_path):
    model = SAC("MlpPolicy", DummyVecEnv([get_task("hopper").make_env]), seed=0, device="cpu",
                policy_kwargs={"net_arch": [32, 32]})
    obs = _states()
    assert np.array_equal(_reloaded(from_sac(model), tmp_path).act(obs), model.predict(obs, deterministic=True)[0])


def test_bc_policy_round_trip_is_exact(tmp_path):
    torch.manual_seed(0)
    net, norm = mlp(11, [16, 16], 3), Standardizer(_states(200))
    obs = _states()
    with torch.no_grad():
        expected = np.clip(net(norm(torch.as_tensor(obs, dtype=torch.float32))).numpy(), -1, 1)
    snapshot = from_mlp(net, norm.mean, norm.std, -np.ones(3, np.float32), np.ones(3, np.float32))
    assert np.array_equal(_reloaded(snapshot, tmp_path).act(obs), expected)


class _Payload:
    """An object a pickle-trusting loader would rebuild (and with it, run its __reduce__)."""

    def __reduce__(self):
        return (os.getpid, ())


@pytest.mark.parametrize("content", [b"not a torch file", None])
def test_a_policy_file_that_is_not_weights_is_refused_without_unpickling(tmp_path, content):
    torch.manual_seed(0)
    net, norm = mlp(11, [16, 16], 3), Standardizer(_states(200))
    from_mlp(net, norm.mean, norm.std, -np.ones(3, np.float32), np.ones(3, np.float32)).save(tmp_path)
    if content is None:
        torch.save({"net.0.weight": _Payload()}, tmp_path / "policy.pt")  # pickled code, not tensors
    else:
        (tmp_path / "policy.pt").write_bytes(content)
    with pytest.raises(ValueError,
                       match=r"policy.pt: not a weights file this project wrote \((UnpicklingError|RuntimeError)\)"):
        PolicySnapshot.load(tmp_path)


@pytest.mark.parametrize("algo", ["ppo", "bc"])
def test_bench_eval_reproduces_the_final_result(tiny_root, tmp_path, algo):
    out = tmp_path / "store"
    bench_in_process("run", "--algo", algo, "--env", "hopper", "--noise", "shuffle", "--seeds", "1",
                     "--preset", "smoke", "--workers", "1", "--out", str(out), data_root=tiny_root, check=True)
    run_dir = next((out / "runs").iterdir())
    final = json.loads((run_dir / "result.json").read_text())["return_mean"]
    proc = bench_in_process("eval", str(run_dir), data_root=tiny_root, check=True)
    assert f"return {final:.2f}" in proc.stdout and "(reproduced)" in proc.stdout, proc.stdout
    assert (run_dir / "policy.pt").stat().st_size < 200_000  # small enough to commit


def test_bench_eval_video_and_bad_input(tiny_root, tmp_path):
    out = tmp_path / "store"
    bench_in_process("run", "--algo", "bc", "--env", "hopper", "--noise", "none", "--seeds", "1", "--preset", "smoke",
                     "--workers", "1", "--out", str(out), data_root=tiny_root, check=True)
    run_dir = next((out / "runs").iterdir())
    assert_user_error(run_bench("eval", str(tmp_path)), "is not a run folder")
    assert_user_error(bench_in_process("eval", str(run_dir), "--episodes", "0"), "--episodes must be a positive number")
    assert_user_error(bench_in_process("eval", str(run_dir), "--video", str(tmp_path / "v.mp4")), "write a .gif")
    (run_dir / "policy.json").unlink()
    assert_user_error(bench_in_process("eval", str(run_dir)), "has no saved policy")


def test_a_video_is_rendered_offscreen(tiny_root, tmp_path, use_root):
    from PIL import Image

    from benchmark.playback import write_video
    use_root(tiny_root)
    out = tmp_path / "store"
    bench_in_process("run", "--algo", "bc", "--env", "hopper", "--noise", "none", "--seeds", "1", "--preset", "smoke",
                     "--workers", "1", "--out", str(out), data_root=tiny_root, check=True)
    try:
        gif = write_video(next((out / "runs").iterdir()), tmp_path / "v.gif", max_steps=10, size=64)
    except Exception as e:  # no EGL here: the README names the packages; CI machines must have it
        if os.environ.get("CI"):
            raise
        pytest.skip(f"offscreen MuJoCo rendering unavailable here: {e}")
    image = Image.open(gif)
    assert image.n_frames == 6 and image.size == (64, 64)  # start + 10 steps, every 2nd frame kept
    image.seek(2)
    assert np.asarray(image.convert("RGB")).std() > 5  # a scene, not a blank frame
