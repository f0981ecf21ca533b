"""``sb3-swarm quickstart``: the main job, end to end, on an embedded default.

It trains LIA_MADDPG on N30-M5 through the rl_zoo3 launcher (:mod:`sb3_swarm.train`, with
validation NATU against greedy every few thousand timesteps and ``best_model.zip`` by
NATU), evaluates the best model with and without policy improvement (``+pi``) against
greedy, greedy_utility and the oracle on held-out scenarios (seeds from 100000), and writes
into ``--out``:

- ``summary.md`` (the table, the budget, the wall-clock, how to reproduce),
  ``summary.csv``, ``scenarios.csv``;
- ``learning_curve.png``: validation NATU over training, with greedy's;
- ``episode.gif``: one held-out episode of the trained policy;
- ``logs/`` (the launcher's run folder: models, ``evaluations.npz``, ``config.yml``) and
  ``tb/`` (tensorboard).

The default budget is meant to finish within 10 minutes on two CPU cores.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
import yaml

PROG = "sb3-swarm quickstart"
ENV = "N30-M5"
#: The embedded training budget, in timesteps = robot transitions (3000 swarm steps x 30 robots).
DEFAULT_TIMESTEPS = 90_000
DEFAULT_SCENARIOS = 30
DEFAULT_VALIDATION_SCENARIOS = 10
EVAL_POINTS = 15
#: LIA_MADDPG's hyperparameters for the quickstart (embedded, so that an installed package
#: needs no zoo_configs/). The paper's: learning rates, tau, 2 x 128 networks; the rest are
#: this project's starting values, which the lead engineer tunes.
HYPERPARAMS: dict[str, Any] = {
    "policy": "MlpPolicy",
    "n_timesteps": DEFAULT_TIMESTEPS,
    "n_envs": 1,
    "learning_rate": 1.0e-3,        # paper: critic Adam 1e-3
    "actor_learning_rate": 2.0e-3,  # paper: actor Adam 2e-3
    "tau": 0.01,                    # paper: eta = 0.01
    "batch_size": 32,               # sampled swarm steps
    "gamma": 1.0,
    "n_steps": 25,
    "learning_starts": 3000,        # timesteps: 100 swarm steps of random scores
    "buffer_size": 100_000,
    "train_freq": 1,
    "gradient_steps": 1,
    "exploration_sigma": 0.1,
    "exploration_epsilon": 0.02,
    "policy_kwargs": "dict(hidden=128, n_hidden=2)",  # paper: 2 x 128
    "env_kwargs": {"reward_mode": "utility", "phi3": 0.0},
}


class QuickstartError(ValueError):
    """A quickstart failure, reported as one line."""


class _OneLineParser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def build_parser() -> argparse.ArgumentParser:
    p = _OneLineParser(prog=PROG, description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="runs/quickstart", help="output folder")
    p.add_argument("--timesteps", type=int, default=None,
                   help=f"training budget in timesteps = robot transitions (default {DEFAULT_TIMESTEPS})")
    p.add_argument("--seed", type=int, default=0, help="training seed")
    p.add_argument("--scenarios", type=int, default=DEFAULT_SCENARIOS,
                   help="held-out scenarios, seeds from 100000")
    p.add_argument("--validation-scenarios", type=int, default=DEFAULT_VALIDATION_SCENARIOS,
                   help="validation scenarios during training, seeds from 90000")
    p.add_argument("--episode-steps", type=int, default=None,
                   help="at most this many steps in the GIF (default: the whole episode)")
    p.add_argument("--verbose", type=int, default=0, help="training output (0: quiet)")
    return p


# ---------------------------------------------------------------------- outputs
def plot_learning_curve(evaluations: dict[str, np.ndarray], path: str | Path,
                        title: str = "LIA_MADDPG on N30-M5") -> Path:
    """Validation NATU (mean +- std over scenarios) against timesteps, with greedy's NATU,
    as a PNG written atomically (matplotlib's Agg canvas; pyplot is not touched)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from sb3_swarm.zoo.checkpoint import atomic_save

    fig = Figure(figsize=(6.4, 4.0), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    steps = np.asarray(evaluations.get("timesteps", []), dtype=float)
    if steps.size:
        natu = np.asarray(evaluations["natu"], dtype=float)
        std = np.asarray(evaluations.get("natu_std", np.zeros_like(natu)), dtype=float)
        ax.plot(steps, natu, marker="o", color="tab:blue", label="LIA_MADDPG")
        ax.fill_between(steps, natu - std, natu + std, color="tab:blue", alpha=0.2)
        greedy = np.asarray(evaluations["natu_greedy"], dtype=float)
        ax.plot(steps, greedy, linestyle="--", color="tab:orange", label="greedy")
        ax.legend(loc="lower right")
    else:
        ax.text(0.5, 0.5, "no validation point: the budget was below one evaluation",
                ha="center", va="center", transform=ax.transAxes)
    ax.set_xlabel("timesteps (robot transitions)")
    ax.set_ylabel("validation NATU (U / U*)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return atomic_save(lambda tmp: fig.savefig(tmp, format="png"), path)


def record_gif(model_path: str | Path, config: Any, seed: int, path: str | Path,
               max_steps: int | None = None) -> Path:
    """One episode of the model as a GIF (``sb3_swarm.visuals.record_episode``, or frames of
    ``render_frame`` written with imageio where that module is absent)."""
    try:
        from sb3_swarm.visuals import record_episode
    except ImportError:
        record_episode = None
    if record_episode is not None:
        return Path(record_episode(str(model_path), config, seed=seed, out=path, progress=False,
                                   size=360, max_steps=max_steps)["path"])
    import imageio.v2 as imageio

    from sb3_swarm.envs.render import render_frame
    from sb3_swarm.envs.world import SwarmWorld
    from sb3_swarm.evaluation import resolve_method
    from sb3_swarm.zoo.checkpoint import atomic_save

    policy, run_config = resolve_method(str(model_path), config)
    world = SwarmWorld(run_config)
    world.reset(seed)
    policy.reset(seed)
    cfg = world.config

    def frame():
        return render_frame(world.snapshot(), cfg.field_size, cfg.d_bind, size=360)

    frames = [frame()]
    limit = cfg.max_cycles if max_steps is None else min(max_steps, cfg.max_cycles)
    while not world.done and len(frames) <= limit:
        world.step(policy.act(world, world.observe() if policy.needs_obs else None))
        frames.append(frame())
    return atomic_save(lambda tmp: imageio.mimsave(tmp, frames, format="GIF", duration=100, loop=0),
                       path)


def _load_evaluations(run_dir: Path) -> dict[str, np.ndarray]:
    path = run_dir / "evaluations.npz"
    if not path.is_file():
        return {}
    with np.load(path) as data:
        return {key: data[key] for key in data}


# ---------------------------------------------------------------------- the job
def quickstart(out: str | Path = "runs/quickstart", timesteps: int | None = None, seed: int = 0,
               scenarios: int = DEFAULT_SCENARIOS,
               validation_scenarios: int = DEFAULT_VALIDATION_SCENARIOS,
               episode_steps: int | None = None, verbose: int = 0) -> dict[str, Any]:
    """Train, evaluate and report (see the module docstring); return the paths and summary.

    Raises :class:`KeyboardInterrupt` after Ctrl-C (the launcher has written a checkpoint).
    """
    from sb3_swarm.envs.config import make_config
    from sb3_swarm.evaluation import (
        HELD_OUT_FIRST_SEED,
        evaluate_methods,
        markdown_table,
        resolve_method,
        write_results,
    )
    from sb3_swarm.heuristics import PolicyImprovement
    from sb3_swarm.train import train

    timesteps = DEFAULT_TIMESTEPS if timesteps is None else timesteps
    for name, value in (("timesteps", timesteps), ("scenarios", scenarios),
                        ("validation_scenarios", validation_scenarios)):
        if not isinstance(value, int) or value < 1:
            raise QuickstartError(f"{name}={value!r}: must be an integer >= 1")
    if episode_steps is not None and episode_steps < 0:
        raise QuickstartError(f"episode_steps={episode_steps!r}: must be >= 0")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    conf = out / "hyperparams.yml"
    from sb3_swarm.zoo.checkpoint import atomic_text, usual_mode

    atomic_text(conf, "# LIA_MADDPG hyperparameters of sb3-swarm quickstart (embedded defaults)\n"
                      + yaml.safe_dump({ENV: HYPERPARAMS}, sort_keys=False))
    eval_freq = max(timesteps // EVAL_POINTS, 1)
    argv = ["--algo", "lia_maddpg", "--env", ENV, "--conf", str(conf), "-n", str(timesteps),
            "--seed", str(seed), "-f", str(out / "logs"), "-tb", str(out / "tb"),
            "--eval-freq", str(eval_freq), "--eval-episodes", str(validation_scenarios),
            "--verbose", str(verbose), "--num-threads", "1"]  # small nets: 1 thread is faster
    if sys.stdout.isatty():
        argv.append("-P")
    print(f"[quickstart] training LIA_MADDPG on {ENV} for {timesteps} timesteps "
          f"({timesteps // 30} swarm steps x 30 robots), validating every {eval_freq}")
    result = train(argv)
    if result.interrupted:
        raise KeyboardInterrupt
    train_seconds = time.perf_counter() - start
    run_dir = result.save_path
    best = run_dir / "best_model.zip"
    model_path = best if best.is_file() else result.model_path
    evaluations = _load_evaluations(run_dir)

    print(f"[quickstart] trained in {train_seconds:.0f} s; evaluating {model_path.name} on "
          f"{scenarios} held-out scenarios (seeds {HELD_OUT_FIRST_SEED}-"
          f"{HELD_OUT_FIRST_SEED + scenarios - 1})")
    eval_start = time.perf_counter()
    config = make_config(preset=ENV, **HYPERPARAMS["env_kwargs"])
    policy, _ = resolve_method(str(model_path), config)
    improved, _ = resolve_method(f"{model_path}+pi", config)
    assert isinstance(improved, PolicyImprovement)
    methods = [("lia_maddpg", policy), ("lia_maddpg+pi", improved), "greedy", "greedy_utility",
               "oracle"]
    rows, summary = evaluate_methods(methods, config, n_scenarios=scenarios,
                                     first_seed=HELD_OUT_FIRST_SEED)
    title = (f"{ENV}: {scenarios} held-out scenarios from seed {HELD_OUT_FIRST_SEED}")
    write_results(out, rows, summary, title)
    for name in ("scenarios.csv", "summary.csv", "summary.md"):
        usual_mode(out / name)
    eval_seconds = time.perf_counter() - eval_start

    curve = plot_learning_curve(evaluations, out / "learning_curve.png",
                                title=f"LIA_MADDPG on {ENV}: validation NATU")
    gif = record_gif(model_path, config, HELD_OUT_FIRST_SEED, out / "episode.gif", episode_steps)
    total_seconds = time.perf_counter() - start
    table = markdown_table(summary)
    best_natu = float(np.max(evaluations["natu"])) if evaluations.get("natu", np.empty(0)).size else None
    chosen = (f"`best_model.zip`, the best validation NATU ({best_natu:.3f} on "
              f"{validation_scenarios} scenarios from seed 90000)" if model_path == best
              and best_natu is not None else f"the final model `{model_path.name}`")
    reproduce = (f"sb3-swarm quickstart --out {out} --timesteps {timesteps} --seed {seed} "
                 f"--scenarios {scenarios} --validation-scenarios {validation_scenarios}")
    text = f"""# sb3-swarm quickstart: LIA_MADDPG on {ENV}

- Training: {timesteps} timesteps ({timesteps // 30} swarm steps x 30 robots), seed {seed},
  {train_seconds:.0f} s.
- Evaluated: {chosen}, with and without policy improvement (`+pi`).
- Held-out test: {title.split(": ", 1)[1]}, {eval_seconds:.0f} s. All in all {total_seconds:.0f} s.

{table}
NATU = U / U* per scenario (U* the clairvoyant utility bound); NATC = mean binding step /
max_cycles; DR = share of scenarios with the highest U (the oracle left out); DR vs greedy =
share of scenarios beating greedy; `+pi` adds policy improvement (Alg. 2); `oracle` is the
centralized, capacity-aware reference, re-planned each step.

Files: `learning_curve.png` (validation NATU over training), `episode.gif` (held-out seed
{HELD_OUT_FIRST_SEED}), `summary.csv`, `scenarios.csv`, `hyperparams.yml`, the run folder
`{run_dir}` (models, `evaluations.npz`, `config.yml`); tensorboard:
`tensorboard --logdir {out / "tb"}`.

Reproduce: `{reproduce}`

The training alone: `sb3-swarm train {" ".join(argv)}`
"""
    atomic_text(out / "summary.md", text)
    paths = {"summary": out / "summary.md", "summary_csv": out / "summary.csv",
             "scenarios_csv": out / "scenarios.csv", "learning_curve": curve, "gif": gif,
             "run_dir": run_dir, "model": model_path}
    print(f"\n{table}")
    print(f"[quickstart] done in {total_seconds:.0f} s; wrote:")
    for key in ("summary", "learning_curve", "gif", "summary_csv", "scenarios_csv", "model"):
        print(f"  {paths[key]}")
    return {**paths, "table": table, "summary_rows": summary, "seconds": total_seconds}


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry: 0 on success, 130 after Ctrl-C, 2 with one line on stderr on errors."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as done:  # --help, or a usage error already printed in one line
        return done.code if isinstance(done.code, int) else 2
    from sb3_swarm.common.metadata import ModelMismatchError
    from sb3_swarm.envs.config import ConfigError
    from sb3_swarm.zoo import CheckpointError, TrainError

    try:
        quickstart(args.out, args.timesteps, args.seed, args.scenarios, args.validation_scenarios,
                   args.episode_steps, args.verbose)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except (QuickstartError, TrainError, CheckpointError, ConfigError, ModelMismatchError,
            FileNotFoundError, PermissionError) as error:
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
