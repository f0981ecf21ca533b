"""``sb3-swarm report RUNS_DIR --out DIR``: Tables I-IV (Markdown and LaTeX) and figures.

Writes ``report.md`` (every table, the run folders it used, the figures), ``tables.tex``
(booktabs tables, the run folders as comments) and ``plots/*.png``, each atomically; with
``--copy-data`` also ``sweep_data/``, the runs' results it was made from.
"""

from __future__ import annotations

import warnings
from pathlib import Path

from sb3_swarm.experiments.report import plots
from sb3_swarm.experiments.report.collect import RunsDir, copy_inputs, load_runs
from sb3_swarm.experiments.report.tables import TABLES, Stat, Table
from sb3_swarm.storage.files import atomic_write_text

DATA_DIR = "sweep_data"  # the copied runs' results in a report's folder (``copy_data``)


def _headers(table: Table) -> list[str]:
    heads = []
    for k, name in enumerate(table.columns):
        if any(isinstance(row[k], Stat) for row in table.rows):
            heads += [f"{name} mean ± std", f"{name} IQM [95 % CI]"]
        else:
            heads.append(name)
    return heads


def _cells(table: Table, row: list, latex: bool) -> list[str]:
    cells = []
    for k, value in enumerate(row):
        stat_column = any(isinstance(r[k], Stat) for r in table.rows)
        if isinstance(value, Stat) and value.n == 1:  # one evaluation: no spread over seeds
            cells += [f"{value.mean:.3f}", "-"]
        elif isinstance(value, Stat):
            pm = r"$\pm$" if latex else "±"
            cells += [f"{value.mean:.3f} {pm} {value.std:.3f}",
                      f"{value.iqm:.3f} [{value.low:.3f}, {value.high:.3f}]"]
        else:
            text = str(value).replace("_", r"\_") if latex else str(value)
            cells += [text, text] if stat_column else [text]
    return cells


def to_markdown(table: Table) -> str:
    """The table as Markdown, followed by the run folders it used."""
    heads = _headers(table)
    lines = [f"## Table {table.number}: {table.title}", "",
             "| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    lines += ["| " + " | ".join(_cells(table, row, latex=False)) + " |" for row in table.rows]
    sources = list(dict.fromkeys(table.sources))
    lines += ["", f"Runs used ({len(sources)}): " + ", ".join(f"`{s}`" for s in sources), ""]
    return "\n".join(lines)


def to_latex(table: Table) -> str:
    """The table as a booktabs ``tabular``, with the run folders as comments."""
    heads = [h.replace("±", r"$\pm$").replace("%", r"\%").replace("_", r"\_") for h in _headers(table)]
    lines = [f"% Table {table.number}: {table.title}"]
    lines += [f"% run: {source}" for source in dict.fromkeys(table.sources)]
    lines += [r"\begin{table}[t]", r"\centering", rf"\caption{{{table.title}}}",
              rf"\begin{{tabular}}{{l{'c' * (len(heads) - 1)}}}", r"\toprule",
              " & ".join(heads) + r" \\", r"\midrule"]
    lines += [" & ".join(_cells(table, row, latex=True)) + r" \\" for row in table.rows]
    lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}", ""]
    return "\n".join(lines)


def write_report(runs_dir: str | Path, out: str | Path, reps: int = 2000,
                 copy_data: bool = False) -> dict[str, Table | str]:
    """Write the report of ``runs_dir`` into ``out``; return each table, or why it was skipped.

    ``reps`` is the number of bootstrap resamples of every confidence interval. With
    ``copy_data`` the runs' results (:func:`~sb3_swarm.experiments.report.collect.copy_inputs`) are first
    copied into ``out/sweep_data`` and the report is made from that copy, so that it ships with
    what it was made from.
    """
    try:
        import rliable  # noqa: F401
    except ImportError:
        raise ValueError("sb3-swarm report needs rliable: pip install 'sb3-swarm[report]'") from None
    with warnings.catch_warnings():  # arch's bootstrap warns about rliable's random_state
        warnings.simplefilter("ignore", FutureWarning)
        if copy_data:
            copy_inputs(runs_dir, Path(out) / DATA_DIR)
            runs_dir = Path(out) / DATA_DIR
        return _write_report(load_runs(runs_dir), str(runs_dir), Path(out), reps)


def _write_report(runs: RunsDir, name: str, out: Path, reps: int) -> dict[str, Table | str]:
    results: dict[str, Table | str] = {}
    markdown = [f"# Report of {name}", "",
                "Over training seeds: mean ± std, and the IQM with its 95 % stratified-bootstrap "
                f"confidence interval (rliable, {reps} resamples). NATU and NATC of a run are its "
                "means over the held-out scenarios; heuristics have one evaluation.", ""]
    if runs.incomplete:
        markdown += [f"Unfinished runs left out ({len(runs.incomplete)}): "
                     + ", ".join(f"`{f}`" for f in runs.incomplete), ""]
    latex = []
    for number, (build, reason) in TABLES.items():
        table = build(runs, reps)
        if table is None:
            results[number] = f"Table {number} skipped: {reason}"
            markdown += [f"## Table {number}", "", results[number] + ".", ""]
        else:
            results[number] = table
            markdown.append(to_markdown(table))
            latex.append(to_latex(table))
    colors = plots.method_colors(runs)
    figures = [plots.learning_curves(runs, out / "plots" / "learning_curves.png", reps),
               plots.performance_profile(runs, out / "plots" / "performance_profile.png", reps)]
    for number, scale_column, dr_column, title in (("I", 0, 5, "DR, best of all methods"),
                                                   ("III", 1, 6, "DR vs greedy (scalability)")):
        if isinstance(results[number], Table):
            figures.append(plots.dr_bars(results[number], out / "plots" / f"dr_table_{number}.png",
                                         scale_column, dr_column, title, colors))
    markdown += ["## Figures", ""] + [f"![{p.stem}](plots/{p.name})" for p in figures if p is not None]
    atomic_write_text(out / "report.md", "\n".join(markdown) + "\n")
    atomic_write_text(out / "tables.tex", "\n".join(latex))
    return results
