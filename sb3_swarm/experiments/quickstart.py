"""``sb3-swarm quickstart``: the main job, end to end, on an embedded default.

It trains LIA_MADDPG on N30-M5 through the rl_zoo3 launcher (:mod:`sb3_swarm.train`: DAgger
imitation of the oracle, then RL fine-tuning, with validation NATU against greedy and
local_auction every few thousand timesteps and ``best_model.zip`` by NATU), evaluates the
best model with and without policy improvement (``+pi``) and as the bids of the price auction
(``+price``) against the heuristic ladder on held-out scenarios (seeds from 100000), and writes
into ``--out``:
``summary.md`` (the table, its legend, the budget, the wall-clock, how to reproduce),
``summary.csv``, ``scenarios.csv``, ``learning_curve.png``, ``episode.gif``, ``logs/`` (the
launcher's run folder) and ``tb/`` (tensorboard). :data:`DESCRIPTION` is its ``--help``.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from sb3_swarm.argparsing import OneLineParser
from sb3_swarm.errors import SwarmError, run_entry
from sb3_swarm.evaluation.evaluate import HELD_OUT_FIRST_SEED

PROG = "sb3-swarm quickstart"
ENV = "N30-M5"
#: The embedded RL budget after imitation, in timesteps = robot transitions (1000 swarm steps x 30).
DEFAULT_TIMESTEPS = 30_000
DEFAULT_SCENARIOS = 30
DEFAULT_VALIDATION_SCENARIOS = 10
EVAL_POINTS = 15
#: LIA_MADDPG's recommended recipe: the N30-M5 entry of zoo_configs/lia_maddpg_dagger.yml (DAgger
#: imitation of the oracle, then RL fine-tuning), written out so that an installed package needs
#: no zoo_configs/ (a test keeps the two equal). As in SB3, the class defaults are the paper's and
#: the tuned values live in zoo_configs/.
HYPERPARAMS: dict[str, Any] = {
    "policy": "MlpPolicy",
    "n_timesteps": DEFAULT_TIMESTEPS,
    "n_envs": 1,
    "learning_rate": 1.0e-3,        # critic, as the paper
    "actor_learning_rate": 2.0e-4,  # 10x below the paper's 2e-3: fine-tuning
    "tau": 0.01,                    # paper: eta = 0.01
    "batch_size": 32,               # sampled swarm steps
    "gamma": 1.0,
    "n_steps": 25,
    "learning_starts": 300,         # timesteps: 10 swarm steps
    "actor_learning_starts": 9000,  # 300 swarm steps of critic-only training first
    "teacher_kl": 1.0,              # KL(imitation policy || actor), kickstarting
    "buffer_size": 100_000,
    "train_freq": 1,
    "gradient_steps": 1,
    "exploration_sigma": 0.1,
    "exploration_epsilon": 0.02,
    "actor_update": "expected",     # tuned; the paper's straight-through Gumbel-softmax is weaker
    "gumbel_temperature": 0.3,
    "policy_kwargs": "dict(net_arch=[128, 128], actor_arch='set')",  # paper: 2 x 128
    "imitation": {"teacher": "oracle", "scales": ["N30-M5", "N60-M10", "N45-M6"], "rounds": 4,
                  "episodes": 8, "epochs": 2},
    "env_kwargs": {"reward_mode": "difference", "phi3": 0.0, "max_tasks": 10},
}
DESCRIPTION = f"""\
The main job, end to end: train LIA_MADDPG on {ENV} (30 robots, 5 tasks) with the
recommended recipe (the N30-M5 entry of zoo_configs/lia_maddpg_dagger.yml, embedded; written
to OUT/hyperparams.yml): DAgger imitation of the centralized oracle, then RL fine-tuning with
a difference reward and a KL term to the imitation policy, validated every few thousand
timesteps against greedy and local_auction; evaluate its best model with and without policy
improvement (+pi) and with its log-probabilities as the bids of a price auction between
neighbours (+price) against the heuristics random, greedy, greedy_utility, local_auction, cbaa
and oracle on held-out scenarios; write into OUT: summary.md (the table with its legend, the
budget, the time and how to reproduce it), summary.csv, scenarios.csv, learning_curve.png,
episode.gif, logs/ (the models) and tb/ (tensorboard). Progress shows throughout: bars on a
terminal, plain lines in a log. The default budget takes a few minutes on 2 CPU cores.
"""
#: What the ladder of heuristics says about a learned method (in summary.md).
LADDER_NOTE = """\
The heuristics, weakest to strongest: random; greedy (the paper's baseline) and
greedy_utility (each robot for itself); local_auction (a robot leaves a task to closer
robots it sees heading there: no communication, the information a learned policy has);
cbaa (a consensus auction with messages between neighbours); oracle (a central planner
that sees everything: a reference, out of the DR contest). A learned decentralized method is
judged against local_auction first: it has the same information; with `+price` its robots
exchange the messages of a price auction between neighbours (30 rounds: three times the floats
of cbaa's 10), so `lia_maddpg+price` is judged against cbaa.
"""


class QuickstartError(SwarmError, ValueError):
    """A quickstart failure, reported as one line."""


def build_parser() -> argparse.ArgumentParser:
    """The quickstart's flags."""
    p = OneLineParser(prog=PROG, description=DESCRIPTION)
    p.add_argument("--out", default="runs/quickstart", help="output folder")
    p.add_argument("--timesteps", type=int, default=DEFAULT_TIMESTEPS,
                   help="RL budget after imitation, in timesteps = robot transitions (30 per swarm step)")
    p.add_argument("--seed", type=int, default=0, help="training seed")
    p.add_argument("--imitation-episodes", type=int, default=None,
                   help="DAgger episodes per round before RL (default: the recipe's; 0: RL only)")
    p.add_argument("--scenarios", type=int, default=DEFAULT_SCENARIOS,
                   help="held-out test scenarios, seeds from 100000")
    p.add_argument("--validation-scenarios", type=int, default=DEFAULT_VALIDATION_SCENARIOS,
                   help="validation scenarios during training, seeds from 90000")
    p.add_argument("--episode-steps", type=int, default=None,
                   help="at most this many steps in the GIF (default: the whole episode)")
    p.add_argument("--verbose", type=int, default=0,
                   help="training output beyond progress (0: none, 1: the launcher's)")
    return p


def recipe(imitation_episodes: int | None = None) -> dict[str, Any]:
    """:data:`HYPERPARAMS`, with ``imitation_episodes`` DAgger episodes per round (0: no
    imitation, RL only; ``None``: the recipe's)."""
    hyperparams = {**HYPERPARAMS, "imitation": dict(HYPERPARAMS["imitation"])}
    if imitation_episodes == 0:
        del hyperparams["imitation"]
    elif imitation_episodes is not None:
        hyperparams["imitation"]["episodes"] = imitation_episodes
    return hyperparams


# ---------------------------------------------------------------------- outputs
def plot_learning_curve(evaluations: dict[str, np.ndarray], path: str | Path,
                        title: str = "LIA_MADDPG on N30-M5", imitation_natu: float | None = None) -> Path:
    """Validation NATU (mean +- std over scenarios) against timesteps, with greedy's and
    local_auction's NATU and, where the recipe imitates first, the imitation policy's point, as
    a PNG written atomically (matplotlib's Agg canvas; pyplot is not touched)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from sb3_swarm.storage.files import atomic_save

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
        if "natu_local_auction" in evaluations:
            ax.plot(steps, np.asarray(evaluations["natu_local_auction"], dtype=float),
                    linestyle="-.", color="tab:green", label="local_auction (the judge)")
        if imitation_natu is not None:
            ax.scatter([0.0], [imitation_natu], marker="*", s=160, color="tab:purple", zorder=3,
                       label="after imitation (DAgger)")
        ax.legend(loc="lower right")
    ax.set_xlabel("timesteps (robot transitions)")
    ax.set_ylabel("validation NATU (U / U*)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return atomic_save(lambda tmp: fig.savefig(tmp, format="png"), path)


def _load_evaluations(run_dir: Path) -> dict[str, np.ndarray]:
    from sb3_swarm.storage.runs import EVALUATIONS_FILE

    path = run_dir / EVALUATIONS_FILE
    if not path.is_file():
        return {}
    with np.load(path) as data:
        return {key: data[key] for key in data}


# ---------------------------------------------------------------------- the job
def quickstart(out: str | Path = "runs/quickstart", timesteps: int | None = None, seed: int = 0,
               scenarios: int = DEFAULT_SCENARIOS,
               validation_scenarios: int = DEFAULT_VALIDATION_SCENARIOS,
               episode_steps: int | None = None, verbose: int = 0,
               imitation_episodes: int | None = None) -> dict[str, Any]:
    """Train, evaluate and report (see :data:`DESCRIPTION`); return the paths and summary.

    Raises :class:`KeyboardInterrupt` after Ctrl-C (the launcher has written a checkpoint).
    """
    from sb3_swarm.evaluation.report import LEGEND
    from sb3_swarm.storage.files import atomic_write_text
    from sb3_swarm.train import train

    timesteps = DEFAULT_TIMESTEPS if timesteps is None else timesteps
    for name, value in (("timesteps", timesteps), ("scenarios", scenarios),
                        ("validation_scenarios", validation_scenarios)):
        if not isinstance(value, int) or value < 1:
            raise QuickstartError(f"{name}={value!r}: must be an integer >= 1")
    if episode_steps is not None and episode_steps < 0:
        raise QuickstartError(f"episode_steps={episode_steps!r}: must be >= 0")
    if imitation_episodes is not None and (not isinstance(imitation_episodes, int) or imitation_episodes < 0):
        raise QuickstartError(f"imitation_episodes={imitation_episodes!r}: must be an integer >= 0")
    hyperparams = recipe(imitation_episodes)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    conf = out / "hyperparams.yml"
    atomic_write_text(conf, "# LIA_MADDPG recipe of sb3-swarm quickstart (the N30-M5 entry of "
                      "zoo_configs/lia_maddpg_dagger.yml)\n"
                      + yaml.safe_dump({ENV: hyperparams}, sort_keys=False))
    eval_freq = max(timesteps // EVAL_POINTS, 1)
    argv = ["--algo", "lia_maddpg", "--env", ENV, "--conf", str(conf), "-n", str(timesteps),
            "--seed", str(seed), "-f", str(out / "logs"), "-tb", str(out / "tb"),
            "--eval-freq", str(eval_freq), "--eval-episodes", str(validation_scenarios),
            "--verbose", str(verbose), "--num-threads", "1",  # small nets: 1 thread is fastest
            "-P"]  # a bar on a terminal, plain lines in a log
    first = "DAgger imitation of the oracle, then " if "imitation" in hyperparams else ""
    print(f"[quickstart] training LIA_MADDPG on {ENV}: {first}{timesteps} timesteps of RL "
          f"({timesteps // 30} swarm steps x 30 robots), validating every {eval_freq}", flush=True)
    result = train(argv)
    if result.interrupted:
        raise KeyboardInterrupt
    train_seconds = time.perf_counter() - start
    best = result.save_path / "best_model.zip"
    model_path = best if best.is_file() else result.model_path
    evaluations = _load_evaluations(result.save_path)
    evaluated = _evaluate(model_path, scenarios, out)
    steps = evaluations.get("timesteps", np.empty(0))
    imitated = "imitation" in hyperparams and steps.size > 0 and steps[0] == 0
    imitation_natu = float(evaluations["natu"][0]) if imitated else None
    curve = plot_learning_curve(evaluations, out / "learning_curve.png",
                                title=f"LIA_MADDPG on {ENV}: validation NATU", imitation_natu=imitation_natu)
    print(f"[quickstart] recording a held-out episode of {model_path.name}", flush=True)
    from sb3_swarm.visuals import record_episode

    gif = record_episode(str(model_path), evaluated["config"], seed=HELD_OUT_FIRST_SEED,
                         out=out / "episode.gif", progress=True, size=360,
                         max_steps=episode_steps)["path"]
    total_seconds = time.perf_counter() - start
    paths = {"summary": out / "summary.md", "summary_csv": out / "summary.csv",
             "scenarios_csv": out / "scenarios.csv", "learning_curve": curve, "gif": gif,
             "run_dir": result.save_path, "model": model_path}
    reproduce = (f"sb3-swarm quickstart --out {out} --timesteps {timesteps} --seed {seed} "
                 f"--scenarios {scenarios} --validation-scenarios {validation_scenarios}")
    natu = evaluations.get("natu", np.empty(0))
    chosen = (f"`best_model.zip`, the best validation NATU ({float(np.max(natu)):.3f} on "
              f"{validation_scenarios} scenario{'s' if validation_scenarios > 1 else ''} from "
              f"seed 90000)" if model_path == best and natu.size
              else f"the final model `{model_path.name}`")
    atomic_write_text(paths["summary"], f"""# sb3-swarm quickstart: LIA_MADDPG on {ENV}

- Training: {_imitation_line(hyperparams, imitation_natu)}{timesteps} timesteps of RL
  ({timesteps // 30} swarm steps x 30 robots), seed {seed}, {train_seconds:.0f} s in all, with the
  recommended recipe (`hyperparams.yml`: the N30-M5 entry of `zoo_configs/lia_maddpg_dagger.yml`).
- Evaluated: {chosen},
  with and without policy improvement (`+pi`) and as the bids of the price auction
  (`+price`), against the heuristics.
- Held-out test: {evaluated["title"].split(": ", 1)[1]}, {evaluated["seconds"]:.0f} s.
  All in all {total_seconds:.0f} s.

{evaluated["table"]}
{LADDER_NOTE}
{LEGEND}
Files: `learning_curve.png` (validation NATU over training), `episode.gif` (held-out seed
{HELD_OUT_FIRST_SEED}), `summary.csv`, `scenarios.csv`, `hyperparams.yml`, the run folder
`{result.save_path}` (models, `evaluations.npz`, `config.yml`); tensorboard:
`tensorboard --logdir {out / "tb"}`.

Reproduce: `{reproduce}`

The training alone: `sb3-swarm train {" ".join(argv)}`
""")
    print(f"\n{evaluated['table']}")
    print(f"[quickstart] done in {total_seconds:.0f} s; wrote:")
    for key in ("summary", "learning_curve", "gif", "summary_csv", "scenarios_csv", "model"):
        print(f"  {paths[key]}")
    return {**paths, "table": evaluated["table"], "summary_rows": evaluated["summary"],
            "seconds": total_seconds}


def _imitation_line(hyperparams: dict[str, Any], natu: float | None) -> str:
    """The summary's words on the imitation phase ("" without one)."""
    if "imitation" not in hyperparams:
        return ""
    settings = hyperparams["imitation"]
    after = f"; validation NATU {natu:.3f} after it" if natu is not None else ""
    return (f"DAgger imitation of the {settings.get('teacher', 'oracle')} ({settings['rounds']} rounds "
            f"of {settings['episodes']} episodes at {', '.join(settings['scales'])}{after}), then ")


def _evaluate(model_path: Path, scenarios: int, out: Path) -> dict[str, Any]:
    """The model, its ``+pi`` and its ``+price`` against the ladder on the held-out scenarios."""
    from sb3_swarm.envs.config import make_config
    from sb3_swarm.evaluation import evaluate_methods, markdown_table, resolve_method, write_results
    from sb3_swarm.heuristics import LADDER

    print(f"[quickstart] evaluating {model_path.name} and the heuristics on {scenarios} held-out "
          f"scenarios (seeds {HELD_OUT_FIRST_SEED}-{HELD_OUT_FIRST_SEED + scenarios - 1})",
          flush=True)
    start = time.perf_counter()
    config = make_config(preset=ENV, **HYPERPARAMS["env_kwargs"])
    methods = [(f"lia_maddpg{suffix}", resolve_method(f"{model_path}{suffix}", config)[0])
               for suffix in ("", "+pi", "+price")] + list(LADDER)
    rows, summary = evaluate_methods(methods, config, n_scenarios=scenarios,
                                     first_seed=HELD_OUT_FIRST_SEED, progress=True)
    title = f"{ENV}: {scenarios} held-out scenarios from seed {HELD_OUT_FIRST_SEED}"
    write_results(out, rows, summary, title)
    return {"config": config, "summary": summary, "table": markdown_table(summary),
            "title": title, "seconds": time.perf_counter() - start}


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry: 0 on success, 130 after Ctrl-C, 2 with one line on stderr on errors."""
    def run() -> None:
        args = build_parser().parse_args(argv)
        quickstart(args.out, args.timesteps, args.seed, args.scenarios, args.validation_scenarios,
                   args.episode_steps, args.verbose, args.imitation_episodes)

    return run_entry(PROG, run)


if __name__ == "__main__":
    sys.exit(main())
