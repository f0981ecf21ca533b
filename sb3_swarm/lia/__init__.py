"""The LIA module: related-robot sets, eq. 16 weights, eq. 14-15 aggregates."""

from sb3_swarm.lia.aggregation import (
    aggregate,
    lia_weights,
    mean_weights,
    nearest_robots,
    pairwise_distances,
    related_set,
)

__all__ = ["aggregate", "lia_weights", "mean_weights", "nearest_robots",
           "pairwise_distances", "related_set"]
