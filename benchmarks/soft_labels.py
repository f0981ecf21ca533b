"""The shipped student's DAgger recipe on the oracle's choices or on its regrets (soft targets).

    python benchmarks/soft_labels.py --temperatures 0 0.05 --seeds 0 1 2 --out runs/soft_labels

For each temperature T and seed S: the model of ``zoo_configs/lia_maddpg_dagger.yml``'s
N60-M10 entry (set actor, its env and imitation settings), trained by :func:`imitate` with
``label_temperature=T`` (0: the oracle's choices, the recipe as shipped; T > 0: each free
robot learns ``softmax(-regret / T)`` over its tasks, :mod:`sb3_swarm.heuristics.regrets`),
saved as ``OUT/set-T<T>-seed<S>.zip``. Then each zip's NATU, raw and as the bids of the price
auction (``+price``), on ``--scenarios`` scenarios at ``--scales`` from ``--first-seed``
(default: the validation seeds 90000+; give 100000 for the held-out suite), one row per zip.

    python benchmarks/soft_labels.py --disagreements 3 \
        --models policies/seeds/lia_maddpg-imitation-N60-M10.zip

How costly a student's disagreements with the oracle are: on that many episodes the zip drives
(seeds 50000+) at each scale, the regret of its choice wherever it is not the oracle's (median,
and the share under 0.05 of utility: near-ties, which soft targets would forgive).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import torch
import yaml

from sb3_swarm import make_swarm_vec_env
from sb3_swarm.envs import make_config
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.evaluation import VALIDATION_FIRST_SEED, evaluate_methods
from sb3_swarm.heuristics.regrets import oracle_regrets
from sb3_swarm.imitation import ActorPolicy, imitate
from sb3_swarm.lia_maddpg import LIA_MADDPG
from sb3_swarm.storage.metadata import preset_configs

RECIPE = "zoo_configs/lia_maddpg_dagger.yml"


def train(temperature: float, seed: int, out: str) -> str:
    """One imitation of the recipe with ``label_temperature=temperature``; the zip's path."""
    entry = yaml.safe_load(open(RECIPE))["N60-M10"]
    env = make_swarm_vec_env(preset="N60-M10", seed=seed, **entry["env_kwargs"])
    model = LIA_MADDPG(entry["policy"], env, seed=seed, policy_kwargs=eval(entry["policy_kwargs"]))
    start = time.perf_counter()
    history = imitate(model, seed=seed, label_temperature=temperature, **entry["imitation"])
    path = os.path.join(out, f"set-T{temperature:g}-seed{seed}.zip")
    model.save(path)
    print(f"{path}: {history[-1]['samples']} samples, loss {history[-1]['loss']:.3f}, "
          f"{time.perf_counter() - start:.0f} s, load {os.getloadavg()[0]:.1f}", flush=True)
    return path


def disagreements(path: str, scales: list[str], episodes: int) -> None:
    """The regrets of the zip's choices where they differ from the oracle's, per scale."""
    model = LIA_MADDPG.load(path, device="cpu")
    student = ActorPolicy(model.policy.actor)
    for scale, config in zip(scales, preset_configs(model.swarm_metadata, scales)):
        costs, choices_seen = [], 0
        for seed in range(50_000, 50_000 + episodes):
            world = SwarmWorld(config)
            world.reset(seed)
            while not world.done:
                choices = student.act(world, world.observe())
                free, regrets = oracle_regrets(world)
                cost = regrets[np.arange(free.size), choices[free]]
                costs.append(cost[cost > 0])
                choices_seen += free.size
                world.step(choices)
        cost = np.concatenate(costs)
        print(f"{scale}: {cost.size / choices_seen:.3f} of {choices_seen} free-robot choices cost "
              f"something; median regret {np.median(cost):.3f}, under 0.05 for "
              f"{np.mean(cost < 0.05):.2f} of them", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--temperatures", nargs="+", type=float, default=[0.0, 0.05])
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--out", default="runs/soft_labels")
    parser.add_argument("--models", nargs="*", default=None, help="evaluate these zips, no training")
    parser.add_argument("--scales", nargs="+", default=["N30-M5", "N60-M10"])
    parser.add_argument("--scenarios", type=int, default=30)
    parser.add_argument("--first-seed", type=int, default=VALIDATION_FIRST_SEED)
    parser.add_argument("--disagreements", type=int, default=0, metavar="K",
                        help="only the regrets of each --models zip's choices on K episodes")
    args = parser.parse_args()
    torch.set_num_threads(1)
    if args.disagreements:
        for path in args.models or []:
            disagreements(path, args.scales, args.disagreements)
        return
    os.makedirs(args.out, exist_ok=True)
    paths = args.models if args.models is not None else [
        train(t, s, args.out) for t in args.temperatures for s in args.seeds]
    print("| zip | " + " | ".join(f"{s} raw / +price" for s in args.scales) + " |\n|---|"
          + "---|" * len(args.scales))
    cells: dict[str, list[str]] = {path: [] for path in paths}
    for scale in args.scales:
        methods = [name for path in paths for name in (path, f"{path}+price")]
        _, summary = evaluate_methods(methods, make_config(preset=scale), n_scenarios=args.scenarios,
                                      first_seed=args.first_seed)
        natu = {row["method"]: row["natu_mean"] for row in summary}
        for path in paths:
            cells[path].append(f"{natu[path]:.3f} / {natu[path + '+price']:.3f}")
    for path in paths:
        print(f"| {path} | " + " | ".join(cells[path]) + " |", flush=True)


if __name__ == "__main__":
    main()
