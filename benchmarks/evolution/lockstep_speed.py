"""Seconds per training episode of evolution (sb3_swarm.imitation.evolution.swarm_utilities):
one episode at a time against the episodes of a config in lockstep (one actor call a step for
all of them), the shipped imitation student, 8 scenarios at N30-M5 and N60-M10, one torch
thread; the utilities are checked equal. benchmarks/RESULTS.md "Session 19".

python benchmarks/evolution/lockstep_speed.py [REPEATS]
"""

import sys
import time

import numpy as np
import torch as th

from sb3_swarm import LIA_MADDPG
from sb3_swarm.imitation.evolution import EVOLUTION_SEED_BASE, swarm_utilities
from sb3_swarm.imitation.model_actor import swarm_actor
from sb3_swarm.storage.metadata import preset_configs

STUDENT = "policies/seeds/lia_maddpg-imitation-N60-M10.zip"


def main() -> None:
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    th.set_num_threads(1)
    model = LIA_MADDPG.load(STUDENT)
    actor, seeds = swarm_actor(model, "evolve"), list(range(EVOLUTION_SEED_BASE, EVOLUTION_SEED_BASE + 8))
    for config in preset_configs(model.swarm_metadata, ["N30-M5", "N60-M10"]):
        alone, together = [], []
        for _ in range(repeats):  # the two in turn, so a change of load falls on both
            clock = time.perf_counter()
            one_by_one = np.concatenate([swarm_utilities(actor, config, [seed]) for seed in seeds])
            alone.append((time.perf_counter() - clock) / len(seeds))
            clock = time.perf_counter()
            lockstep = swarm_utilities(actor, config, seeds)
            together.append((time.perf_counter() - clock) / len(seeds))
        assert np.array_equal(one_by_one, lockstep)
        print(f"N{config.n_robots}-M{config.n_tasks}: {np.median(alone):.3f} s per episode one at a "
              f"time, {np.median(together):.3f} s in lockstep of {len(seeds)}: "
              f"{np.median(alone) / np.median(together):.2f}x (medians of {repeats})")


if __name__ == "__main__":
    main()
