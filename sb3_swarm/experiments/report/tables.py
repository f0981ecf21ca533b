"""The paper's Tables I-IV over training seeds: mean ± std and IQM with 95 % CIs (rliable).

- I: every method per training scale (NATU, NATC, DR as the share of scenarios in which the
  method is the best of all methods but the oracle, per training seed), the heuristics in the
  ladder's order (:data:`~sb3_swarm.heuristics.LADDER`, weakest to strongest);
- II: LIA vs its no-LIA twin (DR pairwise: the share of scenarios it beats the twin), each pair
  with the critic inputs both get besides LIA (:data:`LIA_PAIRS`);
- III: models run at scales they were not trained at, against greedy (DR vs greedy), beside
  the heuristics at each scale;
- IV: with and without policy improvement (DR pairwise: ``+pi`` against the policy alone).

A learned method's figure is one value per training seed (its mean over the held-out
scenarios); a heuristic's is that of its one evaluation (DR: per training seed, as its
contest depends on the learned runs).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from sb3_swarm.envs.config import parse_preset
from sb3_swarm.evaluation.report import method_order
from sb3_swarm.experiments.report.collect import Evaluation, RunsDir
from sb3_swarm.heuristics import LADDER

#: (LIA method, its no-LIA twin, the critic inputs of the two besides LIA) of Table II: a pair
#: differs by LIA alone unless its inputs say otherwise.
LIA_PAIRS = (
    ("lia_maddpg_paper", "maddpg_paper", "neither extra input (the paper's critic)"),
    ("lia_maddpg", "maddpg_extra", "both extra inputs (chosen task's features, closer competitors)"),
    ("lia_maddpg", "maddpg", "unequal: the chosen task's features; closer competitors for LIA only"),
    ("lia_mappo", "mappo", "the same (o_i and the aggregate or pooled state)"),
    ("lia_maac", "maac", "the same (the chosen task's features)"),
)
BASELINES = LADDER  # the heuristics' rows, weakest to strongest
REFERENCE = "oracle"  # DR leaves it out of the contest (docs/design.md §6)
BOOTSTRAP_SEED = 0


def heuristic_rows(evaluation: Evaluation) -> list[str]:
    """The heuristics of a heuristics evaluation in the ladder's order (``cbaa:rounds=3`` where
    ``cbaa`` stands)."""
    return [m for m in method_order(list(evaluation.utility)) if m.partition(":")[0] in LADDER]


def _contests(method: str) -> bool:
    return method.partition(":")[0] != REFERENCE


@dataclass(frozen=True)
class Stat:
    """A figure over training seeds: mean, std, IQM and its 95 % stratified-bootstrap CI."""

    n: int
    mean: float
    std: float
    iqm: float
    low: float
    high: float


@contextmanager
def seeded_bootstrap() -> Iterator[None]:
    """Seed numpy's global stream for a block, then restore it.

    rliable's stratified resampling draws from ``np.random`` whatever ``random_state`` says, so
    this is what makes every confidence interval reproducible; the caller's stream is untouched.
    """
    state = np.random.get_state()
    np.random.seed(BOOTSTRAP_SEED)
    try:
        yield
    finally:
        np.random.set_state(state)


def seed_stat(values: list[float] | np.ndarray, reps: int = 2000) -> Stat:
    """:class:`Stat` of per-seed values; the IQM and its CI come from rliable."""
    from rliable import library, metrics

    values = np.asarray(values, dtype=float)
    if len(values) < 2:
        value = float(values[0])
        return Stat(len(values), value, 0.0, value, value, value)
    with seeded_bootstrap():
        point, interval = library.get_interval_estimates(
            {"x": values.reshape(-1, 1)}, lambda scores: np.array([metrics.aggregate_iqm(scores)]),
            reps=reps)
    return Stat(len(values), float(values.mean()), float(values.std()), float(point["x"][0]),
                float(interval["x"][0, 0]), float(interval["x"][1, 0]))


@dataclass
class Table:
    """A report table: cells are strings, numbers or :class:`Stat` (shown as two columns)."""

    number: str
    title: str
    columns: list[str]
    rows: list[list] = field(default_factory=list)
    sources: list[str] = field(default_factory=list)


def pairwise_dr(mine: np.ndarray, other: np.ndarray) -> float:
    """Share of scenarios where ``mine`` has the higher utility, ties counting half."""
    return float(np.mean(np.where(mine > other, 1.0, np.where(mine == other, 0.5, 0.0))))


def best_of_all_dr(utilities: dict[str, np.ndarray]) -> dict[str, float]:
    """Each method's share of scenarios in which it has the highest utility, ties split."""
    names = list(utilities)
    table = np.stack([utilities[m] for m in names])
    best = table == table.max(axis=0, keepdims=True)
    share = (best / best.sum(axis=0, keepdims=True)).mean(axis=1)
    return dict(zip(names, map(float, share)))


def _by_n(scales):
    return sorted(scales, key=parse_preset)


def table_one(runs: RunsDir, reps: int) -> Table | None:
    """Table I: all methods per training scale."""
    table = Table("I", "All methods at each training scale (DR: best of all methods but the oracle; "
                  "DR vs greedy: pairwise; budget and training wall-clock: mean over seeds)",
                  ["scale", "method", "seeds", "NATU", "NATC", "DR", "DR vs greedy", "timesteps",
                   "train min"])
    for scale in runs.train_scales():
        baseline = runs.heuristics.get(scale)
        learned = {algo: runs.seeds(algo, scale) for algo in runs.algorithms()}
        learned = {algo: seeds for algo, seeds in learned.items() if seeds}
        dr: dict[str, list[float]] = {}
        for seed in sorted({s for seeds in learned.values() for s in seeds}):
            contest = {algo: seeds[seed].evals[scale].utility[algo] for algo, seeds in learned.items()
                       if seed in seeds}
            if baseline is not None:
                contest.update({m: baseline.utility[m] for m in heuristic_rows(baseline)
                                if _contests(m)})
            for method, share in best_of_all_dr(contest).items():
                dr.setdefault(method, []).append(share)
        greedy = baseline.utility.get("greedy") if baseline is not None else None
        for algo, seeds in learned.items():
            evals = [run.evals[scale] for run in seeds.values()]
            vs_greedy = (seed_stat([pairwise_dr(e.utility[algo], greedy) for e in evals], reps)
                         if greedy is not None else "-")
            done = [run.done for run in seeds.values()]
            table.rows.append([scale, algo, len(evals),
                               seed_stat([np.nanmean(e.natu[algo]) for e in evals], reps),
                               seed_stat([np.mean(e.natc[algo]) for e in evals], reps),
                               seed_stat(dr[algo], reps), vs_greedy,
                               int(np.mean([d["timesteps"] for d in done])),
                               round(float(np.mean([d["train_wall_clock_s"] for d in done])) / 60, 1)])
            table.sources += [run.folder for run in seeds.values()]
        if baseline is not None:
            for method in heuristic_rows(baseline):
                vs_greedy = (seed_stat([pairwise_dr(baseline.utility[method], greedy)])
                             if greedy is not None else "-")
                table.rows.append([scale, method, "-", seed_stat([np.nanmean(baseline.natu[method])]),
                                   seed_stat([np.mean(baseline.natc[method])]),
                                   seed_stat(dr[method], reps) if method in dr else "-", vs_greedy, "-", "-"])
            table.sources.append(baseline.folder)
    return table if table.rows else None


def _pairwise_rows(table: Table, scale: str, pairs: list[tuple[str, dict, str, dict]], reps: int) -> None:
    """Rows of two methods compared scenario by scenario on the evaluations of common seeds.

    ``pairs``: ``(method, {seed: Evaluation}, twin, {seed: Evaluation})``.
    """
    for method, evals, twin, twin_evals in pairs:
        common = sorted(set(evals) & set(twin_evals))
        if not common:
            continue
        wins = [pairwise_dr(evals[s].utility[method], twin_evals[s].utility[twin]) for s in common]
        for name, source, dr in ((method, evals, wins), (twin, twin_evals, [1 - w for w in wins])):
            table.rows.append([scale, name, len(common),
                               seed_stat([np.nanmean(source[s].natu[name]) for s in common], reps),
                               seed_stat([np.mean(source[s].natc[name]) for s in common], reps),
                               seed_stat(dr, reps)])


def table_two(runs: RunsDir, reps: int) -> Table | None:
    """Table II: each LIA method against its no-LIA twin, at each training scale."""
    table = Table("II", "LIA against no LIA, with the critic inputs both get besides LIA (DR: "
                  "pairwise, LIA method vs its twin)",
                  ["scale", "method", "seeds", "NATU", "NATC", "DR", "critic inputs"])
    for scale in runs.train_scales():
        for lia, twin, inputs in LIA_PAIRS:
            mine, theirs = runs.seeds(lia, scale), runs.seeds(twin, scale)
            if mine and theirs:
                start = len(table.rows)
                _pairwise_rows(table, scale, [(lia, {s: r.evals[scale] for s, r in mine.items()}, twin,
                                               {s: r.evals[scale] for s, r in theirs.items()})], reps)
                for row in table.rows[start:]:
                    row.append(inputs)
                table.sources += [r.folder for r in (*mine.values(), *theirs.values())]
    return table if table.rows else None


def table_three(runs: RunsDir, reps: int) -> Table | None:
    """Table III: models run at every scale they were evaluated at, against greedy."""
    table = Table("III", "Scalability: trained at one scale, run at others (DR: pairwise vs greedy)",
                  ["trained", "scale", "method", "seeds", "NATU", "NATC", "DR vs greedy"])
    for train_scale in runs.train_scales():
        evaluated = {algo: runs.seeds(algo, train_scale) for algo in runs.algorithms()}
        evaluated = {algo: seeds for algo, seeds in evaluated.items()
                     if len({s for run in seeds.values() for s in run.evals}) > 1}
        scales = _by_n({s for seeds in evaluated.values() for run in seeds.values() for s in run.evals})
        for scale in scales:
            baseline = runs.heuristics.get(scale)
            if baseline is not None:
                for method in heuristic_rows(baseline):
                    table.rows.append([train_scale, scale, method, "-",
                                       seed_stat([np.nanmean(baseline.natu[method])]),
                                       seed_stat([np.mean(baseline.natc[method])]),
                                       seed_stat([pairwise_dr(baseline.utility[method],
                                                              baseline.utility["greedy"])])])
                table.sources.append(baseline.folder)
            for algo, seeds in evaluated.items():
                evals = [run.evals[scale] for run in seeds.values() if scale in run.evals]
                if not evals:
                    continue
                table.rows.append([train_scale, scale, algo, len(evals),
                                   seed_stat([np.nanmean(e.natu[algo]) for e in evals], reps),
                                   seed_stat([np.mean(e.natc[algo]) for e in evals], reps),
                                   seed_stat([pairwise_dr(e.utility[algo], e.utility["greedy"])
                                              for e in evals], reps)])
                table.sources += [e.folder for e in evals]
    return table if table.rows else None


def table_four(runs: RunsDir, reps: int) -> Table | None:
    """Table IV: each learned method with and without policy improvement, at its training scale."""
    table = Table("IV", "With and without policy improvement (DR: pairwise, +pi vs the policy alone)",
                  ["scale", "method", "seeds", "NATU", "NATC", "DR"])
    for scale in runs.train_scales():
        for algo in runs.algorithms():
            seeds = runs.seeds(algo, scale)
            if seeds:
                evals = {s: run.evals[scale] for s, run in seeds.items()}
                _pairwise_rows(table, scale, [(f"{algo}+pi", evals, algo, evals)], reps)
                table.sources += [run.folder for run in seeds.values()]
    return table if table.rows else None


TABLES = {"I": (table_one, "no finished runs"),
          "II": (table_two, "no LIA / no-LIA pair (" + ", ".join(f"{a} + {b}" for a, b, _ in LIA_PAIRS)
                 + ") trained at the same scale"),
          "III": (table_three, "no run was evaluated at a scale other than its own (scalability entries)"),
          "IV": (table_four, "no finished runs")}
