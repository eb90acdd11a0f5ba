"""TPIL (Stadie et al. 2017, third-person imitation) as in the DIDA paper: domain confusion with a
fixed imitator/anchor mix, anchor-buffer-random by default, anchor-buffer-shuffle as a variant."""
from algorithms.base import Algorithm
from algorithms.domain_adversarial import DomainAdversarialSettings, train

TPIL_VARIANTS = [
    Algorithm("tpil", "TPIL: encoder + domain confusion, fixed mix, random-policy anchor in the noisy domain",
              train, offline=False, config_file="tpil.yaml", settings=DomainAdversarialSettings),
    Algorithm("tpil-shuffle", "TPIL ablation: anchor-buffer-shuffle instead of random",
              train, False, "tpil.yaml", DomainAdversarialSettings, (("anchor", "shuffle"),), kind="variant"),
]
