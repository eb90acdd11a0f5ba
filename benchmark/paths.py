"""Where the project keeps its data. Nothing is ever written to the current directory."""
from __future__ import annotations

import os
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parent.parent
CONFIG_DIR = Path(__file__).resolve().parent / "configs"


def data_root() -> Path:
    """Root of experts and demonstration datasets; `BENCH_DATA_ROOT` overrides the shipped one."""
    return Path(os.environ.get("BENCH_DATA_ROOT", PROJECT_ROOT / "datasets" / "store"))


def results_root() -> Path:
    return PROJECT_ROOT / "results"
