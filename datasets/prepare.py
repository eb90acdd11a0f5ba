"""From a clean source to the noisy demonstrations an algorithm sees: one function, one place."""
from __future__ import annotations

from datasets.demos import Demonstrations
from datasets.errors import UserError
from datasets.noise import canonical_noise, draw_noise
from datasets.store import default_dataset_id, load_demonstrations
from datasets.tasks import get_task
from datasets.validate import check_demonstrations


def noisy_demonstrations(env: str, noise: str = "none", seed: int = 0, episodes: int | None = None,
                         source: str | None = None) -> Demonstrations:
    """The first `episodes` clean episodes of `source`, passed through the (env, noise, seed) operator."""
    task = get_task(env)
    noise = canonical_noise(noise)
    if episodes is not None and episodes < 1:
        raise UserError(f"--episodes must be a positive number, got {episodes}")
    clean = load_demonstrations(source or default_dataset_id(env))
    check_demonstrations(clean, task, f"dataset {source or default_dataset_id(env)!r}")
    if episodes is not None:
        clean = clean.take(episodes)
    operator = draw_noise(noise, env, clean.obs_dim, seed)
    return clean.with_states(operator(clean.states()), noise=noise, noise_seed=seed, env=env)
