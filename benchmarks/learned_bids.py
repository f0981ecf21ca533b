"""Learned bids in cbaa's rounds (``ZIP+cbaa``, issue 22) against cbaa, and the price auction
(``price_auction``, ``ZIP+price``), by rounds; and the time of one swarm step of each.

    python benchmarks/learned_bids.py policies/seeds/lia_maddpg-imitation-N60-M10.zip --scale N60-M10 \\
        --rounds 1 3 10 30 --scenarios 30 [--sizes 60 300 1000 --speed-rounds 10]

For each number of rounds: NATU of cbaa, of the model's bids in cbaa's rounds
(:class:`~sb3_swarm.evaluation.methods.LearnedBidAuction`), of the price auction on the utility
and on the model's bids, on held-out scenarios (seeds 100000+), the share of scenarios each
beats cbaa in at the same rounds (ties half), and the model alone; all send the same messages
at the first step (two numbers per slot, per round: a bid and a winner, or a price and a
holder). With ``--sizes``, the time of one swarm step (model inference on every robot's
observations and the rounds; the neighbour search, which ``observe`` does, not counted) at N
robots and M = 10, median of repeats over states of greedy_utility episodes, each method on
the same states; with the load average; one torch thread.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import torch
from ladder import states  # benchmarks/ladder.py: worlds part-way through greedy_utility episodes
from messages import cbaa_floats, median_ms, wins  # benchmarks/messages.py
from scipy.optimize import linear_sum_assignment

from sb3_swarm.envs import make_config
from sb3_swarm.evaluation import evaluate_methods
from sb3_swarm.evaluation.methods import LearnedBidAuction, load_model_policy
from sb3_swarm.heuristics import make_heuristic
from sb3_swarm.heuristics.policies import keep_bound_targets
from sb3_swarm.imitation.dagger import learned_bids


class ExactAssignment:
    """The limit of the price auction on the model's bids, centralized: the exact assignment of
    the free robots to the slots on their log-probabilities (the oracle's solver on the bids)."""

    needs_obs = True
    reward_mode = "utility"

    def __init__(self, model) -> None:
        self.actor = model.model.policy.actor

    def reset(self, seed: int) -> None:
        pass

    def act(self, world, obs):
        bids = learned_bids(self.actor, obs, world.n_tasks)
        choices = bids.argmax(-1)
        free = np.flatnonzero(~world.robot_bound)
        slots = np.repeat(np.arange(world.n_tasks), np.maximum(world.capacity - world.task_bound, 0))
        if free.size and slots.size:
            rows, cols = linear_sum_assignment(bids[free][:, slots], maximize=True)
            choices[free[rows]] = slots[cols]
        return keep_bound_targets(world, choices)


def by_rounds(path: str, scale: str, rounds: list[int], scenarios: int) -> None:
    config = make_config(preset=scale)
    model, run_config = load_model_policy(path, config)
    methods = [("model", model), ("exact", ExactAssignment(model)), "oracle"]
    for r in rounds:
        methods += [(f"cbaa:{r}", make_heuristic(f"cbaa:rounds={r}")),
                    (f"bids:{r}", LearnedBidAuction(model, rounds=r)),
                    (f"price:{r}", make_heuristic(f"price_auction:rounds={r}")),
                    (f"price bids:{r}", LearnedBidAuction(model, rounds=r, protocol="price"))]
    start = time.perf_counter()
    rows, summary = evaluate_methods(methods, run_config, n_scenarios=scenarios)
    natu = {row["method"]: row["natu_mean"] for row in summary}
    n, m = config.n_robots, config.n_tasks
    print(f"{scale}, {scenarios} held-out scenarios, {time.perf_counter() - start:.0f} s, load "
          f"{os.getloadavg()[0]:.1f}; the model alone: {natu['model']:.3f}; the exact assignment "
          f"on its bids (centralized): {natu['exact']:.3f}; the oracle: {natu['oracle']:.3f}\n")
    print("| rounds | floats a robot sends per step | cbaa | learned bids in cbaa (wins vs cbaa) | "
          "price_auction (wins vs cbaa) | learned bids in the price auction (wins vs cbaa) |\n"
          "|---|---|---|---|---|---|")
    for r in rounds:
        cells = [f"{natu[f'{name}:{r}']:.3f} ({wins(rows, f'{name}:{r}', f'cbaa:{r}'):.2f})"
                 for name in ("bids", "price", "price bids")]
        print(f"| {r} | {cbaa_floats(n, m, r)} | {natu[f'cbaa:{r}']:.3f} | {' | '.join(cells)} |",
              flush=True)


def speed(path: str, sizes: list[int], repeats: int, rounds: int = 10) -> None:
    print(f"\nload average at the start {os.getloadavg()[0]:.1f}")
    print(f"| N (M = 10), ms/step at {rounds} rounds | learned bids in cbaa | cbaa | "
          "learned bids in the price auction | price_auction |\n|---|---|---|---|---|")
    for n in sizes:
        worlds = states(n, 10, 5)
        model, _ = load_model_policy(path, make_config(n_robots=n, n_tasks=10))
        policies = [LearnedBidAuction(model, rounds=rounds), make_heuristic(f"cbaa:rounds={rounds}"),
                    LearnedBidAuction(model, rounds=rounds, protocol="price"),
                    make_heuristic(f"price_auction:rounds={rounds}")]
        pairs = [(world, world.observe().copy()) for world in worlds]
        times = [median_ms(lambda pair, policy=policy: policy.act(*pair), pairs, repeats)
                 for policy in policies]
        print(f"| {n} | {' | '.join(f'{t:.1f}' for t in times)} |", flush=True)
    print(f"load average at the end {os.getloadavg()[0]:.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("zip")
    parser.add_argument("--scale", default="N60-M10")
    parser.add_argument("--rounds", type=int, nargs="+", default=[1, 3, 10, 30])
    parser.add_argument("--scenarios", type=int, default=30)
    parser.add_argument("--sizes", type=int, nargs="*", default=[])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--speed-rounds", type=int, default=10)
    args = parser.parse_args()
    torch.set_num_threads(1)
    if args.scenarios:
        by_rounds(args.zip, args.scale, args.rounds, args.scenarios)
    if args.sizes:
        speed(args.zip, args.sizes, args.repeats, args.speed_rounds)


if __name__ == "__main__":
    main()
