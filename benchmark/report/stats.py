"""Aggregate statistics over a (seeds x tasks) score matrix, rliable-style, as small pure functions.

A task is one (env, noise) cell. Intervals are 95% stratified bootstrap intervals: seeds are
resampled with replacement within each task, independently. The probability of improvement
P(X > Y) averages, over tasks, the probability that a random seed of X beats a random seed of Y
(ties count one half).
"""
from __future__ import annotations

from typing import Callable, Sequence

import numpy as np
from scipy import stats  # trim_mean

Tasks = Sequence[np.ndarray]  # one 1-D array of per-seed scores per task
MIN_RUNS_FOR_INTERVAL = 5  # per task: below it a bootstrap over seeds has too few distinct resamples


def interval_informative(*task_sets: Tasks) -> bool:
    """A stratified bootstrap resamples seeds within a task; with fewer than 5 runs per task it
    has so few distinct resamples that its interval (e.g. [1.000, 1.000] from 3 runs) claims a
    certainty the data do not have."""
    return all(len(t) >= MIN_RUNS_FOR_INTERVAL for tasks in task_sets for t in tasks)


def iqm(scores: np.ndarray, axis: int | None = None):
    """Interquartile mean: the mean of the middle 50% of the scores (all of them, or along axis)."""
    if axis is None:
        return float(stats.trim_mean(np.ravel(scores), 0.25))
    return stats.trim_mean(scores, 0.25, axis=axis)


def mean(scores: np.ndarray, axis: int | None = None):
    return float(np.mean(scores)) if axis is None else np.mean(scores, axis=axis)


def aggregate(tasks: Tasks, statistic: Callable[[np.ndarray], float]) -> float:
    return statistic(np.concatenate([np.asarray(t, dtype=float) for t in tasks]))


def bootstrap_interval(tasks: Tasks, statistic: Callable, n_resamples: int = 2000,
                       seed: int = 0) -> tuple[float, float]:
    """95% stratified bootstrap (percentile) interval of `statistic` over all tasks' scores.

    Each resample redraws every task's seeds with replacement, independently, then pools them;
    `statistic(matrix, axis=1)` scores all resamples at once. (scipy.stats.bootstrap does the
    same but refuses tasks with a single seed.)
    """
    rng = np.random.default_rng(seed)
    draws = np.concatenate([s[rng.integers(0, len(s), size=(n_resamples, len(s)))]
                            for s in (np.asarray(t, dtype=float) for t in tasks)], axis=1)
    values = statistic(draws, axis=1)
    return float(np.percentile(values, 2.5)), float(np.percentile(values, 97.5))


def probability_of_improvement(x_tasks: Tasks, y_tasks: Tasks) -> float:
    """P(X > Y): over tasks, the chance that a random seed of X scores above one of Y."""
    per_task = []
    for x, y in zip(x_tasks, y_tasks):
        x, y = np.asarray(x, float)[:, None], np.asarray(y, float)[None, :]
        per_task.append(float(np.mean((x > y) + 0.5 * (x == y))))
    return float(np.mean(per_task))


def probability_of_improvement_interval(x_tasks: Tasks, y_tasks: Tasks, n_resamples: int = 2000,
                                        seed: int = 0) -> tuple[float, float]:
    """95% stratified bootstrap interval of P(X > Y): seeds of X and of Y resampled per task."""
    rng = np.random.default_rng(seed)
    xs = [np.asarray(t, float) for t in x_tasks]
    ys = [np.asarray(t, float) for t in y_tasks]
    draws = [probability_of_improvement([rng.choice(x, len(x)) for x in xs], [rng.choice(y, len(y)) for y in ys])
             for _ in range(n_resamples)]
    return float(np.percentile(draws, 2.5)), float(np.percentile(draws, 97.5))


def performance_profile(tasks: Tasks, thresholds: np.ndarray, n_resamples: int = 2000,
                        seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fraction of runs scoring above each threshold (Agarwal et al. 2021, with every task
    weighted alike), and its 95% stratified bootstrap band: (profile, low, high)."""
    rng = np.random.default_rng(seed)
    arrays = [np.asarray(t, dtype=float) for t in tasks]
    tau = np.asarray(thresholds, dtype=float)
    profile = np.mean([(t[:, None] > tau[None, :]).mean(axis=0) for t in arrays], axis=0)
    draws = np.mean([(t[rng.integers(0, len(t), size=(n_resamples, len(t)))][:, :, None] > tau).mean(axis=1)
                     for t in arrays], axis=0)  # (resamples, thresholds)
    return profile, np.percentile(draws, 2.5, axis=0), np.percentile(draws, 97.5, axis=0)
