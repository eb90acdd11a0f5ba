"""Table 1 (paper §6.1): rows env x noise, columns methods, mean +- std over seeds of the final
return, the best per row in bold, beside the paper's numbers and our difference from them.

A cell with a seed whose policy stands still (`stands_still` in runs.csv, benchmark/standing.py)
is marked † with the count and is never bold: standing is not imitation. A paper cell at the
standing level (mean within 5% of the env's standing return, std under 5% of it: SAIL's Hopper
1021.5 +- 0.3) is marked the same way and never bold either. Nor is a row's best cell bold when its
mean does not beat doing nothing (the env's standing return, or its random return where no standing
policy is measured): the best of a row where nothing imitates is not a win (Hopper / Normal's 70.8).
A cell with fewer seeds than the table's usual count (the most common one: a campaign part way)
says how many it has and is never bold either: a mean over fewer seeds is not the measurement its
neighbours are. Cells with more seeds (PPO's 8 on Hopper) are counted as usual.
"""
from __future__ import annotations

import math

import pandas as pd

from benchmark.paths import CONFIG_DIR
from benchmark.progress import counted
from benchmark.standing import LIVING_FRACTION
from datasets.noise import PAPER_NOISES, parse_noise
from datasets.tasks import tasks

PAPER_METHOD_ORDER = ("dida", "gwil", "sail", "tpil", "gail", "bc")
DASH = "—"
MIXED = "configs differ ‡"
STANDING_MARK = "†"
PAPER_STANDING_TOLERANCE = 0.05  # of the env's standing return, for the mean's distance and the std


def paper_table() -> pd.DataFrame:
    return pd.read_csv(CONFIG_DIR / "paper_table1.csv")


def base_method(column: str) -> str:
    """'gail[short]@quick' -> 'gail' (a column names the method, its variant label and its preset)."""
    return column.split("@")[0].split("[")[0]


def method_order(algos) -> list[str]:
    """The paper's column order first, then any other method present, alphabetically."""
    rank = {a: i for i, a in enumerate(PAPER_METHOD_ORDER)}
    return sorted(set(algos), key=lambda a: (rank.get(base_method(a), len(rank)), a))


def row_order(cells) -> list[tuple[str, str]]:
    """(env, noise) rows: registry order of envs, the paper's noise order, then other noises."""
    cells = set(cells)
    envs = [e for e in tasks() if any(c[0] == e for c in cells)]
    out = []
    for env in envs:
        noises = {n for e, n in cells if e == env}
        out += [(env, n) for n in PAPER_NOISES if n in noises] + [(env, n) for n in sorted(noises - set(PAPER_NOISES))]
    return out


def cell_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Long table: env, noise, algo (the column), its preset and label, seeds, return mean/std,
    normalised mean/std, paper, difference."""
    runs = runs.assign(stands_still=standing_flags(runs),
                       label=runs.get("label", ""), preset=runs.get("preset", ""))  # "": not recorded
    grouped = runs.groupby(["env", "noise", "algo"])
    table = grouped.agg(preset=("preset", "first"), label=("label", "first"),  # one of each per column
                        seeds=("seed", "nunique"), standing=("stands_still", "sum"),
                        return_mean=("return_mean", "mean"),
                        return_std=("return_mean", lambda x: x.std(ddof=0)),
                        normalized_mean=("normalized_return", "mean"),
                        normalized_std=("normalized_return", lambda x: x.std(ddof=0))).reset_index()
    paper = paper_table().rename(columns={"method": "algo", "return_mean": "paper_return_mean",
                                          "return_std": "paper_return_std"})
    table["method"] = table.algo.map(base_method)
    table = table.merge(paper[["env", "noise", "algo", "paper_return_mean", "paper_return_std"]]
                        .rename(columns={"algo": "method"}), on=["env", "noise", "method"], how="left")
    table["paper_normalized"] = [paper_normalized(e, m) for e, m in zip(table.env, table.paper_return_mean)]
    table["difference"] = table.normalized_mean - table.paper_normalized
    table["paper_standing"] = [paper_stands(e, m, sd) for e, m, sd in
                               zip(table.env, table.paper_return_mean, table.paper_return_std)]
    return table


def paper_normalized(env: str, paper_return: float) -> float:
    """A paper return normalised with the paper's expert (and our random policy: the paper gives
    none), so that it compares with our normalised scores, whose expert is ours."""
    task = tasks()[env]
    if pd.isna(paper_return) or task.paper_expert_return is None:
        return float("nan")
    return task.normalize(paper_return, task.paper_expert_return)


def coverage_text(table: pd.DataFrame) -> str:
    """Cells of the paper's Table 1 that these results fill, a cell counted once whatever columns
    of its method fill it: '26 of 72 cells (dida 6 of 12, gwil 1 of 12, ...)'."""
    paper = paper_table()
    cells = set(zip(paper.env, paper.noise, paper.method))
    filled = cells & set(zip(table.env, table.noise, table.algo.map(base_method)))
    per_method = ", ".join(f"{m} {sum(1 for c in filled if c[2] == m)} of {sum(1 for c in cells if c[2] == m)}"
                           for m in PAPER_METHOD_ORDER)
    return f"{len(filled)} of {len(cells)} cells ({per_method})"


def defaults_coverage_by_preset(table: pd.DataFrame) -> str:
    """Coverage again, per preset and with each method's defaults only (no `[label]` variant), so
    that a campaign at one budget shows how far it has come: '`paper` 26 of 72 cells (...)'."""
    return "; ".join(f"`{preset}` {coverage_text(table[(table.preset == preset) & (table.label == '')])}"
                     for preset in sorted(table.preset.unique(), key=lambda p: (p != "paper", p)))


def noise_label(noise: str) -> str:
    """'gaussian' -> 'gaussian (mu=0, sigma=0.1)': a noise with its parameters, defaults included."""
    name, params = parse_noise(noise)
    return f"{name} ({', '.join(f'{k}={v:g}' for k, v in sorted(params.items()))})" if params else name


def standing_flags(runs: pd.DataFrame) -> pd.Series:
    """runs.csv's `stands_still` as booleans (runs made before the column existed: False)."""
    if "stands_still" not in runs:
        return pd.Series(False, index=runs.index)
    return runs.stands_still.astype(str).str.lower().eq("true")


def paper_stands(env: str, mean: float, std: float) -> bool:
    """A paper cell at the env's standing level (its seeds stood, judging by mean and spread)."""
    level = tasks()[env].standing_return
    if level is None or pd.isna(mean) or pd.isna(std):
        return False
    tolerance = PAPER_STANDING_TOLERANCE * abs(level)
    return abs(mean - level) <= tolerance and std <= tolerance


def _grid(table: pd.DataFrame, rows, algos, fmt) -> list[list[str]]:
    """Formatted cells with the best (highest mean) of each row in bold; missing cells a dash.
    Bold needs a competitor (two or more methods in the row) and a win: cells of standing
    policies are marked and left out, and the best is bold only above doing nothing."""
    index = {(r.env, r.noise, r.algo): r for r in table.itertuples()}
    usual = usual_seeds(table) if fmt is not _paper else 0
    grid = []
    for env, noise in rows:
        present = {a: index[(env, noise, a)] for a in algos if (env, noise, a) in index}
        partial = {a for a, r in present.items() if int(r.seeds) < usual}
        values = {a: fmt(r)[1] for a, r in present.items()}
        finite = {a: v for a, v in values.items() if v is not None and not math.isnan(v)
                  and not _marked(fmt, present[a]) and a not in partial}
        best = max(finite.values()) if finite else None
        floor = do_nothing_level(env, normalised=fmt is _normalized)
        wins = best is not None and len(present) > 1 and (floor is None or best > floor)
        texts = {a: fmt(r)[0] + (_seeds_mark(r) if a in partial else "") for a, r in present.items()}
        grid.append([texts.get(a, DASH) for a in algos])
        grid[-1] = [f"**{text}**" if wins and a in finite and finite[a] == best else text
                    for a, text in zip(algos, grid[-1])]
    return grid


def usual_seeds(table: pd.DataFrame) -> int:
    """The table's most common seed count per cell (the larger on a tie; 0 for no cells)."""
    return int(table.seeds.mode().max()) if len(table) else 0


def _seeds_mark(r) -> str:
    return f" ({counted(int(r.seeds), 'seed')})"


def do_nothing_level(env: str, normalised: bool = False) -> float | None:
    """What a policy earns without imitating: the env's standing return (Hopper pays 1 per step
    alive), or its random return where no standing policy is measured; None if neither is."""
    task = tasks()[env]
    level = task.standing_return if task.standing_return is not None else task.random_return
    if level is None or not normalised:
        return level
    scaled = task.normalize(level)
    return None if math.isnan(scaled) else scaled


def _markdown(header: list[str], body: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in body]
    return "\n".join(lines)


def _experts_line(envs) -> str:
    """Each env's experts, said once: ours (what our scores are normalised by) and the paper's."""
    parts = []
    for env in envs:
        task = tasks()[env]
        ours = f"{task.expert_return:.1f}" if task.expert_return is not None else "?"
        paper = f", the paper's {task.paper_expert_return:.1f}" if task.paper_expert_return is not None else ""
        parts.append(f"{env}: our expert {ours}{paper}, random policy {task.random_return:.1f}"
                     if task.random_return is not None else f"{env}: our expert {ours}{paper}")
        if task.standing_return is not None:
            parts[-1] += f", standing policy {task.standing_return:.1f}"
    return "Experts (return over 100 clean episodes): " + "; ".join(parts) + "."


def _marked(fmt, r) -> bool:
    return bool(r.paper_standing) if fmt is _paper else r.standing > 0


def _ours_mark(r) -> str:
    return f" {STANDING_MARK}{int(r.standing)}/{int(r.seeds)}" if r.standing > 0 else ""


def _returns(r):
    return f"{r.return_mean:.1f} ± {r.return_std:.1f}{_ours_mark(r)}", r.return_mean


def _normalized(r):
    return f"{r.normalized_mean:.2f} ± {r.normalized_std:.2f}{_ours_mark(r)}", r.normalized_mean


def _paper(r):
    if pd.isna(r.paper_return_mean):
        return DASH, None
    mark = f" {STANDING_MARK}" if r.paper_standing else ""
    return f"{r.paper_return_mean:.1f} ± {r.paper_return_std:.1f}{mark}", r.paper_return_mean


def _difference(r):
    return (DASH, None) if pd.isna(r.difference) else (f"{r.difference:+.2f}{_ours_mark(r)}", None)


def paper_columns(table: pd.DataFrame) -> pd.DataFrame:
    """One column per method for the paper's numbers (our columns may repeat a method at several
    presets or labels; the paper's value is shown once)."""
    first = table[table.method.isin(PAPER_METHOD_ORDER)].drop_duplicates(["env", "noise", "method"]).copy()
    first["algo"] = first.method
    return first


def refused_lines(refused: pd.DataFrame) -> list[str]:
    """The cells left empty because their runs were made with different settings, and which runs."""
    lines = []
    for (algo, env, noise), cell in refused.groupby(["algo", "env", "noise"]):
        configs = "; ".join(f"config {cid}: runs {', '.join(sorted(g.run_id))}" for cid, g in cell.groupby("config_id"))
        lines.append(f"- {env} / {noise} / {algo}: {configs}")
    return lines


def table1_markdown(table: pd.DataFrame, n_failed: int = 0, refused: pd.DataFrame | None = None) -> str:
    refused = refused if refused is not None else pd.DataFrame(columns=["algo", "env", "noise", "config_id", "run_id"])
    algos = method_order([*table.algo, *refused.algo])
    rows = row_order([*zip(table.env, table.noise), *zip(refused.env, refused.noise)])
    header = ["env", "noise", *algos]
    mixed = set(zip(refused.env, refused.noise, refused.algo))

    def label(body, columns=algos):
        out = []
        for (env, noise), cells in zip(rows, body):
            cells = [MIXED if (env, noise, a) in mixed else c for a, c in zip(columns, cells)]
            out.append([env, noise_label(noise), *cells])
        return out

    seeds = sorted(table.seeds.unique())
    paper = paper_columns(table)
    paper_algos = method_order(paper.algo)
    envs = list(dict.fromkeys(e for e, _ in rows))
    parts = [
        "# Table 1: final return on the clean env (mean ± std over seeds)",
        f"Final return: the trained policy's mean true return over the preset's final evaluation "
        f"episodes, averaged over seeds ({'/'.join(map(str, seeds))} seeds per cell). Best per row in bold, "
        f"when it beats doing nothing (the env's standing return; where none is measured, its random "
        f"return) and another method is in the row; a cell with fewer seeds than most cells "
        f"says how many, e.g. \"(2 seeds)\", and is never bold. "
        f"A column is one method at one preset (`[label]`: a named variant, `bench run --label`); a cell "
        f"pools only runs with one config id.{f' {n_failed} failed runs excluded.' if n_failed else ''}",
        f"Coverage of the paper's Table 1: {coverage_text(table)}. "
        f"By preset, each method's defaults only: {defaults_coverage_by_preset(table)}.",
        _experts_line(envs),
        f"{STANDING_MARK}k/n: k of the cell's n seeds stand still (the final policy lives "
        f"{LIVING_FRACTION:.0%} of the horizon or more on average without moving forward, "
        f"benchmark/standing.py): standing is not imitation, so such a cell is never bold. In the "
        f"paper's table, {STANDING_MARK} marks a cell at the env's "
        f"standing level (mean within 5% of the standing return, std under 5% of it).",
        _markdown(header, label(_grid(table, rows, algos, _returns))),
        "## Normalised score (R - R_random) / (R_expert - R_random), with our expert",
        _markdown(header, label(_grid(table, rows, algos, _normalized))),
        "## The paper's Table 1 (returns)",
        _markdown(["env", "noise", *paper_algos], label(_grid(paper, rows, paper_algos, _paper), paper_algos)),
        "## Ours minus the paper, in normalised score",
        "Our normalised score minus the paper's return normalised with the paper's expert (and our "
        "random policy): raw returns do not compare, because our experts are stronger.",
        _markdown(header, label(_grid(table, rows, algos, _difference))),
    ]
    if len(refused):
        parts += ["## Cells refused: their runs differ in settings",
                  f"{MIXED}: the runs of this column and cell were made with different settings (config "
                  "ids below), so they are not averaged; rerun them alike, or name each variant with "
                  "`bench run --label`.", "\n".join(refused_lines(refused))]
    return "\n\n".join(parts) + "\n"


def _tex_escape(text: str) -> str:
    return text.replace("_", r"\_").replace("%", r"\%")


def table1_latex(table: pd.DataFrame) -> str:
    algos, rows = method_order(table.algo), row_order(zip(table.env, table.noise))
    grid = _grid(table, rows, algos, _returns)
    lines = [r"\begin{table}[t]", r"\centering", r"\small",
             r"\caption{Final return on the clean environment (mean $\pm$ std over seeds); best per row in bold.}",
             r"\begin{tabular}{ll" + "c" * len(algos) + "}", r"\toprule",
             "Env & Noise & " + " & ".join(_tex_escape(a.upper()) for a in algos) + r" \\", r"\midrule"]
    previous = None
    for (env, noise), cells in zip(rows, grid):
        if previous is not None and env != previous:
            lines.append(r"\midrule")
        cells = [c.replace("±", r"$\pm$") for c in cells]
        cells = [r"\textbf{" + c[2:-2] + "}" if c.startswith("**") else c for c in cells]
        env_cell = _tex_escape(env) if env != previous else ""
        lines.append(f"{env_cell} & {_tex_escape(noise_label(noise))} & " + " & ".join(cells) + r" \\")
        previous = env
    lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}"]
    return "\n".join(lines) + "\n"
