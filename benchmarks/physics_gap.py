"""The sim-to-real gap: methods under the kinematic world and under PyBullet physics.

    python benchmarks/physics_gap.py --methods greedy policies/seeds/lia_maddpg-imitation-N60-M10.zip+pi

Runs every method on the same held-out scenarios (seeds 100000+) at each scale under
(a) the numpy world, (b) PyBullet with an acceleration limit, (c) PyBullet with the
acceleration limit and robot-robot collisions, and writes a Markdown table.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import torch

from sb3_swarm.envs import make_config
from sb3_swarm.evaluation import evaluate_methods
from sb3_swarm.storage.files import atomic_write_text

VARIANTS = (("numpy (kinematic)", "numpy", {}),
            ("PyBullet, accel <= {a} m/s^2", "pybullet", {"accel_limit": None}),
            ("PyBullet, accel <= {a} m/s^2, collisions", "pybullet",
             {"accel_limit": None, "collisions": True}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--methods", nargs="+", required=True)
    parser.add_argument("--scales", nargs="+", default=["N30-M5", "N60-M10"])
    parser.add_argument("--scenarios", type=int, default=30)
    parser.add_argument("--accel-limit", type=float, default=0.5)
    parser.add_argument("--out", default="benchmarks/physics_gap.md")
    args = parser.parse_args()
    torch.set_num_threads(1)
    lines = [f"# Kinematic world vs PyBullet physics: {args.scenarios} held-out scenarios "
             f"(seeds 100000+)", "",
             f"Command: `python benchmarks/physics_gap.py --methods {' '.join(args.methods)} "
             f"--scenarios {args.scenarios} --accel-limit {args.accel_limit}`", "",
             "| scale | world | method | NATU | DR vs greedy | NATC | bound | overfull | seconds |",
             "|---|---|---|---|---|---|---|---|---|"]
    for scale in args.scales:
        config = make_config(preset=scale)
        for label, backend, kwargs in VARIANTS:
            kwargs = {k: (args.accel_limit if k == "accel_limit" else v) for k, v in kwargs.items()}
            start = time.perf_counter()
            _, summary = evaluate_methods(args.methods, config, n_scenarios=args.scenarios,
                                          backend=backend, world_kwargs=kwargs)
            seconds = time.perf_counter() - start
            for row in summary:
                lines.append(f"| {scale} | {label.format(a=args.accel_limit)} | {row['method']} | "
                             f"{row['natu_mean']:.3f} ± {row['natu_std']:.3f} | "
                             f"{row['dr_vs_greedy']:.2f} | {row['natc_mean']:.3f} | "
                             f"{row['bound_rate_mean']:.3f} | {row['overfull_mean']:.2f} | "
                             f"{seconds:.0f} |")
            print("\n".join(lines[-len(summary):]), flush=True)
    atomic_write_text(Path(args.out), "\n".join(lines) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
