"""Where the project keeps its data. Nothing is ever written to the current directory."""
from __future__ import annotations

from pathlib import Path

from datasets.errors import UserError
from datasets.paths import PROJECT_ROOT, data_root

CONFIG_DIR = Path(__file__).resolve().parent / "configs"


def results_root() -> Path:
    return PROJECT_ROOT / "results"


def shown_path(path: Path) -> str:
    """A path inside the project relative to it, so a committed file names no machine's folders."""
    try:
        return str(Path(path).resolve().relative_to(PROJECT_ROOT))
    except ValueError:
        return str(path)


def check_outside_store(path: Path) -> None:
    """Refuse an output path inside the dataset store (the data root, or the shipped store)."""
    target = Path(path).expanduser().resolve()
    for store in {data_root().resolve(), (PROJECT_ROOT / "datasets" / "store").resolve()}:
        if target == store or store in target.parents:
            raise UserError(f"{path} is inside the dataset store {store}; write outputs elsewhere "
                            "(files there would break the datasets' checksums)")


def writable_folder(folder: Path) -> bool:
    """Whether a file can really be created in `folder` (permission bits say nothing to root, and
    nothing of /proc or read-only mounts)."""
    import tempfile

    try:
        with tempfile.TemporaryFile(dir=folder):
            return True
    except OSError:
        return False
