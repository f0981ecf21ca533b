"""Result files of ``evaluate``, written atomically."""

from __future__ import annotations

import csv
import io
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and ``os.replace``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", newline="") as handle:
            handle.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def csv_text(rows: list[dict], columns: Sequence[str]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(columns), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({key: row[key] for key in columns})
    return buffer.getvalue()


def markdown_table(summary: list[dict]) -> str:
    """The summary as a Markdown table."""
    head = ("| method | NATU | NATC | DR | DR vs greedy | bound | overfull | utility |\n"
            "|---|---|---|---|---|---|---|---|\n")
    lines = [
        f"| {r['method']} | {r['natu_mean']:.3f} ± {r['natu_std']:.3f} | "
        f"{r['natc_mean']:.3f} ± {r['natc_std']:.3f} | {r['dr']:.2f} | {r['dr_vs_greedy']:.2f} | "
        f"{r['bound_rate_mean']:.3f} | {r['overfull_mean']:.2f} | {r['utility_mean']:.2f} |"
        for r in summary]
    return head + "\n".join(lines) + "\n"


def write_results(out_dir: str | Path, scenario_rows: list[dict], summary: list[dict],
                  title: str) -> None:
    """``scenarios.csv``, ``summary.csv`` and ``summary.md`` in ``out_dir``."""
    from sb3_swarm.evaluation.evaluate import SCENARIO_COLUMNS, SUMMARY_COLUMNS

    out = Path(out_dir)
    atomic_write_text(out / "scenarios.csv", csv_text(scenario_rows, SCENARIO_COLUMNS))
    atomic_write_text(out / "summary.csv", csv_text(summary, SUMMARY_COLUMNS))
    atomic_write_text(out / "summary.md", f"# {title}\n\n" + markdown_table(summary))
