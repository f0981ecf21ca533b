"""How far K rounds of neighbour messages carry (issue 22): the share of the swarm whose
information can reach a robot within K rounds, when each robot hears its alpha nearest.

    python benchmarks/message_reach.py [--scales N30-M5 N60-M10 N100-M8 N300-M10 --rounds 1 2 3 6 10]

States: every 10th step of greedy_utility episodes from the validation seeds (90000+). A robot
hears robot j in one round if j is among its alpha nearest (``SwarmWorld.neighbors``); K rounds
reach whatever reaches one of its neighbours in K - 1. The mean over robots and states, with
the robot itself counted.
"""
import argparse

import numpy as np

from sb3_swarm.envs import make_config
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.evaluation import VALIDATION_FIRST_SEED
from sb3_swarm.heuristics import make_heuristic


def reach_shares(world: SwarmWorld, rounds: list[int]) -> list[float]:
    """Mean share of the swarm heard within each K of ``rounds`` in the world's current state."""
    neighbors, _ = world.neighbors()
    n = world.n_robots
    hears = np.zeros((n, n), dtype=np.int32)  # hears[i, j]: i receives j's message
    valid = neighbors >= 0
    hears[np.nonzero(valid)[0], neighbors[valid]] = 1
    heard, shares = np.eye(n, dtype=np.int32), []
    for k in range(1, max(rounds) + 1):
        heard = ((heard + heard @ hears) > 0).astype(np.int32)
        if k in rounds:
            shares.append(heard.sum(1).mean() / n)
    return shares


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--scales", nargs="+", default=["N30-M5", "N60-M10", "N100-M8", "N300-M10"])
    p.add_argument("--rounds", nargs="+", type=int, default=[1, 2, 3, 6, 10])
    p.add_argument("--episodes", type=int, default=5)
    a = p.parse_args()
    print("| scale | " + " | ".join(f"K = {k}" for k in a.rounds) + " |\n|---|"
          + "---|" * len(a.rounds))
    for scale in a.scales:
        world, policy = SwarmWorld(make_config(preset=scale)), make_heuristic("greedy_utility")
        shares = []
        for seed in range(VALIDATION_FIRST_SEED, VALIDATION_FIRST_SEED + a.episodes):
            world.reset(seed)
            policy.reset(seed)
            step = 0
            while not world.done:
                if step % 10 == 0:
                    shares.append(reach_shares(world, a.rounds))
                world.step(policy.act(world, None))
                step += 1
        print(f"| {scale} | " + " | ".join(f"{s:.3f}" for s in np.mean(shares, 0)) + " |", flush=True)


if __name__ == "__main__":
    main()
