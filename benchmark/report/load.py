"""Read one or more results folders into tables (pure: the store is never modified)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from benchmark.errors import UserError


@dataclass(frozen=True)
class Results:
    runs: pd.DataFrame  # one row per finished ok run: runs.csv columns + `folder`
    failed: pd.DataFrame  # the failed runs, reported but never averaged
    folders: tuple[Path, ...]

    def curves(self) -> pd.DataFrame:
        """Every run's metrics.csv stacked, with algo, env, noise, seed attached."""
        frames = []
        for run in self.runs.itertuples():
            path = Path(run.folder) / "runs" / run.run_id / "metrics.csv"
            if path.exists():
                frame = pd.read_csv(path)
                frame[["algo", "env", "noise", "seed"]] = run.algo, run.env, run.noise, run.seed
                frames.append(frame)
        return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()

    def snapshot_files(self) -> dict[tuple, list[Path]]:
        """(algo, env, noise, seed) -> embedding snapshots, for the runs that wrote them (DIDA, TPIL)."""
        out = {}
        for run in self.runs.itertuples():
            files = sorted((Path(run.folder) / "runs" / run.run_id / "snapshots").glob("round_*.npz"))
            if files:
                out[(run.algo, run.env, run.noise, run.seed)] = files
        return out


def load_results(folders: list[Path]) -> Results:
    frames = []
    for folder in folders:
        csv = folder / "runs.csv"
        if not csv.is_file():
            raise UserError(f"{folder} is not a results folder (no runs.csv); pass folders written by `bench run`")
        frame = pd.read_csv(csv, keep_default_na=False, na_values={"return_mean": [""], "return_std": [""],
                                                                   "normalized_return": [""]})
        frame["folder"] = str(folder)
        frames.append(frame)
    runs = pd.concat(frames, ignore_index=True).drop_duplicates("run_id")
    for col in ("return_mean", "return_std", "normalized_return", "best_return", "best_normalized_return"):
        runs[col] = pd.to_numeric(runs[col], errors="coerce")
    # one column per method and budget: a method run at several presets gets one column each
    presets = runs.groupby("algo").preset.nunique()
    mixed = runs.algo.map(presets) > 1
    runs.loc[mixed, "algo"] = runs.loc[mixed, "algo"] + "@" + runs.loc[mixed, "preset"]
    ok = runs[runs.status == "ok"].reset_index(drop=True)
    return Results(ok, runs[runs.status != "ok"].reset_index(drop=True), tuple(folders))
