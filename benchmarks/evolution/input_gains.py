"""Is a better policy one knob away? Validation NATU (30 scenarios per scale from seed 90000,
N30-M5 and N60-M10) of a student whose input layer weighs one input feature group 0.8x or
1.25x (its columns of ``net.inp.weight`` scaled), beside the student itself: directions the
evolution subspace (layer norms, biases, output layer) cannot take. benchmarks/RESULTS.md
"Session 20".

python benchmarks/evolution/input_gains.py ZIP [GROUP,GROUP,...]
"""

import sys

import numpy as np
import torch as th

from sb3_swarm import LIA_MADDPG
from sb3_swarm.imitation.dagger import validate
from sb3_swarm.storage.metadata import preset_configs


def feature_groups(view) -> dict[str, list[int]]:
    """Columns of the set actor's input (ObservationView.per_task, then the neighbour summary)."""
    task = view.self_width
    extra, width = task + view.task_features, view.per_task_input
    groups = {name: [task + view.task_feature(name)]
              for name in ("distance", "bound_fraction", "reward", "room")}
    groups.update(is_target=[extra], share=[extra + 1], closer=[extra + 2],
                  neighbours_sum=list(range(width, width + 32)),
                  neighbours_max=list(range(width + 32, width + 64)))
    return groups


def main() -> None:
    th.set_num_threads(1)
    model = LIA_MADDPG.load(sys.argv[1])
    actor, configs = model.policy.actor, preset_configs(model.swarm_metadata, ["N30-M5", "N60-M10"])
    weight, columns = actor.net.inp.weight.detach().clone(), feature_groups(actor.view)
    groups = sys.argv[2].split(",") if len(sys.argv) > 2 else list(columns)

    def validation() -> list[float]:
        return list(validate(actor, configs, 30, baseline=None).values())

    print("| input feature | x | N30-M5 | N60-M10 | mean |\n|---|---|---|---|---|")
    natu = validation()
    print(f"| (the student) | 1 | {natu[0]:.4f} | {natu[1]:.4f} | {np.mean(natu):.4f} |", flush=True)
    for group in groups:
        for factor in (0.8, 1.25):
            with th.no_grad():
                actor.net.inp.weight.copy_(weight)
                actor.net.inp.weight[:, columns[group]] *= factor
            natu = validation()
            print(f"| {group} | {factor} | {natu[0]:.4f} | {natu[1]:.4f} | {np.mean(natu):.4f} |",
                  flush=True)


if __name__ == "__main__":
    main()
