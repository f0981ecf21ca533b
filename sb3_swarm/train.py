"""``sb3-swarm train`` / ``python -m sb3_swarm.train``: the rl_zoo3 launcher for the swarm.

It takes the zoo's ``train.py`` flags (``--algo``, ``--env``, ``-conf``, ``-n``, ``--seed``,
``-f``, ``--eval-freq``, ``--save-freq``, ``-tb``, ``-P``, ``-optimize`` ...), registers
this project's algorithms with the zoo and drives
:class:`~sb3_swarm.zoo.SwarmExperimentManager`. ``--resume RUN_DIR`` continues a run from
its latest checkpoint. Units as in SB3: ``-n``, ``--eval-freq``, ``--save-freq`` count
timesteps = robot transitions. :data:`DESCRIPTION` (its ``--help``) has examples.
"""

from __future__ import annotations

import argparse
import sys
import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sb3_swarm.argparsing import KeyValues, OneLineParser

PROG = "sb3-swarm train"
DESCRIPTION = """\
Train any of sb3-swarm's algorithms (or SB3's dqn, ddpg, ppo) on a swarm scale, with the RL
Zoo's yaml hyperparameters and flags. Timesteps count robot transitions (one step of an
N-robot swarm is N of them), as SB3 counts them. Every --eval-freq timesteps, and once at the
end, the model is validated on validation scenarios (seeds from 90000; the held-out test
scenarios start at 100000) against the greedy heuristic, and best_model.zip keeps the best;
Ctrl-C writes a checkpoint that --resume continues. The run folder is LOG_FOLDER/ALGO/ENV_ID
(e.g. logs/lia_maddpg/N60-M10_1), with the final model ENV.zip, best_model.zip,
evaluations.npz, the Monitor CSV and config.yml.

examples:
  sb3-swarm train --algo lia_maddpg --env N60-M10 --conf zoo_configs/lia_maddpg.yml \\
      --seed 0 -n 200000 -f logs/ -tb logs/tb -P
  sb3-swarm train --resume logs/lia_maddpg/N60-M10_1
  sb3-swarm train --algo lia_maddpg --env N30-M5 --conf zoo_configs/lia_maddpg.yml \\
      -optimize --n-trials 20 -n 30000 --no-optim-plots
  sb3-swarm enjoy --algo lia_maddpg --env N60-M10 -f logs/     # watch the latest run
"""


def build_parser() -> argparse.ArgumentParser:
    """The launcher's flags: rl_zoo3's ``train.py`` ones that apply, plus ``--resume``."""
    p = OneLineParser(prog=PROG, description=DESCRIPTION)
    p.add_argument("--algo", default=None,
                   help="algorithm: lia_maddpg, maddpg, mappo, lia_mappo, qmix, linda_qmix, maac, "
                        "lia_maac, dqn, ddpg, ppo (required, unless --resume)")
    p.add_argument("--env", default=None, help="swarm scale: a preset (N30-M5, N60-M10, N90-M10, "
                   "N100-M8, N300-M10) or any N<robots>-M<tasks> (required, unless --resume)")
    p.add_argument("-conf", "--conf", "--conf-file", dest="conf_file", default=None,
                   help="yaml hyperparameter file, e.g. zoo_configs/lia_maddpg.yml (required, "
                        "unless --resume)")
    p.add_argument("--resume", default=None, metavar="DIR",
                   help="continue the run in DIR (a run folder or one of its checkpoints) with its "
                        "own hyperparameters (default: a new run)")
    p.add_argument("-n", "--n-timesteps", type=int, default=-1,
                   help="total timesteps (robot transitions); -1: the yaml's n_timesteps")
    p.add_argument("--seed", type=int, default=-1, help="random seed; -1: draw one")
    p.add_argument("-f", "--log-folder", default="logs", help="log folder")
    p.add_argument("-tb", "--tensorboard-log", default="",
                   help="tensorboard log folder (default: no tensorboard)")
    p.add_argument("-P", "--progress", action="store_true",
                   help="show progress: a bar on a terminal, a plain line every 10 %% in a log "
                        "(default: off)")
    p.add_argument("-i", "--trained-agent", default="",
                   help="zip of a model to continue training; restarts the timestep count, see "
                        "--resume (default: a new model)")
    p.add_argument("--eval-freq", type=int, default=25_000,
                   help="validate every N timesteps (robot transitions) and at the end; <= 0: never")
    p.add_argument("--eval-episodes", type=int, default=5,
                   help="validation scenarios (seeds from 90000)")
    p.add_argument("--save-freq", type=int, default=-1,
                   help="write an atomic checkpoint every N timesteps; <= 0: only on Ctrl-C")
    p.add_argument("--save-replay-buffer", action="store_true",
                   help="save the replay buffer beside the final model (default: off)")
    p.add_argument("--log-interval", type=int, default=-1,
                   help="SB3's log interval; -1: the algorithm's default")
    p.add_argument("--num-threads", type=int, default=-1,
                   help="torch threads; -1: torch's default (1 is fastest for these small networks)")
    p.add_argument("--device", default="auto", help="torch device")
    p.add_argument("--verbose", type=int, default=1, help="0: quiet, 1: info")
    p.add_argument("-uuid", "--uuid", action="store_true",
                   help="add a unique id to the run folder's name (default: off)")
    p.add_argument("--env-kwargs", nargs="+", action=KeyValues, metavar="KEY:VALUE",
                   help="SwarmConfig overrides of the yaml's env_kwargs, e.g. reward_mode:utility "
                        "max_cycles:100 (default: the yaml's)")
    p.add_argument("--eval-env-kwargs", nargs="+", action=KeyValues, metavar="KEY:VALUE",
                   help="SwarmConfig overrides of the validation scenarios (default: --env-kwargs)")
    p.add_argument("-params", "--hyperparams", nargs="+", action=KeyValues, metavar="KEY:VALUE",
                   help="hyperparameter overrides, e.g. learning_starts:1000 (default: the yaml's)")
    opt = p.add_argument_group("hyperparameter optimization (Optuna, scored by validation NATU)")
    opt.add_argument("-optimize", "--optimize-hyperparameters", action="store_true",
                     help="tune the hyperparameters instead of training once (default: off)")
    opt.add_argument("--n-trials", type=int, default=500, help="trials to run")
    opt.add_argument("--max-total-trials", type=int, default=None,
                     help="stop once the study has this many trials (default: no limit)")
    opt.add_argument("--n-jobs", type=int, default=1, help="trials run in parallel")
    opt.add_argument("--sampler", default="tpe", choices=["random", "tpe", "auto"],
                     help="Optuna sampler")
    opt.add_argument("--pruner", default="median", choices=["halving", "median", "none"],
                     help="Optuna pruner")
    opt.add_argument("--n-startup-trials", type=int, default=10,
                     help="trials before the sampler and pruner start deciding")
    opt.add_argument("--n-evaluations", type=int, default=None,
                     help="validations per trial (default: the zoo's)")
    opt.add_argument("--storage", default=None,
                     help="Optuna storage URL, e.g. sqlite:///study.db (default: in memory)")
    opt.add_argument("--study-name", default=None, help="study name (default: Optuna's)")
    opt.add_argument("--trial-id", type=int, default=None,
                     help="id of a trial to re-run from the study (default: none)")
    opt.add_argument("--optimization-log-path", default=None,
                     help="folder for each trial's evaluations and best model (default: none)")
    opt.add_argument("--no-optim-plots", action="store_true",
                     help="no Optuna plots at the end (default: plots)")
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
    from sb3_swarm.storage.checkpoint import CheckpointError, read_checkpoint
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

    from sb3_swarm.algorithms import ALGORITHMS, UnknownAlgorithmError
    from sb3_swarm.zoo.exp_manager import SwarmExperimentManager, TrainError
    from sb3_swarm.zoo.registration import register_with_zoo

    register_with_zoo()
    checkpoint = _resolve_resume(args) if args.resume else None
    if args.algo is None:
        raise TrainError(f"--algo is required; known: {', '.join(sorted(ALGORITHMS))}")
    if args.algo not in ALGORITHMS:
        raise TrainError(str(UnknownAlgorithmError.naming(args.algo)))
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


def print_outcome(result: TrainResult) -> None:
    """Where the final and the best model are, how good the best was, and what to run next."""
    if result.save_path is None or result.interrupted:
        return
    manager = result.manager
    print(f"Final model: {result.model_path}")
    best = result.save_path / "best_model.zip"
    callback = manager.eval_callback
    if best.is_file() and callback is not None and callback.evaluations["natu"]:
        natu = callback.evaluations["natu"]
        k = int(np.argmax(natu))
        print(f"Best model:  {best} (validation NATU {natu[k]:.3f} at "
              f"{int(callback.evaluations['timesteps'][k])} timesteps; greedy "
              f"{callback.evaluations['natu_greedy'][k]:.3f})")
    else:
        print("Best model:  none (no validation: --eval-freq <= 0)")
        best = result.model_path
    env, folder = manager.env_name.gym_id, Path(manager.log_folder)
    print(f"Next: sb3-swarm evaluate --env {env} --methods {best} {best}+pi --scenarios 100\n"
          f"      sb3-swarm enjoy --algo {manager.algo} --env {env} -f {folder}"
          f"{' --load-best' if best.name == 'best_model.zip' else ''}")


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry: 0 on success, 130 after Ctrl-C (a checkpoint was written),
    2 with one line on stderr for any error."""
    from sb3_swarm.errors import run_entry

    def run() -> int:
        result = train(argv)
        print_outcome(result)
        return 130 if result.interrupted else 0

    return run_entry(PROG, run)


if __name__ == "__main__":
    sys.exit(main())
