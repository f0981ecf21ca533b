"""MAAC and LIA_MAAC: Actor-Attention-Critic with dense or related-set attention."""

from sb3_swarm.maac.maac import LIA_MAAC, MAAC
from sb3_swarm.maac.policies import AttentionCritic, MAACPolicy, MlpPolicy

__all__ = ["LIA_MAAC", "MAAC", "AttentionCritic", "MAACPolicy", "MlpPolicy"]
