"""The committed session report (``benchmarks/paper/session``) is what its committed data makes."""

import importlib.util
from pathlib import Path

import pytest

pytest.importorskip("rliable")

ROOT = Path(__file__).resolve().parents[1]
SESSION = ROOT / "benchmarks" / "paper" / "session"
DATA = "benchmarks/paper/session/sweep_data"  # as the report's command names it


def test_committed_tables_are_remade_by_the_committed_data():
    from sb3_swarm.experiments.report import load_runs, to_markdown
    from sb3_swarm.experiments.report.tables import TABLES

    runs = load_runs(ROOT / DATA)
    report = (SESSION / "report.md").read_text()
    assert report.startswith(f"# Report of {DATA}\n")
    for number, (build, _) in TABLES.items():
        table = build(runs, 2000)  # the report's resamples: the same CIs, digit for digit
        assert table is not None and to_markdown(table) in report, f"Table {number} differs"


def test_committed_comparison_with_the_paper_is_remade_by_the_committed_data(monkeypatch):
    spec = importlib.util.spec_from_file_location("vs_paper", ROOT / "benchmarks" / "paper" / "vs_paper.py")
    vs_paper = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(vs_paper)
    monkeypatch.chdir(ROOT)
    changes = "benchmarks/paper/session/changes.md"
    assert vs_paper.compare(DATA, changes) + "\n" == (SESSION / "vs_paper.md").read_text()


def test_no_committed_result_comes_from_a_capped_run_or_names_this_machine():
    import json
    import os
    import shlex

    for done_path in (ROOT / DATA).glob("*/*/seed*/done.json"):
        done = json.loads(done_path.read_text())
        assert not done["capped"] and done["timesteps"] == done["budget"], done_path
        assert not any(os.path.isabs(word) for word in shlex.split(done["command"])), done_path
