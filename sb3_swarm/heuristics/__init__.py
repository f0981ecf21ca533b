"""Heuristic policies, the utility bound and policy improvement (Alg. 2)."""

from sb3_swarm.heuristics.bound import least_travel, utility_bound
from sb3_swarm.heuristics.policies import (
    GreedyPolicy,
    OraclePolicy,
    PolicyImprovement,
    RandomPolicy,
    SwarmPolicy,
    deviation_probability,
    greedy_scores,
)

__all__ = [
    "GreedyPolicy", "OraclePolicy", "PolicyImprovement", "RandomPolicy", "SwarmPolicy",
    "deviation_probability", "greedy_scores", "least_travel", "utility_bound",
]
