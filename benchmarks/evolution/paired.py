"""Paired held-out comparison of two runs of `sb3-swarm evaluate --out`: NATU difference and
the share of scenarios the second method wins (ties count half).

python benchmarks/evolution/paired.py A/scenarios.csv METHOD_A B/scenarios.csv METHOD_B
"""
import sys

import numpy as np
import pandas as pd


def natu(path: str, method: str) -> pd.Series:
    frame = pd.read_csv(path)
    return frame[frame.method == method].set_index("seed")["natu"]


if __name__ == "__main__":
    a, b = natu(sys.argv[1], sys.argv[2]), natu(sys.argv[3], sys.argv[4])
    a, b = a.align(b, join="inner")
    wins = float(np.mean((b > a) + 0.5 * (b == a)))
    print(f"{len(a)} scenarios: {a.mean():.3f} -> {b.mean():.3f} ({b.mean() - a.mean():+.3f}), "
          f"second wins {wins:.2f}")
