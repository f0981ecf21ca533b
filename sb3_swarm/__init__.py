"""sb3-swarm: LIA_MADDPG and baselines for robot-swarm dynamic task allocation on SB3."""

from sb3_swarm.envs import (
    SwarmConfig,
    SwarmTaskAllocationEnv,
    SwarmWorld,
    make_config,
    make_swarm_vec_env,
)

__version__ = "0.1.0"
__all__ = ["SwarmConfig", "SwarmTaskAllocationEnv", "SwarmWorld", "make_config",
           "make_swarm_vec_env"]
