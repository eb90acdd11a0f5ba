"""The results store: `DIR/runs/<id>/` per run, and `DIR/runs.csv`, derived from them.

A run counts as finished when its published folder holds `result.json`. `runs.csv` is rebuilt
from those folders (atomically) after every finished run, so it can never hold a duplicate or a
row for a run that is not on disk.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd

from benchmark.atomic import write_text
from benchmark.spec import config_id_of

RUNS_CSV_COLUMNS = ["run_id", "algo", "label", "config_id", "env", "noise", "seed", "status", "return_mean", "return_std",
                    "normalized_return", "best_return", "best_normalized_return", "env_steps",
                    "forward_displacement", "forward_velocity", "stands_still", "budget", "budget_unit", "preset", "wall_s", "error"]


def is_ok(result: dict) -> bool:
    """A finished run that counts: status ok and a finite final return (a tampered or half-written
    result.json with an inf or NaN return is never ok, so a resume reruns it)."""
    try:
        return result.get("status") == "ok" and math.isfinite(float(result.get("return_mean")))
    except (TypeError, ValueError):
        return False


def finished_results(out_dir: Path) -> dict[str, dict]:
    """run_id -> result, for every published run folder."""
    results = {}
    for f in sorted((out_dir / "runs").glob("*/result.json")):
        try:
            results[f.parent.name] = json.loads(f.read_text())
        except (OSError, json.JSONDecodeError):
            continue  # unreadable: treated as not finished, and rerun
    return results


def run_identity(run_dir: Path) -> dict[str, str]:
    """A run's label and config id, from its config.json (so runs made before either existed get
    them too); empty when config.json is unreadable."""
    try:
        spec = json.loads((run_dir / "config.json").read_text())["spec"]
    except (OSError, json.JSONDecodeError, KeyError, TypeError):
        return {"label": "", "config_id": ""}
    return {"label": spec.get("label", ""), "config_id": config_id_of(spec)}


def write_runs_csv(out_dir: Path) -> Path:
    rows = [{**result, **run_identity(out_dir / "runs" / run_id)}
            for run_id, result in finished_results(out_dir).items()]
    frame = pd.DataFrame(rows, columns=RUNS_CSV_COLUMNS)
    frame = frame.sort_values(["algo", "label", "env", "noise", "seed", "run_id"], kind="stable")
    path = out_dir / "runs.csv"
    write_text(path, frame.to_csv(index=False, float_format="%.6g"))
    return path
