"""DIDA's parts with exact answers: gradient reversal, SAR, lambda schedule, DAS, and the labels."""
import math

import numpy as np
import pytest
import torch
from scipy import stats

from algorithms import ALGORITHMS
from algorithms.core.domain import adaptive_rate, confusion_distribution, das_mix, domain_weight, reverse_gradient
from algorithms.domain_adversarial import DomainAdversarialRewardModel
from datasets.anchor import shuffle_anchor


@pytest.mark.parametrize("lam", [0.0, 0.2, 0.5, 1.7])
def test_gradient_reversal_flips_and_scales(lam):
    x = torch.tensor([1.0, -2.0, 3.0], requires_grad=True)
    y = reverse_gradient(x, lam)
    assert torch.equal(y, x.detach())
    (y * torch.tensor([1.0, 10.0, 100.0])).sum().backward()
    assert torch.equal(x.grad, -lam * torch.tensor([1.0, 10.0, 100.0]))


def test_adaptive_rate_exact_values():
    p = 2 / 3
    assert adaptive_rate(0.0, p) == 0.01  # 0 clipped up
    assert adaptive_rate(p, p) == 0.99  # 1 clipped down
    assert adaptive_rate(1.0, p) == 0.01
    assert adaptive_rate(1 / 3, p) == pytest.approx(0.5)
    assert adaptive_rate(5 / 6, p) == pytest.approx(0.5)
    assert adaptive_rate(0.5, 0.5, clip=(0.0, 1.0)) == 1.0
    assert adaptive_rate(0.25, 1 / 3) == pytest.approx(0.75)
    assert adaptive_rate(0.9, 1 / 2) == pytest.approx(0.2)


def test_lambda_schedule():
    assert domain_weight(0.5, 0.0) == 0.0
    assert domain_weight(0.5, 1.0) == pytest.approx(0.5 * (2 / (1 + math.exp(-10)) - 1))
    assert domain_weight(0.2, 0.1) == pytest.approx(0.2 * (2 / (1 + math.exp(-1)) - 1))
    values = [domain_weight(0.5, q) for q in np.linspace(0, 1, 11)]
    assert all(a < b for a, b in zip(values, values[1:]))


def test_confusion_distribution_clips_and_normalises():
    p = confusion_distribution(torch.tensor([0.0, 0.5, 1.0, 0.3]))
    torch.testing.assert_close(p, torch.tensor([0.1, 0.5, 0.9, 0.3]) / 1.8)


def test_das_mix_replaces_alpha_n_anchor_rows_with_imitator_rows():
    g = torch.Generator().manual_seed(0)
    anchor = torch.arange(100.0).unsqueeze(1)
    imitator = 1000 + torch.arange(100.0).unsqueeze(1)
    mix, chosen = das_mix(anchor, imitator, None, 0.3, g)
    from_imitator = mix[:, 0] >= 1000
    assert int(from_imitator.sum()) == 30 and len(chosen) == 30 and len(set(chosen.tolist())) == 30
    assert torch.equal(mix[~from_imitator], anchor[~from_imitator])
    assert sorted((mix[from_imitator, 0] - 1000).long().tolist()) == sorted(chosen.tolist())


def test_das_mix_at_alpha_zero_is_the_anchor():
    """alpha 0 (`fixed_alpha: 0`, D_p on the anchor alone) draws no imitator row."""
    anchor = torch.arange(10.0).unsqueeze(1)
    mix, chosen = das_mix(anchor, 1000 + anchor, None, 0.0, torch.Generator().manual_seed(0))
    assert torch.equal(mix, anchor) and len(chosen) == 0


def test_das_draws_follow_p_das():
    """Single draws, many times: frequencies match P_das (chi-square), and not the uniform law."""
    g = torch.Generator().manual_seed(1)
    p_noisy = torch.tensor([0.05, 0.2, 0.35, 0.6, 0.95])
    p_das = confusion_distribution(p_noisy)
    imitator = torch.arange(5.0).unsqueeze(1)
    counts = np.zeros(5)
    for _ in range(20000):
        _, chosen = das_mix(torch.zeros(1, 1), imitator, p_das, 1.0, g)
        counts[int(chosen)] += 1
    expected = p_das.double().numpy() / p_das.double().sum().item() * counts.sum()
    assert stats.chisquare(counts, expected).pvalue > 1e-3
    assert stats.chisquare(counts, np.full(5, 4000.0)).pvalue < 1e-12


@pytest.mark.parametrize("noise_input", ["states", "pairs"])
def test_the_labels_of_both_discriminators(noise_input):
    """Imitator states far from the noisy expert's: D_n must call expert and anchor noisy (1) and
    the imitator pure (0), on single embeddings or on D_p's pairs; D_p must score expert pairs
    above imitator and anchor pairs. D_p's mix holds a fixed 10% of imitator rows: at SAR's floor
    (alpha 0.01, ~3 imitator rows a round) its score on imitator pairs is an extrapolation that
    came out above the expert's on one CI machine (1.93 vs 1.08) and below on this one."""
    rng = np.random.default_rng(0)
    obs = rng.normal(3.0, 0.5, size=(600, 4))
    expert = {"observations": obs, "next_observations": obs + 0.1, "actions": np.zeros((600, 1))}
    anchor = shuffle_anchor(expert, seed=0)
    imitator = {"observations": rng.normal(-3.0, 0.5, size=(600, 4))}
    imitator["next_observations"] = imitator["observations"] + 0.1
    cfg = {**ALGORITHMS["dida"].config("hopper"), "batch_size": 256, "lambda0": 0.0,
           "encoder_hidden": [32], "disc_hidden": [32], "learning_rate": 3e-3,
           "policy_updates_per_round": 1, "policy_minibatch_size": 256,  # one full-batch step, for time
           "embedding_dim": 4, "noise_disc_input": noise_input, "sar": False, "fixed_alpha": 0.1}
    model = DomainAdversarialRewardModel(expert, anchor, cfg, seed=0)
    for _ in range(60):
        stats_ = model.update(imitator, progress=0.0)
    with torch.no_grad():
        def p(buffer):  # mean P(noisy) D_n gives the buffer's rows
            s, s2 = (torch.as_tensor(buffer[k], dtype=torch.float32) for k in ("observations", "next_observations"))
            z = torch.cat([model.embed(s), model.embed(s2)], dim=-1) if noise_input == "pairs" else model.embed(s)
            return torch.sigmoid(model.noise_disc(z)).mean()
        assert model.noise_disc.net[0].in_features == (8 if noise_input == "pairs" else 4)
        assert p(expert) > 0.9 and p(anchor) > 0.9
        assert p(imitator) < 0.1
    assert stats_["p_acc"] > 0.95
    r_e, r_a, r_i = (model.rewards(b).mean() for b in (expert, anchor, imitator))
    assert r_e - max(r_a, r_i) > 0.2  # seeds 0-7 here: margins 0.32-0.99


def test_a_per_domain_input_layer_starts_shared_and_is_the_noisy_domains_own():
    """`encoder_input: per_domain`: both domains start with the same first layer; it then learns
    apart from the imitator's, and the imitator's embeddings (so the rewards) never use it."""
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(300, 4))
    expert = {"observations": obs, "next_observations": obs + 0.1, "actions": np.zeros((300, 1))}
    cfg = {**ALGORITHMS["dida"].config("hopper"), "batch_size": 128, "encoder_hidden": [16], "disc_hidden": [16],
           "embedding_dim": 3, "policy_updates_per_round": 2, "policy_minibatch_size": 64,
           "encoder_input": "per_domain"}
    model = DomainAdversarialRewardModel(expert, shuffle_anchor(expert, seed=0), cfg, seed=0)
    x = torch.as_tensor(obs[:20], dtype=torch.float32)
    assert torch.equal(model.embed(x, "noisy"), model.encoder(model.norm(x)))
    imitator = {"observations": rng.normal(size=(300, 4)), "next_observations": rng.normal(size=(300, 4))}
    for _ in range(3):
        model.update(imitator, progress=0.5)
    assert not torch.equal(model.noisy_input.weight, model.encoder[0].weight)
    rewards = model.rewards(imitator)
    with torch.no_grad():
        model.noisy_input.weight.add_(1.0)
    np.testing.assert_array_equal(model.rewards(imitator), rewards)  # the imitator's path: encoder[0]
    assert not torch.equal(model.embed(x, "noisy"), model.encoder(model.norm(x)))


def test_variants_change_one_setting_each():
    base = ALGORITHMS["dida"].config("hopper")
    assert base["sar"] and base["das"] and base["anchor"] == "shuffle" and base["sar_p"] == pytest.approx(2 / 3)
    # the paper's 5 (Hopper) and 7 (Swimmer) D_n steps, times the four passes per round (docs/dida.md)
    assert ALGORITHMS["dida"].config("swimmer")["noise_disc_updates"] == 4 * 7 and base["noise_disc_updates"] == 4 * 5
    diff = lambda name: {k for k, v in ALGORITHMS[name].config("hopper").items() if base.get(k) != v}
    assert diff("dida-no-das") == {"das"}
    assert diff("dida-no-sar") == {"sar", "das"}
    assert diff("dida-p1of3") == {"sar_p"} and diff("dida-p1of2") == {"sar_p"}
    assert diff("tpil") == {"sar", "das", "anchor"}
    assert ALGORITHMS["tpil-shuffle"].config("hopper")["anchor"] == "shuffle"
