"""A sweep's results next to the paper's Tables I-IV: rankings and ratios, not raw NATU.

    python benchmarks/paper/vs_paper.py benchmarks/paper/session/sweep_data \\
        --changes benchmarks/paper/session/changes.md --out benchmarks/paper/session/vs_paper.md

The paper's NATU normaliser is undefined and differs between its tables, so raw NATU is not
comparable across the two: this puts each method's rank, its NATU over greedy's, the LIA minus
no-LIA differences and the pairwise DRs side by side. Ours are over the sweep's training seeds
(mean ± std); the paper's are its published figures (10 training runs, 100 scenarios).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from scipy.stats import spearmanr

from sb3_swarm.experiments.report.collect import RunsDir, load_runs
from sb3_swarm.experiments.report.tables import LIA_PAIRS, pairwise_dr
from sb3_swarm.storage.files import atomic_write_text

# The paper's published figures (../shared/seed, LaTeX tables tab1, tab_lia, tab3, tab_nLIA).
PAPER_TABLE_I_NATU = {  # N -> method -> NATU
    30: {"ddpg": 0.458, "dqn": 0.454, "maac": 0.742, "qmix": 0.769, "linda_qmix": 0.778,
         "mappo": 0.775, "lia_maddpg": 0.793},
    60: {"ddpg": 0.414, "dqn": 0.405, "maac": 0.770, "qmix": 0.806, "linda_qmix": 0.801,
         "mappo": 0.828, "lia_maddpg": 0.864},
    90: {"ddpg": 0.282, "dqn": 0.295, "maac": 0.666, "qmix": 0.730, "linda_qmix": 0.705,
         "mappo": 0.775, "lia_maddpg": 0.863},
}
PAPER_TABLE_I_DR = {  # best of all methods, percent
    30: {"ddpg": 2, "dqn": 3, "maac": 12, "qmix": 10, "linda_qmix": 15, "mappo": 25, "lia_maddpg": 33},
    60: {"ddpg": 1, "dqn": 2, "maac": 6, "qmix": 14, "linda_qmix": 9, "mappo": 23, "lia_maddpg": 45},
    90: {"ddpg": 0, "dqn": 0, "maac": 2, "qmix": 7, "linda_qmix": 3, "mappo": 10, "lia_maddpg": 78},
}
PAPER_TABLE_II = {  # N -> (LIA, twin) -> (LIA NATU, twin NATU, LIA's pairwise DR %)
    30: {("lia_maac", "maac"): (0.784, 0.742, 58), ("lia_mappo", "mappo"): (0.803, 0.774, 62),
         ("lia_maddpg", "maddpg"): (0.793, 0.749, 65)},
    60: {("lia_maac", "maac"): (0.835, 0.770, 69), ("lia_mappo", "mappo"): (0.859, 0.828, 74),
         ("lia_maddpg", "maddpg"): (0.864, 0.782, 80)},
    90: {("lia_maac", "maac"): (0.755, 0.666, 75), ("lia_mappo", "mappo"): (0.884, 0.774, 88),
         ("lia_maddpg", "maddpg"): (0.863, 0.693, 90)},
}
PAPER_TABLE_III = {  # run scale -> (greedy NATU, LIA_MADDPG NATU, LIA_MADDPG's DR vs greedy %)
    "N30-M5": (0.498, 0.525, 58), "N100-M8": (0.420, 0.534, 68), "N300-M10": (0.310, 0.509, 72)}
PAPER_TABLE_IV = {  # N -> (original NATU, improved NATU, improved's pairwise DR %)
    30: (0.513, 0.538, 69), 60: (0.484, 0.534, 79), 90: (0.443, 0.519, 92)}
PAPER_SCALES = {30: "N30-M5", 60: "N60-M10", 90: "N90-M10"}
#: Our variants of a paper method, shown beside it (not in the rank correlation).
VARIANTS = {"dqn": ("dqn_mlp",), "ddpg": ("ddpg_mlp",),
            "lia_maddpg": ("lia_maddpg_paper", "lia_maddpg_dagger")}


def _mean_std(values: list[float], signed: bool = False) -> str:
    values = np.asarray(values, dtype=float)
    mean = f"{values.mean():+.3f}" if signed else f"{values.mean():.3f}"
    return mean if len(values) == 1 else f"{mean} ± {values.std():.3f}"


def _section(title: str, columns: list[str], rows: list[str]) -> list[str]:
    """A Markdown section with a table of ``rows``; nothing when there are none."""
    if not rows:
        return []
    return [f"## {title}", "", "| " + " | ".join(columns) + " |", "|" + "---|" * len(columns), *rows, ""]


def _natu(runs: RunsDir, method: str, scale: str, run_scale: str | None = None) -> list[float]:
    """Per-seed mean NATU of ``method`` (a learned algorithm, maybe with ``+pi``) trained at ``scale``."""
    algo = method.removesuffix("+pi")
    run_scale = run_scale or scale
    return [float(np.nanmean(run.evals[run_scale].natu[method]))
            for run in runs.seeds(algo, scale).values() if run_scale in run.evals]


def _pairwise(runs: RunsDir, scale: str, mine: str, twin: str, run_scale: str | None = None) -> list[float]:
    """Per common seed, the share of scenarios ``mine`` beats ``twin`` (``greedy``: the heuristic)."""
    run_scale = run_scale or scale
    own = runs.seeds(mine.removesuffix("+pi"), scale)
    if twin == "greedy":
        greedy = runs.heuristics[run_scale].utility["greedy"]
        return [pairwise_dr(r.evals[run_scale].utility[mine], greedy)
                for r in own.values() if run_scale in r.evals]
    other = runs.seeds(twin.removesuffix("+pi"), scale)
    return [pairwise_dr(own[s].evals[run_scale].utility[mine], other[s].evals[run_scale].utility[twin])
            for s in sorted(set(own) & set(other))]


def table_one(runs: RunsDir, n: int) -> list[str]:
    """Rank and NATU / greedy of the paper's Table I methods at one scale (our variants of a
    method beside it, with the paper's figures of that method)."""
    scale = PAPER_SCALES[n]
    paper = PAPER_TABLE_I_NATU[n]
    of = {m: m for m in paper} | {v: m for m in paper for v in VARIANTS.get(m, ())}
    ours = {m: _natu(runs, m, scale) for m in of}
    ours = {m: v for m, v in ours.items() if v}
    if not ours or scale not in runs.heuristics:
        return []
    heuristics = runs.heuristics[scale]
    greedy = float(np.nanmean(heuristics.natu["greedy"]))
    paper_rank = {m: k + 1 for k, m in enumerate(sorted(paper, key=paper.get, reverse=True))}
    our_rank = {m: k + 1 for k, m in enumerate(sorted(ours, key=lambda m: -np.mean(ours[m])))}
    seeds = sorted({len(v) for v in ours.values()})
    lines = [f"## Table I at N = {n} (ours: {scale}, {'/'.join(map(str, seeds))} training "
             f"seed{'s' if max(seeds) > 1 else ''}; "
             + ", ".join(f"{h} {np.nanmean(heuristics.natu[h]):.3f}" for h in heuristics.natu) + ")", "",
             "| method | paper NATU | paper rank | paper DR | our NATU | our rank | ours / greedy "
             "| our DR vs greedy |", "|---|---|---|---|---|---|---|---|"]
    for method in sorted(ours, key=our_rank.get):
        natu, base = np.mean(ours[method]), of[method]
        ratio = f"{natu / greedy:.2f}" if natu > 0 else "< 0"
        label = method if base == method else f"{method} (paper: {base})"
        lines.append(f"| {label} | {paper[base]:.3f} | {paper_rank[base]} | "
                     f"{PAPER_TABLE_I_DR[n][base]} % | {_mean_std(ours[method])} | {our_rank[method]} | "
                     f"{ratio} | {_mean_std(_pairwise(runs, scale, method, 'greedy'))} |")
    common = sorted(m for m in ours if m in paper)
    rho = spearmanr([paper[m] for m in common], [np.mean(ours[m]) for m in common]).statistic
    lines += ["", f"Spearman rank correlation of the two NATU columns over the {len(common)} "
              f"methods of the paper's table: {rho:.2f}.", ""]
    return lines


def table_two(runs: RunsDir, n: int) -> list[str]:
    """LIA minus no-LIA NATU and the LIA method's pairwise DR over its twin, for each of our
    pairs (:data:`~sb3_swarm.experiments.report.tables.LIA_PAIRS`, with the critic inputs both get)."""
    scale = PAPER_SCALES[n]
    rows = []
    for (paper_lia, _), (lia_natu, twin_natu, paper_dr) in PAPER_TABLE_II[n].items():
        for lia, twin, inputs in LIA_PAIRS:
            if paper_lia != lia.removesuffix("_paper"):
                continue
            mine, theirs = runs.seeds(lia, scale), runs.seeds(twin, scale)
            common = sorted(set(mine) & set(theirs))
            if not common:
                continue
            diffs = [np.nanmean(mine[s].evals[scale].natu[lia])
                     - np.nanmean(theirs[s].evals[scale].natu[twin]) for s in common]
            rows.append(f"| {lia} - {twin} | {inputs} | {lia_natu - twin_natu:+.3f} | {paper_dr} % | "
                        f"{len(common)} | {_mean_std(diffs, signed=True)} | "
                        f"{_mean_std(_pairwise(runs, scale, lia, twin))} |")
    return _section(f"Table II at N = {n} ({scale}): LIA against no LIA (the paper's row: "
                    f"{', '.join(f'{a} - {b}' for a, b in PAPER_TABLE_II[n])})",
                    ["our pair", "critic inputs besides LIA", "paper NATU difference",
                     "paper DR (LIA wins)", "our seeds", "our NATU difference", "our DR (LIA wins)"],
                    rows)


def table_three(runs: RunsDir, train_scale: str = "N60-M10") -> list[str]:
    """LIA_MADDPG (and +pi) trained at N60-M10 run at other scales, over greedy."""
    rows = []
    for run_scale, (paper_greedy, paper_lia, paper_dr) in PAPER_TABLE_III.items():
        if run_scale not in runs.heuristics:
            continue
        greedy = float(np.nanmean(runs.heuristics[run_scale].natu["greedy"]))
        for method in ("lia_maddpg", "lia_maddpg+pi"):
            natu = _natu(runs, method, train_scale, run_scale)
            if natu:
                rows.append(f"| {run_scale} | {method} | {paper_lia / paper_greedy:.2f} | {paper_dr} % | "
                            f"{len(natu)} | {np.mean(natu) / greedy:.2f} | "
                            f"{_mean_std(_pairwise(runs, train_scale, method, 'greedy', run_scale))} |")
    return _section(f"Table III: LIA_MADDPG trained at {train_scale}, run at other scales, against greedy",
                    ["run at", "method", "paper NATU / greedy", "paper DR vs greedy", "our seeds",
                     "our NATU / greedy", "our DR vs greedy"], rows)


def table_four(runs: RunsDir) -> list[str]:
    """Policy improvement: LIA_MADDPG +pi against the policy alone at its training scale."""
    rows = []
    for n, (paper_original, paper_improved, paper_dr) in PAPER_TABLE_IV.items():
        scale = PAPER_SCALES[n]
        plain, improved = _natu(runs, "lia_maddpg", scale), _natu(runs, "lia_maddpg+pi", scale)
        if plain:
            rows.append(f"| {scale} | {paper_improved - paper_original:+.3f} | {paper_dr} % | {len(plain)} | "
                        f"{_mean_std(np.subtract(improved, plain), signed=True)} | "
                        f"{_mean_std(_pairwise(runs, scale, 'lia_maddpg+pi', 'lia_maddpg'))} |")
    return _section("Table IV: LIA_MADDPG with policy improvement (+pi) against without",
                    ["scale", "paper NATU difference", "paper DR (+pi wins)", "our seeds",
                     "our NATU difference", "our DR (+pi wins)"], rows)


def compare(runs_dir: str | Path, changes: str | Path | None = None) -> str:
    """The Markdown of every comparison the sweep in ``runs_dir`` has the runs for, after the
    Markdown of ``changes`` (what changed since the last comparison) if given."""
    runs = load_runs(runs_dir)
    lines = ["# The sweep against the paper, side by side", "",
             f"Made by `python benchmarks/paper/vs_paper.py {runs_dir}"
             + (f" --changes {changes}" if changes is not None else "") + "` from the sweep's held-out "
             "evaluations (100 scenarios per scale, seeds 100000+). The paper's NATU normaliser is "
             "undefined and differs between its tables, so raw NATU is not comparable: compare ranks, "
             "ratios to greedy, LIA minus no-LIA differences and pairwise DRs. Ours: mean ± std over "
             "training seeds; the paper's: its published figures (10 training runs). DR (Table I): the "
             "paper's is the share of scenarios a method is the best of all; ours here is pairwise "
             "against greedy (the report's Table I has both).", ""]
    if changes is not None:
        lines += [Path(changes).read_text().strip(), ""]
    for n in PAPER_TABLE_I_NATU:
        lines += table_one(runs, n) + table_two(runs, n)
    lines += table_three(runs) + table_four(runs)
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("runs_dir", help="a sweep's runs dir (or a report's sweep_data)")
    parser.add_argument("--changes", default=None, help="Markdown put after the introduction")
    parser.add_argument("--out", default=None, help="Markdown file to write (atomically)")
    args = parser.parse_args()
    text = compare(args.runs_dir, args.changes)
    print(text)
    if args.out:
        atomic_write_text(args.out, text + "\n")


if __name__ == "__main__":
    main()
