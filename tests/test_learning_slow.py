"""Learning tests with thresholds (marked slow: minutes each; `tox -e slow`)."""
import json

import numpy as np
import pytest
from scipy import stats

from benchmark.expert import random_return
from benchmark.spec import make_spec
from benchmark.sweep import run_sweep
from datasets.tasks import get_task

pytestmark = pytest.mark.slow


def _result(out, spec):
    return json.loads((out / "runs" / spec.run_id / "result.json").read_text())


def test_bc_imitates_clean_hopper_and_collapses_under_shuffle(tmp_path):
    clean = make_spec("bc", "hopper", "none", 0, "quick")
    shuffled = make_spec("bc", "hopper", "shuffle", 0, "quick")
    assert run_sweep([clean, shuffled], tmp_path, workers=2) == 0
    assert _result(tmp_path, clean)["normalized_return"] >= 0.8
    assert _result(tmp_path, shuffled)["normalized_return"] < 0.3


def test_gail_beats_random_beyond_chance(tmp_path):
    """GAIL at 100k env steps on clean Hopper against the uniform-random policy: a one-sided Welch
    test on per-episode returns (20 GAIL episodes, 100 random) at p < 0.001, and a 5x margin."""
    spec = make_spec("gail", "hopper", "none", 0, "quick", steps=100_000)
    assert run_sweep([spec], tmp_path, workers=1) == 0
    result = _result(tmp_path, spec)
    rand = random_return(get_task("hopper"))
    n_gail, n_rand = spec.final_eval_episodes, rand["episodes"]
    t = (result["return_mean"] - rand["return_mean"]) / np.sqrt(
        result["return_std"] ** 2 / (n_gail - 1) + rand["return_std"] ** 2 / (n_rand - 1))
    assert stats.t.sf(t, df=min(n_gail, n_rand) - 1) < 1e-3
    assert result["return_mean"] > 5 * rand["return_mean"]
