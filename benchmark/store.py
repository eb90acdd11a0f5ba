"""The results store: `DIR/runs/<id>/` per run, and `DIR/runs.csv`, derived from them.

A run counts as finished when its published folder holds `result.json`. `runs.csv` is rebuilt
from those folders (atomically) after every finished run, so it can never hold a duplicate or a
row for a run that is not on disk.
"""
from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from benchmark.atomic import write_text

RUNS_CSV_COLUMNS = ["run_id", "algo", "env", "noise", "seed", "status", "return_mean", "return_std",
                    "normalized_return", "best_return", "best_normalized_return", "env_steps",
                    "forward_displacement", "forward_velocity", "stands_still", "budget", "budget_unit", "preset", "wall_s", "error"]


def finished_results(out_dir: Path) -> dict[str, dict]:
    """run_id -> result, for every published run folder."""
    results = {}
    for f in sorted((out_dir / "runs").glob("*/result.json")):
        try:
            results[f.parent.name] = json.loads(f.read_text())
        except (OSError, json.JSONDecodeError):
            continue  # unreadable: treated as not finished, and rerun
    return results


def write_runs_csv(out_dir: Path) -> Path:
    rows = list(finished_results(out_dir).values())
    frame = pd.DataFrame(rows, columns=RUNS_CSV_COLUMNS)
    frame = frame.sort_values(["algo", "env", "noise", "seed", "run_id"], kind="stable")
    path = out_dir / "runs.csv"
    write_text(path, frame.to_csv(index=False, float_format="%.6g"))
    return path
