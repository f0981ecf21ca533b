"""The observation layout: the one source of every offset into a robot's observation vector.

Torch code reads observations through :class:`sb3_swarm.common.observation.ObservationView`,
which takes its offsets from here.
"""

from __future__ import annotations

from sb3_swarm.envs.config import SwarmConfig

#: The current observation layout (``SwarmConfig.obs_layout`` selects one of LAYOUT_TASK_FEATURES).
OBS_LAYOUT_VERSION = "v2"
SPEED_SCALE = 5.0  # m/s, the normaliser of speeds and velocities in observations
OBS_BOUND = 2.0  # every observation feature lies in [-OBS_BOUND, OBS_BOUND]
#: The per-task block of each layout; ``valid`` is always last, ``distance`` always 7th.
LAYOUT_TASK_FEATURES = {
    "v1": ("rel_x", "rel_y", "rel_vx", "rel_vy", "cos_dheading", "sin_dheading",
           "distance", "bound_fraction", "reward", "valid"),
    "v2": ("rel_x", "rel_y", "rel_vx", "rel_vy", "cos_dheading", "sin_dheading",
           "distance", "bound_fraction", "reward", "room", "valid"),
}
TASK_FEATURES = LAYOUT_TASK_FEATURES[OBS_LAYOUT_VERSION]


def observation_layout(config: SwarmConfig) -> dict[str, slice]:
    """Named slices of a robot's observation vector (layout ``config.obs_layout``).

    ``self_*`` entries describe the robot, ``tasks`` holds ``max_tasks`` blocks of
    ``LAYOUT_TASK_FEATURES[config.obs_layout]``, ``neighbors`` holds ``alpha`` blocks of
    (rel_x, rel_y, rel_vx, rel_vy, previous-target one-hot over ``max_tasks`` + "none", valid).

    Layout v2 differs from v1 in the task block: ``bound_fraction`` is clipped to 1 (v1's
    reached 5 when every robot bound one task) and ``room`` is the task's remaining room
    ``min(capacity - bound, alpha) / alpha``, comparable with counts of observed neighbours.
    """
    t = config.max_tasks
    n_task = len(LAYOUT_TASK_FEATURES[config.obs_layout])
    n_neigh = 4 + t + 1 + 1
    start_tasks = 6 + t
    start_neigh = start_tasks + t * n_task
    return {
        "self_position": slice(0, 2),
        "self_speed": slice(2, 3),
        "self_heading": slice(3, 5),
        "self_free": slice(5, 6),
        "self_target": slice(6, 6 + t),
        "tasks": slice(start_tasks, start_neigh),
        "neighbors": slice(start_neigh, start_neigh + config.alpha * n_neigh),
    }


def observation_size(config: SwarmConfig) -> int:
    """Length of one robot's observation; independent of ``n_robots``."""
    return observation_layout(config)["neighbors"].stop
