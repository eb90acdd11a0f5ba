"""Read one or more results folders into tables (pure: the store is never modified)."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from algorithms.context import SNAPSHOT_DIR
from benchmark.store import METRICS, RUNS_CSV, run_dir, run_identity
from datasets.errors import UserError


@dataclass(frozen=True)
class Results:
    runs: pd.DataFrame  # one row per finished ok run: runs.csv columns + `folder`; `algo` is the column
    failed: pd.DataFrame  # the failed runs, reported but never averaged
    folders: tuple[Path, ...]
    refused: pd.DataFrame  # ok runs of cells whose runs differ in settings: listed, never pooled

    @cached_property
    def _metrics(self) -> list[tuple[Any, Path, pd.DataFrame | None]]:
        """Per run: its row, its metrics.csv, and that file read (`read_metrics`), once for all the
        figures that draw from it."""
        return [(run, path, read_metrics(path)) for run in self.runs.itertuples()
                for path in [run_dir(run.folder, run.run_id) / METRICS]]

    def curves(self) -> pd.DataFrame:
        """Every run's metrics.csv stacked, with algo, env, noise, seed attached (`read_metrics`:
        only rows whose env steps and return are numbers)."""
        frames = [frame.assign(algo=run.algo, env=run.env, noise=run.noise, seed=run.seed)
                  for run, _, frame in self._metrics if frame is not None]
        return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()

    def runs_without_curve(self) -> list[Path]:
        """The metrics.csv of each online run that `curves` could not use (missing, truncated, edited)."""
        return sorted(path for run, path, frame in self._metrics
                      if frame is None and getattr(run, "env_steps", 1) != 0)

    def snapshot_files(self) -> dict[tuple, list[Path]]:
        """(algo, env, noise, seed) -> embedding snapshots, for the runs that wrote them (DIDA, TPIL)."""
        out = {}
        for run in self.runs.itertuples():
            files = sorted((run_dir(run.folder, run.run_id) / SNAPSHOT_DIR).glob("round_*.npz"))
            if files:
                out[(run.algo, run.env, run.noise, run.seed)] = files
        return out


def read_metrics(path: Path) -> pd.DataFrame | None:
    """A run's learning curve, every column as numbers, keeping the rows whose env steps and return
    are finite; None where the file is missing or unreadable or no such row is left (a results
    folder is user input: a truncated or hand-edited file must not stop the report)."""
    try:
        frame = pd.read_csv(path)
    except (FileNotFoundError, pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, OSError):
        return None
    if frame.empty or "env_steps" not in frame or "return_mean" not in frame:
        return None
    frame = frame.apply(pd.to_numeric, errors="coerce")
    frame = frame[np.isfinite(frame.env_steps) & np.isfinite(frame.return_mean)].reset_index(drop=True)
    return frame if len(frame) else None


REQUIRED_COLUMNS = ("run_id", "algo", "env", "noise", "seed", "status", "return_mean", "return_std",
                    "normalized_return", "best_return", "best_normalized_return", "preset")


def load_results(folders: list[Path]) -> Results:
    frames = []
    for folder in folders:
        csv = folder / RUNS_CSV
        if not csv.is_file():
            raise UserError(f"{folder} is not a results folder (no runs.csv); pass folders written by `bench run`")
        try:
            frame = pd.read_csv(csv, keep_default_na=False, na_values={"return_mean": [""], "return_std": [""],
                                                                       "normalized_return": [""]},
                                dtype={"run_id": str, "config_id": str})  # hex ids, some all digits or "1e5..."
        except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, OSError) as e:
            raise UserError(f"{csv}: unreadable runs.csv ({type(e).__name__}); rebuild it by rerunning the sweep "
                            "(`bench run` with the same arguments rewrites it from the run folders)") from None
        missing = [c for c in REQUIRED_COLUMNS if c not in frame.columns]
        if missing:
            raise UserError(f"{csv}: runs.csv lacks the columns {', '.join(missing)}; "
                            "expected the file `bench run` writes")
        frame["folder"] = str(folder)
        frames.append(frame)
    runs = pd.concat(frames, ignore_index=True).drop_duplicates("run_id")
    for col in ("return_mean", "return_std", "normalized_return", "best_return", "best_normalized_return"):
        runs[col] = pd.to_numeric(runs[col], errors="coerce")
    identity = pd.DataFrame([run_identity(run_dir(f, r)) for f, r in zip(runs.folder, runs.run_id)],
                            index=runs.index, columns=["label", "config_id", "machine"])
    # from config.json: runs.csv files older than the columns lack label and config id; it has no machine column
    runs[["label", "config_id", "machine"]] = identity
    runs["method"] = runs.algo
    runs["algo"] = column_names(runs)
    runs.loc[(runs.status == "ok") & ~np.isfinite(runs.return_mean), "status"] = "failed"  # never ok
    ok = runs[runs.status == "ok"]
    configs = ok.groupby(["algo", "env", "noise"]).config_id.transform("nunique")
    return Results(ok[configs == 1].reset_index(drop=True), runs[runs.status != "ok"].reset_index(drop=True),
                   tuple(folders), ok[configs > 1].reset_index(drop=True))


def column_names(runs: pd.DataFrame) -> pd.Series:
    """The report's column per run: the method, `[label]` for a named variant (`bench run
    --label`), and `@preset` where one of them was run at several presets."""
    names = runs.algo + runs.label.map(lambda label: f"[{label}]" if label else "")
    presets = runs.groupby(names).preset.transform("nunique")
    return names.where(presets == 1, names + "@" + runs.preset)


def task_scores(runs: pd.DataFrame, algo: str, cells: list[tuple[str, str]] | None = None) -> list:
    """Per-task arrays of normalised scores (one entry per seed) for `algo`."""
    sub = runs[runs.algo == algo]
    cells = cells or sorted(set(zip(sub.env, sub.noise)))
    return [sub[(sub.env == e) & (sub.noise == n)].sort_values("seed").normalized_return.to_numpy() for e, n in cells]
