"""LINDA_QMIX: QMIX with LINDA awareness of the alpha nearest neighbours."""

from sb3_swarm.linda_qmix.linda_qmix import LINDA_QMIX
from sb3_swarm.linda_qmix.policies import AwareQNetwork, LINDAPolicy, MlpPolicy

__all__ = ["LINDA_QMIX", "AwareQNetwork", "LINDAPolicy", "MlpPolicy"]
