"""Scenario suites, NATU / NATC / DR, and result files."""

from sb3_swarm.evaluation.evaluate import (
    HELD_OUT_FIRST_SEED,
    VALIDATION_FIRST_SEED,
    evaluate_methods,
    run_episode,
    scenario_bounds,
)
from sb3_swarm.evaluation.methods import ModelPolicy, resolve_method
from sb3_swarm.evaluation.report import markdown_table, write_results

__all__ = [
    "HELD_OUT_FIRST_SEED", "VALIDATION_FIRST_SEED", "ModelPolicy",
    "evaluate_methods", "markdown_table", "resolve_method", "run_episode", "scenario_bounds",
    "write_results",
]
