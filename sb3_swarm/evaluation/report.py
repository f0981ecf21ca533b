"""Result files of ``evaluate``, written atomically."""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from sb3_swarm.evaluation.methods import split_method
from sb3_swarm.storage.files import atomic_write_text


def csv_text(rows: list[dict], columns: Sequence[str]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(columns), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({key: row[key] for key in columns})
    return buffer.getvalue()


LEGEND = """\
NATU: utility U over the clairvoyant bound U* of the same scenario (1 is the bound; mean ± std
over scenarios). NATC: mean binding step / max_cycles (lower binds sooner; a robot never bound
counts max_cycles). DR: share of scenarios in which the method has the highest U of the methods
in the table (ties split; the oracle is a reference, not a contestant: -). DR vs greedy: share
of scenarios in which it beats greedy (ties count half). bound: share of robots bound at the
end. overfull: robots per scenario that bound to an already full task (unpaid). utility: U,
the robots' task rewards minus their travel / L. +pi: with policy improvement (Alg. 2).
+cbaa: the model's log-probabilities as bids in cbaa's rounds (learned bids, cbaa's messages).
+price: the same bids as values in the price auction's rounds (price_auction's messages).
"""


RUN_FILE = re.compile(r"best_model|N\d+-M\d+")  # the model files of a train run folder


def method_order(methods: Sequence[str]) -> list[str]:
    """``methods`` with the heuristics first, weakest to strongest (the ladder of
    :data:`~sb3_swarm.heuristics.LADDER`, each followed by its ``+pi``), then the others in
    the order given."""
    from sb3_swarm.heuristics import LADDER

    def key(item: tuple[int, str]) -> tuple:
        index, method = item
        base, suffixes = split_method(method)
        base = base.partition(":")[0]
        return (0, LADDER.index(base), suffixes, index) if base in LADDER else (1, index)

    return [method for _, method in sorted(enumerate(methods), key=key)]


def short_names(methods: Sequence[str]) -> dict[str, str]:
    """A short row label per method: a model path becomes its file name without ``.zip``
    (with its folders where two models would read the same, and for the files ``sb3-swarm
    train`` names after the run, ``ALGO/ENV_ID/best_model`` and ``ALGO/ENV_ID/ENV``), ``+cbaa``,
    ``+price`` and ``+pi`` kept."""
    models = {}
    for method in methods:
        base, suffixes = split_method(method)
        path = base.rpartition(":")[2]
        if path.endswith(".zip"):
            models[method] = (Path(path).with_suffix("").parts, suffixes)
    paths = {parts for parts, _ in models.values()}
    others = {method for method in methods if method not in models}

    def label(parts: tuple[str, ...], depth: int) -> str:
        return "/".join(parts[-max(depth, 3 if RUN_FILE.fullmatch(parts[-1]) else 1):])

    def clash(depth: int) -> bool:
        labels = {label(parts, depth) for parts in paths}
        return len(labels) < len(paths) or bool(labels & others)

    depth = 1
    while paths and clash(depth) and depth < max(map(len, paths)):
        depth += 1
    if paths and clash(depth):
        return {method: method for method in methods}
    return {method: label(models[method][0], depth) + models[method][1]
            if method in models else method for method in methods}


def _number(value: float, digits: int, spread: float | None = None) -> str:
    if value is None or not np.isfinite(value):
        return "-"
    if spread is None or not np.isfinite(spread):
        return f"{value:.{digits}f}"
    return f"{value:.{digits}f} ± {spread:.{digits}f}"


def markdown_table(summary: list[dict]) -> str:
    """The summary as a Markdown table: the ladder's heuristics first, weakest to strongest,
    model rows by short name with their paths below it, ``-`` where a figure does not apply."""
    by_method = {row["method"]: row for row in summary}
    order = method_order(list(by_method))
    labels = short_names(order)
    head = ("| method | NATU | NATC | DR | DR vs greedy | bound | overfull | utility |\n"
            "|---|---|---|---|---|---|---|---|\n")
    lines = []
    for method in order:
        r = by_method[method]
        lines.append(
            f"| {labels[method]} | {_number(r['natu_mean'], 3, r['natu_std'])} | "
            f"{_number(r['natc_mean'], 3, r['natc_std'])} | {_number(r['dr'], 2)} | "
            f"{_number(r['dr_vs_greedy'], 2)} | {_number(r['bound_rate_mean'], 3)} | "
            f"{_number(r['overfull_mean'], 2)} | {_number(r['utility_mean'], 2)} |")
    paths = {}
    for method in order:
        if labels[method] != method:
            path, suffixes = split_method(method)
            paths.setdefault(labels[method].removesuffix(suffixes), path)
    notes = "".join(f"- `{label}`: `{path}`\n" for label, path in paths.items())
    return head + "\n".join(lines) + "\n" + (f"\n{notes}" if notes else "")


def write_results(out_dir: str | Path, scenario_rows: list[dict], summary: list[dict],
                  title: str) -> None:
    """``scenarios.csv``, ``summary.csv`` and ``summary.md`` in ``out_dir``."""
    from sb3_swarm.evaluation.evaluate import SCENARIO_COLUMNS, SUMMARY_COLUMNS

    out = Path(out_dir)
    atomic_write_text(out / "scenarios.csv", csv_text(scenario_rows, SCENARIO_COLUMNS))
    atomic_write_text(out / "summary.csv", csv_text(summary, SUMMARY_COLUMNS))
    atomic_write_text(out / "summary.md", f"# {title}\n\n{markdown_table(summary)}\n{LEGEND}")
