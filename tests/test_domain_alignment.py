"""The domain-adversarial reward model (DIDA, TPIL) aligns the domains and transfers its reward
across them: Hopper's real demonstrations, the reward model alone (algorithms/alignment_probe.py).

Each test runs the shipped defaults (`dida.yaml`); the first runs' settings (`LEGACY`) fail
them (docs/dida.md, "Alignment settings", has the figures). A probe round is the reward model's
real update, ~1 s on one core, so most multi-round probes run seed 0 in the default run and seed 1
as well under `-m slow` (`tox -e slow`); the ranking under shuffle pools three seeds in the default
run, because one seed's answer moves with the CPU's float arithmetic.
"""
import numpy as np
import pytest
import torch

from algorithms import ALGORITHMS
from algorithms.alignment_probe import probe_data, run_probe
from algorithms.core.domain import noise_accuracy
from algorithms.domain_adversarial import DomainAdversarialRewardModel
from datasets.anchor import shuffle_anchor


def clean_batch(data, n, seed):
    rows = np.random.default_rng(seed).integers(len(data.imitator["observations"]), size=n)
    return {k: data.imitator[k][rows] for k in ("observations", "next_observations")}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_clean_and_noisy_expert_embeddings_have_the_same_scale_at_round_1(seed):
    """Under shuffle, the clean expert (as the imitator) and the noisy expert: mean ||G_f(s)||
    within 2x of each other after one round (the first runs: 5-8x)."""
    data = probe_data("hopper", "shuffle", seed, "expert")
    cfg = ALGORITHMS["dida"].config("hopper")
    torch.manual_seed(seed)  # the networks' initialisation, as a run seeds it (not the previous test's state)
    model = DomainAdversarialRewardModel(data.expert, data.anchor, cfg, seed)
    stats = model.update(clean_batch(data, cfg["batch_size"], seed), progress=0.0)
    with torch.no_grad():
        clean = model.embed(torch.as_tensor(data.heldout_expert["observations"], dtype=torch.float32), "imitator")
        noisy = model.embed(torch.as_tensor(data.expert["observations"], dtype=torch.float32), "noisy")
    ratio = float(clean.norm(dim=-1).mean() / noisy.norm(dim=-1).mean())
    assert 0.5 < ratio < 2.0
    assert 0.5 < stats["embedding_norm_ratio"] < 2.0


ORACLE_ROUNDS = 25  # measured: p_acc reaches 0.67 at round 9 (seed 0) and 18 (seed 1)
PROBE_SEEDS = [0, pytest.param(1, marks=pytest.mark.slow)]


@pytest.mark.parametrize("seed", PROBE_SEEDS)
def test_a_perfect_imitator_does_not_lose_the_domain_game(seed):
    """The clean expert's own transitions as the imitator under shuffle: within rounds 11-25
    (D_n trained for 10 rounds first) p_acc comes down to <= 0.8 (the first runs: 0.88-1.00 over
    those rounds, alpha at 0.01-0.05)."""
    res = run_probe("hopper", "shuffle", seed, "expert", ORACLE_ROUNDS)
    p_acc = [t["p_acc"] for t in res["trajectory"][10:]]
    assert min(p_acc) <= 0.8, p_acc


# Under shuffle the ranking oscillates from round to round (adversarial training), and a run's
# whole trajectory moves with the last bits of its float arithmetic (another CPU's kernels): one
# round's AUC went from 0.84 to 0.42 (seed 1, round 40) and one seed's mean over rounds 45-60
# from 0.85 to 0.63 (seed 0, ATEN_CPU_CAPABILITY=default). Pooled over three seeds that mean was
# 0.81 and 0.78 (docs/dida.md, "The ranking test"), so the test pools them: ~180 probe rounds.
RANKING_SEEDS = (0, 1, 2)
RANKING_WINDOW = (45, 50, 55, 60)
# Without noise: AUC 0.97 / 0.98 at round 10, 0.999 at 15 (seeds 0 / 1), so it stops at 15.
CLEAN_RANKING_ROUND = 15


def test_under_shuffle_the_reward_ranks_clean_expert_above_clean_random_transitions():
    """Trained against a clean random-policy imitator, the reward ranks held-out clean expert
    transitions above held-out clean random ones: AUC > 0.7 averaged over RANKING_WINDOW and
    RANKING_SEEDS (the first runs: AUC 0.01-0.03; 8 G_f + D_p and 5 D_n steps per round: 0.37 /
    0.52 at round 40, expected to fail until the reward model took 4x the steps per round)."""
    aucs = {seed: run_probe("hopper", "shuffle", seed, "random", max(RANKING_WINDOW), RANKING_WINDOW)["auc"]
            for seed in RANKING_SEEDS}
    assert np.mean([list(auc.values()) for auc in aucs.values()]) > 0.7, aucs


@pytest.mark.parametrize("seed", PROBE_SEEDS)
def test_without_noise_the_reward_ranks_clean_expert_above_clean_random_transitions(seed):
    """The same without noise, where the domains are one: AUC > 0.9 at CLEAN_RANKING_ROUND."""
    res = run_probe("hopper", "none", seed, "random", CLEAN_RANKING_ROUND, (CLEAN_RANKING_ROUND,))
    assert res["auc"][CLEAN_RANKING_ROUND] > 0.9


def toy_model(cfg_overrides, seed=0):
    rng = np.random.default_rng(seed)
    obs = rng.normal(3.0, 0.5, size=(600, 4))
    expert = {"observations": obs, "next_observations": obs + 0.1, "actions": np.zeros((600, 1))}
    imitator = {"observations": rng.normal(-3.0, 0.5, size=(600, 4)) @ np.diag([1, 3, 0.3, 1])}
    imitator["next_observations"] = imitator["observations"] + 0.1
    cfg = {**ALGORITHMS["dida"].config("hopper"), "batch_size": 256, "encoder_hidden": [32],
           "disc_hidden": [32], "embedding_dim": 4, **cfg_overrides}
    return DomainAdversarialRewardModel(expert, shuffle_anchor(expert, seed), cfg, seed), imitator


def adam_steps(opt):
    return {int(opt.state[p]["step"]) for group in opt.param_groups for p in group["params"]}


@pytest.mark.parametrize("k,m,every,n_disc", [(1, 256, 1, 5), (4, 64, 1, 5), (8, 64, 5, 1), (3, 200, 2, 3)])
def test_update_counts_per_round_as_configured(k, m, every, n_disc):
    model, imitator = toy_model({"policy_updates_per_round": k, "policy_minibatch_size": m,
                                 "noise_disc_every": every, "noise_disc_updates": n_disc})
    rounds = 7
    updated = [model.update(imitator, progress=0.5)["noise_disc_updated"] for _ in range(rounds)]
    assert adam_steps(model.opt_main) == {k * rounds}
    due = len(range(0, rounds, every))  # rounds 1, 1 + every, ...
    assert adam_steps(model.opt_noise) == {n_disc * due}
    assert updated == [float(r % every == 0) for r in range(rounds)]


def test_joint_noise_disc_also_learns_from_every_encoder_step():
    """`adversarial_noise_disc: joint` (DANN's form): D_n takes its per-round steps and one more
    with each G_f + D_p minibatch step, from the same loss the encoder's reversed gradient comes from."""
    k, n_disc, rounds = 4, 3, 5
    model, imitator = toy_model({"policy_updates_per_round": k, "policy_minibatch_size": 64,
                                 "noise_disc_every": 1, "noise_disc_updates": n_disc,
                                 "adversarial_noise_disc": "joint"})
    for _ in range(rounds):
        model.update(imitator, progress=0.5)
    assert adam_steps(model.opt_main) == {k * rounds}
    assert adam_steps(model.opt_noise) == {(n_disc + k) * rounds}


@pytest.mark.parametrize("m,expected", [(None, 6 * 256), (100, 100), (5000, 6 * 256)])
def test_each_noise_disc_step_fits_its_minibatch(m, expected):
    """`noise_disc_minibatch_size`: each of D_n's steps sees that many of the round's 6 N embeddings
    (all of them when unset or larger); p_acc is still measured on all of them."""
    n_disc = 3
    model, imitator = toy_model({"noise_disc_updates": n_disc, "noise_disc_minibatch_size": m,
                                 "policy_updates_per_round": 1, "policy_minibatch_size": 256})
    rows: list[int] = []
    model.noise_disc.register_forward_hook(
        lambda module, args, out: rows.append(len(args[0])) if torch.is_grad_enabled() else None)
    model.update(imitator, progress=0.5)
    assert rows[:n_disc] == [expected] * n_disc  # then the adversarial pass of G_f's step (6 x 256)
    assert adam_steps(model.opt_noise) == {n_disc}


def test_a_noise_disc_minibatch_must_hold_rows():
    with pytest.raises(ValueError, match="noise_disc_minibatch_size must be a positive number of rows or null, got 0"):
        toy_model({"noise_disc_minibatch_size": 0})


def test_defaults_follow_the_documented_reading():
    cfg = ALGORITHMS["dida"].config("hopper")
    # four passes over the round's N rows in minibatches of 256, and D_n 4 x the paper's steps
    assert cfg["policy_updates_per_round"] * cfg["policy_minibatch_size"] == 4 * cfg["batch_size"]
    assert cfg["noise_disc_updates"] == 4 * 5
    assert cfg["p_acc_timing"] == "before_update" and cfg["input_scaling"] == "global"
    tpil = ALGORITHMS["tpil"].config("hopper")
    for key in ("input_scaling", "policy_updates_per_round", "policy_minibatch_size",
                "noise_disc_every", "noise_disc_updates", "p_acc_timing", "adversarial_noise_disc"):
        assert tpil[key] == cfg[key], key


def test_p_acc_of_a_d_n_that_calls_everything_noisy_is_two_thirds():
    labels = torch.cat([torch.zeros(2 * 50), torch.ones(4 * 50)])
    assert noise_accuracy(torch.full((300,), 3.0), labels) == pytest.approx(2 / 3)
    # in the model: measured on the fresh embeddings before D_n's update, which here would teach
    # it the (easy) domains at once
    model, imitator = toy_model({"learning_rate": 3e-2, "noise_disc_updates": 30})
    last = model.noise_disc.net[-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.fill_(4.0)
    stats = model.update(imitator, progress=0.0)
    assert stats["p_acc"] == pytest.approx(2 / 3)
    assert stats["p_acc_after_update"] > 0.9  # D_n did learn this round; p_acc is not that


def test_the_mixed_probe_imitator_is_half_clean_expert_half_random():
    """The probe's `mixed` pool: every random-policy row, and as many distinct clean expert rows."""
    expert_pool, random_pool, mixed = (probe_data("hopper", "shuffle", 0, kind).imitator
                                       for kind in ("expert", "random", "mixed"))
    n = len(random_pool["observations"])
    assert len(mixed["observations"]) == 2 * n
    np.testing.assert_array_equal(mixed["actions"][n:], random_pool["actions"])
    expert_rows = {row.tobytes() for row in expert_pool["observations"]}
    first_half = {row.tobytes() for row in mixed["observations"][:n]}
    assert len(first_half) == n and first_half <= expert_rows


def test_at_alpha_zero_d_p_learns_from_the_anchor_alone():
    """`sar: false, fixed_alpha: 0`: a round runs with no imitator row among D_p's negatives, so
    D_p's accuracy on imitator rows is not reported, its accuracy on anchor rows is."""
    model, imitator = toy_model({"sar": False, "fixed_alpha": 0.0})
    stats = model.update(imitator, progress=0.5)
    assert stats["alpha"] == 0.0 and "policy_disc_acc_imitator" not in stats
    assert 0.0 <= stats["policy_disc_acc_anchor"] <= 1.0


def test_the_probe_refuses_a_setting_the_model_does_not_have():
    """A mistyped `--set` must not quietly probe the defaults; values are checked as a run's are."""
    assert ALGORITHMS["dida"].reward_model_config("hopper", {"input_scaling": "fixed"})["input_scaling"] == "fixed"
    with pytest.raises(ValueError,
                       match="--set input_scalng: no such reward-model setting of dida; valid: .*input_scaling"):
        ALGORITHMS["dida"].reward_model_config("hopper", {"input_scalng": "fixed"})
    with pytest.raises(ValueError, match=r"dida.yaml: sar_p is 1.0; expected a number in \(0, 1\)"):
        ALGORITHMS["dida"].reward_model_config("hopper", {"sar_p": 1.0})
    with pytest.raises(ValueError, match="no such reward-model setting of tpil"):
        ALGORITHMS["tpil"].reward_model_config("hopper", {"ppo": {"n_envs": 3}})
