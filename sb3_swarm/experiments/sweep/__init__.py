"""The paper's experiments by one command: a grid of runs on Ray (``sb3-swarm sweep``)."""

from sb3_swarm.experiments.sweep.runner import execute_heuristics, execute_run, read_done, run_folder
from sb3_swarm.experiments.sweep.spec import AlgorithmSpec, RunSpec, SpecError, SweepSpec, load_spec
from sb3_swarm.experiments.sweep.sweep import SweepResult, run_sweep

__all__ = [
    "AlgorithmSpec", "RunSpec", "SpecError", "SweepResult", "SweepSpec", "execute_heuristics",
    "execute_run", "load_spec", "read_done", "run_folder", "run_sweep",
]
