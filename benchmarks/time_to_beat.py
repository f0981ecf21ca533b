"""Wall-clock until a run's validation NATU first exceeds greedy's and greedy_utility's.

    python benchmarks/time_to_beat.py logs/n60/lia_maddpg/N60-M10_1 [RUN_DIR ...]

Reads the run's ``evaluations.npz`` (SwarmEvalCallback: validation NATU on seeds 90000+)
and ``0.monitor.csv`` (wall-clock of every episode end) to map each evaluation's timesteps
to seconds since the start. greedy_utility's validation NATU is computed here on the same
scenarios as the callback's (its ``natu_greedy`` is the paper's greedy).
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np

from sb3_swarm.envs import make_config
from sb3_swarm.evaluation import VALIDATION_FIRST_SEED, evaluate_methods


def wall_clock_at(run: Path, timesteps: np.ndarray, n_robots: int) -> np.ndarray:
    """Seconds since the start at which the run had done ``timesteps``."""
    with open(run / "0.monitor.csv") as handle:
        json.loads(handle.readline()[1:])
        rows = list(csv.DictReader(handle))
    lengths = np.array([float(r["l"]) for r in rows])
    seconds = np.array([float(r["t"]) for r in rows])
    # VecMonitor logs one row per robot per episode: a swarm episode of l steps is l * N steps
    done = np.cumsum(lengths)
    return np.interp(timesteps, done, seconds)


def first_above(natu: np.ndarray, threshold, steps: np.ndarray, seconds: np.ndarray) -> str:
    """When ``natu`` first exceeds ``threshold``, in timesteps and minutes."""
    hit = np.flatnonzero(natu > threshold)
    if hit.size == 0:
        return f"not within {steps[-1]:.0f} timesteps ({seconds[-1] / 60:.1f} min)"
    return f"{steps[hit[0]]:.0f} timesteps, {seconds[hit[0]] / 60:.1f} min"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--env", default="N60-M10")
    parser.add_argument("--scenarios", type=int, default=30)
    args = parser.parse_args()
    config = make_config(preset=args.env)
    _, summary = evaluate_methods(["greedy_utility"], config, n_scenarios=args.scenarios,
                                  first_seed=VALIDATION_FIRST_SEED)
    natu_gu = next(r["natu_mean"] for r in summary if r["method"] == "greedy_utility")
    print("| run | evaluations | best NATU | greedy NATU | first > greedy | "
          "greedy_utility NATU | first > greedy_utility |")
    print("|---|---|---|---|---|---|---|")
    for run in map(Path, args.runs):
        data = np.load(run / "evaluations.npz")
        steps, natu, greedy = data["timesteps"], data["natu"], data["natu_greedy"]
        seconds = wall_clock_at(run, steps, config.n_robots)

        beat_greedy = first_above(natu, greedy, steps, seconds)
        beat_utility = first_above(natu, natu_gu, steps, seconds)
        print(f"| {run} | {len(steps)} | {natu.max():.3f} | {greedy[0]:.3f} | {beat_greedy} | "
              f"{natu_gu:.3f} | {beat_utility} |")


if __name__ == "__main__":
    main()
