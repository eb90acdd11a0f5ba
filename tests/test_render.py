"""`bench render`: a noisy state goes back into the simulator only when it is a configuration."""
import os

import pytest

from benchmark.render import physical_problem, render_noise
from datasets.prepare import noisy_demonstrations
from datasets.tasks import get_task
from tests.conftest import assert_user_error, bench_in_process, run_bench


def test_expert_states_are_configurations_and_broken_ones_are_named():
    task = get_task("hopper")
    env = task.make_env()
    states = noisy_demonstrations("hopper", "none", 0, 1).episodes[0].states
    assert all(physical_problem(env, s) is None for s in states[::50])
    thigh = states[100].copy()
    thigh[2] = 1.0  # obs[2] is the thigh joint: its range is [-2.62, 0]
    assert physical_problem(env, thigh) == "joint thigh_joint at 1.00 rad, outside its range [-2.62, 0.00]"
    sunk = states[100].copy()
    sunk[0] = -0.3  # obs[0] is the root height
    assert physical_problem(env, sunk) == "root height -0.30 m: the body would be inside the floor"


@pytest.mark.parametrize("noise", ["shuffle", "gaussian"])
def test_render_writes_frames_and_tsne(tmp_path, noise):
    try:
        paths = render_noise(get_task("hopper"), noise, tmp_path, per_class=60)
    except Exception as e:  # no EGL here: the README names the packages; CI machines must have it
        if os.environ.get("CI"):
            raise
        pytest.skip(f"offscreen MuJoCo rendering unavailable here: {e}")
    assert {p.name for p in paths} == {f"noise_{kind}_hopper_{noise}.{ext}"
                                       for kind in ("frames", "tsne") for ext in ("png", "pdf")}
    assert all(p.stat().st_size > 5000 for p in paths)


def test_render_bad_input():
    assert_user_error(run_bench("render", "--env", "ant", "--noise", "shuffle"), "unknown env 'ant'")
    assert_user_error(bench_in_process("render", "--env", "hopper", "--noise", "salt"), "unknown noise 'salt'")
