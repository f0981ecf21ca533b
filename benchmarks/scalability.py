"""Scalability test (paper Tables III / IV): models trained at N60-M10, run at other scales.

    python benchmarks/scalability.py --group LIA_MADDPG a.zip b.zip c.zip --group LIA_MAPPO d.zip \\
        --scales N30-M5 N60-M10 --out benchmarks/scalability

Every model runs with and without policy improvement (``+pi``) against the whole ladder
(random, greedy, greedy_utility, local_auction, cbaa, oracle) on the same held-out scenarios
(seeds 100000+), in one evaluation per scale. "vs LA" is the share of scenarios in which a
method's utility beats local_auction's (ties count half): the decentralized rule with the
same information, the first yardstick of a learned policy. Writes each scale's CSV files
under ``--out/<scale>/`` and a Markdown table with mean +- std over each group's models
(training seeds) to ``--out/<scale>.md``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from sb3_swarm.envs import make_config
from sb3_swarm.evaluation import evaluate_methods, write_results
from sb3_swarm.heuristics import LADDER
from sb3_swarm.storage.files import atomic_write_text

BASELINES = LADDER


def wins_against(rows: list[dict], reference: str) -> dict[str, float]:
    """Share of scenarios in which each method's utility beats ``reference``'s, ties half."""
    utility: dict[str, dict[int, float]] = {}
    for row in rows:
        utility.setdefault(row["method"], {})[row["scenario"]] = row["utility"]
    theirs = utility[reference]
    return {method: float(np.mean([1.0 if mine[k] > theirs[k] else 0.5 if mine[k] == theirs[k]
                                   else 0.0 for k in theirs]))
            for method, mine in utility.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--group", nargs="+", action="append", required=True,
                        metavar=("NAME", "MODEL"), help="a label and its models (training seeds)")
    parser.add_argument("--scales", nargs="+", default=["N30-M5", "N60-M10", "N100-M8", "N300-M10"])
    parser.add_argument("--scenarios", type=int, default=100)
    parser.add_argument("--first-seed", type=int, default=100_000)
    parser.add_argument("--out", default="benchmarks/scalability")
    args = parser.parse_args()
    torch.set_num_threads(1)
    groups = {group[0]: group[1:] for group in args.group}
    out = Path(args.out)
    for scale in args.scales:
        config = make_config(preset=scale)
        models = [m for paths in groups.values() for m in paths]
        methods = [name for m in models for name in (m, f"{m}+pi")] + list(BASELINES)
        start = time.perf_counter()
        rows, summary = evaluate_methods(methods, config, n_scenarios=args.scenarios,
                                         first_seed=args.first_seed)
        seconds = time.perf_counter() - start
        write_results(out / scale, rows, summary, f"{scale}: {args.scenarios} held-out scenarios")
        by = {row["method"]: row for row in summary}
        vs_la = wins_against(rows, "local_auction")
        lines = [f"## {scale}: {args.scenarios} held-out scenarios from seed {args.first_seed}", "",
                 "Learned methods: mean ± std over training seeds (models); DR is among all "
                 "methods of this table except the oracle. "
                 f"Evaluation took {seconds:.0f} s.", "",
                 "| method | seeds | NATU | vs LA | DR vs greedy | DR | NATC | bound rate | overfull |",
                 "|---|---|---|---|---|---|---|---|---|"]
        for label, paths in groups.items():
            for suffix in ("", "+pi"):
                rs = [by[p + suffix] for p in paths]
                stat = {k: np.array([r[k] for r in rs]) for k in
                        ("natu_mean", "dr_vs_greedy", "dr", "natc_mean", "bound_rate_mean",
                         "overfull_mean")}
                la = np.array([vs_la[p + suffix] for p in paths])
                lines.append(
                    f"| {label}{suffix} | {len(paths)} | {stat['natu_mean'].mean():.3f} ± "
                    f"{stat['natu_mean'].std():.3f} | {la.mean():.2f} | "
                    f"{stat['dr_vs_greedy'].mean():.2f} ± "
                    f"{stat['dr_vs_greedy'].std():.2f} | {stat['dr'].mean():.2f} | "
                    f"{stat['natc_mean'].mean():.3f} | {stat['bound_rate_mean'].mean():.3f} | "
                    f"{stat['overfull_mean'].mean():.2f} |")
        for name in BASELINES:
            r = by[name]
            dr = "-" if name == "oracle" else f"{r['dr']:.2f}"
            lines.append(f"| {name} | - | {r['natu_mean']:.3f} ± {r['natu_std']:.3f} (over scenarios) | "
                         f"{vs_la[name]:.2f} | {r['dr_vs_greedy']:.2f} | {dr} | {r['natc_mean']:.3f} | "
                         f"{r['bound_rate_mean']:.3f} | {r['overfull_mean']:.2f} |")
        text = "\n".join(lines) + "\n"
        atomic_write_text(out / f"{scale}.md", text)
        print(text, flush=True)


if __name__ == "__main__":
    main()
