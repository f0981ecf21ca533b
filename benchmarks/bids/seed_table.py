"""The 3-seed table of the bid-trained zips in the price auction (benchmarks/RESULTS.md, "A price
auction over the same slots"): NATU and the shares of scenarios won against cbaa and against the
same zip +cbaa, from the scenarios.csv files under benchmarks/bids/.

python benchmarks/bids/seed_table.py
"""
import collections
import csv
import os
import statistics

import numpy as np

from sb3_swarm.experiments.report.tables import pairwise_dr

HERE = os.path.dirname(os.path.abspath(__file__))
SCALES = ("N30-M5", "N60-M10", "N100-M8", "N300-M10")
SEEDS = {1: "", 2: "/seed2", 3: "/seed3"}  # seed 1: the shipped zip


def natu_by_seed(path: str) -> dict[str, dict[int, float]]:
    """method -> scenario seed -> NATU of one scenarios.csv (empty if it does not exist)."""
    table: dict[str, dict[int, float]] = collections.defaultdict(dict)
    if os.path.exists(path):
        with open(path) as file:
            for row in csv.DictReader(file):
                table[row["method"]][int(row["seed"])] = float(row["natu"])
    return table


def ending(table: dict[str, dict[int, float]], suffix: str) -> dict[int, float] | None:
    """The one method of ``table`` whose name ends with ``suffix``."""
    return next((scores for method, scores in table.items() if method.endswith(suffix)), None)


def win_share(mine: dict[int, float], theirs: dict[int, float]) -> float:
    """:func:`pairwise_dr` over the scenarios both have."""
    common = sorted(set(mine) & set(theirs))
    return pairwise_dr(np.array([mine[s] for s in common]), np.array([theirs[s] for s in common]))


def main() -> None:
    means = collections.defaultdict(list)
    for seed, folder in SEEDS.items():
        cells = []
        for scale in SCALES:
            price = ending(natu_by_seed(f"{HERE}/price{folder}/{scale}/scenarios.csv"), "+price")
            if price is None:
                cells.append("pending")
                continue
            cbaa = natu_by_seed(f"{HERE}/{scale}/scenarios.csv")["cbaa"]
            own = ending(natu_by_seed(f"{HERE}/trained{folder}/{scale}/scenarios.csv"), "+cbaa")
            mean = statistics.mean(price.values())
            means[scale].append(mean)
            cells.append(f"{mean:.3f} ({win_share(price, cbaa):.2f} / {win_share(price, own):.2f})")
        print(f"| seed {seed} | " + " | ".join(cells) + " |")
    print("| mean ± std | " + " | ".join(
        f"{statistics.mean(v):.3f} ± {statistics.stdev(v):.3f}" if len(v) > 1 else "pending"
        for v in (means[scale] for scale in SCALES)) + " |")


if __name__ == "__main__":
    main()
