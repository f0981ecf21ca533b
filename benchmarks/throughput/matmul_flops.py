"""Matrix-product FLOPs per swarm step of each learner's recipe at N60-M10 (issue 20's floor).

python benchmarks/throughput/matmul_flops.py lia_maddpg lia_mappo maddpg maac lia_maac qmix linda_qmix

Each learner with its ``sb3_swarm.bench.learner_speed.RECIPES`` settings (the README's
updates-to-data ratio), after the benchmark's warm-up; ``torch.profiler`` with ``with_flops``
counts the FLOPs of ``mm``, ``addmm`` and ``bmm`` (and of a few adds and multiplies; the
rest of the elementwise work is not counted) over 10 swarm steps (off-policy) or two rollouts
of 150 (LIA_MAPPO).
"""
import sys

import torch as th
from torch.profiler import profile

from sb3_swarm.algorithms import ALGORITHMS
from sb3_swarm.bench.learner_speed import RECIPES, WARMUP_STEPS
from sb3_swarm.envs import make_swarm_vec_env


def matmul_gflop_per_step(algo: str) -> tuple[float, dict[str, float]]:
    """GFLOP of matrix products per swarm step, in all and by operator."""
    spec, kwargs = ALGORITHMS[algo], dict(RECIPES[algo])
    env = make_swarm_vec_env(preset="N60-M10", seed=0, action_type=spec.action_type,
                             reward_mode="utility", phi3=0.0)
    n, on_policy = env.num_envs, "n_epochs" in kwargs
    if not on_policy:
        kwargs.update(learning_starts=WARMUP_STEPS * n, buffer_size=n * 4000)
    model = spec.cls("MlpPolicy", env, seed=0, **kwargs)
    model.learn((kwargs["n_steps"] if on_policy else WARMUP_STEPS + 5) * n)
    steps = 2 * kwargs["n_steps"] if on_policy else 10
    with profile(with_flops=True) as prof:
        model.learn(steps * n, reset_num_timesteps=False)
    by_op = {event.key: event.flops / steps / 1e9 for event in prof.key_averages() if event.flops}
    return sum(by_op.values()), by_op


def main() -> None:
    th.set_num_threads(1)
    for algo in sys.argv[1:]:
        total, by_op = matmul_gflop_per_step(algo)
        ops = ", ".join(f"{op} {g:.3f}" for op, g in sorted(by_op.items(), key=lambda x: -x[1]))
        print(f"{algo}: {total:.3f} GFLOP per swarm step ({ops})", flush=True)


if __name__ == "__main__":
    main()
