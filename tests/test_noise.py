"""Exact properties of every noise operator (paper §3) and of the anchor buffers."""
import numpy as np
import pytest

from datasets.anchor import broken_pairing, random_anchor, random_episodes, shuffle_anchor
from datasets.demos import Demonstrations, Episode
from datasets.errors import UserError
from datasets.noise import NOISES, PAPER_NOISES, Combined, Linear, canonical_noise, draw_noise, parse_noise

DIM = 11


def make_episodes(n_episodes=8, length=30, dim=DIM, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.normal(size=(length + 1, dim)) for _ in range(n_episodes)]


def is_permutation_matrix(A):
    return (set(np.unique(A)) <= {0.0, 1.0} and np.all(A.sum(0) == 1) and np.all(A.sum(1) == 1))


@pytest.mark.parametrize("name", sorted(NOISES))
def test_never_mutates_and_keeps_shapes(name):
    episodes = make_episodes()
    before = [e.copy() for e in episodes]
    out = draw_noise(name, "hopper", DIM, 0)(episodes)
    for a, b, o in zip(episodes, before, out):
        np.testing.assert_array_equal(a, b)
        assert o.shape == a.shape and not np.shares_memory(o, a)


@pytest.mark.parametrize("name", sorted(NOISES))
def test_fixed_for_a_seed(name):
    episodes = make_episodes()
    first = draw_noise(name, "hopper", DIM, 3)(episodes)
    again = draw_noise(name, "hopper", DIM, 3)(episodes)
    for a, b in zip(first, again):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("name", sorted(set(NOISES) - {"none", "recorded"}))
def test_other_seed_other_operator(name):
    episodes = make_episodes()
    a = np.concatenate(draw_noise(name, "hopper", DIM, 0)(episodes))
    b = np.concatenate(draw_noise(name, "hopper", DIM, 1)(episodes))
    assert not np.allclose(a, b)


def test_other_env_other_operator():
    A0 = draw_noise("shuffle", "hopper", DIM, 0).A
    assert any(not np.array_equal(A0, draw_noise("shuffle", env, DIM, 0).A)
               for env in ("swimmer", "walker2d", "halfcheetah"))


@pytest.mark.parametrize("seed", range(20))
def test_shuffle_is_a_non_identity_permutation(seed):
    op = draw_noise("shuffle", "hopper", DIM, seed)
    assert isinstance(op, Linear) and is_permutation_matrix(op.A)
    assert not np.array_equal(op.A, np.eye(DIM)) and np.all(op.B == 0)
    ep = make_episodes(1)[0]
    perm = op.A.argmax(1)
    np.testing.assert_array_equal(op([ep])[0], ep[:, perm])


@pytest.mark.parametrize("seed", range(20))
def test_doubly_stochastic(seed):
    op = draw_noise("doubly-stochastic", "swimmer", 8, seed)
    A = op.A
    assert np.all(A >= 0)
    np.testing.assert_allclose(A.sum(0), 1.0, atol=1e-12)
    np.testing.assert_allclose(A.sum(1), 1.0, atol=1e-12)
    assert not is_permutation_matrix(A) and np.all(op.B == 0)


def test_normal_matrix_entries_are_standard_normal():
    op = draw_noise("normal", "hopper", 200, 0)
    assert np.all(op.B == 0)
    assert abs(op.A.mean()) < 0.02 and abs(op.A.std() - 1.0) < 0.02  # 40k draws: 5+ sigma margins


@pytest.mark.parametrize("mu,sigma", [(0.0, 0.1), (0.0, 1.0), (0.5, 0.5)])
def test_gaussian_is_per_sample_additive(mu, sigma):
    episodes = make_episodes(20, 100)
    noise = f"gaussian:mu={mu},sigma={sigma}"
    resid = np.concatenate(draw_noise(noise, "hopper", DIM, 0)(episodes)) - np.concatenate(episodes)
    n = resid.size
    assert abs(resid.mean() - mu) < 5 * sigma / np.sqrt(n)
    assert abs(resid.std() - sigma) < 0.03 * sigma
    assert len(np.unique(resid[:, 0])) == len(resid)  # a fresh draw for every state


def test_gaussian_fixed_is_one_offset():
    episodes = make_episodes()
    resid = np.concatenate(draw_noise("gaussian-fixed", "hopper", DIM, 0)(episodes)) - np.concatenate(episodes)
    np.testing.assert_allclose(resid, np.broadcast_to(resid[0], resid.shape), atol=1e-12)


def test_combined_splits_episodes_in_four_equal_parts():
    episodes = make_episodes(n_episodes=48, length=5)
    op = draw_noise("combined", "hopper", DIM, 0)
    assert isinstance(op, Combined)
    part = op.assignment(len(episodes))
    assert np.bincount(part).tolist() == [12, 12, 12, 12]
    out = op(episodes)
    for k, sub in enumerate(op.parts):
        idx = np.flatnonzero(part == k)
        for i, expected in zip(idx, sub([episodes[i] for i in idx])):
            np.testing.assert_array_equal(out[i], expected)
    kinds = [type(p).__name__ for p in op.parts]
    assert kinds == ["Linear", "Linear", "Linear", "PerSampleGaussian"]
    assert is_permutation_matrix(op.parts[0].A) and not is_permutation_matrix(op.parts[1].A)
    assert not np.array_equal(op.assignment(48), draw_noise("combined", "hopper", DIM, 1).assignment(48))


def test_a_combined_part_left_out_by_its_flag():
    """`combined:gaussian=0`: the other three operators, episodes split in three; plain `combined`
    keeps its spelling (so its runs' ids and operators); a flag other than 0 or 1, or every part
    left out, is refused."""
    op = draw_noise("combined:gaussian=0", "hopper", DIM, 0)
    assert [type(p).__name__ for p in op.parts] == ["Linear", "Linear", "Linear"]
    assert is_permutation_matrix(op.parts[0].A)
    assert np.bincount(op.assignment(48)).tolist() == [16, 16, 16]
    assert canonical_noise("combined") == "combined" and canonical_noise("combined:gaussian=1") == "combined"
    for bad in ("combined:gaussian=0.5", "combined:shuffle=0,doubly-stochastic=0,normal=0,gaussian=0"):
        with pytest.raises(UserError, match="each part's flag must be 0 .left out. or 1, and one part at least kept"):
            parse_noise(bad)


def test_time_varying_drifts_from_start_to_end():
    op = draw_noise("time-varying", "hopper", DIM, 0)
    ep = make_episodes(1)[0]
    out = op([ep])[0]
    np.testing.assert_allclose(out[0], op.A_start @ ep[0])
    np.testing.assert_allclose(out[-1], op.A_end @ ep[-1])
    assert not np.allclose(op.A_start, op.A_end)


def test_nonlinear_is_tanh_of_affine():
    op = draw_noise("nonlinear", "hopper", DIM, 0)
    ep = make_episodes(1)[0]
    np.testing.assert_allclose(op([ep])[0], np.tanh(ep @ op.A.T + op.B))


def test_dropout_zeroes_the_rate():
    episodes = make_episodes(20, 200)
    out = np.concatenate(draw_noise("dropout:rate=0.25", "hopper", DIM, 0)(episodes))
    zeros = out == 0
    assert abs(zeros.mean() - 0.25) < 0.01
    np.testing.assert_array_equal(out[~zeros], np.concatenate(episodes)[~zeros])


def test_observations_and_next_observations_share_the_operator():
    rng = np.random.default_rng(0)
    eps = tuple(Episode(rng.normal(size=(11, DIM)), rng.normal(size=(10, 3)), np.ones(10), True, False)
                for _ in range(4))
    demos = Demonstrations(eps, {})
    op = draw_noise("normal", "hopper", DIM, 0)
    noisy = demos.with_states(op(demos.states())).transitions()
    clean = demos.transitions()
    np.testing.assert_allclose(noisy["observations"], clean["observations"] @ op.A.T)
    np.testing.assert_allclose(noisy["next_observations"], clean["next_observations"] @ op.A.T)
    np.testing.assert_array_equal(noisy["actions"], clean["actions"])
    same_episode = noisy["episode_ids"][1:] == noisy["episode_ids"][:-1]
    np.testing.assert_array_equal(noisy["next_observations"][:-1][same_episode],
                                  noisy["observations"][1:][same_episode])


def test_parse_and_canonical_spelling():
    assert parse_noise("gaussian:sigma=0.5") == ("gaussian", {"mu": 0.0, "sigma": 0.5})
    assert canonical_noise("gaussian:sigma=0.1") == "gaussian"
    assert canonical_noise("gaussian:sigma=1,mu=0") == "gaussian:sigma=1"
    assert set(PAPER_NOISES) <= set(NOISES)
    for bad in ("gauss", "gaussian:scale=2", "gaussian:sigma=x", "gaussian:sigma=-1", "shuffle:rate=1"):
        with pytest.raises(UserError):
            parse_noise(bad)
    # an out-of-range value is named alone, with what was given
    with pytest.raises(UserError, match=r"^noise 'gaussian:sigma=-1': sigma must be >= 0, got -1$"):
        parse_noise("gaussian:sigma=-1")
    with pytest.raises(UserError, match=r"^noise 'dropout:rate=1.5': rate must be in \[0, 1\], got 1.5$"):
        parse_noise("dropout:rate=1.5")


def test_broken_pairing_never_pairs_an_index_with_itself():
    rng = np.random.default_rng(0)
    for n in (2, 3, 10, 1000):
        a, b = broken_pairing(n, rng)
        assert sorted(a) == list(range(n)) and sorted(b) == list(range(n)) and np.all(a != b)


def test_shuffle_anchor_is_a_permutation_with_pairs_broken():
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(500, DIM))
    nxt = rng.normal(size=(500, DIM))
    act = rng.normal(size=(500, 3))
    anchor = shuffle_anchor({"observations": obs, "next_observations": nxt, "actions": act}, seed=0)
    order = lambda x: x[np.lexsort(x.T)]
    np.testing.assert_array_equal(order(anchor["observations"]), order(obs))
    np.testing.assert_array_equal(order(anchor["next_observations"]), order(nxt))
    pairs = {(o.tobytes(), n.tobytes()) for o, n in zip(obs, nxt)}
    assert not any((o.tobytes(), n.tobytes()) in pairs
                   for o, n in zip(anchor["observations"], anchor["next_observations"]))


def test_random_anchor_goes_through_the_same_operator():
    clean = random_anchor("hopper", "none", 0, 300)
    noisy = random_anchor("hopper", "shuffle", 0, 300)
    A = draw_noise("shuffle", "hopper", clean["observations"].shape[1], 0).A
    assert len(noisy["observations"]) == 300
    np.testing.assert_array_equal(noisy["observations"], clean["observations"] @ A.T)
    np.testing.assert_array_equal(noisy["next_observations"], clean["next_observations"] @ A.T)
    np.testing.assert_array_equal(noisy["actions"], clean["actions"])


def test_random_anchor_rollouts_are_collected_once_per_env_and_seed():
    random_episodes.cache_clear()
    first = random_anchor("hopper", "normal", 5, 200)
    again = random_anchor("hopper", "normal", 5, 200)
    random_anchor("hopper", "shuffle", 5, 200)  # another noise reuses the same rollouts
    assert random_episodes.cache_info().misses == 1 and random_episodes.cache_info().hits == 2
    for key in first:
        np.testing.assert_array_equal(first[key], again[key])
    random_episodes.cache_clear()
    np.testing.assert_array_equal(random_anchor("hopper", "normal", 5, 200)["observations"], first["observations"])
