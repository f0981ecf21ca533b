"""Relabel a sweep's runs of one algorithm as another name, keeping what they were.

    python benchmarks/paper/relabel_runs.py runs/session dqn dqn_mlp

For runs whose algorithm's yaml changed after they ran: the session's ``dqn``, ``ppo`` and
``ddpg`` runs were trained on a flat MLP, which zoo_configs/{dqn,ppo,ddpg}_mlp.yml now hold,
while zoo_configs/{dqn,ppo,ddpg}.yml took the per-task encoder. Each ``RUNS/OLD/<scale>/seed<k>``
moves to ``RUNS/NEW/...``; its ``done.json`` gets ``algo: NEW`` and ``relabelled_from: OLD``;
the method column of its evaluations (``OLD``, ``OLD+pi``) becomes ``NEW``, ``NEW+pi``.
Nothing is retrained or re-evaluated.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
from pathlib import Path

from sb3_swarm.storage.files import atomic_write_text, move_into_place
from sb3_swarm.storage.runs import DONE


def _relabel_csv(path: Path, names: dict[str, str]) -> None:
    with open(path, newline="") as handle:
        reader = csv.DictReader(handle)
        rows, columns = list(reader), reader.fieldnames
    for row in rows:
        row["method"] = names.get(row["method"], row["method"])
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(path, buffer.getvalue())


def relabel(runs_dir: Path, old: str, new: str) -> list[Path]:
    """Move and relabel every run of ``old`` under ``runs_dir``; return the new run folders."""
    source, target = runs_dir / old, runs_dir / new
    if target.exists():
        raise SystemExit(f"{target} exists already")
    if not source.is_dir():
        raise SystemExit(f"no runs of {old} in {runs_dir}")
    move_into_place(source, target)
    names = {old: new, f"{old}+pi": f"{new}+pi"}
    folders = sorted(target.glob("*/seed*"))
    for folder in folders:
        done = json.loads((folder / DONE).read_text())
        done.update(algo=new, relabelled_from=old)
        atomic_write_text(folder / DONE, json.dumps(done, indent=2, sort_keys=True) + "\n")
        for table in (*folder.glob("eval/*/scenarios.csv"), *folder.glob("eval/*/summary.csv")):
            _relabel_csv(table, names)
        for summary in folder.glob("eval/*/summary.md"):
            text = summary.read_text()
            for before, after in sorted(names.items(), key=lambda item: -len(item[0])):
                text = text.replace(f"| {before} |", f"| {after} |")
            atomic_write_text(summary, text)
    return folders


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("runs_dir", type=Path, help="a sweep's runs dir")
    parser.add_argument("old", help="the algorithm name the runs carry")
    parser.add_argument("new", help="the name to give them")
    args = parser.parse_args()
    for folder in relabel(args.runs_dir, args.old, args.new):
        print(f"{folder}: {args.old} -> {args.new}")


if __name__ == "__main__":
    main()
