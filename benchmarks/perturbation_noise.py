"""Validation NATU of the shipped student under tiny random parameter perturbations: every
actor parameter moved by +-EPS with a random sign, the size and shape of Adam's first step at
learning rate EPS (benchmarks/RESULTS.md "RL fine-tuning after imitation", session 12).

python benchmarks/perturbation_noise.py EPS DRAWS PRESET SCENARIOS    # e.g. 2e-4 8 N30-M5 30
"""
import copy
import statistics
import sys

import torch as th

from sb3_swarm import LIA_MADDPG
from sb3_swarm.envs import make_config
from sb3_swarm.evaluation import ModelPolicy, evaluate_methods

th.set_num_threads(1)
eps, draws, preset, n = float(sys.argv[1]), int(sys.argv[2]), sys.argv[3], int(sys.argv[4])
model = LIA_MADDPG.load("policies/seeds/lia_maddpg-imitation-N60-M10.zip", device="cpu")
original = copy.deepcopy(model.actor.state_dict())
config = make_config(preset=preset, reward_mode="utility", phi3=0.0, max_tasks=10,
                     action_type="continuous")


def natu() -> float:
    """Mean NATU of the model on the validation scenarios (seeds 90000+)."""
    _, summary = evaluate_methods([("m", ModelPolicy(model, model.swarm_metadata))], config,
                                  n_scenarios=n, first_seed=90000)
    return next(r["natu_mean"] for r in summary if r["method"] == "m")


base = natu()
print("unperturbed", round(base, 4), flush=True)
g = th.Generator().manual_seed(0)
vals = []
for d in range(draws):
    model.actor.load_state_dict(original)
    with th.no_grad():
        for p in model.actor.parameters():
            p.add_(eps * (th.randint(0, 2, p.shape, generator=g) * 2 - 1).to(p.dtype))
    vals.append(natu())
    print(d, round(vals[-1], 4), flush=True)
print(f"{preset} {n} scenarios eps {eps}: unperturbed {base:.4f}, perturbed mean "
      f"{statistics.mean(vals):.4f} std {statistics.stdev(vals):.4f} min {min(vals):.4f} "
      f"max {max(vals):.4f}")
