"""Demonstrations in memory: whole episodes of states, their actions, rewards and end flags.

Episodes keep all T+1 states so a noise operator transforms observations and next observations
together. `transitions()` flattens them into D4RL-style rows, always in the same order (episode by
episode, step by step), so a clean and a noisy version of one source line up row for row.
"""
from __future__ import annotations

import zipfile
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from datasets.errors import UserError

NPZ_KEYS = ("observations", "actions", "next_observations", "rewards", "terminals", "timeouts",
            "episode_ids")


@dataclass(frozen=True, eq=False)
class Episode:
    states: np.ndarray  # (T+1, n): s_0 .. s_T
    actions: np.ndarray  # (T, m)
    rewards: np.ndarray  # (T,)
    terminated: bool  # the env ended the episode (no bootstrap)
    truncated: bool  # the time limit ended it

    def __len__(self) -> int:
        return len(self.actions)

    @property
    def true_return(self) -> float:
        return float(self.rewards.sum())


@dataclass(frozen=True, eq=False)
class Demonstrations:
    episodes: tuple[Episode, ...]
    meta: dict  # provenance: source, expert, seeds, noise

    @property
    def obs_dim(self) -> int:
        return self.episodes[0].states.shape[1]

    @property
    def n_transitions(self) -> int:
        return sum(len(ep) for ep in self.episodes)

    def states(self) -> list[np.ndarray]:
        return [ep.states for ep in self.episodes]

    def with_states(self, states: list[np.ndarray], **meta) -> "Demonstrations":
        """The same episodes with their states replaced (e.g. by noisy ones); actions untouched."""
        if len(states) != len(self.episodes):
            raise ValueError("one state array per episode is required")
        episodes = tuple(replace(ep, states=s) for ep, s in zip(self.episodes, states))
        return Demonstrations(episodes, {**self.meta, **meta})

    def take(self, n: int) -> "Demonstrations":
        if n < 1 or n > len(self.episodes):
            raise UserError(f"--episodes must be between 1 and {len(self.episodes)} for this dataset, got {n}")
        return Demonstrations(self.episodes[:n], {**self.meta, "episodes": n})

    def transitions(self) -> dict[str, np.ndarray]:
        """D4RL-style arrays; terminals/timeouts mark the last step of each episode."""
        cols: dict[str, list] = {k: [] for k in NPZ_KEYS}
        for i, ep in enumerate(self.episodes):
            T = len(ep)
            end = np.zeros(T, dtype=bool)
            cols["observations"].append(ep.states[:-1])
            cols["next_observations"].append(ep.states[1:])
            cols["actions"].append(ep.actions)
            cols["rewards"].append(ep.rewards)
            term, tout = end.copy(), end.copy()
            term[-1], tout[-1] = ep.terminated, ep.truncated
            cols["terminals"].append(term)
            cols["timeouts"].append(tout)
            cols["episode_ids"].append(np.full(T, i, dtype=np.int64))
        return {k: np.concatenate(v) for k, v in cols.items()}

    def save_npz(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.tmp.npz")
        try:
            np.savez_compressed(tmp, **self.transitions())
            tmp.replace(path)
        finally:
            tmp.unlink(missing_ok=True)  # never left behind when the write or the rename fails


def from_npz(path: Path) -> Demonstrations:
    """Read a D4RL-style export back into episodes (no pickle: allow_pickle=False), checked first
    (datasets/validate.py): a malformed file is one line naming the array, never a traceback."""
    from datasets.validate import check_npz_arrays

    try:
        loaded = np.load(path, allow_pickle=False)
        if not isinstance(loaded, np.lib.npyio.NpzFile):
            raise UserError(f"{path}: holds one array, not the arrays of an npz archive "
                            f"({', '.join(NPZ_KEYS)})")
        with loaded as f:
            missing = [k for k in NPZ_KEYS if k not in f.files]
            if missing:
                raise UserError(f"{path}: not a demonstration file, missing arrays {', '.join(missing)}")
            arr = {k: f[k] for k in NPZ_KEYS}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
        raise UserError(f"{path}: unreadable or truncated npz file ({type(e).__name__})") from None
    check_npz_arrays(arr, str(path))
    episodes = []
    for i in dict.fromkeys(arr["episode_ids"].tolist()):  # in file order
        rows = np.flatnonzero(arr["episode_ids"] == i)
        states = np.concatenate([arr["observations"][rows], arr["next_observations"][rows[-1:]]]).astype(np.float64)
        episodes.append(Episode(states, arr["actions"][rows].astype(np.float64),
                                arr["rewards"][rows].astype(np.float64),
                                bool(arr["terminals"][rows[-1]]), bool(arr["timeouts"][rows[-1]])))
    return Demonstrations(tuple(episodes), {"source": str(path)})
