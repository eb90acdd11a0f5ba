"""The domain-adversarial reward model shared by DIDA and TPIL (DIDA paper §5, Algorithm 1).

Feature encoder G_f: state -> embedding z. Policy discriminator D_p on (z_t, z_{t+1}): noisy
expert = 1, the imitator/anchor mix Z_mix = 0. Noise discriminator D_n on z: imitator = 0, noisy
expert and anchor = 1, reaching G_f through a gradient reversal layer, so G_f follows
g_p - lambda g_n. The reward is the core's -log(1 - D_p). DIDA builds Z_mix with SAR (alpha
from D_n's accuracy) and DAS (imitator rows drawn by D_n's confusion); TPIL uses a fixed mix.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from algorithms.core.adversarial import (Discriminator, Standardizer, accuracy, as_tensor,
                                         discriminator_loss, reward_from_logits)
from algorithms.core.domain import (adaptive_rate, confusion_distribution, das_mix,
                                    domain_weight, reverse_gradient)
from algorithms.core.loop import train_with_reward_model
from algorithms.core.reward_model import Batch
from algorithms.mlp import mlp
from datasets.anchor import random_anchor, shuffle_anchor

SNAPSHOT_SAMPLES = 128  # embeddings kept per buffer in each snapshot


class DomainAdversarialRewardModel:
    def __init__(self, expert: dict[str, np.ndarray], anchor: dict[str, np.ndarray], cfg: dict,
                 embedding_dim: int, seed: int, snapshot_dir: Path | None = None):
        self.cfg = cfg
        self.expert = (as_tensor(expert["observations"]), as_tensor(expert["next_observations"]))
        self.anchor = (as_tensor(anchor["observations"]), as_tensor(anchor["next_observations"]))
        if len(self.anchor[0]) != len(self.expert[0]):
            raise ValueError("the anchor buffer must have one row per noisy expert transition")
        obs_dim = self.expert[0].shape[1]
        self.norm = Standardizer(expert["observations"])  # one fixed transform for every domain
        self.encoder = mlp(obs_dim, cfg["encoder_hidden"], embedding_dim)
        self.policy_disc = Discriminator(2 * embedding_dim, cfg["disc_hidden"])
        self.noise_disc = Discriminator(embedding_dim, cfg["disc_hidden"])
        self.opt_main = torch.optim.Adam([*self.encoder.parameters(), *self.policy_disc.parameters()],
                                         lr=cfg["learning_rate"])
        self.opt_noise = torch.optim.Adam(self.noise_disc.parameters(), lr=cfg["learning_rate"])
        self.generator = torch.Generator().manual_seed(seed)
        self.snapshot_dir = snapshot_dir
        self.round = 0

    def embed(self, states: torch.Tensor) -> torch.Tensor:
        return self.encoder(self.norm(states))

    def pair(self, s: torch.Tensor, s_next: torch.Tensor) -> torch.Tensor:
        """h_t = concat(G_f(s_t), G_f(s_{t+1})), D_p's input."""
        return torch.cat([self.embed(s), self.embed(s_next)], dim=-1)

    def rewards(self, batch: Batch) -> np.ndarray:
        with torch.no_grad():
            h = self.pair(as_tensor(batch["observations"]), as_tensor(batch["next_observations"]))
            return reward_from_logits(self.policy_disc(h)).numpy()

    def _rows(self, n_total: int, n: int) -> torch.Tensor:
        if n_total >= n:
            return torch.randperm(n_total, generator=self.generator)[:n]
        return torch.randint(n_total, (n,), generator=self.generator)

    def update(self, batch: Batch, progress: float) -> dict[str, float]:
        cfg, n = self.cfg, self.cfg["batch_size"]
        self.round += 1
        idx = self._rows(len(self.expert[0]), n)  # Algorithm 1 line 4: the same rows of B~_E and B~_A
        s_e, s_e2 = self.expert[0][idx], self.expert[1][idx]
        s_a, s_a2 = self.anchor[0][idx], self.anchor[1][idx]
        imitator_obs = as_tensor(batch["observations"])
        rows = self._rows(len(imitator_obs), n)
        s_i, s_i2 = imitator_obs[rows], as_tensor(batch["next_observations"])[rows]

        def noise_batch(z_i, z_i2, z_e, z_e2, z_a, z_a2):
            z = torch.cat([z_i, z_i2, z_e, z_e2, z_a, z_a2])
            labels = torch.cat([torch.zeros(2 * len(z_i)), torch.ones(4 * len(z_e))])
            return z, labels

        # 1. D_n, several updates on fixed embeddings (labels: imitator 0, expert and anchor 1)
        with torch.no_grad():
            z_fixed, labels = noise_batch(*(self.embed(s) for s in (s_i, s_i2, s_e, s_e2, s_a, s_a2)))
        for _ in range(cfg["noise_disc_updates"]):
            noise_loss = F.binary_cross_entropy_with_logits(self.noise_disc(z_fixed), labels)
            self.opt_noise.zero_grad()
            noise_loss.backward()
            self.opt_noise.step()
        with torch.no_grad():
            p_acc = float(((self.noise_disc(z_fixed) > 0).float() == labels).float().mean())

        # 2. SAR and the lambda schedule
        alpha = adaptive_rate(p_acc, cfg["sar_p"], tuple(cfg["alpha_clip"])) if cfg["sar"] else cfg["fixed_alpha"]
        lam = domain_weight(cfg["lambda0"], progress)

        # 3. D_p and G_f, once: L_p on (Z~_E vs Z_mix) + L_n through the gradient reversal layer
        z_i, z_i2, z_e, z_e2, z_a, z_a2 = (self.embed(s) for s in (s_i, s_i2, s_e, s_e2, s_a, s_a2))
        h_i, h_e, h_a = (torch.cat(p, dim=-1) for p in ((z_i, z_i2), (z_e, z_e2), (z_a, z_a2)))
        with torch.no_grad():
            p_noisy = torch.sigmoid(self.noise_disc(z_i))
        p_das = confusion_distribution(p_noisy, tuple(cfg["confusion_clip"])) if cfg["das"] else None
        h_mix, chosen = das_mix(h_a, h_i, p_das, alpha, self.generator)
        e_logits, mix_logits = self.policy_disc(h_e), self.policy_disc(h_mix)
        policy_loss = discriminator_loss(e_logits, mix_logits)
        z_all, labels = noise_batch(z_i, z_i2, z_e, z_e2, z_a, z_a2)
        adversarial_noise_loss = F.binary_cross_entropy_with_logits(
            self.noise_disc(reverse_gradient(z_all, lam)), labels)
        self.opt_main.zero_grad()
        (policy_loss + adversarial_noise_loss).backward()
        self.opt_main.step()

        if self.snapshot_dir is not None and self.round in cfg["snapshot_rounds"]:
            self._snapshot(z_i, z_e, z_a, p_noisy, p_das, chosen)
        return {"p_acc": p_acc, "alpha": alpha, "lambda": lam, "noise_disc_loss": noise_loss.item(),
                "policy_disc_loss": policy_loss.item(), "policy_disc_acc_expert": accuracy(e_logits, 1),
                "policy_disc_acc_mix": accuracy(mix_logits, 0),
                "imitator_p_noisy_mean": float(p_noisy.mean())}

    def _snapshot(self, z_i, z_e, z_a, p_noisy_i, p_das, chosen) -> None:
        """Embeddings of the three buffers with D_n's p(noisy), for the t-SNE and DAS figures."""
        k = SNAPSHOT_SAMPLES
        with torch.no_grad():
            arrays = {"z_imitator": z_i[:k], "z_expert": z_e[:k], "z_anchor": z_a[:k],
                      "p_noisy_imitator": p_noisy_i[:k],
                      "p_noisy_expert": torch.sigmoid(self.noise_disc(z_e[:k])),
                      "p_noisy_anchor": torch.sigmoid(self.noise_disc(z_a[:k])),
                      "p_das_sorted": (p_das if p_das is not None else torch.full_like(p_noisy_i, 1 / len(p_noisy_i))).sort(descending=True).values}
        self.snapshot_dir.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(self.snapshot_dir / f"round_{self.round:05d}.npz",
                            **{name: a.detach().numpy().astype(np.float32) for name, a in arrays.items()})


def make_anchor(ctx, expert: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    kind = ctx.config["anchor"]
    if kind == "shuffle":
        return shuffle_anchor(expert, ctx.spec.seed)
    if kind == "random":
        return random_anchor(ctx.spec.env, ctx.spec.noise, ctx.spec.seed, len(expert["observations"]))
    raise ValueError(f"unknown anchor buffer {kind!r}; valid: random, shuffle")


def train(ctx) -> None:
    expert = ctx.demos.transitions()
    model = DomainAdversarialRewardModel(expert, make_anchor(ctx, expert), ctx.config,
                                         ctx.task.embedding_dim, ctx.spec.seed, ctx.folder / "snapshots")
    train_with_reward_model(ctx, model)
