"""How much of one ES iteration's step is signal: the cosine between the gradient estimates of
the same 16 antithetic directions (sigma 0.03, ``--subspace``, affine by default, centred ranks:
perturbed_fitness and rank_gradient of sb3_swarm.imitation.evolution, as in evolve) on two
disjoint sets of training scenarios (``--scenarios`` at each of ``--scales`` per set, seeds
70000 + 100 x SEED and 70050 + 100 x SEED on), and the correlation of the 16 pair differences;
benchmarks/RESULTS.md "Session 18" (both scales, 8 scenarios) and "Session 21" (one scale at a
time). It also prints the slope the two sets agree on: the square root of the mean product of
their pair differences over 2 sigma, an estimate of the norm of the fitness's gradient in the
subspace's (scaled) coordinates, which bounds how fast ES can climb there (Session 22).

python benchmarks/evolution/gradient_agreement.py ZIP [SEED] [--scales N30-M5 N60-M10]
    [--scenarios 8] [--sigma 0.03] [--subspace affine] [--save OUT.npz]

--save keeps both sets' gradient estimates and pair differences: the same SEED gives the same
directions at every scale, so two scales' files say whether their steps agree.
"""

import argparse

import numpy as np
import torch as th

from sb3_swarm import LIA_MADDPG
from sb3_swarm.imitation.evolution import (
    SUBSPACES,
    perturbation_scales,
    perturbed_fitness,
    rank_gradient,
    scoring,
    subspace_parameters,
)
from sb3_swarm.imitation.model_actor import swarm_actor
from sb3_swarm.storage.metadata import preset_configs

PAIRS = 16  # antithetic directions scored on both sets
SET_SPACING = 50  # the second scenario set starts this many seeds after the first


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("zip")
    p.add_argument("seed", type=int, nargs="?", default=0)
    p.add_argument("--scales", nargs="+", default=["N30-M5", "N60-M10"])
    p.add_argument("--scenarios", type=int, default=8, help=f"per scale and set, at most {SET_SPACING}")
    p.add_argument("--sigma", type=float, default=0.03)
    p.add_argument("--subspace", choices=sorted(SUBSPACES), default="affine")
    p.add_argument("--save", help="OUT.npz: the two sets' gradients and pair differences")
    a = p.parse_args()
    if not 1 <= a.scenarios <= SET_SPACING:
        p.error(f"--scenarios must be in [1, {SET_SPACING}] (the two sets stay disjoint)")
    th.set_num_threads(1)
    model = LIA_MADDPG.load(a.zip)
    actor = swarm_actor(model, "evolve")
    configs = preset_configs(model.swarm_metadata, a.scales)
    params = subspace_parameters(actor, a.subspace)
    theta = th.nn.utils.parameters_to_vector(params).detach().double().numpy()
    directions = np.random.default_rng(100 + a.seed).standard_normal((PAIRS, theta.size))
    scales = perturbation_scales(actor, a.subspace)
    _, score = scoring(actor, a.subspace)
    gradients, differences = [], []
    for first in (70000 + 100 * a.seed, 70000 + 100 * a.seed + SET_SPACING):
        seeds = [list(range(first, first + a.scenarios))] * len(configs)
        fitness = perturbed_fitness(score, theta, directions * scales, a.sigma, configs, seeds)
        paired = fitness[1:].reshape(PAIRS, 2)
        gradients.append(rank_gradient(paired, directions, a.sigma))
        differences.append(paired[:, 0] - paired[:, 1])
        print(f"seeds {first}+: base {fitness[0]:.4f}, perturbed {paired.mean():.4f}, "
              f"|pair difference| {np.abs(differences[-1]).mean():.4f}", flush=True)
    g1, g2 = gradients
    if a.save:
        np.savez(a.save, gradients=np.array(gradients), differences=np.array(differences))
    cosine = g1 @ g2 / np.linalg.norm(g1) / np.linalg.norm(g2)
    slope = np.sqrt(max(float(np.mean(differences[0] * differences[1])), 0.0)) / (2 * a.sigma)
    print(f"{a.zip} {' '.join(a.scales)}, {a.scenarios} scenarios per scale and set, sigma "
          f"{a.sigma}, {a.subspace} ({theta.size} parameters): gradient cosine between the two "
          f"sets {cosine:.3f}, correlation of the {PAIRS} pair differences "
          f"{np.corrcoef(*differences)[0, 1]:.3f}, agreed slope {slope:.4f} "
          f"(x sqrt(pairs / parameters): {slope * np.sqrt(PAIRS / theta.size):.5f})")


if __name__ == "__main__":
    main()
