"""`bench report` on a small committed results folder, made by `bench run --preset smoke` (remade in
session 30 when its runs had gone stale: `bench run --algo dida,gail,bc,dida-no-das --env hopper --noise
none,shuffle,gaussian:sigma=0.5,gaussian:sigma=1 --seeds 2 --preset smoke --out DIR`, then DIR without
tb/, log.txt and policy files; the figures asserted below are that store's)."""
import hashlib
import json
import shutil
from pathlib import Path

import pandas as pd

from benchmark.report.figures import state_tsne
from tests.conftest import assert_user_error, bench_in_process, run_bench

FIXTURE = Path(__file__).parent / "fixtures" / "results-mini"


def _digest(folder: Path) -> str:
    h = hashlib.sha256()
    for f in sorted(p for p in folder.rglob("*") if p.is_file()):
        h.update(str(f.relative_to(folder)).encode() + f.read_bytes())
    return h.hexdigest()


def test_report_from_the_fixture(tmp_path):
    before = _digest(FIXTURE)
    out = tmp_path / "report"
    proc = bench_in_process("report", "--in", str(FIXTURE), "--out", str(out), "--no-state-tsne", check=True)
    printed = {Path(line) for line in proc.stdout.split()}
    for name in ("table1.md", "table1.tex", "table1.csv", "stats.md", "README.md"):
        assert out / name in printed and (out / name).stat().st_size > 0
    for fig in ("learning_curves", "p_acc", "embeddings_tsne", "das_confusion", "ablations", "gail_gaussian_scale"):
        for ext in ("png", "pdf"):
            assert (out / "figures" / f"{fig}.{ext}") in printed, fig
    assert _digest(FIXTURE) == before  # a pure function of the store
    md = (out / "table1.md").read_text()
    assert "| dida | gail | bc | dida-no-das |" in md  # the paper's order, then the rest
    assert "Coverage of the paper's Table 1: 6 of 72 cells (dida 2 of 12, gwil 0 of 12, sail 0 of 12, " \
           "tpil 0 of 12, gail 2 of 12, bc 2 of 12). By preset, each method's defaults only: `smoke` 6 of 72 " \
           "cells (dida 2 of 12, gwil 0 of 12, sail 0 of 12, tpil 0 of 12, gail 2 of 12, bc 2 of 12)." in md
    machine = "AMD EPYC, 2 cores, Linux, torch 2.13.0+cpu, 1 thread"  # the fixture's
    costs = (out / "costs.md").read_text().splitlines()
    assert f"| bc | hopper | {machine} | 8 | 12 | 1k updates | wall |" in costs  # offline: per update
    assert f"| gail | hopper | {machine} | 8 | 184 | 100k env steps | wall |" in costs  # made before cpu_s
    table = pd.read_csv(out / "table1.csv")
    assert set(table.seeds) == {2}
    page = (out / "index.html").read_text()  # one self-contained page: nothing fetched, no scripts
    assert "<script" not in page and 'src="http' not in page and "href=\"http" not in page
    assert page.count('src="data:image/png;base64,') == len(list((out / "figures").glob("*.png")))
    assert "<h2>Table 1: final return" in page and "<th>dida-no-das</th>" in page
    assert "<h2>Runs (32)</h2>" in page and page.count(">config</a>") == 32 and page.count(">curve</a>") == 32
    _every_link_resolves(out / "index.html")
    stats_md = (out / "stats.md").read_text()
    assert "P(dida > X)" in stats_md and "| gail | 4 |" in stats_md
    again = tmp_path / "again"  # the same store gives the same report, byte for byte (no dates in the PDFs)
    bench_in_process("report", "--in", str(FIXTURE), "--out", str(again), "--no-state-tsne", check=True)
    assert _digest(again) == _digest(out)
    assert (out / "sources.txt").read_text() == "tests/fixtures/results-mini\n"  # project-relative
    rebuilt = tmp_path / "rebuilt"  # from its sources.txt alone, `--rebuild` remakes the whole report
    rebuilt.mkdir()
    shutil.copy(out / "sources.txt", rebuilt)
    bench_in_process("report", "--rebuild", str(rebuilt), "--no-state-tsne", check=True)
    assert _digest(rebuilt) == _digest(out)


def _every_link_resolves(page_path: Path) -> None:
    """Every file a page links to exists, every #anchor names an id on the page, every image is embedded."""
    from html.parser import HTMLParser

    class Links(HTMLParser):
        hrefs, ids, images = [], set(), []

        def handle_starttag(self, tag, attrs):
            attrs = dict(attrs)
            if "id" in attrs:
                self.ids.add(attrs["id"])
            if tag == "a":
                self.hrefs.append(attrs["href"])
            if tag == "img":
                self.images.append(attrs["src"])

    links = Links()
    links.feed(page_path.read_text())
    assert links.hrefs and links.images
    for href in links.hrefs:
        if href.startswith("#"):
            assert href[1:] in links.ids, href
        else:
            assert (page_path.parent / href).exists(), href
    assert all(src.startswith("data:image/png;base64,") for src in links.images)
    cell_links = [h for h in links.hrefs if h.startswith("#runs-")]
    assert len(cell_links) >= 16  # every filled Table 1 cell links to its runs


def test_partial_and_combined_folders(tmp_path):
    partial = tmp_path / "partial"
    shutil.copytree(FIXTURE, partial)
    runs = pd.read_csv(partial / "runs.csv")
    runs[~((runs.algo == "gail") & (runs.noise == "shuffle"))].to_csv(partial / "runs.csv", index=False)
    out = tmp_path / "combined"
    bench_in_process("report", "--in", str(partial), "--in", str(FIXTURE), "--out", str(out), "--no-state-tsne",
                     check=True)
    table = pd.read_csv(out / "table1.csv")
    assert len(table) == 16 and set(table.seeds) == {2}  # duplicates across folders counted once
    out2 = tmp_path / "partial-only"
    bench_in_process("report", "--in", str(partial), "--out", str(out2), "--no-state-tsne", check=True)
    md = (out2 / "table1.md").read_text()
    assert "5 of 72 cells" in md and "gail 1 of 12" in md
    assert "| shuffle | " in md and "| — |" in md


def _edit_spec(folder: Path, algo: str, noise: str, seed: int, edit) -> str:
    """Change one run's recorded spec (as if it had been made with other settings); its run id."""
    runs = pd.read_csv(folder / "runs.csv")
    run_id = runs[(runs.algo == algo) & (runs.noise == noise) & (runs.seed == seed)].run_id.item()
    path = folder / "runs" / run_id / "config.json"
    config = json.loads(path.read_text())
    edit(config["spec"])
    path.write_text(json.dumps(config))
    return run_id


def test_runs_with_different_settings_are_never_pooled(tmp_path):
    mixed = tmp_path / "mixed"
    shutil.copytree(FIXTURE, mixed)
    changed = _edit_spec(mixed, "gail", "shuffle", 1, lambda spec: spec["config"]["ppo"].update(n_epochs=5))
    bench_in_process("report", "--in", str(mixed), "--no-state-tsne", check=True)
    md = (mixed / "report" / "table1.md").read_text()
    assert "| hopper | shuffle | 145.9 ± 11.0 | configs differ ‡ |" in md  # refused, not averaged
    refused = md.split("## Cells refused")[1]
    assert "hopper / shuffle / gail" in refused and changed in refused
    table = pd.read_csv(mixed / "report" / "table1.csv")
    assert not ((table.algo == "gail") & (table.noise == "shuffle")).any()

    _edit_spec(mixed, "gail", "shuffle", 1, lambda spec: spec.update(label="short"))
    bench_in_process("report", "--in", str(mixed), "--no-state-tsne", check=True)
    table = pd.read_csv(mixed / "report" / "table1.csv").set_index(["noise", "algo"])
    assert table.loc[("shuffle", "gail"), "seeds"] == 1 and table.loc[("shuffle", "gail[short]"), "seeds"] == 1
    assert "Cells refused" not in (mixed / "report" / "table1.md").read_text()


def test_the_report_names_the_machines_that_made_its_runs(tmp_path):
    """The same spec on another CPU can give another run, so the report says which machines made its
    runs (from config.json; runs from before it was recorded counted apart) and which cells pool
    runs of more than one."""
    store = tmp_path / "machines"
    shutil.copytree(FIXTURE, store)
    runs = pd.read_csv(store / "runs.csv")
    made_on = set()
    for algo, seed, cpu in (("gail", 0, "CPU A"), ("gail", 1, "CPU B"), ("bc", 0, None)):
        run_id = runs[(runs.algo == algo) & (runs.noise == "shuffle") & (runs.seed == seed)].run_id.item()
        path = store / "runs" / run_id / "config.json"
        config = json.loads(path.read_text())
        made_on.add(config.pop("machine"))
        path.write_text(json.dumps(config if cpu is None else {**config, "machine": cpu}))  # None: from before
    (fixture_machine,) = made_on  # the fixture was made on one machine
    bench_in_process("report", "--in", str(store), "--no-state-tsne", check=True)
    readme = (store / "report" / "README.md").read_text()
    assert f"Runs made on: {fixture_machine} (29); CPU A (1); CPU B (1); " \
           "not recorded (made before config.json named the machine) (1). " \
           "Cells with runs from more than one machine: gail hopper/shuffle." in readme, readme  # unrecorded is no machine


def test_missing_data_is_skipped_with_a_note(tmp_path):
    only_bc = tmp_path / "bc"
    shutil.copytree(FIXTURE, only_bc)
    runs = pd.read_csv(only_bc / "runs.csv")
    runs[runs.algo == "bc"].to_csv(only_bc / "runs.csv", index=False)
    proc = bench_in_process("report", "--in", str(only_bc), "--no-state-tsne", check=True)
    assert "skipped p_acc curve" in proc.stderr and "skipped ablation bars" in proc.stderr
    assert not (only_bc / "report" / "figures" / "p_acc.png").exists()


def test_a_truncated_or_edited_metrics_file_does_not_stop_the_report(tmp_path):
    """A results folder is user input: a run whose metrics.csv was cut off (header only) or edited
    into text drops out of the learning curves with a note naming the file; the others are drawn."""
    from benchmark.report import figures
    from benchmark.report.load import load_results, read_metrics

    folder = tmp_path / "results"
    shutil.copytree(FIXTURE, folder)
    online = [p for p in sorted((folder / "runs").glob("*/metrics.csv")) if pd.read_csv(p).env_steps.max() > 0]
    cut, edited = online[:2]
    cut.write_text(cut.read_text().splitlines()[0] + "\n")
    header, row = edited.read_text().splitlines()[:2]
    edited.write_text("\n".join([header, row, "abc" + row[row.index(","):]]) + "\n")  # a row edited into text
    assert read_metrics(cut) is None and len(read_metrics(edited)) == 1  # the text row dropped, the other kept
    results = load_results([folder])
    paths, note = figures.learning_curves(results, tmp_path / "figures")
    assert {p.name for p in paths} == {"learning_curves.png", "learning_curves.pdf"}
    assert note == f"1 run(s) in the learning curves, their metrics.csv missing or unreadable (first: {cut})"
    curves = results.curves()
    assert curves.groupby(["algo", "env", "noise", "seed"]).ngroups == len(results.runs) - 1  # all but the cut one


def test_an_unreadable_embedding_snapshot_is_left_out_with_a_note(tmp_path):
    """Snapshots are read without pickle; a corrupt one (or one holding objects) is named and skipped."""
    import numpy as np

    from benchmark.report import figures
    from benchmark.report.load import load_results

    folder = tmp_path / "results"
    shutil.copytree(FIXTURE, folder)
    results = load_results([folder])
    first = sorted(results.snapshot_files().items())[0][1][0]
    first.write_bytes(b"not a zip")
    pickled = sorted(results.snapshot_files().items())[1][1][0]
    np.savez(pickled, **{k: np.array([object()]) for k in figures.SNAPSHOT_ARRAYS})
    assert figures.read_snapshot(first) is None and figures.read_snapshot(pickled) is None
    paths, note = figures.dida_embeddings(results, tmp_path / "figures")
    assert {p.name for p in paths} == {"embeddings_tsne.png", "embeddings_tsne.pdf", "das_confusion.png",
                                       "das_confusion.pdf"}  # from the next run with readable snapshots
    assert note == f"2 unreadable embedding snapshot(s) in the t-SNE and DAS figures (first: {min(first, pickled)})"


def test_report_bad_input(tmp_path):
    assert_user_error(run_bench("report", "--in", str(tmp_path / "nope")), "not a results folder")
    assert_user_error(bench_in_process("report", "--in", str(FIXTURE), "--in", str(FIXTURE)), "need --out")
    assert_user_error(bench_in_process("report", "--rebuild", str(tmp_path)), "has no sources.txt")
    assert_user_error(bench_in_process("report", "--rebuild", str(tmp_path), "--in", str(FIXTURE)),
                      "leave out --in and --out")
    (tmp_path / "sources.txt").write_text("\n")
    assert_user_error(bench_in_process("report", "--rebuild", str(tmp_path)), "lists no results folders")
    (tmp_path / "sources.txt").write_text("results/no-such-store\n")
    assert_user_error(bench_in_process("report", "--rebuild", str(tmp_path)), "not a results folder")


def test_state_tsne_figures(tmp_path):
    paths, note = state_tsne(["hopper"], tmp_path, per_class=40)
    assert note is None
    assert {p.name for p in paths} == {"states_tsne_full_hopper.png", "states_tsne_full_hopper.pdf",
                                       "states_tsne_simplified_hopper.png", "states_tsne_simplified_hopper.pdf"}


def test_a_committed_report_links_no_git_ignored_logs(tmp_path):
    from benchmark.report.html import committed
    assert committed(Path(__file__).parent.parent / "results" / "report")  # tracked: logs are ignored there
    assert not committed(tmp_path)  # outside the repository: a local report links everything


def test_coverage_by_preset_counts_each_methods_defaults_at_that_preset():
    """A campaign at one budget sees its own progress: a labelled variant fills no cell, and a cell
    filled at `quick` does not count at `paper`; `paper` comes first."""
    from benchmark.report.tables import defaults_coverage_by_preset

    table = pd.DataFrame([("hopper", "none", "dida", "paper", ""), ("hopper", "shuffle", "dida", "quick", ""),
                          ("hopper", "none", "gail", "quick", ""), ("hopper", "shuffle", "gail", "paper", "short"),
                          ("hopper", "gaussian:sigma=0.5", "gail", "paper", "")],  # not a Table 1 cell
                         columns=["env", "noise", "algo", "preset", "label"])
    assert defaults_coverage_by_preset(table) == (
        "`paper` 1 of 72 cells (dida 1 of 12, gwil 0 of 12, sail 0 of 12, tpil 0 of 12, gail 0 of 12, bc 0 of 12); "
        "`quick` 2 of 72 cells (dida 1 of 12, gwil 0 of 12, sail 0 of 12, tpil 0 of 12, gail 1 of 12, bc 0 of 12)")
