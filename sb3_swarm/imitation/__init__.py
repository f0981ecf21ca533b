"""Imitation of a heuristic teacher (DAgger), above the heuristics and the evaluation: the
actor of an SB3 model learns the teacher's choices before (or instead of) reinforcement."""

from sb3_swarm.imitation.dagger import (
    ActorPolicy,
    DAggerConfig,
    check_imitation_settings,
    dagger,
    imitate,
)
from sb3_swarm.imitation.warm_start import warm_start_comm

__all__ = ["ActorPolicy", "DAggerConfig", "check_imitation_settings", "dagger", "imitate",
           "warm_start_comm"]
