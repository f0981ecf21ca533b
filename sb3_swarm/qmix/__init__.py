"""QMIX: a shared agent Q network and a monotonic mixer that works at any swarm size."""

from sb3_swarm.qmix.policies import AgentQNetwork, MlpPolicy, MonotonicMixer, QMIXPolicy
from sb3_swarm.qmix.qmix import QMIX

__all__ = ["QMIX", "AgentQNetwork", "MlpPolicy", "MonotonicMixer", "QMIXPolicy"]
