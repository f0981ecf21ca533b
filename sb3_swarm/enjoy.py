"""``sb3-swarm enjoy`` / ``python -m sb3_swarm.enjoy``: watch a trained run, as rl_zoo3's enjoy.

It finds a run folder of ``sb3-swarm train`` the way ``python -m rl_zoo3.enjoy`` does
(``FOLDER/ALGO/ENV_ID``, ``--exp-id 0`` the latest), loads its final model (``--load-best``:
``best_model.zip``, ``--load-last-checkpoint``: the newest checkpoint) and records held-out
episodes as a labelled GIF or MP4, or evaluates it against the heuristics (``--evaluate K``).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from sb3_swarm.argparsing import OneLineParser, parse_key_values
from sb3_swarm.errors import SwarmError, run_entry

PROG = "sb3-swarm enjoy"
DESCRIPTION = """\
Watch a model trained with sb3-swarm train, as python -m rl_zoo3.enjoy does: find the run
folder FOLDER/ALGO/ENV_ID (the latest with --exp-id 0), load its final model (or the best, or
the newest checkpoint) and record held-out episodes (seeds from 100000) as a GIF or MP4
with the method, scale, step, utility so far and a legend on every frame; or, with
--evaluate K, compare it with and without policy improvement against the heuristics on K
held-out scenarios. The episodes run at the scale and with the env settings it was trained
with (--env-kwargs changes them).

examples:
  sb3-swarm enjoy --algo lia_maddpg --env N30-M5 -f logs/             # the latest run
  sb3-swarm enjoy --algo lia_mappo --env N60-M10 -f logs/ --exp-id 2 --load-best --out run.mp4
  sb3-swarm enjoy --algo lia_maddpg --env N30-M5 -f logs/ --evaluate 30
"""


class EnjoyError(SwarmError, ValueError):
    """The run or its model cannot be found or used; the message says which and why."""


def build_parser() -> argparse.ArgumentParser:
    """rl_zoo3 enjoy's flags that apply to a swarm, plus the recording's."""
    p = OneLineParser(prog=PROG, description=DESCRIPTION)
    p.add_argument("--algo", required=True, help="the algorithm the run trained, e.g. lia_maddpg")
    p.add_argument("--env", required=True, help="the scale it trained at, e.g. N30-M5")
    p.add_argument("-f", "--folder", default="logs", help="log folder of sb3-swarm train")
    p.add_argument("--exp-id", type=int, default=0,
                   help="run number (ENV_ID is ENV_<number>); 0: the latest; -1: FOLDER/ALGO "
                        "is the run folder itself")
    which = p.add_mutually_exclusive_group()
    which.add_argument("--load-best", action="store_true",
                       help="load best_model.zip (the best validation NATU) instead of the final "
                            "model (default: the final model ENV.zip)")
    which.add_argument("--load-last-checkpoint", action="store_true",
                       help="load the newest checkpoint (--save-freq or Ctrl-C) instead of the "
                            "final model (default: the final model)")
    p.add_argument("-n", "--n-timesteps", type=int, default=None,
                   help="timesteps (robot transitions, as in train) to record, over as many "
                        "episodes as they take (default: one episode)")
    p.add_argument("--seed", type=int, default=100_000, help="first scenario seed")
    p.add_argument("--out", default=None,
                   help=".gif or .mp4 to write (default: enjoy.gif in the run folder)")
    p.add_argument("--fps", type=float, default=10, help="frames (decision steps) per second")
    p.add_argument("--evaluate", type=int, default=None, metavar="K",
                   help="evaluate on K held-out scenarios against the heuristics instead of "
                        "recording (default: record)")
    p.add_argument("--env-kwargs", nargs="+", default=None, metavar="KEY:VALUE",
                   help="SwarmConfig overrides of the run's env settings, e.g. max_cycles:100 "
                        "(default: the run's)")
    p.add_argument("--backend", default="numpy",
                   help="numpy (kinematic) or pybullet (physics, needs the sim extra)")
    p.add_argument("--no-progress", action="store_true", help="no progress output (default: shown)")
    return p


def find_run(folder: str | Path, algo: str, env: str, exp_id: int = 0) -> Path:
    """The run folder ``folder/algo/env_<exp_id>`` (``exp_id`` 0: the latest; -1: ``folder/algo``)."""
    from rl_zoo3.utils import get_latest_run_id

    algo_dir = Path(folder) / algo
    if exp_id == 0:
        exp_id = get_latest_run_id(str(algo_dir), env)
        if exp_id == 0:
            raise EnjoyError(f"no run of {algo} on {env} in {algo_dir} (sb3-swarm train writes "
                             f"{algo_dir}/{env}_1, {env}_2 ...): check --algo, --env and -f")
    run = algo_dir / f"{env}_{exp_id}" if exp_id > 0 else algo_dir
    if not run.is_dir():
        raise EnjoyError(f"run folder not found: {run}")
    return run


def model_file(run: Path, env: str, load_best: bool = False,
               load_last_checkpoint: bool = False) -> Path:
    """The model zip of ``run`` to load; :class:`EnjoyError` naming the file if it is missing."""
    if load_last_checkpoint:
        from sb3_swarm.storage.checkpoint import CheckpointError, read_checkpoint

        try:
            return read_checkpoint(run).model_path
        except CheckpointError as error:
            raise EnjoyError(f"--load-last-checkpoint: {error}") from None
    path = run / ("best_model.zip" if load_best else f"{env}.zip")
    if not path.is_file():
        hint = ("the run was never validated (--eval-freq <= 0)" if load_best
                else "the run has not finished: try --load-best or --load-last-checkpoint")
        raise EnjoyError(f"model not found: {path} ({hint})")
    return path


def run_env_kwargs(run: Path, env: str) -> dict[str, Any]:
    """The SwarmConfig fields the run trained with (its ``ENV/config.yml``'s ``env_kwargs``)."""
    path = run / env / "config.yml"
    if not path.is_file():
        return {}
    with open(path) as handle:
        saved = dict(yaml.load(handle, Loader=yaml.UnsafeLoader) or {})  # the zoo's own format
    from sb3_swarm.zoo.exp_manager import split_env_kwargs

    fields, _ = split_env_kwargs(saved.get("env_kwargs"))
    fields.pop("action_type", None)
    return fields


def _overrides(items: Sequence[str] | None) -> dict[str, Any]:
    try:
        return parse_key_values(items, "--env-kwargs")
    except ValueError as error:
        raise EnjoyError(str(error)) from None


def enjoy(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Run ``sb3-swarm enjoy`` with ``argv``; return what was written or measured."""
    args = build_parser().parse_args(argv)
    from sb3_swarm.envs.config import make_config

    run = find_run(args.folder, args.algo, args.env, args.exp_id)
    path = model_file(run, args.env, args.load_best, args.load_last_checkpoint)
    config = make_config(preset=args.env, **{**run_env_kwargs(run, args.env),
                                              **_overrides(args.env_kwargs)})
    print(f"Loading {path}")
    if args.evaluate is not None:
        return _evaluate(str(path), config, args)
    from sb3_swarm.visuals import record_episode

    if args.n_timesteps is not None and args.n_timesteps < 1:
        raise EnjoyError(f"-n {args.n_timesteps}: must be >= 1")
    steps = None if args.n_timesteps is None else math.ceil(args.n_timesteps / config.n_robots)
    out = Path(args.out) if args.out else run / "enjoy.gif"
    which = "best" if args.load_best else "checkpoint" if args.load_last_checkpoint else "final"
    info = record_episode(str(path), config, args.seed, backend=args.backend, out=out,
                          fps=args.fps, progress=not args.no_progress, max_steps=steps,
                          episodes=None if steps is not None else 1,
                          name=f"{args.algo} ({run.name}, {which} model)")
    for episode in info["episodes"]:
        print(f"scenario {episode['seed']}: {episode['steps']} steps, utility "
              f"{episode['utility']:.2f}, {100 * episode['bound_rate']:.0f} % of the robots bound")
    print(f"wrote {info['path']} ({info['frames']} frames)")
    return info


def _evaluate(model: str, config: Any, args: argparse.Namespace) -> dict[str, Any]:
    from sb3_swarm.evaluation import evaluate_methods, markdown_table
    from sb3_swarm.evaluation.report import LEGEND
    from sb3_swarm.heuristics import LADDER

    if args.evaluate < 1:
        raise EnjoyError(f"--evaluate {args.evaluate}: must be >= 1")
    _, summary = evaluate_methods([*LADDER, model, f"{model}+pi"], config,
                                  n_scenarios=args.evaluate, first_seed=args.seed,
                                  progress=not args.no_progress, backend=args.backend)
    print(f"\n{args.env}: {args.evaluate} held-out scenarios from seed {args.seed}\n\n"
          f"{markdown_table(summary)}\n{LEGEND}")
    return {"summary": summary}


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry: 0 on success, 2 with one line on stderr on errors."""
    def run() -> None:
        enjoy(argv)

    return run_entry(PROG, run)


if __name__ == "__main__":
    sys.exit(main())
