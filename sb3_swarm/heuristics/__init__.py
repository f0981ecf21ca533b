"""Heuristic policies, the utility bound and policy improvement (Alg. 2)."""

from sb3_swarm.heuristics.auction import (
    CBAAPolicy,
    LocalAuctionPolicy,
    cbaa_choices,
    local_auction_choices,
)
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
from sb3_swarm.heuristics.price_auction import PriceAuctionPolicy, price_auction_choices
from sb3_swarm.heuristics.registry import HEURISTICS, LADDER, is_heuristic, make_heuristic

__all__ = [
    "CBAAPolicy", "GreedyPolicy", "HEURISTICS", "LADDER", "LocalAuctionPolicy", "OraclePolicy",
    "PolicyImprovement", "PriceAuctionPolicy", "RandomPolicy", "SwarmPolicy", "cbaa_choices",
    "deviation_probability", "greedy_scores", "is_heuristic", "least_travel",
    "local_auction_choices", "make_heuristic", "price_auction_choices", "utility_bound",
]
