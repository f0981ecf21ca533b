"""Seconds per training episode of evolution (``swarm_utilities``, 8 episodes in lockstep) for
the bid-list comm model against the message-free student, timed before and after it in the
same run (one torch thread): what evolving a comm actor costs. benchmarks/RESULTS.md
"Session 20".

python benchmarks/evolution/comm_cost.py
"""

import time

import torch as th

from sb3_swarm import LIA_MADDPG
from sb3_swarm.imitation.evolution import EVOLUTION_SEED_BASE, swarm_utilities
from sb3_swarm.storage.metadata import preset_configs

STUDENT = "policies/seeds/lia_maddpg-imitation-N60-M10.zip"
COMM = "policies/lia_maddpg-comm-N60-M10.zip"


def seconds_per_episode(actor, config, seeds) -> float:
    clock = time.perf_counter()
    swarm_utilities(actor, config, seeds)
    return (time.perf_counter() - clock) / len(seeds)


def main() -> None:
    th.set_num_threads(1)
    student, comm = LIA_MADDPG.load(STUDENT).policy.actor, LIA_MADDPG.load(COMM)
    seeds = list(range(EVOLUTION_SEED_BASE, EVOLUTION_SEED_BASE + 8))
    for config in preset_configs(comm.swarm_metadata, ["N30-M5", "N60-M10"]):
        before = seconds_per_episode(student, config, seeds)
        message = seconds_per_episode(comm.policy.actor, config, seeds)
        after = seconds_per_episode(student, config, seeds)
        print(f"N{config.n_robots}-M{config.n_tasks}: student {before:.3f} / {after:.3f} s, comm "
              f"{message:.3f} s per episode: {message / (0.5 * (before + after)):.1f}x")


if __name__ == "__main__":
    main()
