"""rl_zoo3 integration: the swarm launcher's experiment manager, callbacks and samplers.

``sb3-swarm train`` (:mod:`sb3_swarm.train`) registers :data:`sb3_swarm.algorithms.ALGORITHMS`
with the zoo (:func:`sb3_swarm.zoo.registration.register_with_zoo`) and drives
:class:`sb3_swarm.zoo.exp_manager.SwarmExperimentManager`. This package's face imports neither
rl_zoo3 nor Optuna; those two modules do.
"""

from sb3_swarm.zoo.callbacks import (
    SwarmCheckpointCallback,
    SwarmEvalCallback,
    TrainingProgressCallback,
    TrialSwarmEvalCallback,
)
from sb3_swarm.zoo.monitor import SwarmVecMonitor

__all__ = [
    "SwarmCheckpointCallback", "SwarmEvalCallback", "SwarmVecMonitor", "TrainingProgressCallback",
    "TrialSwarmEvalCallback",
]
