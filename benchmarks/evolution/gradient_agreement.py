"""How much of one ES iteration's step is signal: the cosine between the gradient estimates of
the same 16 antithetic directions (sigma 0.03, the affine subspace, centred ranks:
perturbed_fitness and rank_gradient of
sb3_swarm.imitation.evolution, as in evolve) on two disjoint sets of training
scenarios (8 at N30-M5 and 8 at N60-M10 each, seeds 70000+), and the correlation of the 16 pair
differences; benchmarks/RESULTS.md "Session 18".

python benchmarks/evolution/gradient_agreement.py ZIP [SEED]
"""

import sys

import numpy as np
import torch as th

from sb3_swarm import LIA_MADDPG
from sb3_swarm.imitation.evolution import perturbed_fitness, rank_gradient, scoring, subspace_parameters
from sb3_swarm.imitation.model_actor import swarm_actor
from sb3_swarm.storage.metadata import preset_configs

SIGMA = 0.03


def main() -> None:
    zip_path, seed = sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 0
    th.set_num_threads(1)
    model = LIA_MADDPG.load(zip_path)
    actor = swarm_actor(model, "evolve")
    configs = preset_configs(model.swarm_metadata, ["N30-M5", "N60-M10"])
    params = subspace_parameters(actor, "affine")
    theta = th.nn.utils.parameters_to_vector(params).detach().double().numpy()
    directions = np.random.default_rng(100 + seed).standard_normal((16, theta.size))
    _, score = scoring(actor, "affine")
    gradients, differences = [], []
    for first in (70000 + 100 * seed, 70050 + 100 * seed):
        seeds = list(range(first, first + 8))
        paired = perturbed_fitness(score, theta, directions, SIGMA, configs, seeds)[1:].reshape(16, 2)
        gradients.append(rank_gradient(paired, directions, SIGMA))
        differences.append(paired[:, 0] - paired[:, 1])
    a, b = gradients
    print(f"{zip_path}: gradient cosine between the two scenario sets "
          f"{a @ b / np.linalg.norm(a) / np.linalg.norm(b):.3f}, correlation of the 16 pair "
          f"differences {np.corrcoef(*differences)[0, 1]:.3f}")


if __name__ == "__main__":
    main()
