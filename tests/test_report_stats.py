"""Report statistics on tiny matrices with exact answers."""
import numpy as np
import pytest

from benchmark.report.stats import (aggregate, bootstrap_interval, interval_informative, iqm, mean, performance_profile,
                                    probability_of_improvement, probability_of_improvement_interval)


def test_iqm_is_the_mean_of_the_middle_half():
    assert iqm(np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 100.0])) == 3.5  # drops 0, 1 and 6, 100
    assert iqm(np.arange(4.0)) == 1.5
    assert mean(np.array([1.0, 2.0, 6.0])) == 3.0


def test_aggregate_pools_tasks():
    assert aggregate([np.array([1.0, 3.0]), np.array([5.0])], mean) == 3.0


def test_probability_of_improvement_exact_and_ordered():
    x = [np.array([3.0, 4.0]), np.array([1.0])]
    y = [np.array([1.0, 3.5]), np.array([1.0])]
    # task 1: pairs (3>1, 3<3.5, 4>1, 4>3.5) -> 3/4; task 2: tie -> 1/2; mean 5/8
    assert probability_of_improvement(x, y) == 0.625
    assert probability_of_improvement(y, x) == 0.375  # argument order: P(first > second)
    assert probability_of_improvement(x, x) == 0.5


def test_bootstrap_intervals_contain_the_point_and_collapse_without_spread():
    tasks = [np.array([0.1, 0.5, 0.9, 0.4]), np.array([0.2, 0.3, 0.8, 0.6])]
    low, high = bootstrap_interval(tasks, iqm, n_resamples=500)
    assert low <= aggregate(tasks, iqm) <= high and low < high
    assert bootstrap_interval([np.full(3, 0.7), np.full(3, 0.7)], mean, n_resamples=200) == pytest.approx((0.7, 0.7))
    assert bootstrap_interval([np.array([0.2]), np.array([0.4])], mean) == (pytest.approx(0.3), pytest.approx(0.3))
    lo, hi = probability_of_improvement_interval([np.array([5.0, 6.0])], [np.array([1.0, 2.0])], n_resamples=200)
    assert lo == hi == 1.0


def test_intervals_need_five_runs_per_task():
    assert not interval_informative([np.ones(5), np.ones(4)])
    assert interval_informative([np.ones(5), np.ones(6)], [np.ones(5)])


def test_performance_profile_exact_and_banded():
    tasks = [np.array([0.0, 0.5, 1.0, 1.0]), np.array([0.2, 0.8])]
    profile, low, high = performance_profile(tasks, np.array([-0.1, 0.1, 0.6, 1.0]), n_resamples=300)
    # task 1: above -0.1: 4/4, 0.1: 3/4, 0.6: 2/4, 1.0: 0; task 2: 1, 1, 1/2, 0; tasks weigh alike
    assert profile == pytest.approx([1.0, 0.875, 0.5, 0.0])
    assert np.all(low <= profile) and np.all(profile <= high) and low[0] == high[0] == 1.0 and high[3] == 0.0


def test_a_method_split_by_preset_is_compared_within_each_preset():
    """With DIDA at `quick` and `paper` (columns dida@quick, dida@paper), each is compared with the
    methods run at its own preset: before, the section was skipped ("no dida runs")."""
    import pandas as pd

    from benchmark.report.build import stats_markdown
    rows = [dict(env="hopper", noise="combined", algo=algo, preset=preset, seed=seed, normalized_return=score,
                 return_mean=3000.0 * score, stands_still=False)
            for seed in range(2) for algo, preset, score in
            [("dida@quick", "quick", 0.9), ("dida@paper", "paper", 0.5), ("gail", "quick", 0.3 + 0.7 * seed)]]
    md = stats_markdown(pd.DataFrame(rows))
    assert "skipped" not in md
    quick = md.split("## Probability that dida@quick improves on each method")[1].split("## Probability")[0]
    assert "| gail | 1 | 0.500 " in quick and "dida@paper" not in quick  # 0.9 beats 0.3, loses to 1.0
    paper = md.split("## Probability that dida@paper improves on each method")[1].split("## Probability")[0]
    assert "`paper` preset" in paper and "| gail" not in paper and "| dida@quick" not in paper
