"""Imitation of a heuristic teacher (DAgger), above the heuristics and the evaluation: the
actor of an SB3 model learns the teacher's choices before (or instead of) reinforcement; then
evolution strategies can fine-tune it on the swarm's return."""

from sb3_swarm.imitation.dagger import (
    ActorPolicy,
    DAggerConfig,
    check_imitation_settings,
    dagger,
    imitate,
)
from sb3_swarm.imitation.evolution import EvolutionConfig, evolve, evolve_model
from sb3_swarm.imitation.warm_start import warm_start_comm

__all__ = ["ActorPolicy", "DAggerConfig", "EvolutionConfig", "check_imitation_settings", "dagger",
           "evolve", "evolve_model", "imitate", "warm_start_comm"]
