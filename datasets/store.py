"""The demonstration store: local Minari datasets with a provenance file and a verified checksum.

Layout under `data_root()/minari` (Minari's own layout, so Minari tools can read it):
`bench/<env>/expert-v0/data/...` written by `create_dataset_from_buffers`, plus our
`provenance.json` beside `data/`: the expert and its return, seeds, versions, and a SHA-256 of every
file under `data/`, checked on every load.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
from pathlib import Path

import numpy as np

from datasets.atomic import write_json
from datasets.demos import Demonstrations, Episode, from_npz
from datasets.errors import UserError, exception_line
from datasets.paths import data_root
from datasets.tasks import get_task
from datasets.versions import git_commit, package_versions

DEMO_EPISODES = 50  # the paper's number of expert demonstrations
COLLECT_SEED = 100_000  # episode i of the shipped data starts from env.reset(seed=COLLECT_SEED + i)


def minari_root() -> Path:
    return data_root() / "minari"


def default_dataset_id(env: str) -> str:
    return f"bench/{env}/expert-v0"


@contextlib.contextmanager
def _minari_path(root: Path):
    """Point Minari at `root` for the duration of one call (it reads an environment variable)."""
    old = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(root)
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = old


def checksum(folder: Path) -> str:
    """SHA-256 over the relative paths and bytes of every file under `folder`, in sorted order."""
    h = hashlib.sha256()
    for f in sorted(p for p in folder.rglob("*") if p.is_file()):
        h.update(str(f.relative_to(folder)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def write_minari(demos: Demonstrations, dataset_id: str, root: Path | None = None) -> Path:
    """Write `demos` as a Minari dataset with provenance; returns the dataset folder."""
    import minari
    from minari.data_collector import EpisodeBuffer

    root = root or minari_root()
    folder = root / dataset_id
    if folder.exists():
        raise UserError(f"dataset {dataset_id!r} already exists at {folder}; remove it first to rebuild")
    task = get_task(demos.meta["env"])
    buffers = [EpisodeBuffer(id=i, observations=list(ep.states), actions=list(ep.actions),
                             rewards=list(ep.rewards),
                             terminations=[False] * (len(ep) - 1) + [ep.terminated],
                             truncations=[False] * (len(ep) - 1) + [ep.truncated])
               for i, ep in enumerate(demos.episodes)]
    try:
        with _minari_path(root):
            minari.create_dataset_from_buffers(
                dataset_id, buffers, env=task.gym_id, eval_env=task.gym_id,
                code_permalink="https://github.com/dida-bench/dida-bench",
                author_email="dida-bench@users.noreply.github.com", algorithm_name="SB3 PPO expert (bench expert)",
                author="dida-bench", description=f"{len(buffers)} deterministic expert episodes "
                f"on {task.gym_id}, made by `bench data --env {task.name}`", data_format="hdf5")
        provenance = {**demos.meta, "dataset_id": dataset_id, "git_commit": git_commit(),
                      "versions": package_versions(), "sha256": checksum(folder / "data")}
        write_json(folder / "provenance.json", provenance)
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    return folder


def _resolve(source: str) -> Path:
    """A dataset id (ours, then the user's Minari root), a dataset folder, or its data/*.hdf5 file."""
    path = Path(source).expanduser()
    if path.is_dir():
        return path
    if path.is_file() and path.suffix == ".hdf5" and path.parent.name == "data":
        return path.parent.parent  # a Minari dataset's own data file
    candidates = [minari_root() / source]
    user_root = user_minari_root()
    candidates.append(user_root / source)
    for c in candidates:
        if (c / "data").is_dir():
            return c
    if source.startswith("bench/") and source.endswith("/expert-v0"):
        env = source.split("/")[1]
        raise UserError(f"no demonstrations for {env!r} yet at {candidates[0]}; make them with "
                        f"`bench expert --env {env}` (trains the expert, then collects its demos)")
    raise UserError(f"dataset {source!r} not found: not a folder, and not an id under "
                    f"{candidates[0].parent if '/' not in source else minari_root()} or {user_root} "
                    "(pass a local Minari dataset id, a dataset folder, or an .npz file; --download fetches "
                    "a remote Minari dataset)")


def user_minari_root() -> Path:
    """Where Minari itself keeps datasets (and downloads them to)."""
    return Path(os.environ.get("MINARI_DATASETS_PATH", str(Path.home() / ".minari" / "datasets")))


def download(source: str) -> None:
    """Fetch a remote Minari dataset with Minari's own download (into its own root), unless the
    source is already local: a folder, a file, or an id found locally."""
    if Path(source).expanduser().exists():
        return
    try:
        _resolve(source)  # an id found where a run would look for it
        return
    except UserError:
        pass
    import minari

    try:
        minari.download_dataset(source)
    except Exception as e:  # no network, an unknown id, a server error: Minari raises many types
        raise UserError(f"could not download Minari dataset {source!r} ({exception_line(e)})") from None


def dataset_fingerprint(source: str) -> str:
    """The recorded checksum of a dataset (cheap: read from provenance), for run ids."""
    if source.endswith(".npz"):
        if not Path(source).is_file():
            raise UserError(f"dataset file {source!r} does not exist")
        return hashlib.sha256(Path(source).read_bytes()).hexdigest()
    folder = _resolve(source)
    provenance = read_provenance(folder, source)
    return provenance["sha256"] if "sha256" in provenance else checksum(folder / "data")


def read_provenance(folder: Path, source: str) -> dict:
    """A dataset's provenance.json ({"source": source} when it has none); malformed: one line."""
    path = folder / "provenance.json"
    if not path.exists():
        return {"source": source}
    try:
        provenance = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise UserError(f"{path}: unreadable provenance ({type(e).__name__}); expected the JSON object "
                        "`bench data` writes (remove the file to use the dataset without it)") from None
    if not isinstance(provenance, dict) or not isinstance(provenance.get("sha256", ""), str):
        raise UserError(f"{path}: expected a JSON object with a string sha256")
    return provenance


def load_demonstrations(source: str) -> Demonstrations:
    """Load clean demonstrations from a Minari id, a Minari folder or an .npz export."""
    if source.endswith(".npz"):
        if not Path(source).is_file():
            raise UserError(f"dataset file {source!r} does not exist")
        return from_npz(Path(source))
    folder = _resolve(source)
    provenance = read_provenance(folder, source)
    if "sha256" in provenance and checksum(folder / "data") != provenance["sha256"]:
        raise UserError(f"dataset {source!r} at {folder} fails its checksum: the data was modified "
                        "or truncated; rebuild it with `bench data`")
    from minari.dataset.minari_dataset import MinariDataset

    try:
        dataset = MinariDataset(folder / "data")
        episodes = tuple(
            Episode(np.asarray(ep.observations, dtype=np.float64), np.asarray(ep.actions, dtype=np.float64),
                    np.asarray(ep.rewards, dtype=np.float64), bool(ep.terminations[-1]),
                    bool(ep.truncations[-1]))
            for ep in dataset.iterate_episodes())
    except Exception as e:  # h5py/minari raise many types for a damaged file
        raise UserError(f"dataset {source!r} at {folder} is unreadable ({exception_line(e)})") from None
    if not episodes:
        raise UserError(f"dataset {source!r} at {folder} holds no episodes")
    provenance.setdefault("source", source)
    provenance.setdefault("env", _env_of(dataset))
    return Demonstrations(episodes, provenance)


def _env_of(dataset) -> str | None:
    """The registry name of a Minari dataset's env, when it is one of ours."""
    from datasets.tasks import tasks

    spec = dataset.spec.env_spec
    gym_id = spec.id if spec is not None else None
    base = gym_id.rsplit("-v", 1)[0] if gym_id else None
    for task in tasks().values():
        if task.gym_id.rsplit("-v", 1)[0] == base:
            return task.name
    return None
