"""The results store, its one owner: `DIR/runs/<id>/` per run, and `DIR/runs.csv`, derived from
them; the staging folders runs are written into, their publication, failure records of runs whose
worker died, stale-staging cleanup and what counts as finished. Executors and the runner call it.

A run counts as finished when its published folder holds `result.json`. `runs.csv` is rebuilt
from those folders (atomically) after every finished run, so it can never hold a duplicate or a
row for a run that is not on disk.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import pandas as pd

from benchmark.spec import RunSpec, config_id_of
from datasets.atomic import publish_dir, write_json, write_text
from datasets.versions import git_commit, package_versions

# The files of a run folder and of a results folder: their one spelling (the report, the HTML
# page, `bench eval` and the executors read them through these names).
CONFIG, RESULT, METRICS = "config.json", "result.json", "metrics.csv"
RUNS_CSV = "runs.csv"

RUNS_CSV_COLUMNS = ["run_id", "algo", "label", "config_id", "env", "noise", "seed", "status",
                    "return_mean", "return_std", "normalized_return", "best_return", "best_normalized_return",
                    "env_steps", "forward_displacement", "forward_velocity", "stands_still",
                    "budget", "budget_unit", "preset", "wall_s", "cpu_s", "error"]


def run_dir(out_dir: Path | str, run_id: str) -> Path:
    """Where a published run lives: the one spelling of the layout every reader uses."""
    return Path(out_dir) / "runs" / run_id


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
    for f in sorted((out_dir / "runs").glob(f"*/{RESULT}")):
        try:
            results[f.parent.name] = json.loads(f.read_text())
        except (OSError, json.JSONDecodeError):
            continue  # unreadable: treated as not finished, and rerun
    return results


def run_identity(run_dir: Path) -> dict[str, str]:
    """A run's label and config id (so runs made before either existed get them too) and the
    machine that made it, from its config.json; all empty when config.json is unreadable, the
    machine empty for runs made before config.json recorded it."""
    try:
        config = json.loads((run_dir / CONFIG).read_text())
        spec = config["spec"]
    except (OSError, json.JSONDecodeError, KeyError, TypeError):
        return {"label": "", "config_id": "", "machine": ""}
    return {"label": spec.get("label", ""), "config_id": config_id_of(spec), "machine": str(config.get("machine", ""))}


def write_runs_csv(out_dir: Path) -> Path:
    rows = [{**result, **run_identity(run_dir(out_dir, run_id))}
            for run_id, result in finished_results(out_dir).items()]
    frame = pd.DataFrame(rows, columns=RUNS_CSV_COLUMNS)
    frame = frame.sort_values(["algo", "label", "env", "noise", "seed", "run_id"], kind="stable")
    path = out_dir / RUNS_CSV
    write_text(path, frame.to_csv(index=False, float_format="%.6g"))
    return path


def staging_folder(spec: RunSpec, out_dir: Path) -> Path:
    """A fresh `.staging/<run_id>.<pid>`: private to this process, named so that
    `remove_stale_staging` keeps it while the process lives; published by one rename."""
    staging = out_dir / ".staging" / f"{spec.run_id}.{os.getpid()}"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    return staging


def run_config(spec: RunSpec) -> dict[str, Any]:
    """config.json: the resolved spec and what produced the run, the machine included: the same
    spec on another CPU model can give another run (GWIL's and BC's do: a float difference grows
    over a run), so a cell pooling runs from two CPUs may pool samples of two machines
    (`run_identity` reads it back)."""
    from benchmark.machine import machine
    return {"run_id": spec.run_id, "spec": asdict(spec), "git_commit": git_commit(),
            "versions": package_versions(), "machine": machine()}


def base_result(spec: RunSpec) -> dict[str, Any]:
    """The keys of result.json that every run has, whatever its outcome."""
    return {"run_id": spec.run_id, "algo": spec.algo, "label": spec.label, "config_id": spec.config_id,
            "env": spec.env, "noise": spec.noise,
            "seed": spec.seed, "preset": spec.preset, "budget": spec.budget,
            "budget_unit": spec.budget_unit}


def publish_run(staging: Path, final: Path, result: dict[str, Any]) -> dict[str, Any]:
    """Publish a run folder in one rename and return its result. Two sweeps sharing a store may
    finish one run id at once: the first rename wins, the second process drops its staging
    folder and returns the published result."""
    try:
        publish_dir(staging, final)
        return result
    except OSError:
        shutil.rmtree(staging, ignore_errors=True)
        try:
            return json.loads((final / RESULT).read_text())
        except (OSError, json.JSONDecodeError):
            raise RuntimeError(f"could not publish {final} and no other process did") from None


def publish_files(spec: RunSpec, out_dir: Path, files: dict[str, bytes]) -> None:
    """Write a run folder that came back from a worker ({relative path: bytes}) and publish it as
    `runs/<id>/` in one rename, exactly as `run_one` publishes its own."""
    staging = staging_folder(spec, out_dir)
    for relative, data in files.items():
        path = staging / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
    publish_dir(staging, run_dir(out_dir, spec.run_id))


def record_failure(spec: RunSpec, out_dir: Path, error: str, wall_s: float) -> dict[str, Any]:
    """Publish a failed run for a worker that died (so it never returned a result): config.json and
    result.json with the keys `run_one` writes for a failed run; a rerun retries it."""
    staging = staging_folder(spec, out_dir)
    write_json(staging / CONFIG, run_config(spec))
    result = {**base_result(spec), "status": "failed",
              "error": error.splitlines()[0] if error else "failed", "wall_s": round(wall_s, 2)}
    write_json(staging / RESULT, result)
    (staging / "log.txt").write_text(f"{time.strftime('%H:%M:%S')} worker lost: {error}\n")
    publish_dir(staging, run_dir(out_dir, spec.run_id))
    return result


def remove_stale_staging(out_dir: Path) -> None:
    """Delete the staging folders of killed runs (`<run_id>.<pid>` whose process is gone), and the
    staging root once empty; a sweep running beside this one into the same store keeps its own."""
    staging = out_dir / ".staging"
    if not staging.is_dir():
        return
    for folder in staging.iterdir():
        pid = folder.name.rpartition(".")[2]
        if not (pid.isdigit() and _alive(int(pid))):
            shutil.rmtree(folder, ignore_errors=True)
    with contextlib.suppress(OSError):
        staging.rmdir()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
