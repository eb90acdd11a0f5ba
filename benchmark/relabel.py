"""`bench relabel`: a variant's runs become the defaults' once the defaults are what they ran.

A setting measured as a labelled variant (`bench run --set ... --label L`) and then made the
default leaves its runs under ids no default command asks for. Where the current defaults resolve
to exactly the spec a run was made with (settings, budget, protocol, data), that run is what `bench
run` without the `--set`s and the label makes now: relabelling renames it so (label dropped, run
id recomputed, `config.json` saying where it came from), a sweep then skips it and the report
pools it with the defaults. A run whose spec differs from the defaults' is left where it is,
named, never renamed; nothing is copied, so no run exists twice.
"""
from __future__ import annotations

import contextlib
import json
import os
import shutil
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from benchmark.paths import shown_path
from benchmark.spec import RunSpec, remade_spec
from benchmark.store import CONFIG, RESULT, RUNS_CSV, base_result, is_ok, run_dir, write_runs_csv
from datasets.atomic import publish_dir, write_json
from datasets.errors import UserError

# what a relabelled run keeps of its spec's differences from the defaults' (nothing else may differ)
NAMING = ("label", "overrides")


@dataclass(frozen=True)
class Relabel:
    source: Path  # the labelled run's folder
    spec: RunSpec  # the defaults' spec it matches


def differences(recorded: dict[str, Any], spec: RunSpec) -> list[str]:
    """The fields (settings as dotted keys) where the recorded spec is not the defaults' one."""
    from benchmark.overrides import flatten

    now = asdict(spec)
    fields = sorted((set(recorded) | set(now)) - {*NAMING, "config"})
    out = [k for k in fields if recorded.get(k) != now.get(k)]
    old, new = flatten(recorded.get("config", {})), flatten(now["config"])
    out += [f"config.{k}" for k in sorted(set(old) | set(new)) if old.get(k) != new.get(k)]
    return out


def plan_relabel(store: Path, label: str) -> tuple[list[Relabel], list[str]]:
    """The finished ok runs labelled `label` that match today's defaults, and one line per such run
    that does not (what differs, or why its spec can no longer be made)."""
    if not label:
        raise UserError("--label: name the variant whose runs to relabel (the runs without a label are the defaults)")
    matches, refused = [], []
    for folder in sorted((store / "runs").glob("*")):
        try:
            config = json.loads((folder / CONFIG).read_text())
            result = json.loads((folder / RESULT).read_text())
            recorded = config["spec"]
        except (OSError, json.JSONDecodeError, KeyError, TypeError):
            continue  # not a finished run folder
        if recorded.get("label") != label or not is_ok(result):
            continue
        title = f"{recorded['algo']} {recorded['env']} {recorded['noise']} seed{recorded['seed']} ({folder.name})"
        try:
            spec = remade_spec(recorded, as_default=True)
        except UserError as e:
            refused.append(f"{title}: its spec can no longer be made ({e})")
            continue
        if diff := differences(recorded, spec):
            refused.append(f"{title}: differs from today's defaults in {', '.join(diff)}")
        else:
            matches.append(Relabel(folder, spec))
    if not matches and not refused:
        recorded = pd.read_csv(store / RUNS_CSV, dtype=str, keep_default_na=False).get("label", pd.Series(dtype=str))
        labels = ", ".join(sorted(set(recorded) - {""}))
        raise UserError(f"{store}: no finished runs labelled {label!r}; labels there: {labels or 'none'}")
    return matches, refused


def relabel(store: Path, label: str, out: Path) -> tuple[list[Path], list[str]]:
    """Rename each matching run into `out` (the same store or another) under the defaults' run id:
    config.json and result.json rewritten, every other file moved as it is; `runs.csv` of both
    stores rebuilt. A run id already in `out` is left alone (listed with the refusals)."""
    matches, refused = plan_relabel(store, label)
    moved = []
    for match in matches:
        final = run_dir(out, match.spec.run_id)
        if final.exists():
            refused.append(f"{match.source.name}: {final} exists already (a defaults' run of the same spec)")
            continue
        staging = out / ".staging" / f"{match.spec.run_id}.{os.getpid()}"
        shutil.rmtree(staging, ignore_errors=True)
        staging.parent.mkdir(parents=True, exist_ok=True)
        shutil.copytree(match.source, staging)
        config = json.loads((staging / CONFIG).read_text())
        config.update(run_id=match.spec.run_id, spec=asdict(match.spec),
                      relabelled_from={"run_id": match.source.name, "label": label, "store": shown_path(store)})
        write_json(staging / CONFIG, config)
        result = json.loads((staging / RESULT).read_text())
        write_json(staging / RESULT, {**result, **base_result(match.spec)})
        publish_dir(staging, final)
        shutil.rmtree(match.source)
        moved.append(final)
    with contextlib.suppress(OSError):
        (out / ".staging").rmdir()
    for folder in {store, out}:
        if (folder / "runs").is_dir():
            write_runs_csv(folder)
    return moved, refused
