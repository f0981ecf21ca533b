"""``sb3-swarm train`` / ``python -m sb3_swarm.train``: the rl_zoo3 launcher for the swarm.

It takes the zoo's ``train.py`` flags (``--algo``, ``--env``, ``-conf``, ``-n``, ``--seed``,
``-f``, ``--eval-freq``, ``--save-freq``, ``-tb``, ``-P``, ``-optimize`` ...), registers
this project's algorithms with the zoo and drives
:class:`~sb3_swarm.zoo.SwarmExperimentManager`. ``--resume RUN_DIR`` continues a run from
its latest checkpoint. Units as in SB3: ``-n``, ``--eval-freq``, ``--save-freq`` count
timesteps = robot transitions.

Examples::

    sb3-swarm train --algo lia_maddpg --env N60-M10 --conf zoo_configs/lia_maddpg.yml \\
        --seed 0 -n 200000 -f logs/ -tb logs/tb -P
    sb3-swarm train --resume logs/lia_maddpg/N60-M10_1
    sb3-swarm train --algo lia_maddpg --env N30-M5 --conf zoo_configs/lia_maddpg.yml \\
        -optimize --n-trials 20 -n 30000 --no-optim-plots
"""

from __future__ import annotations

import argparse
import sys
import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
import yaml

PROG = "sb3-swarm train"


class _OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr (exit status 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


class _StoreDict(argparse.Action):
    """rl_zoo3's ``key:value`` dict option; a value that is not a Python expression (as the
    zoo evaluates them, with ``nn``, ``th``, ``np``) is read as yaml (``reward_mode:utility``)."""

    def __call__(self, parser, namespace, values, option_string=None):
        import torch as th
        from torch import nn

        result = {}
        for item in values:
            key, sep, value = item.partition(":")
            if not sep or not key:
                parser.error(f"{option_string} expects key:value, got {item!r}")
            try:
                result[key] = eval(value, {"nn": nn, "th": th, "np": np})
            except Exception:
                try:
                    result[key] = yaml.safe_load(value)
                except yaml.YAMLError:
                    result[key] = value
        setattr(namespace, self.dest, result)


def build_parser() -> argparse.ArgumentParser:
    """The launcher's flags: rl_zoo3's ``train.py`` ones that apply, plus ``--resume``."""
    p = _OneLineParser(prog=PROG, description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--algo", default=None, help="algorithm (lia_maddpg, maddpg, dqn, ddpg, ppo, ...)")
    p.add_argument("--env", default=None, help="swarm preset or N<robots>-M<tasks>, e.g. N60-M10")
    p.add_argument("-conf", "--conf", "--conf-file", dest="conf_file", default=None,
                   help="yaml hyperparameter file, e.g. zoo_configs/lia_maddpg.yml")
    p.add_argument("--resume", default=None, metavar="DIR",
                   help="continue the run in DIR (a run folder or one of its checkpoints)")
    p.add_argument("-n", "--n-timesteps", type=int, default=-1,
                   help="total timesteps (robot transitions), overriding the yaml")
    p.add_argument("--seed", type=int, default=-1, help="random seed (-1: draw one)")
    p.add_argument("-f", "--log-folder", default="logs", help="log folder")
    p.add_argument("-tb", "--tensorboard-log", default="", help="tensorboard log folder")
    p.add_argument("-P", "--progress", action="store_true", help="show SB3's progress bar")
    p.add_argument("-i", "--trained-agent", default="", help="zip of a model to continue training "
                   "(restarts the timestep count; see --resume)")
    p.add_argument("--eval-freq", type=int, default=25_000,
                   help="validate every N timesteps (robot transitions; <= 0: never)")
    p.add_argument("--eval-episodes", type=int, default=5,
                   help="validation scenarios (seeds from 90000)")
    p.add_argument("--save-freq", type=int, default=-1,
                   help="write an atomic checkpoint every N timesteps (<= 0: only on Ctrl-C)")
    p.add_argument("--save-replay-buffer", action="store_true",
                   help="save the replay buffer beside the final model")
    p.add_argument("--log-interval", type=int, default=-1, help="SB3 log interval (-1: default)")
    p.add_argument("--num-threads", type=int, default=-1, help="torch threads (-1: default)")
    p.add_argument("--device", default="auto", help="torch device")
    p.add_argument("--verbose", type=int, default=1, help="0 quiet, 1 info")
    p.add_argument("-uuid", "--uuid", action="store_true", help="unique run folder name")
    p.add_argument("--env-kwargs", nargs="+", action=_StoreDict,
                   help="SwarmConfig overrides key:value (e.g. reward_mode:utility max_cycles:100)")
    p.add_argument("--eval-env-kwargs", nargs="+", action=_StoreDict,
                   help="SwarmConfig overrides of the validation scenarios")
    p.add_argument("-params", "--hyperparams", nargs="+", action=_StoreDict,
                   help="hyperparameter overrides key:value (e.g. learning_starts:1000)")
    opt = p.add_argument_group("hyperparameter optimization (Optuna, scored by validation NATU)")
    opt.add_argument("-optimize", "--optimize-hyperparameters", action="store_true")
    opt.add_argument("--n-trials", type=int, default=500)
    opt.add_argument("--max-total-trials", type=int, default=None)
    opt.add_argument("--n-jobs", type=int, default=1)
    opt.add_argument("--sampler", default="tpe", choices=["random", "tpe", "auto"])
    opt.add_argument("--pruner", default="median", choices=["halving", "median", "none"])
    opt.add_argument("--n-startup-trials", type=int, default=10)
    opt.add_argument("--n-evaluations", type=int, default=None)
    opt.add_argument("--storage", default=None)
    opt.add_argument("--study-name", default=None)
    opt.add_argument("--trial-id", type=int, default=None)
    opt.add_argument("--optimization-log-path", default=None)
    opt.add_argument("--no-optim-plots", action="store_true")
    return p


@dataclass
class TrainResult:
    """What a :func:`train` call produced."""

    save_path: Path | None  # the run folder (None after -optimize)
    model_path: Path | None  # the final model zip
    interrupted: bool
    manager: Any  # the SwarmExperimentManager
    model: Any = None  # the trained model (None after -optimize)


def _resolve_resume(args: argparse.Namespace):
    from sb3_swarm.zoo.checkpoint import CheckpointError, read_checkpoint
    from sb3_swarm.zoo.exp_manager import RESUMED_ARGS

    checkpoint = read_checkpoint(args.resume)
    manifest = checkpoint.manifest
    for flag, key in (("algo", "algo"), ("env", "env")):
        given = getattr(args, flag)
        if given is not None and given != manifest[key]:
            raise CheckpointError(f"checkpoint {checkpoint.path} is {manifest['algo']} on "
                                  f"{manifest['env']}; --{flag} {given} does not match it")
    if args.conf_file is not None:
        raise CheckpointError("--resume continues with the checkpoint's own hyperparameters: "
                              "drop --conf (override single values with -params)")
    if args.optimize_hyperparameters or args.trained_agent:
        raise CheckpointError("--resume cannot be combined with -optimize or -i")
    args.algo, args.env = manifest["algo"], manifest["env"]
    # the run's own settings, unless given again on this command line
    defaults = build_parser().parse_args([])
    for name, value in (manifest.get("run_args") or {}).items():
        if name in RESUMED_ARGS and getattr(args, name) == getattr(defaults, name):
            setattr(args, name, value)
    if args.seed < 0:
        args.seed = int(manifest.get("seed", 0))
    if args.n_timesteps <= 0:
        args.n_timesteps = int(manifest["n_timesteps"])
    return checkpoint


def train(argv: Sequence[str] | None = None) -> TrainResult:
    """Run the launcher with command-line arguments ``argv``; raise on failure."""
    args = build_parser().parse_args(argv)
    import torch as th
    from stable_baselines3.common.utils import set_random_seed

    from sb3_swarm.zoo import ZOO_ALGORITHMS, register_with_zoo
    from sb3_swarm.zoo.exp_manager import SwarmExperimentManager, TrainError

    register_with_zoo()
    checkpoint = _resolve_resume(args) if args.resume else None
    if args.algo is None:
        raise TrainError(f"--algo is required; known: {', '.join(sorted(ZOO_ALGORITHMS))}")
    if args.algo not in ZOO_ALGORITHMS:
        raise TrainError(f"unknown algorithm {args.algo!r}; known: {', '.join(sorted(ZOO_ALGORITHMS))}")
    if args.env is None:
        raise TrainError("--env is required (a preset such as N60-M10, or N<robots>-M<tasks>)")
    if checkpoint is None and args.conf_file is None:
        raise TrainError(f"--conf is required (e.g. --conf zoo_configs/{args.algo}.yml)")
    if args.trained_agent and not (args.trained_agent.endswith(".zip")
                                   and Path(args.trained_agent).is_file()):
        raise TrainError(f"-i {args.trained_agent}: not a model .zip file")
    if args.seed < 0:
        args.seed = int(np.random.randint(2**32 - 1, dtype="int64"))
    set_random_seed(args.seed)
    if args.num_threads > 0:
        th.set_num_threads(args.num_threads)
    if args.verbose:
        print("=" * 10, args.env, "=" * 10)
        print(f"Seed: {args.seed}")

    manager = SwarmExperimentManager(
        args, args.algo, args.env, args.log_folder, args.tensorboard_log, args.n_timesteps,
        args.eval_freq, args.eval_episodes, args.save_freq, args.hyperparams, args.env_kwargs,
        args.eval_env_kwargs, args.trained_agent, args.optimize_hyperparameters, args.storage,
        args.study_name, args.n_trials, args.max_total_trials, args.n_jobs, args.sampler,
        args.pruner, args.optimization_log_path, n_startup_trials=args.n_startup_trials,
        n_evaluations=args.n_evaluations, truncate_last_trajectory=True,
        uuid_str=f"_{uuid.uuid4()}" if args.uuid else "", seed=args.seed,
        log_interval=args.log_interval, save_replay_buffer=args.save_replay_buffer,
        verbose=args.verbose, vec_env_type="dummy", n_eval_envs=1,
        no_optim_plots=args.no_optim_plots, device=args.device, config=args.conf_file,
        show_progress=args.progress, trial_id=args.trial_id, resume=checkpoint)
    results = manager.setup_experiment()
    if results is None:
        manager.hyperparameters_optimization()
        return TrainResult(None, None, False, manager)
    model, _ = results
    manager.learn(model)
    manager.save_trained_model(model)
    model_path = Path(manager.save_path) / f"{manager.env_name}.zip"
    return TrainResult(Path(manager.save_path), model_path, manager.interrupted, manager, model)


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry: 0 on success, 130 after Ctrl-C (a checkpoint was written),
    2 with one line on stderr for any error."""
    from sb3_swarm.common.metadata import ModelMismatchError
    from sb3_swarm.envs.config import ConfigError
    from sb3_swarm.zoo.checkpoint import CheckpointError
    from sb3_swarm.zoo.exp_manager import TrainError

    try:
        result = train(argv)
    except SystemExit as done:  # --help, or a usage error already printed in one line
        return done.code if isinstance(done.code, int) else 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except (TrainError, CheckpointError, ConfigError, ModelMismatchError, FileNotFoundError,
            PermissionError) as error:
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return 2
    return 130 if result.interrupted else 0


if __name__ == "__main__":
    sys.exit(main())
