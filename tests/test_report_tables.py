"""``sb3-swarm report``: the heuristics' rows of Tables I and III follow the ladder."""

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rliable")

from sb3_swarm.experiments.report.collect import Evaluation, Run, RunsDir  # noqa: E402
from sb3_swarm.experiments.report.tables import table_one, table_three  # noqa: E402
from sb3_swarm.heuristics import LADDER  # noqa: E402

SHUFFLED = ["oracle", "cbaa", "greedy", "random", "local_auction", "greedy_utility"]


def _evaluation(folder: str, methods: list[str], seed: int) -> Evaluation:
    rng = np.random.default_rng(seed)
    utility = {m: rng.normal(size=5) for m in methods}
    return Evaluation(folder, np.arange(100_000, 100_005), utility,
                      {m: u / 10 for m, u in utility.items()},
                      {m: rng.uniform(size=5) for m in methods})


def test_heuristic_rows_follow_the_ladder():
    heuristics = {scale: _evaluation(f"heuristics/{scale}", SHUFFLED, k)
                  for k, scale in enumerate(("N6-M2", "N9-M2"))}
    evals = {scale: _evaluation(f"lia/{scale}", ["lia_maddpg", "greedy"], 7 + k)
             for k, scale in enumerate(("N6-M2", "N9-M2"))}
    run = Run("lia_maddpg", "N6-M2", 0, "lia_maddpg/N6-M2/seed0",
              {"timesteps": 240, "train_wall_clock_s": 60.0}, evals, None)
    runs = RunsDir(Path("."), [run], heuristics)
    one = table_one(runs, reps=10)
    assert [row[1] for row in one.rows] == ["lia_maddpg", *LADDER]
    assert [row[5] for row in one.rows][-1] == "-"  # the oracle's DR: not in the contest
    three = table_three(runs, reps=10)
    for scale in ("N6-M2", "N9-M2"):
        assert [row[2] for row in three.rows if row[1] == scale] == [*LADDER, "lia_maddpg"]
    greedy_utility = next(row for row in three.rows if row[2] == "greedy_utility")
    wins = np.mean(heuristics["N6-M2"].utility["greedy_utility"] > heuristics["N6-M2"].utility["greedy"])
    assert greedy_utility[6].mean == pytest.approx(wins)  # its DR vs greedy, scenario by scenario
