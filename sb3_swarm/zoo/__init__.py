"""rl_zoo3 integration: the swarm launcher's algorithms, experiment manager and callbacks.

``sb3-swarm train`` (:mod:`sb3_swarm.train`) registers :data:`ZOO_ALGORITHMS` with the zoo
and drives :class:`SwarmExperimentManager`. Add an algorithm with :func:`register_algorithm`.
"""

from sb3_swarm.zoo.algorithms import (
    ZOO_ALGORITHMS,
    ZooAlgorithm,
    register_algorithm,
    register_with_zoo,
    sample_lia_maddpg_params,
)
from sb3_swarm.zoo.callbacks import (
    SwarmCheckpointCallback,
    SwarmEvalCallback,
    TrainingProgressCallback,
    TrialSwarmEvalCallback,
)
from sb3_swarm.zoo.checkpoint import Checkpoint, CheckpointError, read_checkpoint, write_checkpoint
from sb3_swarm.zoo.exp_manager import SwarmExperimentManager, TrainError
from sb3_swarm.zoo.monitor import SwarmVecMonitor

__all__ = [
    "ZOO_ALGORITHMS", "Checkpoint", "CheckpointError", "SwarmCheckpointCallback", "SwarmEvalCallback",
    "SwarmExperimentManager", "SwarmVecMonitor", "TrainError", "TrainingProgressCallback",
    "TrialSwarmEvalCallback", "ZooAlgorithm", "read_checkpoint",
    "register_algorithm", "register_with_zoo", "sample_lia_maddpg_params", "write_checkpoint",
]
