"""Checks on demonstrations before anything is built from them: one line naming the file, the
field and what was expected, so a user's dataset fails before a sweep creates a single run.

Two levels: `check_npz_arrays` (the D4RL-style arrays of an .npz, before they are cut into
episodes) and `check_demonstrations` (any source, against the env the runs will act in).
"""
from __future__ import annotations

import numpy as np

from datasets.errors import UserError

FLOAT_FIELDS = ("observations", "actions", "next_observations", "rewards")


def _numeric(name: str, array: np.ndarray, where: str) -> None:
    if not (np.issubdtype(array.dtype, np.number) or array.dtype == bool):
        raise UserError(f"{where}: {name} has dtype {array.dtype}; expected numbers")


def _finite(name: str, array: np.ndarray, where: str) -> None:
    if np.issubdtype(array.dtype, np.floating) and not np.isfinite(array).all():
        bad = np.argwhere(~np.isfinite(array))[0]
        raise UserError(f"{where}: {name} holds NaN or inf (first at index {tuple(int(i) for i in bad)}); "
                        "expected finite values")


def check_npz_arrays(arrays: dict[str, np.ndarray], where: str) -> None:
    """Shapes, dtypes, lengths and episode ids of D4RL-style arrays (rows of one episode contiguous,
    each row's next observation the next row's observation)."""
    for name, array in arrays.items():
        _numeric(name, array, where)
    rows = len(arrays["observations"]) if arrays["observations"].ndim else 0
    if rows == 0:
        raise UserError(f"{where}: observations has no rows; expected at least one transition")
    for name in ("observations", "next_observations", "actions"):
        if arrays[name].ndim != 2:
            raise UserError(f"{where}: {name} has shape {arrays[name].shape}; expected (rows, dim)")
    for name, array in arrays.items():
        if array.ndim == 0 or len(array) != rows:
            raise UserError(f"{where}: {name} has {array.shape[0] if array.ndim else 0} rows, observations "
                            f"{rows}; expected arrays of equal length")
    for name in FLOAT_FIELDS:
        _finite(name, arrays[name], where)
    ids = arrays["episode_ids"]
    if ids.ndim != 1 or not np.issubdtype(ids.dtype, np.integer):
        raise UserError(f"{where}: episode_ids has dtype {ids.dtype} and shape {ids.shape}; "
                        "expected integers, one per row")
    starts = np.flatnonzero(np.diff(ids) != 0) + 1
    if len(np.unique(ids)) != len(starts) + 1:
        raise UserError(f"{where}: episode_ids are not contiguous (an episode's rows must be consecutive)")
    same_episode = np.diff(ids) == 0
    chained = np.isclose(arrays["next_observations"][:-1], arrays["observations"][1:]).all(axis=1)
    if not chained[same_episode].all():
        row = int(np.flatnonzero(same_episode & ~chained)[0])
        raise UserError(f"{where}: next_observations row {row} differs from observations row {row + 1} of the "
                        "same episode; expected consecutive rows of one episode to chain")


def check_demonstrations(demos, task, where: str) -> None:
    """At least one episode; per episode, finite numeric states, actions and rewards of matching
    lengths; observation and action sizes those of `task`'s env; the env recorded (if any) `task`."""
    recorded = demos.meta.get("env")
    if recorded not in (None, task.name):
        raise UserError(f"{where}: recorded for env {recorded!r}; expected {task.name!r}")
    if not demos.episodes:
        raise UserError(f"{where}: holds no episodes; expected at least one")
    env = task.make_env()
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    env.close()
    for i, ep in enumerate(demos.episodes):
        at = f"{where}: episode {i}"
        arrays = (("observations", ep.states, 2), ("actions", ep.actions, 2), ("rewards", ep.rewards, 1))
        for name, array, dims in arrays:
            _numeric(name, array, at)
            if array.ndim != dims:
                raise UserError(f"{at}: {name} has shape {array.shape}; expected {dims}-D")
            _finite(name, array, at)
        if len(ep.actions) < 1 or len(ep.states) != len(ep.actions) + 1 or len(ep.rewards) != len(ep.actions):
            raise UserError(f"{at}: {len(ep.states)} observations, {len(ep.actions)} actions, {len(ep.rewards)} "
                            "rewards; expected T + 1 observations for T >= 1 actions and rewards")
        if ep.states.shape[1] != obs_dim:
            raise UserError(f"{at}: observations have {ep.states.shape[1]} dimensions; {task.gym_id} has {obs_dim}")
        if ep.actions.shape[1] != act_dim:
            raise UserError(f"{at}: actions have {ep.actions.shape[1]} dimensions; {task.gym_id} has {act_dim}")
