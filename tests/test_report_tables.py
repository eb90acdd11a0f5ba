"""Table 1 formatting: best in bold, missing cells, the paper column and the difference."""
import pandas as pd

from benchmark.report.tables import cell_table, table1_latex, table1_markdown


def _runs():
    rows = []
    for seed, (dida, gail) in enumerate([(2000.0, 300.0), (2200.0, 500.0)]):
        rows += [dict(env="hopper", noise="shuffle", algo=algo, seed=seed, return_mean=value,
                      normalized_return=value / 3000) for algo, value in (("dida", dida), ("gail", gail))]
    rows.append(dict(env="hopper", noise="none", algo="gail", seed=0, return_mean=1000.0, normalized_return=0.3))
    return pd.DataFrame(rows)


def test_cells_with_paper_numbers_and_differences():
    table = cell_table(_runs()).set_index(["env", "noise", "algo"])
    cell = table.loc[("hopper", "shuffle", "dida")]
    assert cell.seeds == 2 and cell.return_mean == 2100.0 and cell.return_std == 100.0
    assert cell.paper_return_mean == 2248.1
    # normalised: ours (2000 + 2200) / 2 / 3000 = 0.7; the paper's with its expert 1813.6 and our
    # random policy 16.67: (2248.1 - 16.67) / (1813.6 - 16.67) = 1.241801
    assert abs(cell.paper_normalized - 2231.43 / 1796.93) < 1e-9
    assert abs(cell.difference - (0.7 - 2231.43 / 1796.93)) < 1e-9


def test_markdown_bold_best_missing_and_paper():
    md = table1_markdown(cell_table(_runs()), n_failed=1)
    first = md.split("## Normalised")[0]
    assert "| hopper | shuffle | **2100.0 ± 100.0** | 400.0 ± 100.0 |" in first
    assert "| hopper | none | — | 1000.0 ± 0.0 (1 seed) |" in first  # one method (and one seed): no bold
    assert "our expert 3393.7, the paper's 1813.6" in first and first.count("3393.7") == 1  # said once
    assert "Coverage of the paper's Table 1: 3 of 72 cells (dida 1 of 12, gwil 0 of 12" in first
    assert "gail 2 of 12, bc 0 of 12)" in first and "1 failed runs excluded" in first
    paper = md.split("## The paper's Table 1")[1].split("## Ours minus")[0]
    assert "**2248.1 ± 475.8**" in paper and "1708.4 ± 436.8" in paper
    # normalised: 0.7 - 1.2418 and 400 / 3000 - (316.1 - 16.67) / 1796.93
    assert "| hopper | shuffle | -0.54 | -0.03 |" in md.split("## Ours minus")[1]


def test_noise_labels_carry_their_parameters():
    md = table1_markdown(cell_table(_runs().replace({"noise": {"none": "gaussian"}})))
    assert "| hopper | gaussian (mu=0, sigma=0.1) |" in md


def test_the_paper_value_is_shown_once_per_method():
    runs = _runs()
    twice = pd.concat([runs, runs[runs.algo == "gail"].assign(algo="gail@paper")])
    md = table1_markdown(cell_table(twice))
    paper = md.split("## The paper's Table 1")[1].split("## Ours minus")[0]
    assert paper.count("316.1 ± 463.0") == 1 and "| env | noise | dida | gail |\n" in paper
    assert md.split("## The paper's")[0].count("| gail | gail@paper |") == 2  # ours: both columns, both tables


def test_latex_is_booktabs_with_bold():
    tex = table1_latex(cell_table(_runs()))
    assert r"\toprule" in tex and r"\bottomrule" in tex and r"\textbf{2100.0 $\pm$ 100.0}" in tex
    assert "Env & Noise & DIDA & GAIL" in tex


def test_bold_needs_a_win_over_doing_nothing_and_a_competitor():
    """Hopper's standing return is 999.09 (datasets/configs/tasks.yaml): a best of 700 beats no
    one who stands; a lone unflagged cell among flagged ones is a win."""
    rows = [dict(env="hopper", noise="normal", algo="sail", seed=0, return_mean=700.0, normalized_return=0.2),
            dict(env="hopper", noise="normal", algo="bc", seed=0, return_mean=30.0, normalized_return=0.004),
            dict(env="hopper", noise="shuffle", algo="dida", seed=0, return_mean=1200.0, normalized_return=0.35),
            dict(env="hopper", noise="shuffle", algo="gail", seed=0, return_mean=995.0, normalized_return=0.29,
                 stands_still=True)]
    md = table1_markdown(cell_table(pd.DataFrame(rows)))
    ours, normalised = md.split("## Normalised")[0], md.split("## Normalised")[1].split("## The paper's")[0]
    assert "| hopper | normal | — | 700.0 ± 0.0 | — | 30.0 ± 0.0 |" in ours  # nothing bold: no one imitates
    assert "| hopper | shuffle | **1200.0 ± 0.0** | — | 995.0 ± 0.0 †1/1 | — |" in ours
    assert "| hopper | normal | — | 0.20 ± 0.00 | — | 0.00 ± 0.00 |" in normalised  # floor 0.29
    assert "**0.35 ± 0.00**" in normalised
    assert "beats doing nothing" in ours


def test_a_cell_with_fewer_seeds_than_most_says_so_and_is_never_bold():
    """A campaign part way: GAIL's one seed has the row's highest mean, but it is not the
    measurement DIDA's two are (two seeds per cell is the table's usual count); a cell with more
    seeds than usual (PPO's 8 on Hopper) is not marked."""
    rows = [dict(env="hopper", noise=noise, algo="dida", seed=s, return_mean=v, normalized_return=v / 3000)
            for noise in ("none", "gaussian") for s, v in ((0, 2000.0), (1, 2200.0))]
    rows += [dict(env="hopper", noise="none", algo="gail", seed=0, return_mean=3000.0, normalized_return=1.0)]
    rows += [dict(env="hopper", noise="gaussian", algo="ppo", seed=s, return_mean=2400.0 + s, normalized_return=0.8)
             for s in range(8)]
    md = table1_markdown(cell_table(pd.DataFrame(rows)))
    ours, normalised = md.split("## Normalised")[0], md.split("## Normalised")[1].split("## The paper's")[0]
    assert "| hopper | none | **2100.0 ± 100.0** | 3000.0 ± 0.0 (1 seed) | — |" in ours
    assert "| hopper | none | **0.70 ± 0.03** | 1.00 ± 0.00 (1 seed) | — |" in normalised
    assert "| hopper | gaussian (mu=0, sigma=0.1) | 2100.0 ± 100.0 | — | **2403.5 ± 2.3** |" in ours
    assert "fewer seeds than most cells" in ours
