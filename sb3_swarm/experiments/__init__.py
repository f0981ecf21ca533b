"""The experiment layer: the quickstart, the sweep of trainings on Ray, and the report of its
run folders (Tables I-IV).

The sweep and the report read run folders through :mod:`sb3_swarm.storage.runs` and never
import the training layer (:mod:`sb3_swarm.zoo`, rl_zoo3, Optuna); they start trainings as
``sb3-swarm train`` subprocesses.
"""
