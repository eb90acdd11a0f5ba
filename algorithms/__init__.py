"""The algorithm registry: name -> Algorithm. A new method is one module plus one line here."""
from __future__ import annotations

from algorithms.base import Algorithm
from algorithms.bc import BC
from algorithms.dida import DIDA_VARIANTS
from algorithms.gail import GAIL
from algorithms.gwil import GWIL_VARIANTS
from algorithms.ppo_true_reward import PPO_TRUE_REWARD
from algorithms.sail import SAIL
from algorithms.tpil import TPIL_VARIANTS
from datasets.errors import unknown

ALGORITHMS: dict[str, Algorithm] = {a.name: a for a in [BC, GAIL, *DIDA_VARIANTS, *TPIL_VARIANTS, SAIL, *GWIL_VARIANTS,
                                                      PPO_TRUE_REWARD]}

METHODS = tuple(name for name, a in ALGORITHMS.items() if a.kind == "method")  # what `--algo all` runs


def get_algorithm(name: str) -> Algorithm:
    if name not in ALGORITHMS:
        raise unknown("algorithm", name, ALGORITHMS)
    return ALGORITHMS[name]
