"""The ``sb3-swarm`` command line: quickstart, train, enjoy, evaluate, render, sweep, report,
benchmark."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from sb3_swarm.argparsing import OneLineParser, parse_key_values
from sb3_swarm.envs.config import make_config
from sb3_swarm.errors import SwarmError, run_entry


class CommandError(SwarmError):
    """A failure to report as one line on stderr."""


def _parse_env_kwargs(items: Sequence[str] | None) -> dict:
    try:
        return parse_key_values(items, "--env-kwargs")
    except ValueError as error:
        raise CommandError(str(error)) from None


def cmd_evaluate(args: argparse.Namespace) -> None:
    from sb3_swarm.evaluation import evaluate_methods, markdown_table, write_results
    from sb3_swarm.evaluation.report import LEGEND

    config = make_config(preset=args.env, **_parse_env_kwargs(args.env_kwargs))
    if args.scenarios < 1:
        raise CommandError(f"--scenarios must be >= 1, got {args.scenarios}")
    physics = f", backend {args.backend}" + (f" {_world_kwargs(args)}" if args.backend == "pybullet"
                                             else "")
    title = f"{args.env}: {args.scenarios} scenarios from seed {args.first_seed}{physics}"
    print(f"[evaluate] {title}; {len(args.methods)} methods: {' '.join(args.methods)}", flush=True)
    rows, summary = evaluate_methods(args.methods, config, n_scenarios=args.scenarios,
                                     first_seed=args.first_seed, progress=not args.no_progress,
                                     backend=args.backend, world_kwargs=_world_kwargs(args))
    print(f"\n{title}\n\n{markdown_table(summary)}\n{LEGEND}")
    if args.out:
        write_results(args.out, rows, summary, title)
        print(f"wrote {args.out}/scenarios.csv, summary.csv, summary.md")


def _world_kwargs(args: argparse.Namespace) -> dict:
    if args.backend != "pybullet":
        if args.accel_limit is not None or args.collisions:
            raise CommandError("--accel-limit and --collisions need --backend pybullet")
        return {}
    return {"accel_limit": args.accel_limit, "collisions": args.collisions}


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


def cmd_sweep(args: argparse.Namespace) -> None:
    from sb3_swarm.experiments.sweep import load_spec, run_sweep

    spec = load_spec(args.spec)
    runs_dir = args.runs_dir or f"runs/{spec.name}"
    result = run_sweep(spec, runs_dir, ray_address=args.ray_address, workers=args.workers)
    if result.failed or result.unfinished:
        raise CommandError(f"{len(result.failed)} run(s) failed ({', '.join(result.failed)}), "
                           f"{len(result.unfinished)} stopped by their wall-clock cap "
                           f"({', '.join(result.unfinished)}); run the same command again to "
                           f"redo or resume them")


def cmd_report(args: argparse.Namespace) -> None:
    from sb3_swarm.experiments.report import write_report

    if args.reps < 1:
        raise CommandError(f"--reps must be >= 1, got {args.reps}")
    for number, table in write_report(args.runs_dir, args.out, reps=args.reps,
                                        copy_data=args.copy_data).items():
        print(table if isinstance(table, str) else f"Table {number}: {len(table.rows)} rows")
    print(f"wrote {args.out}/report.md, tables.tex, plots/")


DESCRIPTION = """\
sb3-swarm: multi-agent reinforcement learning for robot-swarm task allocation, on
Stable-Baselines3, PettingZoo and the RL Zoo. N robots choose among M moving tasks, each
with room for ceil(N / M) robots; a method is scored by NATU, its utility over an upper
bound of the utility in the same scenario (1 = the bound).

first steps:
  sb3-swarm quickstart --out runs/quickstart      train, evaluate, plot and record (minutes)
  sb3-swarm evaluate --env N30-M5 --scenarios 20  the heuristics, weakest to strongest
  sb3-swarm train --algo lia_maddpg --env N30-M5 --conf zoo_configs/lia_maddpg.yml -f logs -P
  sb3-swarm enjoy --algo lia_maddpg --env N30-M5 -f logs   record the latest run as a GIF

Run sb3-swarm COMMAND --help for a command's options.
"""
ENV_HELP = ("swarm scale: a preset (N30-M5, N60-M10, N90-M10, N100-M8, N300-M10) or any "
            "N<robots>-M<tasks>")
KWARGS_HELP = "SwarmConfig overrides, e.g. max_cycles:100 reward_mode:utility (default: none)"
EVALUATE = """\
Run methods on the same held-out scenarios (seeds from 100000) and compare them: NATU
(utility over the scenario's bound U*), NATC (how soon robots bind), DR (share of scenarios
won) and DR vs greedy. A method is a heuristic (random, greedy, greedy_utility,
local_auction, cbaa, oracle: the ladder, weakest to strongest; options as cbaa:rounds=3; also
price_auction, a distributed price auction toward the oracle's assignment, options as
price_auction:rounds=30,epsilon=0.1), a model zip written by sb3-swarm train, or a plain SB3
zip as algo:path.zip; +pi adds policy improvement; a model's +cbaa runs cbaa's rounds with the
model's log-probabilities as the bids (learned bids, cbaa's messages), its +price the price
auction's 30 rounds with them (learned values, the auction's messages). greedy is always run:
it is the baseline of DR vs greedy.

examples:
  sb3-swarm evaluate --env N30-M5 --scenarios 20
  sb3-swarm evaluate --env N300-M10 --methods greedy local_auction oracle \\
      policies/lia_maddpg-N60-M10.zip+pi --out results/
  sb3-swarm evaluate --env N60-M10 --methods cbaa policies/lia_maddpg-N60-M10.zip+cbaa
  sb3-swarm evaluate --env N60-M10 --methods price_auction policies/lia_maddpg-bids-N60-M10.zip+price
"""
RENDER = """\
Record one held-out episode of a method as a GIF or MP4: tasks are squares in their binding
range, robots dots in the colour of their task; each frame says the method, scale, step, the
utility so far and the robots bound, with a legend.
"""
DELEGATED = {  # they parse their own arguments (each also runs as python -m MODULE)
    "quickstart": ("train LIA_MADDPG on N30-M5 and report it against the heuristics "
                   "(summary.md, learning curve, GIF)", "sb3_swarm.experiments.quickstart"),
    "train": ("train any algorithm with the RL Zoo launcher (yaml hyperparameters, "
              "checkpoints, --resume, -optimize)", "sb3_swarm.train"),
    "enjoy": ("watch a trained run as rl_zoo3's enjoy does: record or evaluate its model",
              "sb3_swarm.enjoy"),
}


def _add_backend_flags(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--backend", default="numpy",
                        help="numpy (kinematic, fast) or pybullet (physics; needs the sim extra)")
    parser.add_argument("--accel-limit", type=float, default=None,
                        help="pybullet: robot acceleration limit in m/s^2 (default: unlimited)")
    parser.add_argument("--collisions", action="store_true",
                        help="pybullet: robots collide (default: they pass through each other)")


def _add_evaluate(sub) -> None:
    from sb3_swarm.heuristics import LADDER

    evaluate = sub.add_parser("evaluate", help="compare methods on held-out scenarios",
                              description=EVALUATE)
    evaluate.add_argument("--env", default="N60-M10", help=ENV_HELP)
    evaluate.add_argument("--env-kwargs", nargs="*", metavar="KEY:VALUE", help=KWARGS_HELP)
    evaluate.add_argument("--methods", nargs="+", default=list(LADDER), metavar="METHOD",
                          help="methods to compare (default: the heuristic ladder, "
                               + " ".join(LADDER) + ")")
    evaluate.add_argument("--scenarios", type=int, default=100, help="scenarios to run")
    evaluate.add_argument("--first-seed", type=int, default=100_000,
                          help="seed of the first scenario (100000 on: the held-out suite; "
                               "90000-99999: validation)")
    evaluate.add_argument("--out", default=None,
                          help="folder for scenarios.csv, summary.csv, summary.md (default: "
                               "print only)")
    evaluate.add_argument("--no-progress", action="store_true",
                          help="no progress output (default: a bar on a terminal, lines in a log)")
    _add_backend_flags(evaluate)
    evaluate.set_defaults(func=cmd_evaluate)


def _add_render(sub) -> None:
    render = sub.add_parser("render", help="record one episode of a method as a GIF or MP4",
                            description=RENDER)
    render.add_argument("--env", default="N30-M5", help=ENV_HELP)
    render.add_argument("--env-kwargs", nargs="*", metavar="KEY:VALUE", help=KWARGS_HELP)
    render.add_argument("--method", default="greedy",
                        help="a heuristic, a model zip or algo:path.zip (a model optionally "
                             "+cbaa or +price), optionally +pi")
    render.add_argument("--seed", type=int, default=100_000, help="scenario seed")
    render.add_argument("--out", default="run.gif", help="file to write, .gif or .mp4")
    render.add_argument("--fps", type=float, default=10, help="frames (decision steps) per second")
    render.add_argument("--no-progress", action="store_true",
                        help="no progress output (default: a bar on a terminal, lines in a log)")
    _add_backend_flags(render)
    render.set_defaults(func=cmd_render)


def _add_sweep_and_report(sub) -> None:
    sweep = sub.add_parser("sweep", help="train and evaluate a grid of runs on Ray (sweeps/*.yml)",
                           description="Train and evaluate every run of a sweep spec on Ray, one "
                                       "CPU each; run it again to continue an interrupted sweep.")
    sweep.add_argument("--spec", required=True, help="sweep spec, e.g. sweeps/session.yml")
    sweep.add_argument("--runs-dir", default=None, help="run folders (default: runs/SPEC_NAME)")
    sweep.add_argument("--ray-address", default=None,
                       help="Ray cluster address (default: a local Ray)")
    sweep.add_argument("--workers", type=int, default=None,
                       help="runs at once on a local Ray (default: every core)")
    sweep.set_defaults(func=cmd_sweep)

    report = sub.add_parser("report", help="Tables I-IV (Markdown, LaTeX) and figures of a sweep",
                            description="Tables I-IV of the paper over a sweep's runs (mean ± std "
                                        "and IQM with 95 % bootstrap CIs over training seeds), "
                                        "as report.md and tables.tex, and figures in plots/.")
    report.add_argument("runs_dir", help="a sweep's runs dir")
    report.add_argument("--out", default="report", help="output folder")
    report.add_argument("--reps", type=int, default=2000, help="bootstrap resamples per CI")
    report.add_argument("--copy-data", action="store_true",
                        help="copy the runs' results (not the models) into OUT/sweep_data and "
                             "report from the copy, so the report ships with its data "
                             "(default: off)")
    report.set_defaults(func=cmd_report)


def build_parser() -> argparse.ArgumentParser:
    """The ``sb3-swarm`` parser and its subcommands."""
    parser = OneLineParser(prog="sb3-swarm", description=DESCRIPTION)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    # A prefix character that never occurs hands every argument, --help included, through
    # unparsed to the delegated command's own parser.
    for name, (text, _) in DELEGATED.items():
        delegated = sub.add_parser(name, help=text, add_help=False, prefix_chars="\x01")
        delegated.add_argument("args", nargs=argparse.REMAINDER)
        delegated.set_defaults(func=None)
    _add_evaluate(sub)
    _add_render(sub)
    _add_sweep_and_report(sub)
    bench = sub.add_parser("benchmark", help="speed benchmarks (see benchmarks/RESULTS.md)",
                           description="Speed benchmarks: env steps per second (env), training "
                                       "throughput and gradient steps per second (train), "
                                       "PyBullet physics (physics).")
    bench.add_argument("which", choices=["env", "train", "physics"], help="which benchmark")
    bench.set_defaults(func=cmd_benchmark)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; every failure is one line on stderr and exit status 2."""
    parser = build_parser()
    args = None

    def parse() -> None:
        nonlocal args
        args = parser.parse_args(argv)

    code = run_entry("sb3-swarm", parse)
    if args is None:  # --help, or a usage error already printed in one line
        return code
    if args.func is None:  # train, quickstart, enjoy: their own parsers, the same error path
        import importlib

        return importlib.import_module(DELEGATED[args.command][1]).main(args.args)
    func: Callable[[argparse.Namespace], None] = args.func
    return run_entry(f"sb3-swarm {args.command}", lambda: func(args))


if __name__ == "__main__":
    sys.exit(main())
