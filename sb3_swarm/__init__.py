"""sb3-swarm: LIA_MADDPG and baselines for robot-swarm dynamic task allocation on SB3."""

from sb3_swarm.envs import (  # noqa: I001
    SwarmConfig,
    SwarmTaskAllocationEnv,
    SwarmWorld,
    make_config,
    make_swarm_vec_env,
)

from sb3_swarm.lia_maddpg import LIA_MADDPG

__version__ = "0.1.0"
__all__ = ["LIA_MADDPG", "SwarmConfig", "SwarmTaskAllocationEnv", "SwarmWorld", "make_config",
           "make_swarm_vec_env"]
