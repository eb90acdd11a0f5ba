"""The domain-adversarial reward model shared by DIDA and TPIL (DIDA paper §5, Algorithm 1).

Feature encoder G_f: state -> embedding z. Policy discriminator D_p on (z_t, z_{t+1}): noisy
expert = 1, the imitator/anchor mix Z_mix = 0. Noise discriminator D_n on z: imitator = 0, noisy
expert and anchor = 1, reaching G_f through a gradient reversal layer, so G_f follows
g_p - lambda g_n. The reward is the core's -log(1 - D_p). DIDA builds Z_mix with SAR (alpha
from D_n's accuracy) and DAS (imitator rows drawn by D_n's confusion); TPIL uses a fixed mix.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal, get_args

import numpy as np
import torch
import torch.nn.functional as F

from algorithms.context import SNAPSHOT_DIR, RunContext
from algorithms.core.adversarial import (Discriminator, Standardizer, accuracy, as_tensor, discriminator_loss,
                                         interpolate_gradient_penalty, reward_from_logits)
from algorithms.core.domain import (RunningStandardizer, ScalarStandardizer, adaptive_rate, confusion_distribution,
                                    das_mix, domain_weight, noise_accuracy, reverse_gradient)
from algorithms.core.loop import LearnerSettings, train_with_reward_model
from algorithms.core.reward_model import Batch
from algorithms.mlp import mlp
from datasets.anchor import random_anchor, shuffle_anchor
from datasets.settings import Count, NonNegativeFloat, PositiveFloat, PositiveInt, Probability, Range, Widths

SNAPSHOT_SAMPLES = 128  # embeddings kept per buffer in each snapshot

InputScaling = Literal["global", "per_buffer", "fixed"]
PAccTiming = Literal["before_update", "after_update"]
AdversarialNoiseDisc = Literal["previous", "updated", "joint"]
NoiseDiscInput = Literal["states", "pairs"]
EncoderInput = Literal["shared", "per_domain"]
Anchor = Literal["shuffle", "random"]  # datasets/anchor.py's ANCHORS


@dataclass(frozen=True)
class DomainAdversarialSettings:
    """`algorithms/configs/dida.yaml` and `tpil.yaml` (one reward model, two default sets)."""

    embedding_dim: PositiveInt  # z's size (10 Hopper, 7 Swimmer: the paper's table)
    encoder_hidden: Widths
    disc_hidden: Widths
    learning_rate: PositiveFloat
    batch_size: PositiveInt  # N rows of each buffer per round
    lambda0: NonNegativeFloat
    policy_disc_gradient_penalty: NonNegativeFloat  # zero-centred, on expert-mix interpolates of D_p's input
    noise_disc_updates: Count
    input_scaling: InputScaling
    policy_updates_per_round: PositiveInt
    policy_minibatch_size: PositiveInt | None
    noise_disc_every: PositiveInt
    p_acc_timing: PAccTiming
    adversarial_noise_disc: AdversarialNoiseDisc
    sar: bool
    sar_p: Annotated[float, Range(0, 1, low_open=True, high_open=True)]  # SAR divides by p and 1 - p
    das: bool
    fixed_alpha: Probability
    alpha_clip: tuple[Probability, Probability]
    confusion_clip: tuple[Probability, Probability]
    anchor: Anchor
    snapshot_rounds: tuple[PositiveInt, ...]
    ppo: LearnerSettings
    # what D_n sees: each z (the paper's D_n(z)), or D_p's own input (z_t, z_{t+1}), so that the
    # domain confusion covers every feature D_p can use (docs/dida.md)
    noise_disc_input: NoiseDiscInput = "states"
    # G_f's first (linear) layer: one for both domains (the paper's G_f), or one per domain with
    # the rest shared, so an affine noise s~ = A s + B can be undone by the noisy domain's layer
    # alone (W_noisy = W A^-1); both start from the same weights (docs/dida.md)
    encoder_input: EncoderInput = "shared"
    # rows of the round's embeddings each D_n step fits: all of them (None: 6 N with single states),
    # or a fresh random subset of this many per step (cost: D_n's steps are ~2/3 of a round)
    noise_disc_minibatch_size: PositiveInt | None = None


# Settings added after the first runs, with the values that reproduce those runs (the YAML files
# set every one; `alignment_probe.py` runs them; docs/dida.md gives the chosen defaults and the
# figures behind them).
LEGACY = {"input_scaling": "fixed", "policy_updates_per_round": 1, "policy_minibatch_size": None,
          "noise_disc_every": 1, "p_acc_timing": "after_update", "adversarial_noise_disc": "updated",
          "policy_disc_gradient_penalty": 0.0}
CHOICES = {"input_scaling": get_args(InputScaling), "p_acc_timing": get_args(PAccTiming),
           "adversarial_noise_disc": get_args(AdversarialNoiseDisc)}


def setting(cfg: dict, key: str):
    value = cfg.get(key, LEGACY[key])
    if key in CHOICES and value not in CHOICES[key]:
        raise ValueError(f"unknown {key} {value!r}; valid: {', '.join(CHOICES[key])}")
    return value


class DomainAdversarialRewardModel:
    def __init__(self, expert: dict[str, np.ndarray], anchor: dict[str, np.ndarray], cfg: dict,
                 seed: int, snapshot_dir: Path | None = None):
        self.cfg = cfg
        self.expert = (as_tensor(expert["observations"]), as_tensor(expert["next_observations"]))
        self.anchor = (as_tensor(anchor["observations"]), as_tensor(anchor["next_observations"]))
        if len(self.anchor[0]) != len(self.expert[0]):
            raise ValueError("the anchor buffer must have one row per noisy expert transition")
        obs_dim = self.expert[0].shape[1]
        # `fixed`: the noisy expert's per-dimension mean and std, for every domain; `global`: its
        # one mean and one std over all entries, for every domain (unchanged by a permutation of
        # the dimensions); `per_buffer`: `fixed` for the noisy buffers (expert, anchor), the
        # imitator by the running per-dimension statistics of its own rollouts
        self.scaling = setting(cfg, "input_scaling")
        self.norm = (ScalarStandardizer(expert["observations"]) if self.scaling == "global"
                     else Standardizer(expert["observations"]))
        self.imitator_norm = RunningStandardizer(obs_dim) if self.scaling == "per_buffer" else self.norm
        embedding_dim = cfg["embedding_dim"]
        self.encoder = mlp(obs_dim, cfg["encoder_hidden"], embedding_dim)
        # per_domain: the noisy domain's own copy of the first layer (self.encoder[0] is the imitator's)
        self.noisy_input = (copy.deepcopy(self.encoder[0]) if cfg.get("encoder_input", "shared") == "per_domain"
                            else None)
        self.policy_disc = Discriminator(2 * embedding_dim, cfg["disc_hidden"])
        self.noise_pairs = cfg.get("noise_disc_input", "states") == "pairs"
        self.noise_disc = Discriminator(embedding_dim * (2 if self.noise_pairs else 1), cfg["disc_hidden"])
        encoder_params = [*self.encoder.parameters(), *(self.noisy_input.parameters() if self.noisy_input else [])]
        self.opt_main = torch.optim.Adam([*encoder_params, *self.policy_disc.parameters()], lr=cfg["learning_rate"])
        self.opt_noise = torch.optim.Adam(self.noise_disc.parameters(), lr=cfg["learning_rate"])
        if cfg.get("noise_disc_minibatch_size") is not None and cfg["noise_disc_minibatch_size"] < 1:
            raise ValueError(f"noise_disc_minibatch_size must be a positive number of rows or null, "
                             f"got {cfg['noise_disc_minibatch_size']}")
        self.generator = torch.Generator().manual_seed(seed)
        self.snapshot_dir = snapshot_dir
        self.round = 0
        self.policy_steps = 0  # G_f + D_p optimiser steps so far
        self.noise_steps = 0  # D_n optimiser steps so far

    def embed(self, states: torch.Tensor, domain: str = "noisy") -> torch.Tensor:
        """G_f(s) after the input transform of `domain`: "noisy" (expert, anchor) or "imitator"."""
        if domain not in ("noisy", "imitator"):
            raise ValueError(f"unknown domain {domain!r}; valid: noisy, imitator")
        if domain == "imitator":
            return self.encoder(self.imitator_norm(states))
        if self.noisy_input is None:
            return self.encoder(self.norm(states))
        return self.encoder[1:](self.noisy_input(self.norm(states)))

    def pair(self, s: torch.Tensor, s_next: torch.Tensor, domain: str = "imitator") -> torch.Tensor:
        """h_t = concat(G_f(s_t), G_f(s_{t+1})), D_p's input."""
        return torch.cat([self.embed(s, domain), self.embed(s_next, domain)], dim=-1)

    def rewards(self, batch: Batch, domain: str = "imitator") -> np.ndarray:
        """The reward of each transition; `domain` says which input transform its states take
        (the policy's rollouts are imitator transitions; "noisy" is for diagnostics)."""
        with torch.no_grad():
            h = self.pair(as_tensor(batch["observations"]), as_tensor(batch["next_observations"]), domain)
            return reward_from_logits(self.policy_disc(h)).numpy()

    def _rows(self, n_total: int, n: int) -> torch.Tensor:
        if n_total >= n:
            return torch.randperm(n_total, generator=self.generator)[:n]
        return torch.randint(n_total, (n,), generator=self.generator)

    def _minibatches(self, n: int) -> list[torch.Tensor | None]:
        """K index sets into the round's N rows: one full batch (None) when K = 1 and the size is
        N or unset, disjoint slices of a permutation when K m <= N, fresh draws otherwise."""
        k = setting(self.cfg, "policy_updates_per_round")
        m = setting(self.cfg, "policy_minibatch_size") or n
        if k == 1 and m >= n:
            return [None]
        m = min(m, n)
        if k * m <= n:
            perm = torch.randperm(n, generator=self.generator)
            return [perm[j * m:(j + 1) * m] for j in range(k)]
        return [torch.randperm(n, generator=self.generator)[:m] for _ in range(k)]

    def noise_disc_due(self) -> bool:
        """D_n learns on rounds 1, 1 + k, 1 + 2k, ... (k = `noise_disc_every`)."""
        return (self.round - 1) % setting(self.cfg, "noise_disc_every") == 0

    def update(self, batch: Batch, progress: float) -> dict[str, float]:
        cfg, n = self.cfg, self.cfg["batch_size"]
        imitator_obs = as_tensor(batch["observations"])
        imitator_next = as_tensor(batch["next_observations"])
        # what this rollout was paid (the model is unchanged since `rewards`)
        with torch.no_grad():
            paid = reward_from_logits(self.policy_disc(self.pair(imitator_obs, imitator_next)))
        if self.scaling == "per_buffer":
            self.imitator_norm.update(imitator_obs)
        self.round += 1
        idx = self._rows(len(self.expert[0]), n)  # Algorithm 1 line 4: the same rows of B~_E and B~_A
        s_e, s_e2 = self.expert[0][idx], self.expert[1][idx]
        s_a, s_a2 = self.anchor[0][idx], self.anchor[1][idx]
        rows = self._rows(len(imitator_obs), n)
        s_i, s_i2 = imitator_obs[rows], imitator_next[rows]
        domains = ("imitator", "imitator", "noisy", "noisy", "noisy", "noisy")

        def embed_all(sel=None):
            states = (s_i, s_i2, s_e, s_e2, s_a, s_a2)
            return [self.embed(s if sel is None else s[sel], d) for s, d in zip(states, domains)]

        def noise_batch(z_i, z_i2, z_e, z_e2, z_a, z_a2):
            if self.noise_pairs:  # one row per transition: 1/3 imitator, as with single states
                z = torch.cat([torch.cat(p, dim=-1) for p in ((z_i, z_i2), (z_e, z_e2), (z_a, z_a2))])
                return z, torch.cat([torch.zeros(len(z_i)), torch.ones(2 * len(z_e))])
            z = torch.cat([z_i, z_i2, z_e, z_e2, z_a, z_a2])
            labels = torch.cat([torch.zeros(2 * len(z_i)), torch.ones(4 * len(z_e))])
            return z, labels

        # 1. D_n (labels: imitator 0, expert and anchor 1) on the round's embeddings, G_f fixed;
        #    p_acc first on the fresh embeddings, before D_n has seen them
        with torch.no_grad():
            fresh = embed_all()
            z_fixed, labels = noise_batch(*fresh)
            logits_before = self.noise_disc(z_fixed)
            p_acc_before = noise_accuracy(logits_before, labels)
            noise_loss = F.binary_cross_entropy_with_logits(logits_before, labels)
        adversary = self.noise_disc
        updated = self.noise_disc_due()
        if updated:
            if setting(cfg, "adversarial_noise_disc") == "previous":
                adversary = copy.deepcopy(self.noise_disc).requires_grad_(False)
            m = cfg.get("noise_disc_minibatch_size")
            for _ in range(cfg["noise_disc_updates"]):
                z_step, labels_step = z_fixed, labels
                if m is not None and m < len(z_fixed):
                    sel = torch.randperm(len(z_fixed), generator=self.generator)[:m]
                    z_step, labels_step = z_fixed[sel], labels[sel]
                noise_loss = F.binary_cross_entropy_with_logits(self.noise_disc(z_step), labels_step)
                self.opt_noise.zero_grad()
                noise_loss.backward()
                self.opt_noise.step()
                self.noise_steps += 1
        with torch.no_grad():
            p_acc_after = noise_accuracy(self.noise_disc(z_fixed), labels)
        p_acc = p_acc_before if setting(cfg, "p_acc_timing") == "before_update" else p_acc_after

        # 2. SAR and the lambda schedule
        alpha = adaptive_rate(p_acc, cfg["sar_p"], tuple(cfg["alpha_clip"])) if cfg["sar"] else cfg["fixed_alpha"]
        lam = domain_weight(cfg["lambda0"], progress)

        # 3. D_p and G_f, K minibatch steps: L_p on (Z~_E vs Z_mix) + L_n through the gradient
        #    reversal layer, against D_n after (`updated`) or before (`previous`) its update, or
        #    (`joint`, as DANN trains) against the live D_n, which learns from each of these steps
        #    too, so G_f cannot escape it by moving the domain within a round
        joint = setting(cfg, "adversarial_noise_disc") == "joint"
        imitator_hits, anchor_hits, imitator_rows, anchor_rows = 0.0, 0.0, 0, 0
        for sel in self._minibatches(n):
            z_i, z_i2, z_e, z_e2, z_a, z_a2 = embed_all(sel)
            h_i, h_e, h_a = (torch.cat(p, dim=-1) for p in ((z_i, z_i2), (z_e, z_e2), (z_a, z_a2)))
            with torch.no_grad():
                p_noisy = torch.sigmoid(self.noise_disc(h_i if self.noise_pairs else z_i))
            p_das = confusion_distribution(p_noisy, tuple(cfg["confusion_clip"])) if cfg["das"] else None
            h_mix, chosen, positions = das_mix(h_a, h_i, p_das, alpha, self.generator, return_positions=True)
            e_logits, mix_logits = self.policy_disc(h_e), self.policy_disc(h_mix)
            policy_loss = discriminator_loss(e_logits, mix_logits)
            penalty_weight = setting(cfg, "policy_disc_gradient_penalty")
            penalty = (penalty_weight * interpolate_gradient_penalty(  # GAIL's remedy for a vanishing reward
                self.policy_disc, h_e.detach(), h_mix.detach(), self.generator, target=0.0)
                if penalty_weight else 0.0)
            z_all, labels_mb = noise_batch(z_i, z_i2, z_e, z_e2, z_a, z_a2)
            adversarial_noise_loss = F.binary_cross_entropy_with_logits(
                adversary(reverse_gradient(z_all, lam)), labels_mb)
            self.opt_main.zero_grad()
            if joint:
                self.opt_noise.zero_grad()
            (policy_loss + penalty + adversarial_noise_loss).backward()
            self.opt_main.step()
            self.policy_steps += 1
            if joint:  # D_n's own gradient of L_n (the reversal acts on G_f only)
                self.opt_noise.step()
                self.noise_steps += 1
            with torch.no_grad():
                from_imitator = torch.zeros(len(h_mix), dtype=torch.bool)
                from_imitator[positions] = True
                negative = mix_logits <= 0
                imitator_hits += float(negative[from_imitator].sum())
                anchor_hits += float(negative[~from_imitator].sum())
                imitator_rows += int(from_imitator.sum())
                anchor_rows += int((~from_imitator).sum())

        if self.snapshot_dir is not None and self.round in cfg["snapshot_rounds"]:
            self._snapshot(z_i, (z_e, z_e2), (z_a, z_a2), p_noisy, p_das, chosen)
        with torch.no_grad():
            norm = lambda z: float(z.norm(dim=-1).mean())
            norm_ratio = norm(fresh[0]) / max(norm(fresh[2]), 1e-12)
        # D_p's accuracy (calling a row non-expert) on the mix's imitator rows and its anchor rows,
        # reported only for the rows the round had (alpha N rounds to 0 below alpha = 1 / 2N)
        split = {**({"policy_disc_acc_imitator": imitator_hits / imitator_rows} if imitator_rows else {}),
                 **({"policy_disc_acc_anchor": anchor_hits / anchor_rows} if anchor_rows else {})}
        return {**split, "p_acc": p_acc, "alpha": alpha, "lambda": lam, "noise_disc_loss": noise_loss.item(),
                "p_acc_before_update": p_acc_before, "p_acc_after_update": p_acc_after,
                "noise_disc_updated": float(updated),
                "policy_disc_loss": policy_loss.item(), "policy_disc_acc_expert": accuracy(e_logits, 1),
                "policy_disc_acc_mix": accuracy(mix_logits, 0),
                "imitator_reward_mean": float(paid.mean()), "imitator_reward_std": float(paid.std()),
                # mean ||G_f(s)|| of the imitator's states over the noisy expert's, this round
                "embedding_norm_ratio": norm_ratio,
                "imitator_p_noisy_mean": float(p_noisy.mean())}

    def _snapshot(self, z_i, expert_pairs, anchor_pairs, p_noisy_i, p_das, chosen) -> None:
        """Embeddings of the three buffers with D_n's p(noisy), for the t-SNE and DAS figures."""
        k = SNAPSHOT_SAMPLES
        (z_e, z_e2), (z_a, z_a2) = expert_pairs, anchor_pairs
        noise_input = lambda z, z2: torch.cat([z[:k], z2[:k]], dim=-1) if self.noise_pairs else z[:k]
        with torch.no_grad():
            arrays = {"z_imitator": z_i[:k], "z_expert": z_e[:k], "z_anchor": z_a[:k],
                      "p_noisy_imitator": p_noisy_i[:k],
                      "p_noisy_expert": torch.sigmoid(self.noise_disc(noise_input(z_e, z_e2))),
                      "p_noisy_anchor": torch.sigmoid(self.noise_disc(noise_input(z_a, z_a2))),
                      "p_das_sorted": (p_das if p_das is not None else torch.full_like(p_noisy_i, 1 / len(p_noisy_i))
                                       ).sort(descending=True).values}
        self.snapshot_dir.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(self.snapshot_dir / f"round_{self.round:05d}.npz",
                            **{name: a.detach().numpy().astype(np.float32) for name, a in arrays.items()})


def make_anchor(ctx: RunContext, expert: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    kind = ctx.config["anchor"]
    if kind == "shuffle":
        return shuffle_anchor(expert, ctx.seed)
    if kind == "random":
        return random_anchor(ctx.task.name, ctx.noise, ctx.seed, len(expert["observations"]))
    raise ValueError(f"unknown anchor buffer {kind!r}; valid: random, shuffle")


def train(ctx: RunContext) -> None:
    expert = ctx.demos.transitions()
    model = DomainAdversarialRewardModel(expert, make_anchor(ctx, expert), ctx.config, ctx.seed,
                                         ctx.folder / SNAPSHOT_DIR)
    train_with_reward_model(ctx, model)
