"""A finished run's saved policy, back in the simulator: `bench eval` evaluates it with the run's
own protocol (same start states, deterministic, clean env, true reward) and renders an episode."""
from __future__ import annotations

import itertools
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from algorithms.policy_io import PolicySnapshot
from benchmark.evaluation import evaluate
from benchmark.runner import FINAL_EVAL_SEED
from benchmark.store import CONFIG
from datasets import rollout
from datasets.errors import UserError, exception_line
from datasets.tasks import get_task


def load_run(run_dir: Path) -> tuple[dict[str, Any], PolicySnapshot]:
    """The run's spec and its final policy; one line when the folder is not a run with one."""
    config, policy = run_dir / CONFIG, run_dir / "policy.json"
    if not config.is_file():
        raise UserError(f"{run_dir} is not a run folder (no config.json); pass DIR/runs/<run_id>")
    if not policy.is_file() or not (run_dir / "policy.pt").is_file():
        raise UserError(f"{run_dir} has no saved policy (runs made before policies were saved have none)")
    try:
        spec = json.loads(config.read_text())["spec"]
        return spec, PolicySnapshot.load(run_dir)
    except (OSError, ValueError, KeyError, RuntimeError) as e:
        raise UserError(f"{run_dir}: unreadable run or policy ({exception_line(e)})") from None


def evaluate_saved_policy(run_dir: Path, episodes: int | None = None) -> tuple[dict[str, float], dict[str, Any]]:
    """The saved policy over the run's final-evaluation start states (its first `episodes`)."""
    spec, policy = load_run(run_dir)
    count = episodes or spec["final_eval_episodes"]
    return evaluate(policy.act, get_task(spec["env"]), count, FINAL_EVAL_SEED + 1000 * spec["seed"]), spec


def write_video(run_dir: Path, out: Path, max_steps: int | None = None, size: int = 256) -> Path:
    """One deterministic episode from the first final-evaluation start state, rendered offscreen
    (MuJoCo through EGL unless MUJOCO_GL says otherwise), as an animated GIF at the env's rate."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    from PIL import Image

    spec, policy = load_run(run_dir)
    task = get_task(spec["env"])
    try:
        env = task.make_env(render_mode="rgb_array", width=size, height=size)
        env.reset(seed=FINAL_EVAL_SEED + 1000 * spec["seed"])
        env.render()
    except Exception as e:  # no GL library: say which package provides it
        raise UserError(f"offscreen rendering failed ({type(e).__name__}); install libegl1 and libgl1-mesa-dri "
                        "(Debian/Ubuntu) or set MUJOCO_GL=osmesa with libosmesa6") from None
    frames = []
    episode = rollout.steps(env, lambda obs: policy.act(obs[None])[0], [FINAL_EVAL_SEED + 1000 * spec["seed"]],
                            on_reset=lambda obs: frames.append(env.render()))
    for _ in itertools.islice(episode, max_steps or task.max_episode_steps):
        frames.append(env.render())
    env.close()
    images = [Image.fromarray(np.asarray(f)) for f in frames[::2]]  # every 2nd frame keeps files small
    fps = env.metadata.get("render_fps", 125) / 2
    out.parent.mkdir(parents=True, exist_ok=True)
    images[0].save(out, save_all=True, append_images=images[1:], duration=max(20, int(1000 / fps)), loop=0)
    return out
