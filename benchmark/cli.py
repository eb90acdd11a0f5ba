"""The `bench` command line. Each subcommand parses, validates, then calls one library function.

Where a command lives: this file holds the entry point and the commands about data (list, expert,
data, references); benchmark/commands.py the commands about runs (run, perf, report, eval, render)."""
from __future__ import annotations

import argparse
import re
import shutil
import sys
from pathlib import Path

from datasets.errors import UserError


class _Parser(argparse.ArgumentParser):
    """argparse that reports bad input in one line with exit code 2 (no usage dump)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def cmd_list(args) -> int:
    from algorithms import ALGORITHMS
    from benchmark.presets import PRESETS
    from benchmark.suites import suites
    from datasets.anchor import ANCHORS
    from datasets.noise import NOISES
    from datasets.tasks import tasks

    def section(title, rows):
        print(f"{title}:")
        width = max(len(name) for name, _ in rows)
        for name, text in rows:
            print(f"  {name:<{width}}  {text}")
        print()

    section("environments", [(t.name, f"{t.gym_id}: {t.description}") for t in tasks().values()])
    section("noise types", [(n.name, n.description + ("" if n.in_paper else " [beyond paper]"))
                            for n in NOISES.values()])
    section("anchor buffers", list(ANCHORS.items()))
    from benchmark.costs import core_seconds, other_machine_note

    quick, paper = PRESETS["quick"], PRESETS["paper"]

    def cost(a) -> str:
        unit = "updates" if a.offline else "env_steps"
        budget = lambda p: p.offline_updates if a.offline else p.env_steps
        return (f"~{core_seconds(a.name, budget(quick), unit) / 60:.0f} core-min at quick, "
                f"~{core_seconds(a.name, budget(paper), unit) / 60:.0f} at paper")

    section("algorithms (`--algo all` runs the methods; cost measured per method, benchmark/costs.py)",
            [(a.name, f"[{a.kind}] {a.description} ({cost(a)})") for a in ALGORITHMS.values()])
    if note := other_machine_note():
        print(f"{note}\n")
    section("presets", [(p.name, p.summary()) for p in PRESETS.values()])
    section("suites", [(s.name, s.summary()) for s in suites().values()])
    return 0


def cmd_expert(args) -> int:
    from benchmark.commands import check_seed
    check_seed(args.seed)
    if args.steps is not None and args.steps < 1:
        raise UserError(f"--steps must be a positive number, got {args.steps}")
    from benchmark.expert import collect, load_expert, train_expert
    from datasets.store import DEMO_EPISODES, default_dataset_id, minari_root, write_minari

    folder = train_expert(args.env, steps=args.steps, seed=args.seed, force=args.force,
                          progress=not args.quiet)
    evaluation = load_expert(args.env).meta["evaluation"]
    print(f"expert for {args.env}: {evaluation['return_mean']:.1f} +- {evaluation['return_std']:.1f} "
          f"over {evaluation['episodes']} episodes; stored in {folder}")
    dataset = minari_root() / default_dataset_id(args.env)
    if dataset.exists():
        shutil.rmtree(dataset)  # the old demonstrations came from the replaced expert
    print(f"demonstrations: {write_minari(collect(args.env, DEMO_EPISODES), default_dataset_id(args.env))}")
    return 0


def cmd_data(args) -> int:
    from benchmark.commands import check_seed
    from benchmark.paths import check_outside_store, writable_folder
    from datasets.paths import data_root
    from datasets.prepare import noisy_demonstrations
    from datasets.store import dataset_fingerprint, default_dataset_id, minari_root, write_minari

    check_seed(args.seed)
    if args.format == "npz" and args.out is None:
        raise UserError("--format npz needs --out FILE")
    if args.out is not None:
        if len(args.out.name.encode()) > 200:
            raise UserError(f"--out: the file name is {len(args.out.name.encode())} bytes long; keep it under 200")
        check_outside_store(args.out)
        if args.out.is_dir():
            raise UserError(f"--out {args.out} is a folder; give a file name, e.g. {args.out / 'demos.npz'}")
        if args.out.exists() and not args.force:
            raise UserError(f"{args.out} already exists; pass --force to overwrite it")
        if not args.out.parent.is_dir() or not writable_folder(args.out.parent):
            raise UserError(f"--out {args.out}: {args.out.parent} is not a writable folder")
    if args.download:
        if args.source is None:
            raise UserError("--download needs --source (a remote Minari dataset id)")
        from datasets.store import download
        download(args.source)
    demos = noisy_demonstrations(args.env, args.noise, args.seed, args.episodes, args.source)
    if args.format == "npz":
        demos.save_npz(args.out)
        print(args.out)
        return 0
    if demos.meta["noise"] == "none" and args.source is None and args.episodes is None:
        print(minari_root() / default_dataset_id(args.env))
        return 0
    tag = re.sub(r"[^A-Za-z0-9-]+", "-", demos.meta["noise"].replace(".", "p"))  # Minari ids: [\w-]
    # the cache key names the source by its checksum: another --source never reuses this one's build
    source = dataset_fingerprint(args.source or default_dataset_id(args.env))[:12]
    dataset_id = f"bench/{args.env}/{tag}-seed{args.seed}-ep{len(demos.episodes)}-src{source}-v0"
    root = data_root() / "derived"
    folder = root / dataset_id
    if not folder.exists():
        write_minari(demos, dataset_id, root=root)
    print(folder)
    return 0


def cmd_references(args) -> int:
    from benchmark.expert import expert_dir, load_expert
    from benchmark.standing import motion_references
    from datasets.tasks import get_task

    task = get_task(args.env)
    if task.standing_pose is None:
        raise UserError(f"env {task.name!r} has no standing_pose in datasets/configs/tasks.yaml; add one first")
    expert = load_expert(task.name).act if (expert_dir(task.name) / "policy.pt").exists() else None
    print(f"# {task.name}: measured by `bench references` (paste into datasets/configs/tasks.yaml)")
    for key, value in motion_references(task, expert).items():
        print(f"  {key}: {'null' if value is None else value}")
    return 0


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("dida-bench")
    except PackageNotFoundError:
        return "not installed"


DESCRIPTION = """Benchmark harness for imitation learning from noisy demonstrations (DIDA, ICML 2024):
DIDA, TPIL, GAIL, BC, SAIL and GWIL on MuJoCo envs whose expert demonstrations passed through a
noise s~ = A s + B. Start with `bench list`; `bench run --algo all --env hopper --seeds 1 --preset smoke`
runs a sweep, `bench report --in DIR` turns its results into tables and figures. `bench COMMAND
--help` says more; the README has the presets, their cost and the reproduction status."""


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="bench", description=DESCRIPTION)
    p.add_argument("--version", action="version", version=f"bench (dida-bench) {_version()}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    sub.add_parser("list", help="registered environments, noises, algorithms, presets and suites")

    e = sub.add_parser("expert", help="train a PPO expert, evaluate it (100 episodes), collect its demos")
    e.add_argument("--env", required=True)
    e.add_argument("--steps", type=int, help="env steps (default: the env's setting)")
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--force", action="store_true", help="replace an existing expert")
    e.add_argument("--quiet", action="store_true", help="no progress bar")

    d = sub.add_parser("data", help="build a clean or noisy demonstration dataset and print where it is")
    d.add_argument("--env", required=True)
    d.add_argument("--noise", default="none", help="a noise type, optionally with parameters: gaussian:sigma=0.5")
    d.add_argument("--seed", type=int, default=0, help="draws the noise operator")
    d.add_argument("--episodes", type=int, help="use the first K episodes (default: all)")
    d.add_argument("--source", help="a local Minari dataset id, a dataset folder or an .npz file")
    d.add_argument("--download", action="store_true",
                   help="fetch --source with Minari's own download when it is a remote Minari id not found locally")
    d.add_argument("--format", choices=("minari", "npz"), default="minari")
    d.add_argument("--out", type=Path, help="output file for --format npz")
    d.add_argument("--force", action="store_true", help="overwrite --out")

    ref = sub.add_parser("references", help="measure an env's standing-policy return and velocity and the "
                         "expert's velocity (the stand-still references in tasks.yaml)")
    ref.add_argument("--env", required=True)

    from benchmark.commands import add_commands
    add_commands(sub)
    return p


COMMANDS = {"list": cmd_list, "expert": cmd_expert, "data": cmd_data, "references": cmd_references}


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        from benchmark.commands import COMMANDS as MORE_COMMANDS  # loads the registries: may fail on an edited file
        return {**COMMANDS, **MORE_COMMANDS}[args.command](args)
    except UserError as e:
        print(f"bench: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("bench: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
