"""The ladder's decentralized rungs, measured (issue 12).

``python benchmarks/ladder.py [--quality] [--speed] [--quick]``

- quality: NATU of the ladder on held-out scenarios at N60-M10 (30) and N300-M10 (8), and
  cbaa against its rounds (1, 3, 10, 30);
- speed: ``observe`` with layout v1 and v2 side by side at N=300 (interleaved repeats, so both
  see the same load), and the time per step of local_auction and cbaa at N = 30, 300, 1000,
  with greedy_utility measured in the same run as the reference.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sb3_swarm.envs.config import make_config
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.evaluation import evaluate_methods
from sb3_swarm.heuristics import LADDER, make_heuristic

ROUNDS = (1, 3, 10, 30)


def quality(scales: dict[str, int]) -> None:
    print("| scale | scenarios | " + " | ".join(LADDER) + " |")
    print("|---|---|" + "---|" * len(LADDER))
    rounds_rows = []
    for scale, n in scales.items():
        methods = list(LADDER) + [f"cbaa:rounds={r}" for r in ROUNDS if r != 10]
        _, summary = evaluate_methods(methods, make_config(preset=scale), n_scenarios=n)
        natu = {row["method"]: row["natu_mean"] for row in summary}
        print(f"| {scale} | {n} | " + " | ".join(f"{natu[m]:.3f}" for m in LADDER) + " |")
        rounds_rows.append((scale, [natu["cbaa" if r == 10 else f"cbaa:rounds={r}"] for r in ROUNDS]))
    print("\n| scale | " + " | ".join(f"cbaa rounds={r}" for r in ROUNDS) + " |")
    print("|---|" + "---|" * len(ROUNDS))
    for scale, values in rounds_rows:
        print(f"| {scale} | " + " | ".join(f"{v:.3f}" for v in values) + " |")


def states(n_robots: int, n_tasks: int, count: int) -> list[SwarmWorld]:
    """Worlds part-way through greedy_utility episodes (steps 0, 10, 20, ...)."""
    worlds = []
    greedy = make_heuristic("greedy_utility")
    for k in range(count):
        world = SwarmWorld(make_config(n_robots=n_robots, n_tasks=n_tasks))
        world.reset(90_000 + k)
        for _ in range(10 * k):
            if not world.done:
                world.step(greedy.act(world, None))
        worlds.append(world)
    return worlds


def per_step_ms(act, worlds: list[SwarmWorld], repeats: int) -> float:
    """Median over repeats of the mean time of one ``act`` call over ``worlds``, in ms."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for world in worlds:
            world._neighbors_cache = None  # a new step: neighbours are found again
            act(world, None)
        times.append((time.perf_counter() - start) / len(worlds))
    return 1e3 * float(np.median(times))


def observe_speed(n_robots: int, repeats: int) -> None:
    worlds = {layout: SwarmWorld(make_config(n_robots=n_robots, n_tasks=10, obs_layout=layout))
              for layout in ("v1", "v2")}
    for world in worlds.values():
        world.reset(0)
    times = {layout: [] for layout in worlds}
    for _ in range(repeats):  # interleaved: v1, v2, v1, v2, ...
        for layout, world in worlds.items():
            start = time.perf_counter()
            for _ in range(20):
                world._neighbors_cache = None
                world.observe()
            times[layout].append((time.perf_counter() - start) / 20)
    v1, v2 = (1e3 * float(np.median(times[layout])) for layout in ("v1", "v2"))
    print(f"\nobserve at N={n_robots}, M=10: v1 {v1:.3f} ms, v2 {v2:.3f} ms, v2/v1 = {v2 / v1:.2f}")


def speed(sizes: list[int], repeats: int) -> None:
    observe_speed(300, repeats * 5)
    print("\n| N | greedy_utility ms/step | local_auction ms/step (ratio) | "
          "cbaa rounds=3 ms/step (ratio) | cbaa rounds=10 ms/step (ratio) |")
    print("|---|---|---|---|---|")
    for n in sizes:
        worlds = states(n, 10, 5)
        reference = per_step_ms(make_heuristic("greedy_utility").act, worlds, repeats)
        cells = []
        for method in ("local_auction", "cbaa:rounds=3", "cbaa"):
            ms = per_step_ms(make_heuristic(method).act, worlds, repeats)
            cells.append(f"{ms:.2f} ({ms / reference:.1f}x)")
        print(f"| {n} | {reference:.3f} | " + " | ".join(cells) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quality", action="store_true", help="NATU of the ladder (slow)")
    parser.add_argument("--speed", action="store_true", help="time per step")
    parser.add_argument("--quick", action="store_true", help="a smoke run with tiny budgets")
    args = parser.parse_args()
    run_all = not (args.quality or args.speed)
    if args.quality or run_all:
        quality({"N60-M10": 2, "N300-M10": 1} if args.quick else {"N60-M10": 30, "N300-M10": 8})
    if args.speed or run_all:
        speed([30, 100] if args.quick else [30, 300, 1000], 2 if args.quick else 7)


if __name__ == "__main__":
    main()
