"""LIA_MADDPG: the algorithm, its policy and its joint replay buffer."""

from sb3_swarm.common.buffers import JointReplayBuffer
from sb3_swarm.lia_maddpg.lia_maddpg import LIA_MADDPG
from sb3_swarm.lia_maddpg.policies import LIAPolicy, MlpPolicy

__all__ = ["LIA_MADDPG", "JointReplayBuffer", "LIAPolicy", "MlpPolicy"]
