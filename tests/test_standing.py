"""Stand-still detection: the evaluation records forward motion, a standing policy is flagged and
the shipped expert is not, side-by-side evaluation is the sequential protocol, and Table 1 marks
standing cells (ours and the paper's) and never bolds them."""
import numpy as np
import pandas as pd

from benchmark.evaluation import evaluate
from benchmark.expert import load_expert
from benchmark.report.tables import cell_table, paper_stands, table1_markdown
from benchmark.standing import hold_pose_policy, stands_still, velocity_threshold
from datasets.tasks import get_task

HOPPER = get_task("hopper")


def test_a_standing_policy_on_hopper_is_flagged_and_the_shipped_expert_is_not():
    standing = evaluate(hold_pose_policy(HOPPER), HOPPER, episodes=2, seed=5)
    assert standing["length_mean"] == 1000 and 950 < standing["return_mean"] < 1050  # lives, earns ~1/step
    assert abs(standing["forward_velocity"]) < 0.01 and stands_still(HOPPER, standing)
    expert = evaluate(load_expert("hopper").act, HOPPER, episodes=2, seed=5)
    assert expert["forward_velocity"] > 2.0 and expert["forward_displacement"] > 15.0
    assert not stands_still(HOPPER, expert)


def test_a_policy_that_falls_is_poor_not_standing():
    zero = lambda obs: np.zeros((len(obs), 3))
    result = evaluate(zero, HOPPER, episodes=2, seed=5)
    assert result["length_mean"] < 500 and not stands_still(HOPPER, result)


def test_a_policy_in_place_that_lives_half_the_horizon_is_flagged():
    """Final metrics of committed runs: GWIL's clean-Hopper seed 2 at `paper` stays in place and
    falls in some episodes (flagged since the living bar fell from 90% to half the horizon); SAIL's
    in-place run that falls before half of it is left to its score; a forward hop is not flagged."""
    assert stands_still(HOPPER, {"length_mean": 872.12, "forward_velocity": -0.0154})
    assert stands_still(HOPPER, {"length_mean": 500.0, "forward_velocity": 0.0})
    assert not stands_still(HOPPER, {"length_mean": 429.3, "forward_velocity": 0.049})
    assert not stands_still(HOPPER, {"length_mean": 1000.0, "forward_velocity": 1.11})


def test_threshold_is_a_tenth_of_the_way_from_standing_to_expert_velocity():
    expected = HOPPER.standing_velocity + 0.1 * (HOPPER.expert_velocity - HOPPER.standing_velocity)
    assert velocity_threshold(HOPPER) == expected
    assert velocity_threshold(get_task("walker2d")) is None  # no references: never flagged


def test_side_by_side_evaluation_equals_the_sequential_protocol():
    policy = hold_pose_policy(HOPPER)
    noisy = lambda obs: policy(obs) + 0.3 * np.sin(obs[:, :3] * 7.0)  # deterministic, falls at varied times
    together = evaluate(noisy, HOPPER, episodes=4, seed=11)
    apart = evaluate(noisy, HOPPER, episodes=4, seed=11, side_by_side=False)
    assert together == apart
    assert together["episodes"] == 4


def test_paper_cells_at_the_standing_level_are_marked():
    assert paper_stands("hopper", 1021.5, 0.3)  # the paper's SAIL, Hopper, gaussian
    assert not paper_stands("hopper", 955.4, 256.1)  # GWIL, doubly-stochastic: spread over seeds
    assert not paper_stands("hopper", 2248.1, 475.8)


def test_standing_cells_are_marked_and_never_bold():
    """A flagged cell stays out of bold even with the row's highest mean; the best unflagged one
    (above standing's 999.09, so a win) takes it."""
    rows = []
    for seed in range(2):
        rows += [dict(env="hopper", noise="gaussian", algo="dida", seed=seed, return_mean=2000.0 + seed,
                      normalized_return=0.59, stands_still=True),
                 dict(env="hopper", noise="gaussian", algo="gail", seed=seed, return_mean=1700.0,
                      normalized_return=0.5, stands_still=False),
                 dict(env="hopper", noise="gaussian", algo="sail", seed=seed, return_mean=1600.0,
                      normalized_return=0.47, stands_still=False)]
    md = table1_markdown(cell_table(pd.DataFrame(rows)))
    first = md.split("## Normalised")[0]
    # dida, sail, gail
    assert "| gaussian (mu=0, sigma=0.1) | 2000.5 ± 0.5 †2/2 | 1600.0 ± 0.0 | **1700.0 ± 0.0** |" in first
    paper = md.split("## The paper's Table 1")[1].split("## Ours minus")[0]
    assert "1021.5 ± 0.3 †" in paper and "**1021.5" not in paper


def test_a_policy_must_act_on_a_batch():
    import pytest
    with pytest.raises(ValueError, match=r"batch of actions \(n, action_dim\); it returned shape \(3,\)"):
        evaluate(lambda obs: np.zeros(3), HOPPER, episodes=2, seed=0)
