"""The README's tables (the first screen's and "In short") are copied by hand from
`results/report/table1.csv`; this keeps the copy honest: every cell's mean, standing count and seed
count, the paper's cells and the campaign's run count must say what the committed report and store
say."""
import csv
import itertools
import re
from pathlib import Path

import pytest

from benchmark.report.html import pipe_table_rows
from benchmark.report.tables import do_nothing_level

ROOT = Path(__file__).parent.parent
README = (ROOT / "README.md").read_text()
METHODS = {"DIDA": "dida", "TPIL": "tpil", "GAIL": "gail", "BC": "bc", "SAIL": "sail", "GWIL": "gwil"}
NOISES = {"none": "none", "shuffle": "shuffle", "doubly-stochastic": "doubly-stochastic", "Normal": "normal",
          "Gaussian (sigma 0.1)": "gaussian", "combined": "combined"}
CELL = re.compile(r"^(?P<mean>-?\d+\.\d\d)(?: †(?P<standing>\d+))?(?: \((?P<seeds>\d+) seeds?\))?$")


def _report() -> dict[tuple[str, str, str], dict[str, str]]:
    with open(ROOT / "results" / "report" / "table1.csv") as f:
        return {(r["env"], r["noise"], r["algo"]): r for r in csv.DictReader(f) if not r["label"]}


def _table_after(marker: str) -> list[dict[str, str]]:
    """The first markdown table at or after `marker` in the README, as dicts keyed by its header."""
    lines = README[README.index(marker):].splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith("|"))
    table = list(itertools.takewhile(lambda line: line.startswith("|"), lines[first:]))
    header, *body = pipe_table_rows(table)
    return [dict(zip(header, row)) for row in body]


def test_the_in_short_table_says_what_the_report_says():
    """Its `quick` grid (the `paper` one is the first screen's, below)."""
    preset, report = "quick", _report()
    rows = _table_after(f"At `{preset}` (")
    assert len(rows) == 12, "one row per Table 1 cell"
    for row in rows:
        env, noise = row["env"].lower(), NOISES[row["noise"]]
        for column, method in METHODS.items():
            where = f"README `{preset}` {row['env']}/{row['noise']} {column}"
            cell, entry = row[column], report.get((env, noise, f"{method}@{preset}"))
            if cell == "—":
                assert entry is None, f"{where}: '—' but the report has {entry['normalized_mean']}"
                continue
            parsed = CELL.match(cell)
            assert parsed and entry is not None, f"{where}: {cell!r} has no report cell or does not parse"
            assert parsed["mean"] == f"{float(entry['normalized_mean']):.2f}", f"{where}: {cell} against the report"
            assert int(parsed["standing"] or 0) == int(entry["standing"]), f"{where}: {cell}, standing"
            assert int(parsed["seeds"] or 3) == int(entry["seeds"]), f"{where}: {cell}, seeds"
        paper = next(r for r in report.values() if (r["env"], r["noise"], r["method"]) == (env, noise, "dida"))
        assert row["paper's DIDA"] == f"{float(paper['paper_normalized']):.2f}"


TOP_CELL = re.compile(r"^(?P<bold>\*\*)?(?P<mean>-?\d+\.\d\d)(?P=bold)?(?: †(?P<standing>\d+))?"
                      r"(?: \((?P<seeds>\d+) seeds\))? \((?P<paper>-?\d+\.\d\d)(?P<paper_standing> †)?\)$")
FRONT_PRESET = "paper"


@pytest.mark.parametrize("env", ["Hopper", "Swimmer"])
def test_the_front_tables_say_what_the_report_says(env):
    """The first screen's tables: ours, its standing and seed counts, the paper's cell (with its †),
    and bold exactly where the header says: a row's best cell, no seed standing, above standing."""
    report = _report()
    rows = _table_after(f"| {env} | DIDA | TPIL |")
    noises = {"Gaussian": "gaussian", **NOISES}
    assert len(rows) == 6
    for row in rows:
        cells = {}
        for column, method in METHODS.items():
            where = f"README's {env} table, {row[env]} {column}"
            key = (env.lower(), noises[row[env]], f"{method}@{FRONT_PRESET}")
            parsed, entry = TOP_CELL.match(row[column]), report.get(key)
            assert parsed and entry is not None, f"{where}: {row[column]!r}"
            assert parsed["mean"] == f"{float(entry['normalized_mean']):.2f}", where
            assert int(parsed["standing"] or 0) == int(entry["standing"]), where
            assert int(parsed["seeds"] or 3) == int(entry["seeds"]), f"{where}: seeds"
            assert parsed["paper"] == f"{float(entry['paper_normalized']):.2f}", where
            assert bool(parsed["paper_standing"]) == (entry["paper_standing"] == "True"), where
            cells[column] = parsed
        moving = {c: float(p["mean"]) for c, p in cells.items() if not p["standing"]}
        best = max(moving.values(), default=None)
        floor = do_nothing_level(env.lower(), normalised=True)
        bold = {c for c, p in cells.items() if p["bold"]}
        expected = {c for c, v in moving.items() if v == best and best > floor}
        assert bold == expected, f"README's {env} table, {row[env]}: bold {sorted(bold)}, the rule gives {sorted(expected)}"


def test_the_campaign_count_is_the_stores():
    """"N of 216" counts the store's finished runs that belong to the suite (GWIL's extra Hopper seeds
    3-5 there are not among them)."""
    from benchmark.suites import get_suite
    suite = get_suite("table1")
    cells = {(a, e, n, str(seed)) for a in suite.algos for e in suite.envs for n in suite.noises
             for seed in range(suite.seeds)}
    with open(ROOT / "results" / "table1-paper" / "runs.csv") as f:
        finished = sum(r["status"] == "ok" and (r["algo"], r["env"], r["noise"], r["seed"]) in cells
                       for r in csv.DictReader(f))
    claims = re.findall(rf"(\d+) of (?:its|the)\s+{len(cells)}\b", README)
    assert claims and all(int(n) == finished for n in claims), (claims, finished)
