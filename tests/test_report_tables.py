"""Table 1 formatting: best in bold, missing cells, the paper column and the difference."""
import pandas as pd

from benchmark.report.tables import cell_table, table1_latex, table1_markdown


def _runs():
    rows = []
    for seed, (dida, gail) in enumerate([(2000.0, 300.0), (2200.0, 500.0)]):
        rows += [dict(env="hopper", noise="shuffle", algo="dida", seed=seed, return_mean=dida, normalized_return=dida / 3000),
                 dict(env="hopper", noise="shuffle", algo="gail", seed=seed, return_mean=gail, normalized_return=gail / 3000)]
    rows.append(dict(env="hopper", noise="none", algo="gail", seed=0, return_mean=1000.0, normalized_return=0.3))
    return pd.DataFrame(rows)


def test_cells_with_paper_numbers_and_differences():
    table = cell_table(_runs()).set_index(["env", "noise", "algo"])
    cell = table.loc[("hopper", "shuffle", "dida")]
    assert cell.seeds == 2 and cell.return_mean == 2100.0 and cell.return_std == 100.0
    assert cell.paper_return_mean == 2248.1 and round(cell.difference, 1) == -148.1


def test_markdown_bold_best_missing_and_paper():
    md = table1_markdown(cell_table(_runs()), n_failed=1)
    first = md.split("## Normalised")[0]
    assert "| hopper (expert 3393.7, paper 1813.6) | shuffle | **2100.0 ± 100.0** | 400.0 ± 100.0 |" in first
    assert "| hopper (expert 3393.7, paper 1813.6) | none | — | 1000.0 ± 0.0 |" in first  # one method: no bold
    assert "1 of 4 cells missing" in first and "1 failed runs excluded" in first
    paper = md.split("## The paper's Table 1")[1].split("## Ours minus")[0]
    assert "**2248.1 ± 475.8**" in paper and "1708.4 ± 436.8" in paper
    assert "| shuffle | -148.1 | +83.9 |" in md.split("## Ours minus")[1]  # 2100 - 2248.1, 400 - 316.1


def test_latex_is_booktabs_with_bold():
    tex = table1_latex(cell_table(_runs()))
    assert r"\toprule" in tex and r"\bottomrule" in tex and r"\textbf{2100.0 $\pm$ 100.0}" in tex
    assert "Env & Noise & DIDA & GAIL" in tex
