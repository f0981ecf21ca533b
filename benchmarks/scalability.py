"""Scalability test (paper Table III/IV): models trained at N60-M10, run at N30-M5 ... N300-M10.

    python benchmarks/scalability.py MODEL.zip [MODEL.zip ...] --out benchmarks/scalability

Evaluates each model with and without policy improvement against greedy, greedy_utility
and the oracle on the held-out scenarios (seeds 100000+), writes every evaluation's CSV
files under ``--out/<scale>/<model>`` and a Markdown table with mean +- std over models
(training seeds) to ``--out/README.md``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from sb3_swarm.envs import make_config
from sb3_swarm.evaluation import evaluate_methods, write_results
from sb3_swarm.evaluation.report import atomic_write_text

SCALES = ("N30-M5", "N60-M10", "N100-M8", "N300-M10")
BASELINES = ("greedy", "greedy_utility", "oracle")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("models", nargs="+")
    parser.add_argument("--scales", nargs="+", default=list(SCALES))
    parser.add_argument("--scenarios", type=int, default=100)
    parser.add_argument("--first-seed", type=int, default=100_000)
    parser.add_argument("--out", default="benchmarks/scalability")
    args = parser.parse_args()
    torch.set_num_threads(1)
    out = Path(args.out)
    lines = [f"# Scalability: {len(args.models)} model(s), {args.scenarios} held-out scenarios "
             f"from seed {args.first_seed}", "",
             "Models: " + ", ".join(f"`{m}`" for m in args.models), "",
             "NATU and DR vs greedy: mean +- std over the models (training seeds); baselines "
             "are deterministic given the scenarios.", "",
             "| scale | method | NATU | DR vs greedy | NATC | overfull |", "|---|---|---|---|---|---|"]
    for scale in args.scales:
        config = make_config(preset=scale)
        per_model: dict[str, list[dict]] = {"model": [], "model+pi": []}
        baselines: dict[str, dict] = {}
        for k, model in enumerate(args.models):
            methods = [model, f"{model}+pi", *BASELINES]
            rows, summary = evaluate_methods(methods, config, n_scenarios=args.scenarios,
                                             first_seed=args.first_seed)
            write_results(out / scale / f"model{k}", rows, summary,
                          f"{scale}: {model}, {args.scenarios} scenarios")
            by_method = {row["method"]: row for row in summary}
            per_model["model"].append(by_method[model])
            per_model["model+pi"].append(by_method[f"{model}+pi"])
            baselines = {m: by_method[m] for m in BASELINES}
        for name, rows in per_model.items():
            natu = np.array([r["natu_mean"] for r in rows])
            dr = np.array([r["dr_vs_greedy"] for r in rows])
            natc = np.array([r["natc_mean"] for r in rows])
            over = np.array([r["overfull_mean"] for r in rows])
            label = "LIA_MADDPG" + ("+pi" if name.endswith("+pi") else "")
            lines.append(f"| {scale} | {label} | {natu.mean():.3f} ± {natu.std():.3f} | "
                         f"{dr.mean():.2f} ± {dr.std():.2f} | {natc.mean():.3f} | {over.mean():.2f} |")
        for name, row in baselines.items():
            lines.append(f"| {scale} | {name} | {row['natu_mean']:.3f} | {row['dr_vs_greedy']:.2f} | "
                         f"{row['natc_mean']:.3f} | {row['overfull_mean']:.2f} |")
        print("\n".join(lines[-(len(per_model) + len(baselines)):]), flush=True)
    atomic_write_text(out / "README.md", "\n".join(lines) + "\n")
    print(f"wrote {out / 'README.md'}")


if __name__ == "__main__":
    main()
