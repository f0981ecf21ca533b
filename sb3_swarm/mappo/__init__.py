"""MAPPO and LIA_MAPPO: PPO with a shared masked actor and a centralised value function."""

from sb3_swarm.mappo.mappo import LIA_MAPPO, MAPPO, MAPPORolloutBuffer
from sb3_swarm.mappo.policies import MAPPOPolicy, MlpPolicy, ValueNormalizer

__all__ = ["LIA_MAPPO", "MAPPO", "MAPPOPolicy", "MAPPORolloutBuffer", "MlpPolicy", "ValueNormalizer"]
