"""Untrusted input: every class of bad input exits 2 with one line naming the problem, and leaves
the dataset store and the output path exactly as they were. Then user datasets end to end."""
import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from benchmark.cli import main
from benchmark.store import publish_run
from datasets.store import load_demonstrations, write_minari
from tests.conftest import bench_in_process


def tree(*roots: Path) -> dict[str, str]:
    """Every file under the roots with a digest of its bytes (missing roots: nothing)."""
    out = {}
    for root in roots:
        for f in sorted(p for p in Path(root).rglob("*") if p.is_file()) if Path(root).exists() else []:
            out[str(f)] = hashlib.sha256(f.read_bytes()).hexdigest()
    return out


@pytest.fixture
def bench(tiny_root, use_root):
    """Run `bench ARGS` in this process against the tiny data root: (exit code, stderr lines)."""
    use_root(tiny_root)

    def call(*args: str) -> tuple[int, list[str]]:
        proc = bench_in_process(*args)
        return proc.returncode, proc.stderr.strip().splitlines()
    return call


@pytest.fixture
def refused(bench, tiny_root, tmp_path):
    """Assert `bench ARGS` is refused: exit 2, one line with `fragment`, store and tmp untouched."""
    def check(fragment: str, *args: str) -> None:
        before = tree(tiny_root, tmp_path)
        code, err = bench(*args)
        assert code == 2 and len(err) == 1 and fragment in err[0], (code, err)
        assert tree(tiny_root, tmp_path) == before
    return check


def _npz(tiny_root, use_root, path: Path, **changes) -> Path:
    """The tiny root's clean demonstrations as an npz, with some arrays replaced."""
    use_root(tiny_root)
    arrays = load_demonstrations("bench/hopper/expert-v0").transitions()
    arrays.update(changes)
    np.savez(path, **arrays)
    return path


RUN = ["run", "--algo", "bc", "--env", "hopper", "--noise", "none", "--seeds", "1", "--preset", "smoke",
       "--workers", "1"]


# --- silent wrong data -------------------------------------------------------------------------
@pytest.mark.parametrize("change, fragment", [
    (lambda a: {"observations": a["observations"][:, :8], "next_observations": a["next_observations"][:, :8]},
     "observations have 8 dimensions; Hopper-v5 has 11"),
    (lambda a: {"observations": np.where(np.arange(len(a["observations"]))[:, None] == 5, np.nan, a["observations"])},
     "observations holds NaN or inf (first at index (5, 0))"),
    (lambda a: {"rewards": np.full(len(a["rewards"]), np.inf)}, "rewards holds NaN or inf"),
    (lambda a: {"actions": a["actions"].astype(str)}, "actions has dtype <U"),
])
def test_a_wrong_npz_is_refused_by_data_and_run(tiny_root, use_root, refused, tmp_path, change, fragment):
    use_root(tiny_root)
    arrays = load_demonstrations("bench/hopper/expert-v0").transitions()
    path = _npz(tiny_root, use_root, tmp_path / "user.npz", **change(arrays))
    refused(fragment, "data", "--env", "hopper", "--source", path, "--format", "npz", "--out", tmp_path / "x.npz")
    refused(fragment, *RUN, "--dataset", path, "--out", tmp_path / "store")


def test_a_minari_dataset_with_nan_observations_is_refused(tiny_root, use_root, refused, tmp_path):
    use_root(tiny_root)
    demos = load_demonstrations("bench/hopper/expert-v0").take(2)
    states = [s.copy() for s in demos.states()]
    states[1][3, 2] = np.nan
    folder = write_minari(demos.with_states(states), "user/hopper/nan-v0", root=tmp_path / "minari")
    refused("episode 1: observations holds NaN or inf (first at index (3, 2))", *RUN, "--dataset", folder,
            "--out", tmp_path / "store")


def test_derived_datasets_are_keyed_by_their_source(bench, tiny_root, use_root, tmp_path):
    use_root(tiny_root)
    three = tmp_path / "three.npz"
    load_demonstrations("bench/hopper/expert-v0").take(3).save_npz(three)
    code, _ = bench("data", "--env", "hopper", "--noise", "shuffle", "--episodes", "2")
    shipped = main(["data", "--env", "hopper", "--noise", "shuffle", "--episodes", "2"])
    assert code == 0 and shipped == 0
    code, _ = bench("data", "--env", "hopper", "--noise", "shuffle", "--episodes", "2", "--source", three)
    derived = sorted(p.name for p in (tiny_root / "derived" / "bench" / "hopper").iterdir())
    assert code == 0 and len([d for d in derived if d.startswith("shuffle-seed0-ep2")]) == 2, derived


# --- the store cannot be damaged from the command line -----------------------------------------
def test_outputs_inside_the_dataset_store_are_refused(refused, tiny_root):
    refused("is inside the dataset store", "data", "--env", "hopper", "--format", "npz",
            "--out", tiny_root / "minari" / "x.npz")
    refused("is inside the dataset store", *RUN, "--out", tiny_root / "results")
    refused("is inside the dataset store", "report", "--in", Path(__file__).parent / "fixtures" / "results-mini",
            "--out", tiny_root / "report", "--no-state-tsne")


def test_a_corrupted_dataset_stops_run_before_anything_is_created(bench, tiny_root, use_root, tmp_path):
    root = tmp_path / "root"
    shutil.copytree(tiny_root, root)
    data = next((root / "minari" / "bench" / "hopper" / "expert-v0" / "data").glob("*.hdf5"))
    data.write_bytes(data.read_bytes()[:-100])  # truncated
    use_root(root)
    before = tree(root)
    code, err = bench(*RUN, "--out", tmp_path / "store")
    use_root(root)  # `bench` pointed at the tiny root again
    assert code == 2 and len(err) == 1 and "fails its checksum" in err[0], err
    assert not (tmp_path / "store").exists() and tree(root) == before


# --- non-finite parameters, noise syntax, huge grids -------------------------------------------
@pytest.mark.parametrize("noise", ["gaussian:sigma=nan", "gaussian:sigma=inf", "gaussian:mu=-inf"])
def test_non_finite_noise_parameters_are_refused(refused, tmp_path, noise):
    refused("must be a finite number", "data", "--env", "hopper", "--noise", noise)
    refused("must be a finite number", *RUN[:6], noise, "--seeds", "1", "--out", tmp_path / "s")


def test_the_readmes_noise_syntax_works_in_run(tiny_root, use_root, capsys, tmp_path):
    use_root(tiny_root)
    code = main([*RUN[:6], "gaussian:sigma=0.5,mu=0,shuffle", "--seeds", "1", "--preset", "smoke",
                 "--dry-run", "--out", str(tmp_path / "s")])
    out, err = capsys.readouterr()
    assert code == 0 and "bench run --dry-run: 2 runs," in out  # two noises: the Gaussian and shuffle
    # at most the price note
    assert all(line.startswith("note: this machine") for line in err.strip().splitlines()), err


def test_huge_seed_counts_are_refused_at_once(refused, tmp_path):
    refused("--seeds must be between 1 and 1000", *RUN[:8], "100000000", "--dry-run", "--out", tmp_path / "s")


# --- one line instead of a traceback ------------------------------------------------------------
def test_malformed_provenance_is_one_line(bench, tiny_root, use_root, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(tiny_root / "minari" / "bench" / "hopper" / "expert-v0", copy)
    (copy / "provenance.json").write_text("{not json")
    before = tree(tiny_root, copy)
    code, err = bench("data", "--env", "hopper", "--source", copy, "--format", "npz", "--out", tmp_path / "x.npz")
    assert code == 2 and len(err) == 1 and "provenance.json: unreadable provenance" in err[0], err
    assert tree(tiny_root, copy) == before and not (tmp_path / "x.npz").exists()


@pytest.mark.parametrize("make, fragment", [
    (lambda a, p: np.save(p.with_suffix(".npy"), a["observations"]) or p.with_suffix(".npy").rename(p),
     "holds one array, not the arrays of an npz archive"),
    (lambda a, p: np.savez(p, **{k: v[:0] for k, v in a.items()}), "observations has no rows"),
    (lambda a, p: np.savez(p, **{**a, "rewards": a["rewards"][:-3]}), "rewards has"),
    (lambda a, p: np.savez(p, **{**a, "episode_ids": a["episode_ids"] + 0.5}), "episode_ids has dtype float64"),
    (lambda a, p: np.savez(p, **{**a, "observations": a["observations"][:, 0]}), "observations has shape"),
    (lambda a, p: np.savez(p, **{**a, "episode_ids": a["episode_ids"][::-1].copy()}), "next_observations row"),
    (lambda a, p: np.savez(p, **{**a, "episode_ids": np.arange(len(a["episode_ids"])) % 2}), "not contiguous"),
])
def test_malformed_npz_files_are_one_line(tiny_root, use_root, refused, tmp_path, make, fragment):
    use_root(tiny_root)
    arrays = load_demonstrations("bench/hopper/expert-v0").transitions()
    path = tmp_path / "bad.npz"
    make(arrays, path)
    refused(fragment, "data", "--env", "hopper", "--source", path, "--format", "npz", "--out", tmp_path / "x.npz")


def test_bad_numbers_and_paths_are_one_line(refused, tmp_path):
    refused("--seed must be >= 0, got -1", "data", "--env", "hopper", "--seed", "-1")
    refused("--seed must be >= 0, got -1", "expert", "--env", "hopper", "--seed", "-1")
    refused("is a folder; give a file name", "data", "--env", "hopper", "--format", "npz", "--out", tmp_path)
    assert not list(tmp_path.glob(".*tmp*"))  # no temp file left behind
    refused("is not a writable folder", "data", "--env", "hopper", "--format", "npz", "--out", "/proc/x.npz")
    refused("is not writable", *RUN, "--out", "/proc/bench-results")
    refused("the file system allows 255", *RUN, "--out", tmp_path / ("x" * 300))
    refused("keep it under 200", "data", "--env", "hopper", "--format", "npz", "--out", tmp_path / ("y" * 300))


def test_a_malformed_runs_csv_is_one_line(refused, tmp_path):
    folder = tmp_path / "results"
    shutil.copytree(Path(__file__).parent / "fixtures" / "results-mini", folder)
    (folder / "runs.csv").write_text('run_id,algo\n"unterminated\n')
    refused("unreadable runs.csv (ParserError)", "report", "--in", folder, "--no-state-tsne")
    (folder / "runs.csv").write_text("run_id,algo\nabc,gail\n")
    refused("runs.csv lacks the columns env, noise, seed", "report", "--in", folder, "--no-state-tsne")
    (folder / "runs.csv").write_bytes(b"\xff\xfe\x00garbage")
    refused("runs.csv", "report", "--in", folder, "--no-state-tsne")


# --- tampered or half-trusted results -------------------------------------------------------------
def test_a_non_finite_result_is_never_ok(bench, tmp_path):
    out, two_seeds = tmp_path / "store", [*RUN[:8], "2", *RUN[9:]]
    code, err = bench(*two_seeds, "--out", out)
    assert code == 0, err
    result_file = sorted((out / "runs").glob("*/result.json"))[0]
    result = json.loads(result_file.read_text())
    result_file.write_text(json.dumps({**result, "return_mean": float("inf")}))
    code, err = bench(*two_seeds, "--out", out)
    assert code == 0 and any("1 already finished" in line and "1 to run" in line for line in err), err
    assert np.isfinite(json.loads(result_file.read_text())["return_mean"])  # rerun, replaced

    result_file.write_text(json.dumps({**result, "return_mean": float("inf")}))
    runs = pd.read_csv(out / "runs.csv")
    runs.loc[runs.run_id == result_file.parent.name, "return_mean"] = np.inf
    runs.to_csv(out / "runs.csv", index=False)
    code, _ = bench("report", "--in", out, "--no-state-tsne")
    table = (out / "report" / "table1.md").read_text()
    assert code == 0 and "inf" not in table and "1 failed runs excluded" in table


def test_two_publishers_of_one_run_one_wins(tmp_path):
    final = tmp_path / "runs" / "abc"
    first, second = tmp_path / "a", tmp_path / "b"
    for folder, value in ((first, 1.0), (second, 2.0)):
        folder.mkdir()
        (folder / "result.json").write_text(json.dumps({"status": "ok", "return_mean": value}))
    assert publish_run(first, final, {"return_mean": 1.0}) == {"return_mean": 1.0}
    (final / "keep").write_text("")  # a published run folder is never empty
    final_copy = tree(final)
    import benchmark.store as store

    def racing(tmp_dir, final_dir):  # the other process renamed first: ours fails
        raise OSError(39, "Directory not empty")
    original, store.publish_dir = store.publish_dir, racing
    try:
        assert publish_run(second, final, {"return_mean": 2.0})["return_mean"] == 1.0
    finally:
        store.publish_dir = original
    assert not second.exists() and tree(final) == final_copy


# --- user datasets end to end ------------------------------------------------------------------
def test_user_datasets_run_and_match_the_shipped_data(tiny_root, use_root, tmp_path):
    use_root(tiny_root)
    npz = tmp_path / "mine.npz"
    load_demonstrations("bench/hopper/expert-v0").save_npz(npz)
    minari_copy = tmp_path / "mine-minari"
    shutil.copytree(tiny_root / "minari" / "bench" / "hopper" / "expert-v0", minari_copy)
    returns = {}
    for name, extra in (("shipped", []), ("npz", ["--dataset", str(npz)]), ("minari", ["--dataset", str(minari_copy)]),
                        ("hdf5", ["--dataset", str(next((minari_copy / "data").glob("*.hdf5")))])):
        out = tmp_path / name
        bench_in_process(*RUN, "--out", str(out), *extra, data_root=tiny_root, check=True)
        config = json.loads(next((out / "runs").glob("*/config.json")).read_text())["spec"]
        returns[name] = json.loads(next((out / "runs").glob("*/result.json")).read_text())["return_mean"]
        if extra:
            assert config["dataset"] == extra[1]
    assert len(set(returns.values())) == 1, returns  # same data, same result, whatever the format
    # already-noisy data: no operator, scored against the dataset's own expert return
    out = tmp_path / "recorded"
    bench_in_process(*RUN[:6], "recorded", "--seeds", "1", "--preset", "smoke", "--workers", "1", "--out", str(out),
                     "--dataset", str(npz), data_root=tiny_root, check=True)
    result = json.loads(next((out / "runs").glob("*/result.json")).read_text())
    demo_mean = float(np.mean([ep.true_return for ep in load_demonstrations(str(npz)).episodes]))
    assert result["expert_reference"] == "dataset" and result["expert_reference_return"] == pytest.approx(demo_mean)
    assert result["return_mean"] == returns["shipped"]  # the same data as clean, scored otherwise


def test_a_remote_minari_id_is_fetched_only_when_asked(bench, tiny_root, use_root, tmp_path, monkeypatch):
    """Offline: Minari's download is replaced by a copy of a local dataset into Minari's root."""
    import minari

    user_root = tmp_path / "minari-root"
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(user_root))
    fetched = []

    def fake_download(dataset_id, force_download=False):
        fetched.append(dataset_id)
        shutil.copytree(tiny_root / "minari" / "bench" / "hopper" / "expert-v0", user_root / dataset_id)
    monkeypatch.setattr(minari, "download_dataset", fake_download)
    args = ["data", "--env", "hopper", "--source", "mujoco/hopper/remote-v0", "--format", "npz"]
    code, err = bench(*args, "--out", tmp_path / "x.npz")
    assert code == 2 and "--download fetches a remote Minari dataset" in err[0] and not fetched
    code, err = bench(*args, "--out", tmp_path / "x.npz", "--download")
    assert code == 0 and fetched == ["mujoco/hopper/remote-v0"] and (tmp_path / "x.npz").exists(), err
    code, err = bench(*RUN, "--dataset", "mujoco/hopper/remote-v0", "--download", "--out", tmp_path / "s")
    assert code == 0 and fetched == ["mujoco/hopper/remote-v0"], err  # already local: not fetched again

    def offline(dataset_id, force_download=False):
        raise ConnectionError("no network")
    monkeypatch.setattr(minari, "download_dataset", offline)
    code, err = bench(*args, "--out", tmp_path / "y.npz", "--download", "--source", "mujoco/ant/other-v0")
    assert code == 2 and err == ["bench: error: could not download Minari dataset 'mujoco/ant/other-v0' "
                                 "(ConnectionError: no network)"]
