"""The swarm world, its PettingZoo env and its SB3 vectorization."""

from sb3_swarm.envs.config import PRESETS, ConfigError, SwarmConfig, make_config, parse_preset
from sb3_swarm.envs.layout import OBS_LAYOUT_VERSION, observation_layout, observation_size
from sb3_swarm.envs.swarm_env import SwarmTaskAllocationEnv, env, parallel_env, raw_env
from sb3_swarm.envs.vec_env import SwarmVecEnv, make_swarm_vec_env
from sb3_swarm.envs.world import SwarmWorld, WorldSnapshot

__all__ = [
    "PRESETS", "ConfigError", "OBS_LAYOUT_VERSION", "SwarmConfig", "SwarmTaskAllocationEnv",
    "SwarmVecEnv", "SwarmWorld", "WorldSnapshot", "env", "make_config", "make_swarm_vec_env",
    "observation_layout", "observation_size", "parallel_env", "parse_preset", "raw_env",
]
