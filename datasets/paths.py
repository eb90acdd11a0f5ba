"""Where the data lives, for every layer: the project root and the data root (experts and
demonstration datasets; `BENCH_DATA_ROOT` overrides the shipped store)."""
from __future__ import annotations

import os
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parent.parent
DATASETS_CONFIG_DIR = Path(__file__).resolve().parent / "configs"  # the task registry (tasks.yaml)


def data_root() -> Path:
    return Path(os.environ.get("BENCH_DATA_ROOT", PROJECT_ROOT / "datasets" / "store"))
