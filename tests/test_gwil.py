"""GWIL's Gromov-Wasserstein reward: the per-step costs add up to POT's GW distance, and the
invariance the harness relies on: shuffle noise (a permutation of coordinates) leaves coupling and
rewards exactly as on clean data, a Normal noise matrix changes them. Then what the reward must do
on Hopper: an expert episode earns clearly more than one standing still, the actions count, and an
episode cut by a rollout's end gets, for its later piece, the rewards of the whole episode."""
import copy

import numpy as np
import ot
import pytest

from algorithms import ALGORITHMS
from algorithms.core.loop import segment_ids
from algorithms.gwil import (GwilRewardModel, gw_coupling, gw_rewards, gw_step_costs, normalised_distances,
                             with_start_anchor)
from datasets.prepare import noisy_demonstrations

CFG = {"max_points": 100, "expert_points": 50, "action_weight": 1.0, "reward_buffer": 20480}
# the sorted-state term at its weight from the first rollout (its ramp, when one is set, off)
CONSTANT_WEIGHT = {"sorted_state_ramp_from": 0.0, "sorted_state_ramp_to": 0.0}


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


def test_identical_geometry_gives_zero_cost_and_raw_reward_zero():
    states = _imitator_states(50)
    rewards, gw = gw_rewards(states, normalised_distances(states), max_points=250)
    assert gw == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(rewards, 0.0, atol=1e-7)


def test_subsampling_gives_each_step_its_representatives_reward():
    states = _imitator_states(120)
    expert = normalised_distances(_imitator_states(200)[::4])
    rewards, _ = gw_rewards(states, expert, max_points=50)  # stride 3: 40 representatives
    assert len(rewards) == 120
    np.testing.assert_array_equal(rewards[0::3], rewards[1::3])
    np.testing.assert_array_equal(rewards[0::3], rewards[2::3])


def _episodes_batch(*episodes) -> dict:
    """One env's rollout: (states, actions) episodes back to back, each ended."""
    states, actions = np.vstack([e[0] for e in episodes]), np.vstack([e[1] for e in episodes])
    dones = np.zeros(len(states), dtype=bool)
    dones[np.cumsum([len(e[0]) for e in episodes]) - 1] = True
    return {"observations": states, "actions": actions, "dones": dones,
            "segment_ids": segment_ids(dones[:, None]).reshape(-1),
            "env_ids": np.zeros(len(states), dtype=np.int64)}


def _rollout(per_env: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> dict:
    """A vec-env rollout flattened time-major (row t * n_envs + e) from each env's (states,
    actions, dones), all of the same length, as the core's loop hands it over."""
    states, actions, dones = (np.stack([env[k] for env in per_env], axis=1) for k in range(3))
    n_steps, n_envs = dones.shape
    return {"observations": states.reshape(n_steps * n_envs, -1),
            "actions": actions.reshape(n_steps * n_envs, -1), "dones": dones.reshape(-1),
            "segment_ids": segment_ids(dones).reshape(-1),
            "env_ids": np.broadcast_to(np.arange(n_envs), (n_steps, n_envs)).reshape(-1)}


def _random_actions(n: int, seed: int = 2) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, size=(n, 3))


def _standing(expert, seed: int, n: int = 1000) -> tuple[np.ndarray, np.ndarray]:
    """Hopper standing still: the expert's first state held with a tiny drift, its first action held."""
    rng = np.random.default_rng(seed)
    states = expert.states[0] + np.cumsum(rng.normal(scale=1e-3, size=(n, expert.states.shape[1])), axis=0)
    actions = np.clip(expert.actions[0] + rng.normal(scale=0.05, size=(n, expert.actions.shape[1])), -1, 1)
    return states, actions


def _model(episode, **cfg) -> GwilRewardModel:
    return GwilRewardModel(episode.states[:-1], episode.actions, {**CFG, **cfg})


@pytest.mark.parametrize("variant", [{}, {"integral_weight": 10.0}, {"start_anchor_mass": 0.5},
                                     {"sorted_state_weight": 0.2}])
def test_rewards_under_shuffle_equal_clean_and_differ_under_normal(demos, variant):
    batch = _episodes_batch((_imitator_states(120), _random_actions(120)),
                            (_imitator_states(80), _random_actions(80)))
    out = {}
    for noise, d in demos.items():
        model = _model(d.episodes[0], max_points=250, expert_points=250, **variant)
        out[noise] = (model.rewards(batch), model.expert_distances)
    assert not np.allclose(demos["none"].episodes[0].states, demos["shuffle"].episodes[0].states)
    np.testing.assert_allclose(out["shuffle"][1], out["none"][1], atol=1e-12)
    np.testing.assert_allclose(out["shuffle"][0], out["none"][0], atol=1e-9)
    assert np.abs(out["normal"][0] - out["none"][0]).max() > 1e-3


def test_the_start_anchor_holds_its_mass_is_matched_and_at_mass_0_changes_nothing():
    """`with_start_anchor`: the first point repeated in front with `mass` of a marginal that sums to
    1; between two copies of one geometry the two anchors are coupled with each other (all of their
    mass) and every raw reward is 0; at mass 0 points, coupling and rewards are the original's."""
    states = _imitator_states(60)
    anchored, marginal = with_start_anchor(states, 0.5)
    np.testing.assert_array_equal(anchored[0], states[0])
    np.testing.assert_array_equal(anchored[1:], states)
    assert marginal[0] == 0.5 and marginal.sum() == pytest.approx(1.0) and np.allclose(marginal[1:], 0.5 / 60)
    expert = normalised_distances(anchored)
    coupling = gw_coupling(expert, expert, marginal, marginal)
    assert coupling[0, 0] + coupling[0, 1] == pytest.approx(0.5, abs=1e-9)  # the anchor and its twin
    rewards, gw = gw_rewards(states, expert, max_points=250, anchor_mass=0.5, expert_marginal=marginal)
    assert len(rewards) == 60 and gw == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(rewards, 0.0, atol=1e-9)
    unanchored, none = with_start_anchor(states, 0.0)
    assert unanchored is states and none is None
    plain = normalised_distances(states[::2])
    np.testing.assert_array_equal(gw_rewards(states, plain, 30, anchor_mass=0.0)[0], gw_rewards(states, plain, 30)[0])


def test_coupling_under_shuffle_equals_clean(demos):
    da = normalised_distances(_imitator_states(100))
    couplings = {n: gw_coupling(da, normalised_distances(d.episodes[0].states[1:][::4])) for n, d in demos.items()}
    np.testing.assert_allclose(couplings["shuffle"], couplings["none"], atol=1e-9)
    assert np.abs(couplings["normal"] - couplings["none"]).max() > 1e-4


def test_segment_ids_split_at_episode_ends_per_env():
    dones = np.array([[0, 0], [1, 0], [0, 0], [0, 1], [1, 0]], dtype=bool)
    np.testing.assert_array_equal(segment_ids(dones), [[0, 5], [0, 5], [1, 5], [1, 5], [1, 6]])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_an_expert_episode_earns_over_1_2x_a_standing_one(demos, seed):
    """The former reward (1 - n c_i) gave 990.8 against 977.5-982.5 (-1%): PPO learned to stand."""
    reference, expert = demos["none"].episodes
    episodes = [(expert.states[:-1], expert.actions), _standing(reference, seed)]
    model = _model(reference)
    rewards = model.rewards(_episodes_batch(*episodes))  # a first rollout: standardised on itself
    model.update(_episodes_batch(*episodes), 0.0)
    assert (rewards > 0).all()  # surviving a step always earns: falling is never the better deal
    assert rewards[:1000].sum() > 1.2 * rewards[1000:].sum()
    # the imitator stuck standing: a buffer of standing episodes, then the two again
    standing_rollout = _episodes_batch(_standing(reference, seed + 10), _standing(reference, seed + 20))
    model.rewards(standing_rollout)
    model.update(standing_rollout, 0.0)
    rewards = model.rewards(_episodes_batch(*episodes))
    assert rewards[:1000].sum() > 1.2 * rewards[1000:].sum()


def test_changing_the_actions_changes_the_rewards(demos):
    reference, expert = demos["none"].episodes
    states = expert.states[:-1]
    own, random = (states, expert.actions), (states, _random_actions(len(states)))
    clean = _model(reference).raw_rewards(_episodes_batch(own))[0]
    other = _model(reference).raw_rewards(_episodes_batch(random))[0]
    assert np.abs(clean - other).max() > 1e-2
    assert clean.mean() > other.mean() + 5e-3  # the expert's own actions in its states align better
    both = _model(reference).rewards(_episodes_batch(own, random))  # and earn more, standardised together
    assert both[:len(states)].sum() > both[len(states):].sum()


@pytest.mark.parametrize("variant", [{}, {"integral_weight": 10.0},
                                     {"integral_weight": 10.0, "integral_horizon": "episode"},
                                     {"start_anchor_mass": 0.5}])
def test_an_episode_split_across_rollouts_gets_its_whole_rewards_for_the_later_piece(demos, variant):
    """Two envs, rollouts of 150 steps after a warm-up one. Env 0: episode A (50 steps), E (100 +
    120 steps: cut by the first rollout's end), F (open). Env 1: G, 400 steps over three rollouts.
    With the integral block, the carried steps are what its running sum starts from; with the
    start anchor, the carried first step is the anchor."""
    reference, expert = demos["none"].episodes
    rng = np.random.default_rng(3)
    s = expert.states[:-1] + rng.normal(scale=0.05, size=expert.states[:-1].shape)
    a = np.clip(expert.actions + rng.normal(scale=0.3, size=expert.actions.shape), -1, 1)
    env0 = np.r_[np.arange(50), np.arange(100, 320), np.arange(400, 580)]  # A, E, F: 450 steps
    env1 = np.arange(500, 950)  # G (500-899), then H (open)
    done0, done1 = np.isin(env0, [49, 319]), env1 == 899
    rollouts = [_rollout([(s[env0[k]], a[env0[k]], done0[k]), (s[env1[k]], a[env1[k]], done1[k])])
                for k in (slice(0, 150), slice(150, 300), slice(300, 450))]

    def whole(model, first: int, end: int) -> np.ndarray:
        """The rewards `model` gives the episode s[first:end] coupled whole, in an env with no carry."""
        batch = _episodes_batch((s[first:end], a[first:end]))
        batch["env_ids"][:] = 99
        return copy.deepcopy(model).rewards(batch)

    model = _model(reference, **variant)
    warm_up = _rollout([(s[k:k + 60], a[k:k + 60], np.arange(60) % 30 == 29) for k in (0, 600)])
    model.rewards(warm_up)
    model.update(warm_up, 0.0)  # now the state scale and the standardiser come from earlier rollouts
    first = model.rewards(rollouts[0])
    # E's first piece (env 0, steps 50-149) gets the rewards of E so far (its first 100 steps)
    np.testing.assert_allclose(first[0::2][50:], whole(model, 100, 200), rtol=0, atol=1e-12)
    model.update(rollouts[0], 0.0)
    second = model.rewards(rollouts[1])
    # E's later piece (env 0, steps 0-119) gets what the whole of E gets for those steps
    np.testing.assert_allclose(second[0::2][:120], whole(model, 100, 320)[100:], rtol=0, atol=1e-12)
    assert np.abs(second[0::2][:120] - whole(model, 200, 320)).max() > 1e-3  # not the piece alone
    model.update(rollouts[1], 0.0)
    third = model.rewards(rollouts[2])
    np.testing.assert_allclose(third[1::2][:100], whole(model, 500, 900)[300:], rtol=0, atol=1e-12)
    np.testing.assert_allclose(third[0::2], whole(model, 400, 580)[30:], rtol=0, atol=1e-12)


def test_standardised_by_the_demonstrations_standing_earns_nothing(demos):
    """`reward_reference: demonstrations`: the zero point is an expert step (the raw rewards of
    other demonstrations against the imitated one), not the imitator's own average, so a standing
    imitator is not paid for surviving however long it stands."""
    clean = noisy_demonstrations("hopper", "none", seed=0, episodes=4)
    others = [(e.states[:-1], e.actions) for e in clean.episodes[2:4]]
    model = GwilRewardModel(clean.episodes[0].states[:-1], clean.episodes[0].actions,
                            {**CFG, "reward_reference": "demonstrations"}, others)
    expert = clean.episodes[1]
    for seed in (0, 1):
        episodes = [(expert.states[:-1], expert.actions), _standing(clean.episodes[0], seed)]
        rewards = model.rewards(_episodes_batch(*episodes))
        expert_sum, standing_sum = rewards[:1000].sum(), rewards[1000:].sum()
        assert expert_sum > 300 and standing_sum < 0.1 * expert_sum, (expert_sum, standing_sum)
        model.update(_episodes_batch(*episodes), 0.0)  # the imitator's steps move nothing
    with pytest.raises(ValueError, match="needs demonstrations"):
        GwilRewardModel(expert.states[:-1], expert.actions, {**CFG, "reward_reference": "demonstrations"})


def test_in_the_experts_unit_a_shrunk_motion_is_far_from_the_expert(demos):
    """Divided by its own maximum distance, an episode doing the expert's motion at a tenth of its
    size is the expert episode to GW (the same distance exactly: a policy that barely sways along
    the expert's orbit scores as the expert); in the expert trajectory's unit (`distance_scale:
    expert_max`) it is ~10x as far (measured 9.9x): how far a policy moves counts."""
    reference, expert = demos["none"].episodes
    states, actions = expert.states[:-1], expert.actions
    centre = states.mean(0)
    shrunk = (centre + 0.1 * (states - centre), 0.1 * actions)
    ratios = {}
    for scale in ("episode_max", "expert_max"):
        model = _model(reference, distance_scale=scale)
        _, gws, _ = model.raw_rewards(_episodes_batch((states, actions), shrunk))
        ratios[scale] = gws[1] / gws[0]
    assert ratios["episode_max"] == pytest.approx(1.0, abs=1e-9) and ratios["expert_max"] > 5, ratios


def test_the_reward_map_is_sigmoid_softplus_or_identity_of_the_standardised_reward_at_its_temperature():
    from algorithms.gwil import RewardStandardiser
    raw = np.array([-1.0, 0.0, 1.0])  # mean 0, std sqrt(2/3): z = raw * sqrt(3/2)
    z = raw / (np.sqrt(2 / 3) + 1e-8)
    np.testing.assert_allclose(RewardStandardiser(10)(raw), 1 / (1 + np.exp(-z)), rtol=1e-12)
    np.testing.assert_allclose(RewardStandardiser(10, reward_map="softplus")(raw), np.log1p(np.exp(z)), rtol=1e-12)
    np.testing.assert_allclose(RewardStandardiser(10, reward_map="identity")(raw), z, rtol=1e-12)
    np.testing.assert_allclose(RewardStandardiser(10, temperature=3.0)(raw), 1 / (1 + np.exp(-z / 3)), rtol=1e-12)
    with pytest.raises(ValueError, match="unknown reward_map 'tanh'; valid: sigmoid, softplus, identity"):
        RewardStandardiser(10, reward_map="tanh")


def test_an_absorbing_reward_is_paid_on_terminating_steps_only(demos):
    """DAC's absorbing state for a sign-neutral reward: a termination is paid the absorbing state's
    z for the rest of the discounted horizon, gamma / (1 - gamma) * z; a time-limit end is not."""
    expert = demos["none"].episodes[0]
    batch = _episodes_batch((_imitator_states(60), _random_actions(60)),
                            (_imitator_states(40), _random_actions(40, seed=3)))
    batch["truncated"] = np.zeros(100, dtype=bool)
    batch["truncated"][99] = True  # the second episode hits the time limit, the first falls
    plain = _model(expert, reward_map="identity").rewards(batch)
    absorbing = GwilRewardModel(expert.states[:-1], expert.actions,
                                {**CFG, "reward_map": "identity", "absorbing_reward": -10.0}, gamma=0.99).rewards(batch)
    expected = plain.copy()
    expected[59] += 0.99 / 0.01 * -10.0
    np.testing.assert_allclose(absorbing, expected, rtol=1e-12)


def test_the_imitator_unit_runs_freezes_at_the_first_rollout_or_is_the_experts(demos):
    """A standing imitator's running unit shrinks to its own sway, which blows the sway up to the
    expert's size; `first_rollout` keeps the first rollout's unit, `expert` the expert's own."""
    expert = demos["none"].episodes[0]
    wide = _episodes_batch((_imitator_states(200), _random_actions(200)))
    narrow = _episodes_batch((0.01 * _imitator_states(200), _random_actions(200)))
    from algorithms.gwil import total_std
    units = {}
    for unit in ("running", "first_rollout", "expert"):
        model = _model(expert, imitator_unit=unit)
        first = model.state_scale(wide)
        for batch in (wide, *[narrow] * 30):
            model.rewards(batch)
            model.update(batch, 0.0)
        units[unit] = (first, model.state_scale(narrow))
    assert units["running"][0] == pytest.approx(total_std(wide["observations"]))
    assert units["running"][1] < 0.5 * units["running"][0]  # it follows the narrow rollouts down
    assert units["first_rollout"] == pytest.approx((total_std(wide["observations"]),) * 2)
    assert units["expert"] == pytest.approx((total_std(expert.states[:-1]),) * 2)


def test_the_shipped_defaults_pay_the_experts_size_however_long_the_imitator_stands():
    """gwil.yaml's defaults (distances in the expert's unit, the imitator's states in the expert's
    unit): the expert's own episode earns far more than the same motion at half its size or a
    standing episode, and still does after many rollouts of standing (the running unit shrinks
    instead: the test above). With the first rollout's unit (a random policy's states, about half
    the expert's spread) the half-size motion is what earns, and the expert's own episode nothing."""
    from algorithms.base import env_settings
    from algorithms.gwil import GwilSettings
    from datasets.anchor import random_episodes
    clean = noisy_demonstrations("hopper", "none", seed=0, episodes=5)
    others = [(e.states[:-1], e.actions) for e in clean.episodes[2:5]]
    first = _episodes_batch(*[(e.states[:-1], e.actions) for e in random_episodes("hopper", 0, 2048).episodes])
    expert = clean.episodes[1]
    centre = expert.states[:-1].mean(0)
    half_size = (centre + (expert.states[:-1] - centre) / 2.2, expert.actions)
    probe = _episodes_batch((expert.states[:-1], expert.actions), half_size, _standing(clean.episodes[0], 1))
    standing = _episodes_batch(_standing(clean.episodes[0], 0))
    paid = {}
    for unit in ("expert", "first_rollout"):
        cfg = {**env_settings("gwil.yaml", "hopper", GwilSettings), "imitator_unit": unit}
        model = GwilRewardModel(clean.episodes[0].states[:-1], clean.episodes[0].actions, cfg, others, gamma=0.99)
        model.rewards(first)
        model.update(first, 0.0)
        before = model.rewards(probe)
        for _ in range(20):
            model.rewards(standing)
            model.update(standing, 0.0)
        after = model.rewards(probe)
        paid[unit] = [(r[:1000].sum(), r[1000:2000].sum(), r[2000:].sum()) for r in (before, after)]
    assert env_settings("gwil.yaml", "hopper", GwilSettings)["imitator_unit"] == "expert"
    for expert_sum, half_sum, standing_sum in paid["expert"]:
        assert expert_sum > 300 and expert_sum > 10 * half_sum and expert_sum > 1000 * standing_sum, paid["expert"]
    assert paid["expert"][1] == pytest.approx(paid["expert"][0])  # a fixed unit: standing changes nothing
    assert all(half_sum > 10 * expert_sum for expert_sum, half_sum, _ in paid["first_rollout"]), paid["first_rollout"]


def _paid_expert_in_place_and_standing(setting: str, values: tuple[float, ...], **fixed) -> dict[float, list[float]]:
    """For each value of a GWIL setting (over gwil.yaml's Hopper defaults and `fixed`): what an
    expert episode, the same episode with its forward velocity (Hopper's observation 5) centred (a
    hop in place) and a hold of the first state earn, per 1,000 steps, against demonstration 0, in
    a first rollout (where the defaults' ramped sorted-state term is still off)."""
    from algorithms.base import env_settings
    from algorithms.gwil import GwilSettings
    clean = noisy_demonstrations("hopper", "none", seed=0, episodes=5)
    others = [(e.states[:-1], e.actions) for e in clean.episodes[2:5]]
    expert = clean.episodes[1]
    in_place = expert.states[:-1] - np.eye(11)[5] * expert.states[:-1, 5].mean()
    batch = _episodes_batch((expert.states[:-1], expert.actions), (in_place, expert.actions),
                            _standing(clean.episodes[0], 0))
    paid = {}
    for value in values:
        cfg = {**env_settings("gwil.yaml", "hopper", GwilSettings), **fixed, setting: value}
        model = GwilRewardModel(clean.episodes[0].states[:-1], clean.episodes[0].actions, cfg, others, gamma=0.99)
        rewards = model.rewards(batch)
        paid[value] = [rewards[k * 1000:(k + 1) * 1000].sum() for k in range(3)]
    return paid


def test_the_integral_block_sees_the_forward_speed_that_gw_on_states_cannot():
    """GW compares distances, so a constant added to a coordinate changes nothing: the expert's
    episode with its forward velocity centred, a hop in place, earns exactly the expert's reward.
    The running sum of the states (for the velocity, the distance travelled) tells them apart: at
    weight 10 the expert earns >3x its centred copy, and standing still nothing."""
    paid = _paid_expert_in_place_and_standing("integral_weight", (0.0, 10.0))
    assert paid[0.0][0] == pytest.approx(paid[0.0][1], rel=1e-9), paid  # blind to the forward speed
    expert_sum, in_place_sum, standing_sum = paid[10.0]
    assert expert_sum > 3 * in_place_sum and expert_sum > 1000 * standing_sum, paid


def test_sorted_states_see_the_forward_speed_and_keep_a_permutation_invariant():
    """The fused term on sorted states sees each value's level, which distances cannot: the hop in
    place (paid exactly the expert's reward by GW alone) earns less than the expert's own at
    weight 0.2, and a hold of the first state nearly nothing; the term's costs of the expert's own
    points against themselves are zero on the diagonal, and a permutation of the states' coordinates
    leaves them unchanged."""
    from algorithms.gwil import SortedStateTerm
    paid = _paid_expert_in_place_and_standing("sorted_state_weight", (0.0, 0.2), **CONSTANT_WEIGHT)
    assert paid[0.0][0] == pytest.approx(paid[0.0][1], rel=1e-9), paid  # GW alone: blind to the speed
    expert_sum, in_place_sum, standing_sum = paid[0.2]
    # measured: 507.6 against 412.5 (1.23x) and 26.2
    assert expert_sum > 1.15 * in_place_sum and expert_sum > 10 * standing_sum, paid
    points = np.random.default_rng(0).normal(size=(30, 5))
    term = SortedStateTerm.from_expert(points, 4, 0.2)
    np.testing.assert_allclose(np.diag(term.costs(points)), 0.0, atol=1e-12)
    assert term.costs(points[:, [3, 1, 0, 2, 4]]) == pytest.approx(term.costs(points))  # a permutation of the states


def test_the_sorted_term_ramps_in_and_the_demonstrations_reference_moves_with_it():
    """Ramped from 40% to 80% of the budget, the sorted term is off before (rewards exactly GW
    alone's), at 60% half its weight and from 80% its full weight, each time paying what a model
    built at that constant weight pays (its demonstrations' reference recomputed with it)."""
    from algorithms.base import env_settings
    from algorithms.gwil import GwilSettings
    clean = noisy_demonstrations("hopper", "none", seed=0, episodes=5)
    others = [(e.states[:-1], e.actions) for e in clean.episodes[2:5]]
    batch = _episodes_batch((clean.episodes[1].states[:-1], clean.episodes[1].actions), _standing(clean.episodes[0], 0))
    defaults = {**env_settings("gwil.yaml", "hopper", GwilSettings), **CONSTANT_WEIGHT}

    def model(**cfg) -> GwilRewardModel:
        return GwilRewardModel(clean.episodes[0].states[:-1], clean.episodes[0].actions, {**defaults, **cfg},
                               others, gamma=0.99)

    ramped = model(sorted_state_weight=0.2, sorted_state_ramp_from=0.4, sorted_state_ramp_to=0.8)
    np.testing.assert_allclose(ramped.rewards(batch), model(sorted_state_weight=0.0).rewards(batch), rtol=1e-12)
    for progress, weight in ((0.3, 0.0), (0.6, 0.1), (0.8, 0.2), (1.0, 0.2)):  # a rollout's rewards: the share
        assert ramped.update(batch, progress)["gw_sorted_share"] == pytest.approx(weight)  # set after the last
        constant = model(sorted_state_weight=weight)
        np.testing.assert_allclose(ramped.rewards(batch), constant.rewards(batch), rtol=1e-12)
    with pytest.raises(ValueError, match="sorted_state_ramp_from"):
        model(sorted_state_weight=0.2, sorted_state_ramp_from=0.8, sorted_state_ramp_to=0.4)


def test_the_probe_scores_a_saved_policy_the_demonstrations_and_standing(tmp_path):
    """`python -m algorithms.gwil_probe`: a saved policy's episode is stepped in the env (an untrained
    policy falls before 1,000 steps), the six demonstrations earn about the sigmoid's half per
    step, standing nothing."""
    import torch

    from algorithms.gwil_probe import scored_episodes
    from algorithms.mlp import mlp
    from algorithms.policy_io import from_mlp
    torch.manual_seed(0)
    from_mlp(mlp(11, [8], 3), torch.zeros(11), torch.ones(11), -np.ones(3, np.float32),
             np.ones(3, np.float32)).save(tmp_path)
    cfg = ALGORITHMS["gwil"].reward_model_config("hopper", {})
    rows = dict(scored_episodes("hopper", "none", 0, [tmp_path], cfg))
    policy = rows.pop(f"policy {tmp_path.name}")
    standing = rows.pop("standing (first state held)")
    assert 0 < policy["steps"] < 1000 and policy["return"] > 0 and 0 <= policy["reward"] < policy["steps"]
    assert len(rows) == 6 and all(0.4 * r["steps"] < r["reward"] < 0.7 * r["steps"] for r in rows.values()), rows
    assert standing["reward"] < 1.0


def test_under_combined_noise_the_nearest_demonstrations_standardise_as_clean_ones_do():
    """Under combined noise the demonstrations after the imitated one may carry other operators,
    and their raw rewards against it spread ~95x as wide as clean ones (seed 0), which flattens the
    reward; the nearest demonstrations by GW distance spread as the clean ones do."""
    spread = {}
    for noise, choice in (("none", "next"), ("combined", "next"), ("combined", "nearest")):
        episodes = noisy_demonstrations("hopper", noise, seed=0).episodes
        candidates = episodes[1:4] if choice == "next" else episodes[1:]
        model = GwilRewardModel(episodes[0].states[:-1], episodes[0].actions,
                                ALGORITHMS["gwil"].reward_model_config("hopper", {"reference_choice": choice}),
                                [(e.states[:-1], e.actions) for e in candidates], gamma=0.99)
        spread[noise, choice] = model.standardiser.reference.std()
    clean = spread["none", "next"]
    assert spread["combined", "next"] > 20 * clean and 0.5 * clean < spread["combined", "nearest"] < 2 * clean, spread


def test_the_fingerprint_digests_each_stage_and_moves_only_where_a_setting_acts():
    """`gwil_probe --fingerprint`, to compare machines stage by stage: a pure function of the spec,
    and a setting that acts only after the coupling (the reward map) changes only the last line."""
    from algorithms.gwil_probe import fingerprint
    cfg = ALGORITHMS["gwil"].reward_model_config("hopper", {})
    first = fingerprint("hopper", "none", 0, cfg)
    assert list(first) == ["expert distances", "episode distances", "coupling", "step costs", "raw rewards",
                           "reference", "rewards"]
    assert fingerprint("hopper", "none", 0, cfg) == first and all(len(v) == 12 for v in first.values())
    identity = ALGORITHMS["gwil"].reward_model_config("hopper", {"reward_map": "identity"})
    mapped = fingerprint("hopper", "none", 0, identity)
    assert {k for k in first if mapped[k] != first[k]} == {"rewards"}
