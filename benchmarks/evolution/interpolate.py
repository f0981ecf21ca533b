"""Validation NATU (30 scenarios per scale from seed 90000, N30-M5 and N60-M10) along the line
from a student to its evolved policy: the evolution subspace's parameters at
``start + alpha * (evolved - start)`` (the other parameters are the start's, which evolution
does not move). benchmarks/RESULTS.md "Session 20".

python benchmarks/evolution/interpolate.py START.zip EVOLVED.zip 0,0.25,0.5,0.75,1,1.25,1.5
"""

import sys

import numpy as np
import torch as th

from sb3_swarm import LIA_MADDPG
from sb3_swarm.imitation.dagger import validate
from sb3_swarm.imitation.evolution import subspace_parameters
from sb3_swarm.storage.metadata import preset_configs


def main() -> None:
    th.set_num_threads(1)
    start, evolved = LIA_MADDPG.load(sys.argv[1]), LIA_MADDPG.load(sys.argv[2])
    params = subspace_parameters(start.policy.actor, "affine")
    origin, end = (th.nn.utils.parameters_to_vector(subspace_parameters(m.policy.actor, "affine"))
                   .detach().double().numpy() for m in (start, evolved))
    configs = preset_configs(start.swarm_metadata, ["N30-M5", "N60-M10"])
    print(f"step norm {np.linalg.norm(end - origin):.3f}")
    print("| alpha | N30-M5 | N60-M10 | mean |\n|---|---|---|---|")
    for alpha in (float(a) for a in sys.argv[3].split(",")):
        vector = th.as_tensor(origin + alpha * (end - origin), dtype=th.float32)
        th.nn.utils.vector_to_parameters(vector, params)
        natu = list(validate(start.policy.actor, configs, 30, baseline=None).values())
        print(f"| {alpha} | {natu[0]:.4f} | {natu[1]:.4f} | {np.mean(natu):.4f} |", flush=True)


if __name__ == "__main__":
    main()
