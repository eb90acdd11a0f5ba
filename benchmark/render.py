"""What the imitator is shown: expert states beside the same states after a noise operator, set
back into the simulator and rendered, and a t-SNE of clean and noisy states with those frames at
their points (`bench render --env E --noise N`).

A v5 locomotion observation is the joint positions without the root's x (and y) followed by the
joint velocities, so a state (noisy or not) is put back with qpos = [0, .., s[:k]], qvel = s[k:].
A noisy state is a configuration only if its position entries lie within the model's joint
ranges (with a margin of a tenth of the range: MuJoCo's limits are soft) and its root height
(where the env has one) keeps the body off the floor; otherwise it is no physical state, and the
frame says so instead of drawing it as if it were one.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from datasets.tasks import Task

SOFT_LIMIT_MARGIN = 0.1  # of a joint's range; the shipped Hopper expert goes up to 0.02 rad past its limits


def simulator_state(model, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(qpos, qvel) of an observation: the root coordinates it leaves out (Hopper 1, Swimmer 2)
    set to 0, then the positions it has, then the velocities."""
    skip = model.nq - (len(state) - model.nv)
    return np.concatenate([np.zeros(skip), state[:model.nq - skip]]), state[model.nq - skip:]


def physical_problem(env, state: np.ndarray) -> str | None:
    """Why `state` is not a configuration of `env`'s model (None when it is one)."""
    model = env.unwrapped.model
    qpos, _ = simulator_state(model, state)
    for j in range(model.njnt):
        if model.jnt_limited[j]:
            low, high = model.jnt_range[j]
            value = qpos[model.jnt_qposadr[j]]
            margin = SOFT_LIMIT_MARGIN * (high - low)  # MuJoCo's limits are soft: the expert crosses them a little
            if not low - margin <= value <= high + margin:
                name = model.joint(j).name
                return f"joint {name} at {value:.2f} rad, outside its range [{low:.2f}, {high:.2f}]"
    names = [model.joint(j).name for j in range(model.njnt)]
    if "rootz" in names:  # an absolute height (it starts above 0.5 m: Hopper, Walker2d) must keep off the floor
        adr = model.jnt_qposadr[names.index("rootz")]
        if model.qpos0[adr] > 0.5 and qpos[adr] < 0.1:
            return f"root height {qpos[adr]:.2f} m: the body would be inside the floor"
    return None


def render_state(env, state: np.ndarray) -> np.ndarray:
    env.unwrapped.set_state(*simulator_state(env.unwrapped.model, state))
    return env.render()


def noise_frames(task: Task, clean: np.ndarray, noisy: np.ndarray, count: int = 4, size: int = 160):
    """`count` states spread over one episode (`clean` and `noisy`: its states, row for row), each
    rendered clean and noisy: (clean frames, noisy frames or None, noisy-state problems or None,
    the state indices)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    picks = np.linspace(0, len(clean) - 1, count + 2).astype(int)[1:-1]
    env = task.make_env(render_mode="rgb_array", width=size, height=size)
    env.reset(seed=0)
    clean_frames, noisy_frames, problems = [], [], []
    for t in picks:
        clean_frames.append(render_state(env, clean[t]))
        problem = physical_problem(env, noisy[t])
        problems.append(problem)
        noisy_frames.append(None if problem else render_state(env, noisy[t]))
    env.close()
    return clean_frames, noisy_frames, problems, picks


def render_noise(task: Task, noise: str, out: Path, seed: int = 0, per_class: int = 300) -> list[Path]:
    """Two figures: frames (expert states above, the same states after the noise below) and a
    t-SNE of clean and noisy states with the frames placed at their states' points."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.offsetbox import AnnotationBbox, OffsetImage

    from benchmark.report.figures import _tsne, save
    from datasets.prepare import noisy_demonstrations

    clean_demos = noisy_demonstrations(task.name, "none", seed)
    noisy_demos = noisy_demonstrations(task.name, noise, seed)
    first_clean, first_noisy = clean_demos.episodes[0].states, noisy_demos.episodes[0].states
    clean_frames, noisy_frames, problems, picks = noise_frames(task, first_clean, first_noisy)
    n = len(picks)
    fig, axes = plt.subplots(2, n, figsize=(1.6 * n, 3.6), squeeze=False)
    for k in range(n):
        axes[0, k].imshow(clean_frames[k])
        axes[0, k].set_title(f"expert, step {picks[k]}", fontsize=7)
        if noisy_frames[k] is not None:
            axes[1, k].imshow(noisy_frames[k])
            axes[1, k].set_title("after the noise", fontsize=7)
        else:
            why = problems[k].replace(", ", ",\n").replace(": ", ":\n")
            axes[1, k].text(0.5, 0.5, "no physical state:\n" + why, ha="center",
                            va="center", fontsize=6, wrap=True, transform=axes[1, k].transAxes)
        for ax in axes[:, k]:
            ax.set_xticks([])
            ax.set_yticks([])
    fig.suptitle(f"{task.name}: expert states (top) and the same states under {noise} (seed {seed})", fontsize=8)
    paths = save(fig, out, f"noise_frames_{task.name}_{_slug(noise)}")

    clean = clean_demos.transitions()["observations"]
    noisy = noisy_demos.transitions()["observations"]
    rng = np.random.default_rng(0)
    rows = rng.choice(len(clean), min(per_class, len(clean)), replace=False)
    points = np.concatenate([clean[rows], noisy[rows], first_clean[picks], first_noisy[picks]])
    xy = _tsne(points)
    m = len(rows)
    fig, ax = plt.subplots(figsize=(4.6, 3.6))
    ax.scatter(*xy[:m].T, s=3, color="C0", label="expert (clean)")
    ax.scatter(*xy[m:2 * m].T, s=3, color="C3", label=f"expert under {noise}")
    framed = xy[2 * m:]
    for k in range(n):
        for frames, point, color in ((clean_frames, framed[k], "C0"), (noisy_frames, framed[n + k], "C3")):
            if frames[k] is not None:
                box = AnnotationBbox(OffsetImage(frames[k], zoom=0.18), point, frameon=True, pad=0.1,
                                     bboxprops={"edgecolor": color})
                ax.add_artist(box)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.legend(frameon=False, fontsize=6, loc="upper right")
    ax.set_title(f"t-SNE of {task.name} states, clean and under {noise}, with rendered frames", fontsize=8)
    return paths + save(fig, out, f"noise_tsne_{task.name}_{_slug(noise)}")


def _slug(noise: str) -> str:
    return "".join(c if c.isalnum() or c in ".-" else "_" for c in noise)
