"""Report figures (PNG and PDF), each a function of the loaded results. A figure whose data the
results lack is skipped with a note, never drawn from anything else."""
from __future__ import annotations

import zipfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from benchmark.report.load import Results  # noqa: E402
from benchmark.report.tables import base_method, method_order, row_order  # noqa: E402
from datasets.tasks import tasks  # noqa: E402

plt.rcParams.update({"font.size": 8, "axes.titlesize": 8, "axes.labelsize": 8, "legend.fontsize": 7,
                     "xtick.labelsize": 7, "ytick.labelsize": 7, "figure.dpi": 150})
COLUMN_WIDTH = 3.4  # inches: one column of a two-column paper


def save(fig, out: Path, name: str) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{name}.png", out / f"{name}.pdf"]
    if not fig.legends:  # a figure-level legend was placed after its own tight_layout
        fig.tight_layout()
    for p in paths:  # no creation date in the PDFs: the same results give the same report, byte for byte
        fig.savefig(p, bbox_inches="tight", metadata={"CreationDate": None} if p.suffix == ".pdf" else None)
    plt.close(fig)
    return paths


def _grid(n: int, width: float = COLUMN_WIDTH, cols: int = 3, height: float = 1.6):
    cols = min(cols, n)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols / 1.6, height * rows + 0.4), squeeze=False)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    return fig, axes.ravel()


def performance_profiles(results: Results, out: Path) -> tuple[list[Path], str | None]:
    """Agarwal et al. (2021): per method, the fraction of runs above each normalised score, over the
    tasks it was run on, with a 95% stratified bootstrap band; the standing level marked per env."""
    from benchmark.report.load import task_scores
    from benchmark.report.stats import performance_profile

    runs = results.runs.dropna(subset=["normalized_return"])
    if runs.empty:
        return [], "performance profiles: no normalised scores"
    scores = runs.normalized_return
    thresholds = np.linspace(min(0.0, scores.min()), max(1.0, scores.max()), 101)
    fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.4))
    for i, algo in enumerate(method_order(runs.algo)):
        per_task = task_scores(runs, algo)
        profile, low, high = performance_profile(per_task, thresholds)
        ax.plot(thresholds, profile, color=f"C{i}", lw=1, label=f"{algo} ({len(per_task)} tasks)")
        ax.fill_between(thresholds, low, high, color=f"C{i}", alpha=0.2, lw=0)
    for env in sorted(set(runs.env)):
        task = tasks()[env]
        standing = task.normalize(task.standing_return) if task.standing_return is not None else None
        if standing is not None:
            ax.axvline(standing, color="grey", ls="-.", lw=0.8)
            ax.text(standing, 1.02, f"{env} standing", fontsize=6, color="grey", ha="center")
    ax.set_xlabel("normalised score τ")
    ax.set_ylabel("fraction of runs with score > τ")
    ax.set_ylim(0, 1.08)
    ax.legend(frameon=False, fontsize=6)
    return save(fig, out, "performance_profiles"), None


def learning_curves(results: Results, out: Path) -> tuple[list[Path], str | None]:
    curves = results.curves()
    online = curves[curves.env_steps > 0] if not curves.empty else curves
    if online.empty:
        return [], "learning curves: no online runs with a learning curve"
    cells = row_order(zip(online.env, online.noise))
    offline = results.runs[results.runs.env_steps == 0]  # BC: a final return, no curve
    fig, axes = _grid(len(cells))
    algos = method_order(results.runs.algo)
    colors = {a: f"C{i}" for i, a in enumerate(algos)}
    for ax, (env, noise) in zip(axes, cells):
        cell = online[(online.env == env) & (online.noise == noise)]
        for algo, runs in cell.groupby("algo"):
            # seeds share eval points (same budget and rollout size): average per point
            stats = runs.groupby("env_steps").return_mean.agg(["mean", "std", "count"]).reset_index()
            x = stats.env_steps / 1e3
            ax.plot(x, stats["mean"], color=colors[algo], label=f"{algo} (n={stats['count'].max()})", lw=1,
                    marker="o" if len(x) < 4 else None, ms=2)
            ax.fill_between(x, stats["mean"] - stats["std"].fillna(0), stats["mean"] + stats["std"].fillna(0),
                            color=colors[algo], alpha=0.2, lw=0)
        for algo, runs in offline[(offline.env == env) & (offline.noise == noise)].groupby("algo"):
            ax.axhline(runs.return_mean.mean(), color=colors[algo], ls=":", lw=1, label=f"{algo} (offline, final)")
        expert, standing = tasks()[env].expert_return, tasks()[env].standing_return
        if expert is not None:
            ax.axhline(expert, color="k", ls="--", lw=0.8, label="expert")
        if standing is not None:  # what a policy that only stands upright scores
            ax.axhline(standing, color="grey", ls="-.", lw=0.8, label="standing still")
        ax.set_title(f"{env}, {noise}")
        ax.set_xlabel("env steps (thousands)")
        ax.set_ylabel("return")
    handles = {}
    for ax in axes:
        for h, l in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(l, h)
    fig.suptitle("Learning curves: evaluation return on the clean env (mean ± std over seeds)")
    fig.tight_layout()
    fig.legend(handles.values(), handles.keys(), loc="upper center", ncol=4, frameon=False,
               bbox_to_anchor=(0.5, 0.0))
    unusable = results.runs_without_curve()
    note = (f"{len(unusable)} run(s) in the learning curves, their metrics.csv missing or unreadable "
            f"(first: {unusable[0]})" if unusable else None)  # printed as "skipped ..."
    return save(fig, out, "learning_curves"), note


def p_acc_curve(results: Results, out: Path) -> tuple[list[Path], str | None]:
    curves = results.curves()
    if curves.empty or "p_acc" not in curves:
        return [], "p_acc curve: no run logged p_acc (DIDA or TPIL)"
    curves = curves.dropna(subset=["p_acc"])
    fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.2))
    for i, ((algo, env, noise), runs) in enumerate(curves.groupby(["algo", "env", "noise"])):
        stats = runs.groupby("env_steps").p_acc.agg(["mean", "std"]).reset_index()
        ax.plot(stats.env_steps / 1e3, stats["mean"], lw=1, color=f"C{i % 10}", label=f"{algo}, {env}, {noise}")
    for level in (1 / 3, 2 / 3):
        ax.axhline(level, color="grey", ls=":", lw=0.8)
    ax.set_xlabel("env steps (thousands)")
    ax.set_ylabel("p_acc (noise disc. accuracy)")
    ax.set_ylim(0, 1.02)
    ax.set_title("Noise discriminator accuracy (dotted: 1/3 and 2/3)")
    ax.legend(loc="best", frameon=False)
    return save(fig, out, "p_acc"), None


def _tsne(x: np.ndarray, seed: int = 0) -> np.ndarray:
    from sklearn.manifold import TSNE

    perplexity = min(30.0, max(5.0, (len(x) - 1) / 4))
    # 500 iterations (sklearn's default is 1000): the layout is settled well before on these
    # few hundred to two thousand points, and the report stays quick
    return TSNE(n_components=2, perplexity=perplexity, init="pca", max_iter=500,
                random_state=seed).fit_transform(x)


SNAPSHOT_ARRAYS = ("z_imitator", "z_anchor", "z_expert", "p_das_sorted")


def read_snapshot(path: Path) -> dict[str, np.ndarray] | None:
    """One embedding snapshot's arrays (numbers only, never pickle), or None where the file is
    unreadable or lacks one of them: a results folder is user input."""
    try:
        with np.load(path) as d:
            arrays = {k: np.array(d[k]) for k in SNAPSHOT_ARRAYS}  # as stored (float32): the same t-SNE
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        return None
    return arrays if all(a.dtype.kind == "f" for a in arrays.values()) else None


def dida_embeddings(results: Results, out: Path) -> tuple[list[Path], str | None]:
    snaps = {key: [(f, read_snapshot(f)) for f in files] for key, files in results.snapshot_files().items()}
    if not snaps:
        return [], "embedding t-SNE and DAS figures: no run wrote embedding snapshots"
    unreadable = sorted(f for pairs in snaps.values() for f, d in pairs if d is None)
    note = (f"{len(unreadable)} unreadable embedding snapshot(s) in the t-SNE and DAS figures (first: "
            f"{unreadable[0]})" if unreadable else None)  # printed as "skipped ..."
    usable = {key: [(f, d) for f, d in pairs if d is not None] for key, pairs in snaps.items()}
    usable = {key: pairs for key, pairs in usable.items() if pairs}
    if not usable:
        return [], note
    paths = []
    key = sorted(usable)[0]  # one run: the first algorithm, env, noise, seed
    files = usable[key]
    fig, axes = plt.subplots(1, len(files), figsize=(1.5 * len(files) + 0.5, 1.9), squeeze=False)
    for ax, (f, d) in zip(axes[0], files):
        groups = [("imitator", d["z_imitator"]), ("anchor (noisy)", d["z_anchor"]), ("noisy expert", d["z_expert"])]
        xy = _tsne(np.concatenate([g for _, g in groups]))
        start = 0
        for i, (label, g) in enumerate(groups):
            ax.scatter(*xy[start:start + len(g)].T, s=2, color=f"C{i}", label=label)
            start += len(g)
        ax.set_title(f"round {int(f.stem.split('_')[1])}")
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(f"t-SNE of {key[0]} embeddings ({key[1]}, {key[2]}, seed {key[3]}) over training")
    fig.tight_layout()
    fig.legend(*axes[0][0].get_legend_handles_labels(), loc="upper center", bbox_to_anchor=(0.5, 0.0),
               ncol=3, frameon=False, markerscale=3)
    paths += save(fig, out, "embeddings_tsne")

    fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.2))
    for i, (f, d) in enumerate(files):
        p = d["p_das_sorted"]
        ax.plot(np.arange(len(p)) / len(p), p * len(p), lw=1, color=f"C{i}", label=f"round {int(f.stem.split('_')[1])}")
    ax.axhline(1.0, color="grey", ls=":", lw=0.8)
    ax.set_xlabel("imitator sample rank (fraction, most confused first)")
    ax.set_ylabel("N x P_das (1 = uniform)")
    ax.set_title(f"DAS confusion probabilities ({key[0]}, {key[1]}, {key[2]})")
    ax.legend(frameon=False)
    paths += save(fig, out, "das_confusion")
    return paths, note


def ablation_bars(results: Results, out: Path) -> tuple[list[Path], str | None]:
    """One panel per `ablation-*` suite (its algorithms, in the suite's order), where the results
    hold a variant of it: the suites are the one definition of which runs an ablation compares."""
    from algorithms import ALGORITHMS
    from benchmark.suites import suites

    runs = results.runs
    variants = {a for a in runs.algo if a in ALGORITHMS and ALGORITHMS[a].kind == "variant"}
    if not variants:
        return [], "ablation bars: no ablation variant in the results"
    groups = {name.removeprefix("ablation-"): suite.algos for name, suite in suites().items()
              if name.startswith("ablation-") and not isinstance(suite.algos, str)}
    panels = [(name, [a for a in algos if a in set(runs.algo)]) for name, algos in groups.items()]
    panels = [(n, a) for n, a in panels if len(a) > 1 and set(a) & variants]
    fig, axes = _grid(len(panels), cols=len(panels), height=2.0)
    for ax, (name, algos) in zip(axes, panels):
        sub = runs[runs.algo.isin(algos)]
        noises = [n for _, n in row_order(zip(sub.env, sub.noise))]
        noises = list(dict.fromkeys(noises))
        width = 0.8 / len(algos)
        for i, algo in enumerate(algos):
            stats = sub[sub.algo == algo].groupby("noise").normalized_return.agg(["mean", "std"]).reindex(noises)
            ax.bar(np.arange(len(noises)) + i * width, stats["mean"], width, yerr=stats["std"], label=algo,
                   color=f"C{i}", capsize=1.5, error_kw={"lw": 0.6})
        ax.set_xticks(np.arange(len(noises)) + 0.4 - width / 2, noises, rotation=30, ha="right")
        ax.set_ylabel("normalised score")
        ax.set_title(f"ablation: {name} (mean ± std over seeds, all envs)")
        ax.legend(frameon=False, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    return save(fig, out, "ablations"), None


def gaussian_scale(results: Results, out: Path) -> tuple[list[Path], str | None]:
    """Score against the Gaussian noise's sigma, per env and method, for every method run at two
    or more scales (GAIL for Prop. 4.1; DIDA beside it where the results hold it)."""
    from datasets.noise import parse_noise

    runs = results.runs
    gaussian = runs[np.array([parse_noise(n)[0] == "gaussian" for n in runs.noise], dtype=bool)]
    gaussian = gaussian.assign(sigma=gaussian.noise.map(lambda n: parse_noise(n)[1]["sigma"]))
    scales = gaussian.groupby("algo").sigma.nunique()
    gaussian = gaussian[gaussian.algo.isin(scales[scales >= 2].index)]
    if not (gaussian.algo.map(base_method) == "gail").any():  # 'gail' or 'gail@quick'
        return [], "GAIL against Gaussian scale: fewer than two Gaussian scales of GAIL in the results"
    fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.2))
    for i, ((env, algo), sub) in enumerate(gaussian.groupby(["env", "algo"])):
        stats = sub.groupby("sigma").normalized_return.agg(["mean", "std", "count"]).reset_index()
        ax.errorbar(stats.sigma, stats["mean"], yerr=stats["std"].fillna(0), marker="o", ms=3, lw=1,
                    capsize=2, color=f"C{i}", label=f"{env} {algo} (n={stats['count'].max()} seeds)")
    ax.set_xlabel("Gaussian noise sigma")
    ax.set_ylabel("normalised score")
    ax.set_title("Under Gaussian noise of growing scale (Prop. 4.1)")
    ax.legend(frameon=False)
    return save(fig, out, "gail_gaussian_scale"), None


def state_tsne(envs: list[str], out: Path, per_class: int = 300) -> tuple[list[Path], str | None]:
    """The paper's Figure 1 and its full appendix figure: states of the clean expert, a random
    policy and each noise type, from the shipped demonstrations (seed 0 operators)."""
    from datasets.anchor import random_anchor
    from datasets.errors import UserError
    from datasets.noise import PAPER_NOISES
    from datasets.prepare import noisy_demonstrations

    paths, skipped = [], []
    for env in envs:
        try:
            classes = {("expert (clean)" if n == "none" else n):
                       noisy_demonstrations(env, n, 0).transitions()["observations"] for n in PAPER_NOISES}
        except UserError:
            skipped.append(env)
            continue
        classes["random policy"] = random_anchor(env, "none", 0, 5000)["observations"]
        rng = np.random.default_rng(0)
        picked = {k: v[rng.choice(len(v), min(per_class, len(v)), replace=False)] for k, v in classes.items()}
        xy = _tsne(np.concatenate(list(picked.values())))
        for name, limit in (("states_tsne_full", per_class), ("states_tsne_simplified", 10)):
            fig, ax = plt.subplots(figsize=(COLUMN_WIDTH, 2.8))
            start = 0
            for i, (label, v) in enumerate(picked.items()):
                pts = xy[start:start + len(v)][:limit]
                ax.scatter(*pts.T, s=3 if limit > 10 else 14, color=f"C{i}", label=label,
                           marker="o" if limit > 10 else "os^vD<>"[i % 7], zorder=3 if i == 0 else 2)
                start += len(v)
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(f"t-SNE of {env} states: clean expert, random policy, noisy experts"
                         + ("" if limit > 10 else f" ({limit} per class)"))
            ax.legend(frameon=False, markerscale=2 if limit > 10 else 1, fontsize=6, loc="center left",
                      bbox_to_anchor=(1.0, 0.5))
            paths += save(fig, out, f"{name}_{env}")
    return paths, (f"state t-SNE: no demonstrations for {', '.join(skipped)}" if skipped else None)
