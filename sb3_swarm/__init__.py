"""sb3-swarm: LIA_MADDPG and baselines for robot-swarm dynamic task allocation on SB3."""

from sb3_swarm.envs import (  # noqa: I001
    SwarmConfig,
    SwarmTaskAllocationEnv,
    SwarmWorld,
    make_config,
    make_swarm_vec_env,
)

from sb3_swarm.lia_maddpg import LIA_MADDPG
from sb3_swarm.linda_qmix import LINDA_QMIX
from sb3_swarm.maac import LIA_MAAC, MAAC
from sb3_swarm.mappo import LIA_MAPPO, MAPPO
from sb3_swarm.qmix import QMIX

__version__ = "0.1.0"
__all__ = ["LIA_MAAC", "LIA_MADDPG", "LIA_MAPPO", "LINDA_QMIX", "MAAC", "MAPPO", "QMIX", "SwarmConfig",
           "SwarmTaskAllocationEnv", "SwarmWorld", "make_config", "make_swarm_vec_env"]
