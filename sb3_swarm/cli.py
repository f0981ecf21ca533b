"""The ``sb3-swarm`` command line (DESIGN §7)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

import yaml

from sb3_swarm.envs.config import ConfigError, make_config


class CommandError(Exception):
    """A failure to report as one line on stderr."""


def _parse_env_kwargs(items: Sequence[str] | None) -> dict:
    kwargs = {}
    for item in items or []:
        key, sep, value = item.partition(":")
        if not sep:
            raise CommandError(f"--env-kwargs expects key:value, got {item!r}")
        kwargs[key] = yaml.safe_load(value)
    return kwargs


def cmd_evaluate(args: argparse.Namespace) -> None:
    from sb3_swarm.evaluation import evaluate_methods, markdown_table, write_results

    config = make_config(preset=args.env, **_parse_env_kwargs(args.env_kwargs))
    if args.scenarios < 1:
        raise CommandError(f"--scenarios must be >= 1, got {args.scenarios}")
    rows, summary = evaluate_methods(args.methods, config, n_scenarios=args.scenarios,
                                     first_seed=args.first_seed, progress=args.progress,
                                     backend=args.backend, world_kwargs=_world_kwargs(args))
    physics = f", backend {args.backend}" + (f" {_world_kwargs(args)}" if args.backend == "pybullet"
                                             else "")
    title = f"{args.env}: {args.scenarios} scenarios from seed {args.first_seed}{physics}"
    table = markdown_table(summary)
    print(f"{title}\n\n{table}")
    if args.out:
        write_results(args.out, rows, summary, title)
        print(f"wrote {args.out}/scenarios.csv, summary.csv, summary.md")


def _world_kwargs(args: argparse.Namespace) -> dict:
    if args.backend != "pybullet":
        if args.accel_limit is not None or args.collisions:
            raise CommandError("--accel-limit and --collisions need --backend pybullet")
        return {}
    return {"accel_limit": args.accel_limit, "collisions": args.collisions}


def _add_backend_flags(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--backend", default="numpy", help="numpy (kinematic) or pybullet (physics)")
    parser.add_argument("--accel-limit", type=float, default=None,
                        help="pybullet: robot acceleration limit in m/s^2 (default unlimited)")
    parser.add_argument("--collisions", action="store_true", help="pybullet: robots collide")


def cmd_render(args: argparse.Namespace) -> None:
    from sb3_swarm.visuals import record_episode

    config = make_config(preset=args.env, **_parse_env_kwargs(args.env_kwargs))
    info = record_episode(args.method, config, args.seed, backend=args.backend, out=args.out,
                          fps=args.fps, progress=not args.no_progress,
                          world_kwargs=_world_kwargs(args) or None)
    print(f"wrote {args.out} ({info.get('frames', '?')} frames)")


def cmd_benchmark(args: argparse.Namespace) -> None:
    if args.which == "env":
        from sb3_swarm.bench.env_speed import main as env_main

        env_main([])
    elif args.which == "train":
        from sb3_swarm.bench.train_speed import main as train_main

        train_main()
    else:
        from sb3_swarm.bench.physics_speed import physics_benchmark

        physics_benchmark()


def cmd_train(args: argparse.Namespace) -> int:
    from sb3_swarm.train import main as train_main

    return train_main(args.args)


def cmd_quickstart(args: argparse.Namespace) -> int:
    from sb3_swarm.quickstart import main as quickstart_main

    return quickstart_main(args.args)


def cmd_sweep(args: argparse.Namespace) -> None:
    from sb3_swarm.sweep import load_spec, run_sweep

    spec = load_spec(args.spec)
    runs_dir = args.runs_dir or f"runs/{spec.name}"
    result = run_sweep(spec, runs_dir, ray_address=args.ray_address, workers=args.workers)
    if result.failed:
        raise CommandError(f"{len(result.failed)} run(s) failed ({', '.join(result.failed)}); "
                           f"run the same command again to redo them")


def cmd_report(args: argparse.Namespace) -> None:
    from sb3_swarm.report import write_report

    if args.reps < 1:
        raise CommandError(f"--reps must be >= 1, got {args.reps}")
    for number, table in write_report(args.runs_dir, args.out, reps=args.reps,
                                        copy_data=args.copy_data).items():
        print(table if isinstance(table, str) else f"Table {number}: {len(table.rows)} rows")
    print(f"wrote {args.out}/report.md, tables.tex, plots/")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sb3-swarm", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    # `train` and `quickstart` parse their own flags (sb3_swarm.train / sb3_swarm.quickstart,
    # also run as `python -m ...`): a prefix character that never occurs hands every argument,
    # `--help` included, through unparsed.
    for name, func, text in (
            ("quickstart", cmd_quickstart, "train LIA_MADDPG on N30-M5 and report it against the "
                                           "heuristics (summary.md, plot, GIF)"),
            ("train", cmd_train, "train any algorithm with rl_zoo3 (yaml hyperparameters, "
                                 "checkpoints, --resume, -optimize)")):
        delegated = sub.add_parser(name, help=text, add_help=False, prefix_chars="\x01")
        delegated.add_argument("args", nargs=argparse.REMAINDER)
        delegated.set_defaults(func=func)

    evaluate = sub.add_parser("evaluate", help="evaluate methods on held-out scenarios")
    evaluate.add_argument("--env", default="N60-M10", help="preset, e.g. N60-M10")
    evaluate.add_argument("--env-kwargs", nargs="*", help="SwarmConfig overrides, key:value")
    evaluate.add_argument("--methods", nargs="+", default=["random", "greedy", "greedy_utility",
                                                             "oracle"])
    evaluate.add_argument("--scenarios", type=int, default=100)
    evaluate.add_argument("--first-seed", type=int, default=100_000)
    evaluate.add_argument("--out", default=None, help="folder for scenarios.csv / summary.csv")
    evaluate.add_argument("--progress", action="store_true", help="show a progress bar")
    _add_backend_flags(evaluate)

    render = sub.add_parser("render", help="record one episode of a method as a GIF or MP4")
    render.add_argument("--env", default="N30-M5")
    render.add_argument("--env-kwargs", nargs="*", help="SwarmConfig overrides, key:value")
    render.add_argument("--method", default="greedy", help="as in evaluate (model zips too)")
    render.add_argument("--seed", type=int, default=100_000, help="scenario seed")
    render.add_argument("--out", default="run.gif", help=".gif or .mp4")
    render.add_argument("--fps", type=float, default=10)
    render.add_argument("--no-progress", action="store_true")
    _add_backend_flags(render)
    render.set_defaults(func=cmd_render)

    sweep = sub.add_parser("sweep", help="train and evaluate a grid of runs on Ray (sweeps/*.yml)")
    sweep.add_argument("--spec", required=True, help="sweep spec, e.g. sweeps/paper.yml")
    sweep.add_argument("--runs-dir", default=None, help="run folders (default runs/<spec name>)")
    sweep.add_argument("--ray-address", default=None, help="Ray cluster address (default: local Ray)")
    sweep.add_argument("--workers", type=int, default=None,
                       help="runs at once (local Ray's CPUs; default: all cores)")
    sweep.set_defaults(func=cmd_sweep)

    report = sub.add_parser("report", help="Tables I-IV (Markdown, LaTeX) and figures of a sweep's runs")
    report.add_argument("runs_dir", help="a sweep's runs dir")
    report.add_argument("--out", default="report", help="output folder")
    report.add_argument("--reps", type=int, default=2000, help="bootstrap resamples per CI")
    report.add_argument("--copy-data", action="store_true",
                        help="copy the runs' results (not the models) into OUT/sweep_data and "
                             "report from the copy, so the report ships with its data")
    report.set_defaults(func=cmd_report)

    bench = sub.add_parser("benchmark", help="speed benchmarks (see benchmarks/RESULTS.md)")
    bench.add_argument("which", choices=["env", "train", "physics"])
    bench.set_defaults(func=cmd_benchmark)
    evaluate.set_defaults(func=cmd_evaluate)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; every failure is one line on stderr and exit status 2."""
    parser = build_parser()
    args = parser.parse_args(argv)
    func: Callable[[argparse.Namespace], int | None] = args.func
    if func in (cmd_train, cmd_quickstart):  # they report their own errors, in one line
        return func(args)
    try:
        func(args)
    except KeyboardInterrupt:
        print("sb3-swarm: interrupted", file=sys.stderr)
        return 130
    except (CommandError, ConfigError, ValueError, FileNotFoundError, OSError) as error:
        print(f"sb3-swarm {args.command}: error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
