"""Validation NATU when a random share of the robots (0, 0.1, 0.3, 1) runs a fitted actor and
the rest the shipped student: is a rollout-fitted change good for one robot but not for all?

python benchmarks/rollout_labels/mix.py FITTED.zip N30-M5 N60-M10
"""
import sys

import numpy as np
import torch as th

from sb3_swarm import LIA_MADDPG
from sb3_swarm.evaluation import evaluate_methods
from sb3_swarm.storage.metadata import preset_configs

th.set_num_threads(1)

base = LIA_MADDPG.load("policies/seeds/lia_maddpg-imitation-N60-M10.zip").policy.actor
fitted = LIA_MADDPG.load(sys.argv[1])
new, meta = fitted.policy.actor, fitted.swarm_metadata


class Mix:
    needs_obs = True
    reward_mode = "utility"

    def __init__(self, frac):
        self.frac = frac

    def reset(self, seed):
        self.rng = np.random.default_rng([seed, 5])

    def act(self, world, obs):
        if not hasattr(self, "mask") or len(self.mask) != world.n_robots or world.step_count == 0:
            self.mask = self.rng.random(world.n_robots) < self.frac
        with th.no_grad():
            o = th.as_tensor(obs)
            c = (
                th.where(th.as_tensor(self.mask)[:, None], new.logits(o), base.logits(o))
                .argmax(-1)
                .numpy()
            )
        return np.where(world.robot_bound, world.robot_target, c)


for cfg, scale in zip(preset_configs(meta, sys.argv[2:]), sys.argv[2:]):
    _, summary = evaluate_methods(
        [(f"f{f}", Mix(f)) for f in (0.0, 0.1, 0.3, 1.0)], cfg, n_scenarios=30, first_seed=90000
    )
    print(scale, {r["method"]: round(r["natu_mean"], 4) for r in summary})
