"""GWIL's Gromov-Wasserstein reward: the per-step costs add up to POT's GW distance, and the
invariance the harness relies on: shuffle noise (a permutation of coordinates) leaves coupling and
rewards exactly as on clean data, a Normal noise matrix changes them."""
import numpy as np
import ot
import pytest

from algorithms.core.loop import segment_ids
from algorithms.gwil import (GwilRewardModel, gw_coupling, gw_rewards, gw_step_costs,
                             normalised_distances)
from datasets.prepare import noisy_demonstrations


@pytest.fixture(scope="module")
def demos():
    return {noise: noisy_demonstrations("hopper", noise, seed=0, episodes=2)
            for noise in ("none", "shuffle", "normal")}


def _imitator_states(n: int = 120) -> np.ndarray:
    return np.random.default_rng(1).normal(size=(n, 11)).cumsum(0) * 0.1


def test_step_costs_sum_to_the_gw_distance_and_lie_in_unit_range():
    rng = np.random.default_rng(0)
    da, de = normalised_distances(rng.normal(size=(40, 5))), normalised_distances(rng.normal(size=(30, 3)))
    assert da.max() == 1.0 and np.allclose(da, da.T) and np.all(np.diag(da) == 0)
    coupling = gw_coupling(da, de)
    np.testing.assert_allclose(coupling.sum(1), np.full(40, 1 / 40), atol=1e-9)
    np.testing.assert_allclose(coupling.sum(0), np.full(30, 1 / 30), atol=1e-9)
    costs = gw_step_costs(da, de, coupling)
    gw = ot.gromov.gromov_wasserstein2(da, de, ot.unif(40), ot.unif(30), loss_fun="square_loss")
    assert costs.sum() == pytest.approx(gw, rel=1e-6)
    assert (costs >= -1e-12).all() and (40 * costs <= 1 + 1e-12).all()


def test_identical_geometry_gives_zero_cost_and_reward_one():
    states = _imitator_states(50)
    rewards, gw = gw_rewards(states, normalised_distances(states), max_points=250)
    assert gw == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(rewards, 1.0, atol=1e-7)


def test_subsampling_gives_each_step_its_representatives_reward():
    states = _imitator_states(120)
    expert = normalised_distances(_imitator_states(200)[::4])
    rewards, _ = gw_rewards(states, expert, max_points=50)  # stride 3: 40 representatives
    assert len(rewards) == 120
    np.testing.assert_array_equal(rewards[0::3], rewards[1::3])
    np.testing.assert_array_equal(rewards[0::3], rewards[2::3])


def test_rewards_under_shuffle_equal_clean_and_differ_under_normal(demos):
    batch = {"next_observations": np.vstack([_imitator_states(120), _imitator_states(80)]),
             "segment_ids": np.repeat([0, 1], [120, 80])}
    out = {}
    for noise, d in demos.items():
        model = GwilRewardModel(d.episodes[0].states[1:], {"max_points": 250, "expert_points": 250})
        out[noise] = (model.rewards(batch), model.expert_distances)
    assert not np.allclose(demos["none"].episodes[0].states, demos["shuffle"].episodes[0].states)
    np.testing.assert_allclose(out["shuffle"][1], out["none"][1], atol=1e-12)
    np.testing.assert_allclose(out["shuffle"][0], out["none"][0], atol=1e-9)
    assert np.abs(out["normal"][0] - out["none"][0]).max() > 1e-3


def test_coupling_under_shuffle_equals_clean(demos):
    da = normalised_distances(_imitator_states(100))
    couplings = {n: gw_coupling(da, normalised_distances(d.episodes[0].states[1:][::4])) for n, d in demos.items()}
    np.testing.assert_allclose(couplings["shuffle"], couplings["none"], atol=1e-9)
    assert np.abs(couplings["normal"] - couplings["none"]).max() > 1e-4


def test_segment_ids_split_at_episode_ends_per_env():
    dones = np.array([[0, 0], [1, 0], [0, 0], [0, 1], [1, 0]], dtype=bool)
    np.testing.assert_array_equal(segment_ids(dones), [[0, 5], [0, 5], [1, 5], [1, 5], [1, 6]])
