"""Wall-clock until a run's validation NATU first exceeds greedy's, greedy_utility's and
local_auction's.

    python benchmarks/time_to_beat.py logs/n60/lia_maddpg/N60-M10_1 [RUN_DIR ...]

Reads the run's ``evaluations.npz`` (SwarmEvalCallback: validation NATU on seeds 90000+)
and ``0.monitor.csv`` (wall-clock of every swarm episode end) to map each evaluation's
timesteps to seconds since the start; a run that imitated a teacher before RL (zoo yaml
``imitation:``) starts RL after the DAgger seconds its model records. greedy_utility's and
local_auction's validation NATU are computed here on the same scenarios as the callback's
(its ``natu_greedy`` is the paper's greedy).
"""

from __future__ import annotations

import argparse
import csv
import json
import zipfile
from pathlib import Path

import numpy as np

from sb3_swarm.envs import make_config
from sb3_swarm.evaluation import VALIDATION_FIRST_SEED, evaluate_methods


def imitation_seconds(run: Path) -> float:
    """DAgger wall-clock recorded in the run's final model (0 without imitation)."""
    for model in run.glob("*.zip"):
        with zipfile.ZipFile(model) as archive:
            history = json.loads(archive.read("data")).get("imitation_history")
        if history:
            return float(history[-1]["seconds"])
    return 0.0


def wall_clock_at(run: Path, timesteps: np.ndarray, n_robots: int) -> np.ndarray:
    """Seconds since the start at which the run had done ``timesteps``."""
    with open(run / "0.monitor.csv") as handle:
        json.loads(handle.readline()[1:])
        rows = list(csv.DictReader(handle))
    seconds = np.array([float(r["t"]) for r in rows])
    if rows and "timesteps" in rows[0]:  # one row per swarm episode
        done = np.array([float(r["timesteps"]) for r in rows])
    else:  # older runs: one row per robot per episode, a swarm episode of l steps is l * N
        done = np.cumsum([float(r["l"]) for r in rows])
    start = imitation_seconds(run)
    return np.interp(timesteps, np.r_[0.0, done], np.r_[start, seconds])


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
    _, summary = evaluate_methods(["greedy_utility", "local_auction"], config,
                                  n_scenarios=args.scenarios, first_seed=VALIDATION_FIRST_SEED)
    natu_of = {r["method"]: r["natu_mean"] for r in summary}
    natu_gu, natu_la = natu_of["greedy_utility"], natu_of["local_auction"]
    print("| run | evaluations | best NATU | greedy NATU | first > greedy | "
          "greedy_utility NATU | first > greedy_utility | local_auction NATU | "
          "first > local_auction |")
    print("|---|---|---|---|---|---|---|---|---|")
    for run in map(Path, args.runs):
        data = np.load(run / "evaluations.npz")
        steps, natu, greedy = data["timesteps"], data["natu"], data["natu_greedy"]
        seconds = wall_clock_at(run, steps, config.n_robots)

        beat_greedy = first_above(natu, greedy, steps, seconds)
        beat_utility = first_above(natu, natu_gu, steps, seconds)
        beat_auction = first_above(natu, natu_la, steps, seconds)
        print(f"| {run} | {len(steps)} | {natu.max():.3f} | {greedy[0]:.3f} | {beat_greedy} | "
              f"{natu_gu:.3f} | {beat_utility} | {natu_la:.3f} | {beat_auction} |")


if __name__ == "__main__":
    main()
