"""The commands about runs (`bench run`, `perf`, `report`, `eval`, `render`, `relabel`): parsers and handlers.
cli.py holds the entry point and the commands about data (list, expert, data, references)."""
from __future__ import annotations

import os
import sys
from pathlib import Path

from benchmark.paths import results_root
from datasets.errors import UserError


def add_commands(sub) -> None:
    r = sub.add_parser("run", help="run a sweep (resumable): algorithms x envs x noises x seeds")
    r.add_argument("--algo", help="names, comma-separated, or all")
    r.add_argument("--env", help="names, comma-separated, or all")
    r.add_argument("--noise", default="all", help="noise settings, comma-separated, or all (the paper's six)")
    r.add_argument("--seeds", type=int, default=None,
                   help="number of seeds, 0..K-1 (default 3, or the suite's; given, it overrides the suite's)")
    r.add_argument("--suite", help="a named grid from benchmark/configs/suites")
    r.add_argument("--preset", default="quick", help="smoke | quick | paper (default quick)")
    r.add_argument("--steps", type=int, help="override the preset's budget")
    r.add_argument("--set", dest="overrides", action="append", metavar="KEY=VALUE",
                   help="override a method or learner setting, e.g. ppo.n_epochs=5 (repeatable; checked "
                   "against the settings that exist; part of the run id)")
    r.add_argument("--label", help="name this variant in runs.csv, tables and figures (part of the run id)")
    r.add_argument("--dataset", help="demonstrations to use instead of the shipped ones: a Minari dataset id or "
                   "folder, its data/*.hdf5 file, or a D4RL-style .npz (one env; its checksum enters the run id)")
    r.add_argument("--download", action="store_true",
                   help="fetch --dataset with Minari's own download when it is a remote Minari id not found locally")
    r.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    r.add_argument("--backend", default="local",
                   help="local (a process pool) | ray (Ray tasks) | slurm (a submitit job array); default local")
    r.add_argument("--address", help="ray: join this cluster (auto, or HOST:PORT) instead of starting a "
                   "local Ray with --workers CPUs")
    r.add_argument("--partition", help="slurm: the partition to submit to (default: the cluster's)")
    r.add_argument("--time-limit", type=int, help="slurm: minutes per job (default 240); a job that runs "
                   "out of time is requeued and its run starts over")
    r.add_argument("--cpus-per-task", type=int, help="slurm: CPUs per job (default 1)")
    r.add_argument("--array-parallelism", type=int,
                   help="slurm: jobs of the array running at once (default --workers). "
                   "BENCH_SUBMITIT_CLUSTER=local runs the jobs as local processes instead")
    r.add_argument("--out", type=Path, help="store folder (default results/<suite or sweep>-<preset>)")
    r.add_argument("--dry-run", action="store_true",
                   help="list the runs that would start and their estimated cost; run nothing")

    p = sub.add_parser("perf", help="training throughput of algorithms vs bare SB3 PPO, in one process")
    p.add_argument("--algo", required=True, help="names, comma-separated, or all")
    p.add_argument("--env", default="hopper")
    p.add_argument("--steps", type=int, help="env steps per measurement (default 20480; 100000 with --whole-run)")
    p.add_argument("--repeats", type=int, help="interleaved rounds; the median is reported (default 3; 1 with "
                   "--whole-run, where a speed-up is then the median of the rounds' own ratios)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--whole-run", action="store_true",
                   help="time complete runs (training, reward model, evaluation at --preset's protocol); "
                   "--steps defaults to 100000 here")
    p.add_argument("--baseline", action="store_true",
                   help="with --whole-run: also time each method under the previous shared setting, "
                   "through SB3's own PPO update and DummyVecEnv")
    p.add_argument("--preset", default="quick", help="with --whole-run: the evaluation protocol (default quick)")
    p.add_argument("--noise", default="none", help="with --whole-run: the demonstrations' noise (default none)")
    p.add_argument("--set", dest="overrides", action="append", metavar="KEY=VALUE",
                   help="with --whole-run: also time each method with a setting changed, as bench run --set "
                   "(repeatable): a row <algo>[set] beside the defaults', with its speed-up over them")
    p.add_argument("--save-costs", action="store_true",
                   help="with --whole-run: write the measured per-method costs to benchmark/configs/costs.yaml "
                   "(what `bench list` and --dry-run price runs from)")

    ev = sub.add_parser("eval", help="reload a run's saved final policy and evaluate it (the run's protocol)")
    ev.add_argument("run_dir", type=Path, help="a run folder: DIR/runs/<run_id>")
    ev.add_argument("--episodes", type=int, help="episodes (default: the run's final evaluation count)")
    ev.add_argument("--video", type=Path, help="also render one deterministic episode offscreen to FILE.gif "
                    "(MuJoCo EGL rendering: needs libegl1 / libgl1-mesa-dri)")

    rn = sub.add_parser("render", help="expert states beside the same states after a noise, rendered, and "
                        "their t-SNE with the frames")
    rn.add_argument("--env", required=True)
    rn.add_argument("--noise", required=True, help="a noise setting, e.g. shuffle or gaussian:sigma=0.5")
    rn.add_argument("--seed", type=int, default=0, help="draws the noise operator (as seed k of a sweep)")
    rn.add_argument("--out", type=Path, help="figure folder (default results/render)")

    rp = sub.add_parser("report", help="tables, statistics and figures from results folders (never trains)")
    rp.add_argument("--in", dest="inputs", type=Path, nargs="+", action="extend",
                    help="results folders (default: every folder under results/ with a runs.csv)")
    rp.add_argument("--out", type=Path, help="report folder (default: DIR/report for one input)")
    rp.add_argument("--rebuild", type=Path, metavar="REPORT_DIR",
                    help="rebuild a report folder in place from the results folders it was built from "
                         "(its sources.txt), e.g. results/report after new runs")
    rp.add_argument("--no-state-tsne", action="store_true", help="skip the state t-SNE figures (slowest)")

    rl = sub.add_parser("relabel", help="make a labelled variant's runs the defaults' runs, where today's defaults "
                        "are exactly what they ran (label dropped, run id recomputed; the others are named, not moved)")
    rl.add_argument("--in", dest="store", type=Path, required=True, help="the store holding the labelled runs")
    rl.add_argument("--label", required=True, help="the variant's label (bench run --label)")
    rl.add_argument("--out", type=Path, help="the store to move them into (default: the same)")
    rl.add_argument("--dry-run", action="store_true", help="list what would move and what would not; move nothing")


def check_seed(seed: int) -> None:
    if seed < 0:
        raise UserError(f"--seed must be >= 0, got {seed}")


def cmd_report(args) -> int:
    import sys

    from benchmark.report.build import build_report, report_sources
    from benchmark.store import RUNS_CSV

    inputs, out_arg = args.inputs, args.out
    if args.rebuild is not None:
        if inputs or out_arg:
            raise UserError("--rebuild REPORT_DIR takes its results folders and its output from REPORT_DIR; "
                            "leave out --in and --out")
        inputs, out_arg = report_sources(args.rebuild), args.rebuild
    inputs = inputs or sorted(p.parent for p in results_root().glob(f"*/{RUNS_CSV}"))
    if not inputs:
        raise UserError(f"no results folders under {results_root()}; run `bench run` first or pass --in DIR")
    for folder in inputs:
        if not (folder / RUNS_CSV).is_file():
            raise UserError(f"{folder} is not a results folder (no runs.csv); pass folders written by `bench run`")
    if out_arg is None and len(inputs) > 1:
        raise UserError("several --in folders need --out DIR for the combined report")
    out = (out_arg or inputs[0] / "report").resolve()
    from benchmark.sweep import check_writable
    check_writable(out)
    written, notes, stale = build_report([p.resolve() for p in inputs], out, state_figures=not args.no_state_tsne)
    for path in written:
        print(path)
    for note in notes:
        print(f"bench report: skipped {note}", file=sys.stderr)
    if stale:
        print(f"bench report: warning, {stale}", file=sys.stderr)
    return 0


def cmd_relabel(args) -> int:
    from benchmark.relabel import plan_relabel, relabel
    from benchmark.store import RUNS_CSV
    from benchmark.sweep import check_writable

    if not (args.store / RUNS_CSV).is_file():
        raise UserError(f"{args.store} is not a results folder (no runs.csv); pass a folder written by `bench run`")
    out = (args.out or args.store).resolve()
    if args.dry_run:
        matches, refused = plan_relabel(args.store.resolve(), args.label)
        for match in matches:
            print(f"{match.source} -> {out / 'runs' / match.spec.run_id}")
    else:
        check_writable(out)
        moved, refused = relabel(args.store.resolve(), args.label, out)
        for path in moved:
            print(path)
    for line in refused:
        print(f"bench relabel: kept {line}", file=sys.stderr)
    return 0


def cmd_perf(args) -> int:
    import json

    from algorithms import ALGORITHMS
    from benchmark.machine import machine
    from benchmark.perf import measure
    from benchmark.sweep import expand
    from datasets.tasks import get_task

    get_task(args.env)
    algos = list(expand(args.algo, tuple(ALGORITHMS), "algorithm", ALGORITHMS))
    if args.steps is None:
        args.steps = 100_000 if args.whole_run else 20_480
    if args.steps < 1:
        raise UserError(f"--steps must be a positive number, got {args.steps}")
    offline = [a for a in algos if ALGORITHMS[a].offline]
    if offline and not args.whole_run:
        raise UserError(f"bench perf compares env-step throughput; {', '.join(offline)} is offline "
                        "(it takes no env steps)")
    if args.repeats is None:
        args.repeats = 1 if args.whole_run else 3
    if args.repeats < 1:
        raise UserError(f"--repeats must be at least 1, got {args.repeats}")
    for attr, flag in (("baseline", "--baseline"), ("save_costs", "--save-costs"), ("overrides", "--set")):
        if getattr(args, attr) and not args.whole_run:
            raise UserError(f"{flag} needs --whole-run (it times complete runs)")
    if args.overrides and args.save_costs:
        raise UserError("--save-costs records the default settings' costs; run it without --set")
    if args.whole_run:
        return _whole_run_report(args, algos)
    result = measure(algos, args.env, args.steps, args.repeats)
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"bench perf: {args.env}, {args.steps} env steps each, median of {args.repeats}; {machine()}")
    for name, row in result.items():
        print(f"  {name:<20} {row['steps_per_s']:>9.0f} env steps/s   {row['ratio_to_ppo']:.2f}x bare PPO")
    return 0


def _whole_run_report(args, algos: list[str]) -> int:
    import json

    from benchmark.machine import machine
    from benchmark.overrides import parse_overrides
    from benchmark.perf import measure_whole_runs
    from benchmark.presets import get_preset
    from benchmark.sweep import check_algorithm_overrides
    from datasets.noise import canonical_noise
    from datasets.tasks import get_task

    preset = get_preset(args.preset)
    canonical_noise(args.noise)
    overrides = parse_overrides(args.overrides)
    check_algorithm_overrides(algos, get_task(args.env).name, overrides, "bench perf")
    rows = measure_whole_runs(algos, args.env, args.noise, args.steps, preset.name, args.baseline, overrides,
                              args.repeats)
    if args.save_costs:
        import yaml

        from benchmark.paths import CONFIG_DIR
        from benchmark.perf import costs_yaml
        from datasets.atomic import write_text
        path = CONFIG_DIR / "costs.yaml"
        previous = yaml.safe_load(path.read_text()) if path.exists() else None
        write_text(path, costs_yaml(rows, args.env, args.steps, preset.name, previous))
    if args.json:
        print(json.dumps(rows))
        return 0
    changed = "".join(f", --set {key}={text}" for key, (text, _) in overrides.items())
    print(f"bench perf --whole-run: {args.env}, noise {args.noise}, {args.steps:,} env steps per run with "
          f"{preset.name}'s evaluation ({preset.evaluations} x {preset.eval_episodes} episodes, final "
          f"{preset.final_eval_episodes}){changed}"
          f"{f'; median of {args.repeats} interleaved rounds' if args.repeats > 1 else ''}; {machine()}")
    print(f"  {'':<22} {'wall s':>8} {'env steps/core-s':>17} {'x raw env':>10} {'core-s/100k':>12} "
          f"{'speed-up':>9} {'x ppo':>7} {'reward model s':>15} {'eval s':>7} {'speed-up w/o RM':>16} "
          f"{'cost x GAIL':>12}")
    for name, row in rows.items():
        if name == "env_random_actions":
            print(f"  {name:<22} {'':>8} {row['steps_per_s']:>17.0f} {1.0:>10.3f}")
            continue
        if row["unit"] == "updates":
            print(f"  {name:<22} {row['wall_s']:>8.1f} {row['steps_per_s']:>11.0f} updates/core-s (offline, "
                  f"{row['core_s_per_1k_updates']:.2f} core-s per 1k updates)")
            continue
        speedup = next((f"{row[k]:.2f}x" for k in ("speedup", "speedup_over_defaults") if k in row), "")
        to_ppo = f"{row['ratio_to_ppo']:.2f}" if "ratio_to_ppo" in row else ""
        outside = f"{row['speedup_outside_reward_model']:.2f}x" if "speedup_outside_reward_model" in row else ""
        to_gail = f"{row['cost_x_gail']:.2f}" if "cost_x_gail" in row else ""
        print(f"  {name:<22} {row['wall_s']:>8.1f} {row['steps_per_s']:>17.0f} {row['ratio_to_env']:>10.3f} "
              f"{row['core_s_per_100k']:>12.0f} {speedup:>9} {to_ppo:>7} {row['reward_model_s']:>15.1f} "
              f"{row['evaluation_s']:>7.1f} {outside:>16} {to_gail:>12}")
    if overrides:
        print("  speed-up: over the previous setting (@baseline); in the [set] rows, over the defaults")
    for name, row in rows.items():
        if "speedup_samples" in row:
            print(f"  {name}: speed-up per round {', '.join(f'{r:.2f}x' for r in row['speedup_samples'])}; "
                  f"wall s per round {', '.join(f'{w:.1f}' for w in row['wall_s_samples'])}")
    return 0


def cmd_run(args) -> int:
    from benchmark.executors import BACKEND_OPTIONS, check_backend
    from benchmark.presets import get_preset
    from benchmark.suites import get_suite
    from benchmark.sweep import check_workers, grid_specs, make_grid, run_sweep

    flags = dict.fromkeys(name for names in BACKEND_OPTIONS.values() for name in names)
    options = {k: getattr(args, k) for k in flags if getattr(args, k) is not None}
    check_backend(args.backend, options)
    get_preset(args.preset)
    check_workers(args.workers)  # before --dry-run prints a plan
    if args.suite:
        if args.algo or args.env:
            raise UserError("--suite fixes the grid; do not combine it with --algo or --env")
        suite = get_suite(args.suite)
        grid = make_grid(suite.algos, suite.envs, suite.noises, suite.seeds if args.seeds is None else args.seeds)
    else:
        if not args.algo or not args.env:
            raise UserError("give --algo and --env (names, comma-separated, or all), or --suite NAME")
        grid = make_grid(args.algo, args.env, args.noise, 3 if args.seeds is None else args.seeds)
    out = args.out or results_root() / f"{args.suite or 'sweep'}-{args.preset}"
    from benchmark.overrides import check_label, parse_overrides
    from benchmark.sweep import check_datasets, check_writable
    overrides, label = parse_overrides(args.overrides), check_label(args.label)
    if not args.dry_run:
        check_writable(out.resolve())
    dataset = args.dataset or (suite.dataset if args.suite else None)
    if args.download:  # after the cheap checks: the only side effect before the sweep
        if dataset is None:
            raise UserError("--download needs --dataset (a remote Minari dataset id)")
        from datasets.store import download
        download(dataset)
    if dataset is not None and Path(dataset).expanduser().exists():
        dataset = str(Path(dataset).expanduser().resolve())  # workers may run elsewhere
    specs = grid_specs(grid, args.preset, args.steps, overrides, label, dataset)
    check_datasets(specs)
    if args.dry_run:
        from benchmark.costs import other_machine_note
        from benchmark.sweep import dry_run
        plan, priced_elsewhere = dry_run(specs, out.resolve(), options.get("array_parallelism", args.workers))
        print(plan)
        if priced_elsewhere and (note := other_machine_note()):
            print(note, file=sys.stderr)
        return 0
    return run_sweep(specs, out.resolve(), args.workers, args.backend, options)


def cmd_eval(args) -> int:
    import json

    from benchmark.playback import evaluate_saved_policy, write_video
    from benchmark.store import RESULT

    if args.episodes is not None and args.episodes < 1:
        raise UserError(f"--episodes must be a positive number, got {args.episodes}")
    if args.video is not None and args.video.suffix.lower() != ".gif":
        raise UserError(f"--video {args.video}: write a .gif (Pillow); MP4 would need ffmpeg")
    result, spec = evaluate_saved_policy(args.run_dir, args.episodes)
    recorded = args.run_dir / RESULT
    print(f"{spec['algo']} {spec['env']} {spec['noise']} seed {spec['seed']}: return {result['return_mean']:.2f} "
          f"+- {result['return_std']:.2f} over {result['episodes']} episodes, forward velocity "
          f"{result['forward_velocity']:.3f} m/s")
    if recorded.is_file() and args.episodes in (None, spec["final_eval_episodes"]):
        final = json.loads(recorded.read_text()).get("return_mean")
        same = final is not None and abs(final - result["return_mean"]) < 1e-9
        print(f"the run's final result: {final:.2f} ({'reproduced' if same else 'DIFFERS'})")
    if args.video is not None:
        print(f"video: {write_video(args.run_dir, args.video)}")
    return 0


def cmd_render(args) -> int:
    from benchmark.render import render_noise
    from benchmark.sweep import check_writable
    from datasets.noise import canonical_noise
    from datasets.tasks import get_task

    task, noise = get_task(args.env), canonical_noise(args.noise)
    check_seed(args.seed)
    out = (args.out or results_root() / "render").resolve()
    check_writable(out)
    for path in render_noise(task, noise, out, args.seed):
        print(path)
    return 0


COMMANDS = {"run": cmd_run, "perf": cmd_perf, "report": cmd_report, "eval": cmd_eval, "render": cmd_render,
            "relabel": cmd_relabel}
