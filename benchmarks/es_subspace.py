"""Evolution strategies on the swarm's return (sb3_swarm.imitation.evolution.evolve) from a
saved student: writes OUT.zip (the model with the best validated actor) and OUT.json (the
history: per iteration the training fitness of the actor and of its perturbations, the
distance moved, the validation NATU every --validate-every iterations); benchmarks/RESULTS.md
"Session 17: evolution strategies".

python benchmarks/es_subspace.py ZIP OUT [--subspace affine --iterations 40 --pairs 16
    --scenarios 8 [8 ...] --sigma 0.03 --lr 0.005 --scales N30-M5 N60-M10 --validation-scales ...
    --seed 0 --workers 1]
python benchmarks/es_subspace.py ZIP OUT --subspace affine --export THETA.npy
    (OUT.zip: ZIP with a parameter vector saved by an earlier version of this script)
"""

import argparse
import json

import numpy as np
import torch as th

from sb3_swarm import LIA_MADDPG
from sb3_swarm.imitation.evolution import SUBSPACES, evolve_model, subspace_parameters
from sb3_swarm.storage.files import atomic_save_model, atomic_write_text


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("zip")
    p.add_argument("out")
    p.add_argument("--subspace", choices=sorted(SUBSPACES), default="affine")
    p.add_argument("--iterations", type=int, default=40)
    p.add_argument("--pairs", type=int, default=16)
    p.add_argument("--scenarios", type=int, nargs="+", default=[8],
                   help="training scenarios per scale: one count, or one per --scales")
    p.add_argument("--sigma", type=float, default=0.03)
    p.add_argument("--lr", type=float, default=0.005)
    p.add_argument("--scales", nargs="+", default=["N30-M5", "N60-M10"])
    p.add_argument("--validation-scales", nargs="+", help="default: --scales")
    p.add_argument("--validate-every", type=int, default=5)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--export", help="a saved parameter vector (.npy) to write into ZIP instead")
    a = p.parse_args()
    th.set_num_threads(1)
    model = LIA_MADDPG.load(a.zip)
    if a.export:
        params = subspace_parameters(model.policy.actor, a.subspace)
        th.nn.utils.vector_to_parameters(th.as_tensor(np.load(a.export), dtype=th.float32), params)
        atomic_save_model(model, f"{a.out}.zip")
        return
    history = evolve_model(model, scales=a.scales, seed=a.seed, verbose=1,
                           validation_scales=a.validation_scales or a.scales, workers=a.workers,
                           subspace=a.subspace, iterations=a.iterations, pairs=a.pairs,
                           scenarios=a.scenarios[0] if len(a.scenarios) == 1 else a.scenarios,
                           sigma=a.sigma, learning_rate=a.lr, validate_every=a.validate_every)
    atomic_save_model(model, f"{a.out}.zip")
    atomic_write_text(f"{a.out}.json", json.dumps({"args": vars(a), "history": history}, indent=1))


if __name__ == "__main__":
    main()
