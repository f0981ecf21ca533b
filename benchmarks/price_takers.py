"""Are the oracle's M task prices all a robot needs? Price takers against the ladder.

    python benchmarks/price_takers.py --scales N30-M5 N60-M10 --scenarios 30

Each step every free robot takes, on its own, its task of largest ``utility - price`` at the
task prices that support the oracle's plan (:func:`~sb3_swarm.heuristics.regrets.oracle_prices`:
M numbers shared by the whole swarm, the only centralized input; where robots outnumber the
slots, one whose best is to stay unassigned, no task above 0 net, takes greedy_utility's
task). No other coordination: robots with the same best task all head for it. Printed: NATU
on the validation scenarios (seeds 90000+) beside the oracle, cbaa and local_auction, and the
share of free robots whose choice is the oracle's. A diagnostic of what learned messages would
have to carry (issue 22), not a method of the ladder.
"""

from __future__ import annotations

import argparse

import numpy as np

from sb3_swarm.envs import make_config
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.evaluation import VALIDATION_FIRST_SEED, evaluate_methods
from sb3_swarm.heuristics import make_heuristic
from sb3_swarm.heuristics.policies import greedy_scores, keep_bound_targets
from sb3_swarm.heuristics.regrets import oracle_prices


class PriceTakers:
    """Every free robot's task of largest utility net of :func:`oracle_prices`."""

    needs_obs = False
    reward_mode = "paper"

    def __init__(self) -> None:
        self.oracle = make_heuristic("oracle")
        self.same = self.total = 0

    def reset(self, seed: int) -> None:
        pass

    def act(self, world: SwarmWorld, obs: np.ndarray | None) -> np.ndarray:
        utility = greedy_scores(world, 1.0)
        prices = oracle_prices(world)
        net = np.where(np.isnan(prices), -np.inf, utility - np.nan_to_num(prices))
        free = ~world.robot_bound
        room = np.maximum(world.capacity - world.task_bound, 0).sum()
        stays_out = (net.max(1) <= 0) if free.sum() > room else np.zeros(len(free), bool)
        choices = np.where(stays_out, utility.argmax(1), net.argmax(1))
        self.same += int((choices == self.oracle.act(world, None))[free].sum())
        self.total += int(free.sum())
        return keep_bound_targets(world, choices)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--scales", nargs="+", default=["N30-M5", "N60-M10"])
    parser.add_argument("--scenarios", type=int, default=30)
    args = parser.parse_args()
    print("| scale | price takers | oracle | cbaa | local_auction | price takers' choices = the oracle's |\n"
          "|---|---|---|---|---|---|")
    for scale in args.scales:
        takers = PriceTakers()
        _, summary = evaluate_methods([("price_takers", takers), "oracle", "cbaa", "local_auction"],
                                      make_config(preset=scale), n_scenarios=args.scenarios,
                                      first_seed=VALIDATION_FIRST_SEED)
        natu = {row["method"]: row["natu_mean"] for row in summary}
        print(f"| {scale} | {natu['price_takers']:.3f} | {natu['oracle']:.3f} | {natu['cbaa']:.3f} | "
              f"{natu['local_auction']:.3f} | {takers.same / max(takers.total, 1):.3f} |", flush=True)


if __name__ == "__main__":
    main()
