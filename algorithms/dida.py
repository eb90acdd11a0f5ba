"""DIDA (Denoised Imitation learning based on Domain Adaptation) and its ablation variants.

All are the domain-adversarial reward model of `algorithms/domain_adversarial.py` with different
settings: DIDA = anchor-buffer-shuffle + SAR (p = 2/3) + DAS.
"""
from algorithms.base import Algorithm
from algorithms.domain_adversarial import DomainAdversarialSettings, train

DIDA = Algorithm("dida", "DIDA: encoder + policy and noise discriminators, shuffle anchor, SAR, DAS",
                 train, offline=False, config_file="dida.yaml", settings=DomainAdversarialSettings)
DIDA_VARIANTS = [
    DIDA,
    Algorithm("dida-no-sar", "DIDA ablation: fixed alpha 0.5, no SAR (and so no DAS, which needs it)",
              train, False, "dida.yaml", DomainAdversarialSettings, (("sar", False), ("das", False)), kind="variant"),
    Algorithm("dida-no-das", "DIDA ablation: SAR kept, imitator rows drawn uniformly (no DAS)",
              train, False, "dida.yaml", DomainAdversarialSettings, (("das", False),), kind="variant"),
    Algorithm("dida-p1of3", "DIDA ablation: SAR with p = 1/3", train, False, "dida.yaml",
              DomainAdversarialSettings, (("sar_p", 1 / 3),), kind="variant"),
    Algorithm("dida-p1of2", "DIDA ablation: SAR with p = 1/2", train, False, "dida.yaml",
              DomainAdversarialSettings, (("sar_p", 1 / 2),), kind="variant"),
]
