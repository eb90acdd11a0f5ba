"""Build a report folder from results folders: tables, statistics, figures, and a list of notes."""
from __future__ import annotations

import platform
from pathlib import Path

import pandas as pd

from benchmark.paths import PROJECT_ROOT, shown_path
from benchmark.report import figures
from benchmark.report.load import Results, load_results, task_scores
from benchmark.report.stats import (MIN_RUNS_FOR_INTERVAL, aggregate, bootstrap_interval, interval_informative, iqm,
                                    mean, probability_of_improvement, probability_of_improvement_interval)
from benchmark.report.tables import cell_table, method_order, standing_flags, table1_latex, table1_markdown
from datasets.atomic import write_text
from datasets.errors import UserError

NOT_INFORMATIVE = f"n/a (< {MIN_RUNS_FOR_INTERVAL} runs per task)"
SOURCES = "sources.txt"  # the results folders a report was built from, one per line: what `--rebuild` reads


def report_sources(report: Path) -> list[Path]:
    """The results folders a report folder was built from, so it can be rebuilt from them alone."""
    listing = Path(report) / SOURCES
    if not listing.is_file():
        raise UserError(f"{report} has no {SOURCES}, so it is not a report folder written by `bench report`; "
                        "pass its results folders with --in FOLDER ... --out DIR")
    lines = [Path(line.strip()) for line in listing.read_text().splitlines() if line.strip()]
    if not lines:
        raise UserError(f"{listing} lists no results folders; pass them with --in FOLDER ... --out DIR")
    return [line if line.is_absolute() else PROJECT_ROOT / line for line in lines]


def _interval(tasks, statistic) -> str:
    if not interval_informative(tasks):
        return NOT_INFORMATIVE
    low, high = bootstrap_interval(tasks, statistic)
    return f"[{low:.3f}, {high:.3f}]"


def stats_markdown(runs: pd.DataFrame, reference: str = "dida") -> str:
    lines = ["# Aggregate statistics of normalised scores",
             "Normalised score (R - R_random) / (R_expert - R_random) of the final return. Intervals: 95% "
             "stratified bootstrap over seeds within each task (task = env x noise; 2000 resamples, seed 0), "
             f"given only where every task has at least {MIN_RUNS_FOR_INTERVAL} runs: with fewer, the "
             "bootstrap has too few distinct resamples and its interval would claim a certainty the runs "
             "do not have. Performance profiles: figures/performance_profiles.png.",
             "`standing`: runs whose final policy stands still (benchmark/standing.py); their scores (~0.29 "
             "on Hopper) are in the statistics as returns, but they are not imitation.",
             "", "| method | tasks | runs | standing | IQM [95% CI] | mean [95% CI] |", "|---|---|---|---|---|---|"]
    standing = runs.assign(stands_still=standing_flags(runs)).groupby("algo").stands_still.sum()
    for algo in method_order(runs.algo):
        tasks = task_scores(runs, algo)
        lines.append(f"| {algo} | {len(tasks)} | {sum(len(t) for t in tasks)} | {int(standing.get(algo, 0))} "
                     f"| {aggregate(tasks, iqm):.3f} {_interval(tasks, iqm)} "
                     f"| {aggregate(tasks, mean):.3f} {_interval(tasks, mean)} |")
    preset = runs.groupby("algo").preset.first()  # one per column: a method run at several is split by it
    references = [c for c in method_order(runs.algo) if c == reference or c.startswith(f"{reference}@")]
    if not references:
        lines += ["", f"## Probability that {reference} improves on each method",
                  f"(skipped: no {reference} runs in these results)"]
    for ref in references:  # each preset's runs against the methods run at that preset only
        lines += ["", f"## Probability that {ref} improves on each method",
                  f"P({ref} > X): over the tasks both have, at the `{preset[ref]}` preset, the chance that a "
                  f"random seed of {ref} scores above a random seed of X (ties count one half), with a 95% "
                  "stratified bootstrap interval.", "",
                  f"| X | common tasks | P({ref} > X) [95% CI] |", "|---|---|---|"]
        ref_cells = set(zip(runs[runs.algo == ref].env, runs[runs.algo == ref].noise))
        for algo in method_order(runs.algo):
            if algo == ref or preset[algo] != preset[ref]:
                continue
            common = sorted(ref_cells & set(zip(runs[runs.algo == algo].env, runs[runs.algo == algo].noise)))
            if not common:
                lines.append(f"| {algo} | 0 | — |")
                continue
            x, y = task_scores(runs, ref, common), task_scores(runs, algo, common)
            p = probability_of_improvement(x, y)
            if interval_informative(x, y):
                lo, hi = probability_of_improvement_interval(x, y)
                lines.append(f"| {algo} | {len(common)} | {p:.3f} [{lo:.3f}, {hi:.3f}] |")
            else:
                lines.append(f"| {algo} | {len(common)} | {p:.3f} {NOT_INFORMATIVE} |")
    return "\n".join(lines) + "\n"


def costs_markdown(runs) -> str:
    """What the runs paid per method, env and machine, from `cpu_s` or, for runs made before it
    was recorded, `wall_s` (benchmark/costs.py)."""
    from benchmark.costs import cost_table

    lines = ["# Cost of the runs", "",
             "Core-seconds per 100k env steps (online methods) or per 1k updates (BC): the median over runs of "
             "what a run paid over the budget it spent, each run on one core, evaluation included, per machine "
             "(a price carries over between CPUs only roughly). Timed by: `cpu`, the run's own CPU time (`cpu_s`), "
             "which runs beside it do not inflate; `wall`, its wall time (`wall_s`), for runs made before "
             "they recorded CPU time: those that shared a loaded machine read slower. The two are never pooled.", "",
             "| method | env | machine | runs | core-s | per | timed by |", "|---|---|---|---|---|---|---|"]
    lines += [f"| {r.algo} | {r.env} | {r.machine or 'not recorded'} | {r.runs} | {r.core_s:.0f} | {r.unit} "
              f"| {r.clock} |" for r in cost_table(runs).itertuples()]
    return "\n".join(lines) + "\n"


def stale_runs(runs: pd.DataFrame) -> str | None:
    """One line naming the runs whose recorded command today's code runs with other settings (a
    default changed since they were made), counted per cell; None when every run is current. They
    stay in the tables (a store made by an older version still reports), so the line says so."""
    import json

    from benchmark.spec import remade_run_id, run_id_of
    from benchmark.store import CONFIG, run_dir

    stale = []
    for run in runs.itertuples():
        try:
            recorded = json.loads((run_dir(run.folder, run.run_id) / CONFIG).read_text())["spec"]
        except (OSError, ValueError, KeyError, TypeError):
            recorded = None
        if recorded is None or remade_run_id(recorded) != run_id_of(recorded):
            stale.append(f"{run.algo} {run.env}/{run.noise}")
    if not stale:
        return None
    cells = pd.Series(stale).value_counts().sort_index()
    return (f"stale runs: {len(stale)} of {len(runs)} were made with settings their command no longer runs "
            "(rerun them, or `bench relabel` a variant that became the default); in the tables as made: "
            + ", ".join(f"{cell} ({n})" for cell, n in cells.items()))


def made_on(runs: pd.DataFrame) -> str:
    """Which machines made the runs, with counts, and the cells whose runs come from more than one
    recorded machine: the same spec on another CPU can give another run, so such a cell may pool
    samples of two machines."""
    counts = runs.machine.replace("", "not recorded (made before config.json named the machine)").value_counts()
    ordered = sorted(counts.items(), key=lambda name_n: (-name_n[1], name_n[0]))  # most runs first, then by name
    line = "Runs made on: " + "; ".join(f"{name} ({n})" for name, n in ordered)
    recorded = runs[runs.machine != ""]
    mixed = recorded.groupby(["algo", "env", "noise"]).machine.nunique()
    mixed = [f"{algo} {env}/{noise}" for (algo, env, noise), n in mixed.items() if n > 1]
    return line + (f". Cells with runs from more than one machine: {', '.join(mixed)}" if mixed else "")


def build_report(folders: list[Path], out: Path, state_figures: bool = True) -> tuple[list[Path], list[str], str | None]:
    results: Results = load_results(folders)
    written: list[Path] = []
    notes: list[str] = []
    if results.runs.empty:
        notes.append("no finished ok runs: tables and figures skipped")
        return written, notes, None
    table = cell_table(results.runs)
    for name, text in (("table1.md", table1_markdown(table, len(results.failed), results.refused)),
                       ("table1.tex", table1_latex(table)),
                       ("stats.md", stats_markdown(results.runs))):
        write_text(out / name, text)
        written.append(out / name)
    write_text(out / "table1.csv", table.to_csv(index=False, float_format="%.4f"))
    written.append(out / "table1.csv")
    write_text(out / "costs.md", costs_markdown(results.runs))
    written.append(out / "costs.md")
    makers = [figures.learning_curves, figures.performance_profiles, figures.p_acc_curve, figures.dida_embeddings,
              figures.ablation_bars, figures.gaussian_scale]
    for make in makers:
        paths, note = make(results, out / "figures")
        written += paths
        if note:
            notes.append(note)
    if state_figures:
        paths, note = figures.state_tsne(sorted(set(results.runs.env)), out / "figures")
        written += paths
        if note:
            notes.append(note)
    shown = [shown_path(f) for f in folders]
    write_text(out / SOURCES, "".join(f"{folder}\n" for folder in shown))
    written.append(out / SOURCES)
    sources = ", ".join(shown)
    machine = (f"Report built on {platform.machine()}, {platform.system()}. {len(results.runs)} ok runs, "
               f"{len(results.failed)} failed. {made_on(results.runs)}")
    stale = stale_runs(results.runs)
    readme = ["# Report", f"Built by `bench report` from: {sources}.", f"{machine}.",
              *([f"**Warning, {stale}.**"] if stale else []), "",
              *[f"- {p.relative_to(out)}" for p in written], "",
              "Skipped:" if notes else "", *[f"- {n}" for n in notes]]
    write_text(out / "README.md", "\n".join(readme) + "\n")
    written.append(out / "README.md")
    from benchmark.report.html import index_html
    write_text(out / "index.html", index_html(out, results.runs, sources, machine))
    written.append(out / "index.html")
    return written, notes, stale
