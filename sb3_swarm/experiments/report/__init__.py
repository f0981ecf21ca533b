"""Tables I-IV of the paper and their figures from a sweep's runs dir (``sb3-swarm report``)."""

from sb3_swarm.experiments.report.collect import RunsDir, load_runs
from sb3_swarm.experiments.report.report import to_latex, to_markdown, write_report
from sb3_swarm.experiments.report.tables import Stat, Table, seed_stat

__all__ = ["RunsDir", "Stat", "Table", "load_runs", "seed_stat", "to_latex", "to_markdown", "write_report"]
