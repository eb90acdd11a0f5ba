"""What GWIL's reward pays, without training: each saved policy's episode, the demonstrations'
own and a standing one, scored by the reward model a run starts with.

A run that ends in a behaviour its reward pays at least as well as the expert's own episode has
found the reward's optimum, not a learner's failure. Per episode: its length, mean forward
velocity (the simulator's x velocity), true return, and the sum of GWIL's rewards under the given
settings (gwil.yaml's defaults for the env, with `--set` on top; the noise's demonstrations). The
imitated episode is demonstration `expert_episode`; the scored demonstrations are the
`reference_episodes` after it (the standardiser's reference: their mean z is 0, so their steps
earn about sigmoid(0) = 0.5 each; with `reference_choice: nearest` the reference is instead the
nearest of all the others) and as many again after those.

    python -m algorithms.gwil_probe --env hopper \
        --policy results/gwil-clean-quick/runs/5cafa20152ab328e --set integral_weight=10

`--fingerprint` prints instead a digest of each stage of the reward on fixed inputs (a
demonstration's points against the imitated one's: distances, coupling, step costs, the
standardised rewards): the same spec gave other GWIL runs on two CPU models while DIDA's were
identical, and comparing these lines between machines says at which stage the numbers part.
"""
from __future__ import annotations

import argparse
import hashlib
from pathlib import Path

import numpy as np
import yaml

from algorithms import ALGORITHMS
from algorithms.gwil import GwilRewardModel, couple, reference_indices
from algorithms.policy_io import PolicySnapshot
from datasets import rollout
from datasets.prepare import noisy_demonstrations
from datasets.tasks import get_task

START_SEED = 123  # every policy's episode starts from this reset


def policy_episode(policy_dir: Path, env_name: str) -> tuple[np.ndarray, np.ndarray, float, float]:
    """One deterministic episode of the saved policy: states, actions, true return, mean x velocity."""
    policy = PolicySnapshot.load(policy_dir)
    env = get_task(env_name).make_env()
    steps = list(rollout.steps(env, lambda obs: policy.act(obs[None])[0], [START_SEED]))
    return (np.array([s.obs for s in steps]), np.array([s.action for s in steps]),
            float(sum(s.reward for s in steps)), float(np.mean([s.info["x_velocity"] for s in steps])))


def scored_episodes(env_name: str, noise: str, seed: int, policies: list[Path],
                    cfg: dict) -> list[tuple[str, dict]]:
    """(name, {steps, velocity, return, reward}) for each policy, the demonstrations and standing;
    `seed` draws the noise, as a run's seed does."""
    clean = noisy_demonstrations(env_name, "none", seed=seed)
    demos = clean if noise == "none" else noisy_demonstrations(env_name, noise, seed=seed)
    first, n_ref = cfg["expert_episode"], cfg["reference_episodes"]
    picks = [(first + k) % len(demos.episodes) for k in range(1, 2 * n_ref + 1)]
    imitated, nearest = demos.episodes[first], cfg.get("reference_choice", "next") == "nearest"
    model = GwilRewardModel(imitated.states[:-1], imitated.actions, cfg,
                            [(demos.episodes[k].states[:-1], demos.episodes[k].actions)
                             for k in reference_indices(len(demos.episodes), cfg)],
                            gamma=cfg["ppo"]["gamma"])
    # scored as the imitator sees them, in clean states; a demonstration's velocity is not recorded (—)
    episodes = [(f"policy {p.name}", *policy_episode(p, env_name)) for p in policies]
    for k in picks:
        e = clean.episodes[k]
        reference = k in picks[:n_ref] and not nearest
        episodes.append((f"demonstration {k}{' (reference)' if reference else ''}", e.states[:-1],
                         e.actions, float(e.rewards.sum()), float("nan")))
    start = clean.episodes[first]
    hold = len(start.actions)
    episodes.append(("standing (first state held)", np.repeat(start.states[:1], hold, 0),
                     np.repeat(start.actions[:1], hold, 0), float("nan"), 0.0))
    return [(name, {"steps": len(actions), "velocity": velocity, "return": ret,
                    "reward": float(model.rewards(whole_episode_batch(states, actions)).sum())})
            for name, states, actions, ret, velocity in episodes]


def whole_episode_batch(states: np.ndarray, actions: np.ndarray) -> dict[str, np.ndarray]:
    """One complete episode as a rollout the reward model relabels: one env, one segment, ended."""
    n = len(actions)
    return {"observations": states, "actions": actions, "dones": np.arange(n) == n - 1,
            "truncated": np.zeros(n, dtype=bool), "segment_ids": np.zeros(n, dtype=np.int64),
            "env_ids": np.zeros(n, dtype=np.int64)}


def digest(array: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()[:12]


def fingerprint(env_name: str, noise: str, seed: int, cfg: dict) -> dict[str, str]:
    """Digests of the reward's stages for the first demonstration after the reference ones, scored
    against the imitated one with the model's settings: bit-for-bit equal on two machines when
    their arithmetic agrees, so the first differing line is where a run's numbers start to part."""
    demos = noisy_demonstrations(env_name, noise, seed=seed).episodes
    references = reference_indices(len(demos), cfg)
    imitated = demos[cfg["expert_episode"] % len(demos)]
    model = GwilRewardModel(imitated.states[:-1], imitated.actions, cfg,
                            [(demos[k].states[:-1], demos[k].actions) for k in references], gamma=cfg["ppo"]["gamma"])
    scored = demos[(max(references) + 1) % len(demos)]
    states, actions = scored.states[:-1], scored.actions
    points = model.points(states, actions, model.state_scale({"observations": states}))
    coupled = couple(points, *model.coupling_settings())
    batch = whole_episode_batch(states, actions)
    return {"expert distances": digest(model.expert_distances), "episode distances": digest(coupled.distances),
            "coupling": digest(coupled.coupling), "step costs": digest(coupled.costs),
            "raw rewards": digest(model.episode_rewards(points)[0]),
            "reference": "none" if model.standardiser.reference is None else digest(model.standardiser.reference),
            "rewards": digest(model.rewards(batch))}


def cell(value: float, fmt: str) -> str:
    return "—" if np.isnan(value) else f"{value:{fmt}}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="hopper")
    parser.add_argument("--noise", default="none")
    parser.add_argument("--seed", type=int, default=0, help="the noise's draw (a run's seed)")
    parser.add_argument("--policy", action="append", default=[], type=Path, metavar="DIR",
                        help="a folder with policy.json and policy.pt (a run folder); repeatable")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="a GWIL setting over gwil.yaml's (YAML value), repeatable")
    parser.add_argument("--fingerprint", action="store_true",
                        help="print a digest of each stage of the reward on fixed inputs (to compare machines)")
    args = parser.parse_args()
    if any("=" not in item for item in args.set):
        parser.error(f"--set takes KEY=VALUE, got {next(i for i in args.set if '=' not in i)!r}")
    overrides = {k: yaml.safe_load(v) for k, v in (s.split("=", 1) for s in args.set)}
    try:
        cfg = ALGORITHMS["gwil"].reward_model_config(args.env, overrides)
    except ValueError as e:
        parser.error(str(e))
    if args.fingerprint:
        print(f"GWIL reward stages on {args.env}/{args.noise} (noise seed {args.seed}), sha256 prefixes")
        for stage, value in fingerprint(args.env, args.noise, args.seed, cfg).items():
            print(f"{stage:<20} {value}")
        return
    missing = [str(p) for p in args.policy if not (p / "policy.json").is_file() or not (p / "policy.pt").is_file()]
    if missing:
        parser.error(f"--policy {missing[0]}: no policy.json and policy.pt there "
                     "(pass a run folder, DIR/runs/<run_id>)")
    print(f"GWIL's rewards on {args.env}/{args.noise} (noise seed {args.seed}), gwil.yaml's settings"
          f"{''.join(' ' + s for s in args.set)}")
    print(f"{'episode':<36} {'steps':>6} {'x vel':>7} {'return':>8} {'GWIL reward':>12}")
    for name, row in scored_episodes(args.env, args.noise, args.seed, args.policy, cfg):
        print(f"{name:<36} {row['steps']:>6} {cell(row['velocity'], '.2f'):>7} {cell(row['return'], '.1f'):>8} "
              f"{row['reward']:>12.1f}")


if __name__ == "__main__":
    main()
