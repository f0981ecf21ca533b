"""The observation layout: the one source of every offset into a robot's observation vector.

A robot's observation is a self block, ``max_tasks`` task blocks and ``alpha`` neighbour
blocks, each a sequence of named features (:data:`SELF_FEATURES`, :data:`LAYOUT_TASK_FEATURES`,
:data:`NEIGHBOR_FEATURES`). The world writes every feature by name
(:mod:`sb3_swarm.envs.observation_writer`) and torch code reads by name
(:class:`sb3_swarm.common.observation.ObservationView`), so reordering or adding a feature
here (with the writer's computation of a new one) changes nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from sb3_swarm.envs.config import SwarmConfig

#: The current observation layout (``SwarmConfig.obs_layout`` selects one of LAYOUT_TASK_FEATURES).
OBS_LAYOUT_VERSION = "v2"
SPEED_SCALE = 5.0  # m/s, the normaliser of speeds and velocities in observations
OBS_BOUND = 2.0  # every observation feature lies in [-OBS_BOUND, OBS_BOUND]
#: The robot's own block: position / field size, speed, heading, free flag, and the one-hot
#: of its current target over the ``max_tasks`` slots (``target``).
SELF_FEATURES = ("x", "y", "speed", "cos_heading", "sin_heading", "free", "target")
#: The per-task block of each layout, one float each.
LAYOUT_TASK_FEATURES = {
    "v1": ("rel_x", "rel_y", "rel_vx", "rel_vy", "cos_dheading", "sin_dheading",
           "distance", "bound_fraction", "reward", "valid"),
    "v2": ("rel_x", "rel_y", "rel_vx", "rel_vy", "cos_dheading", "sin_dheading",
           "distance", "bound_fraction", "reward", "room", "valid"),
}
#: One neighbour's block: relative position and velocity, the one-hot of its previous target
#: over the ``max_tasks`` slots plus "none" (``previous_target``), and the slot's valid flag.
NEIGHBOR_FEATURES = ("rel_x", "rel_y", "rel_vx", "rel_vy", "previous_target", "valid")


def _offsets(names: tuple[str, ...], widths: dict[str, int]) -> dict[str, slice]:
    offsets, start = {}, 0
    for name in names:
        offsets[name] = slice(start, start + widths.get(name, 1))
        start = offsets[name].stop
    return offsets


@dataclass(frozen=True)
class ObservationLayout:
    """Where every feature of a robot's observation sits, for one ``max_tasks``, ``alpha`` and
    layout version.

    ``self_offsets`` and ``neighbor_offsets`` map feature names to slices inside their block,
    ``task_index`` maps a task feature to its index inside a task block; ``tasks_start`` and
    ``neighbors_start`` are the blocks' positions in the whole vector.
    """

    max_tasks: int
    alpha: int
    version: str = OBS_LAYOUT_VERSION

    self_offsets: dict[str, slice] = field(init=False, compare=False, repr=False)
    task_features: tuple[str, ...] = field(init=False, repr=False)
    task_index: dict[str, int] = field(init=False, compare=False, repr=False)
    neighbor_offsets: dict[str, slice] = field(init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.version not in LAYOUT_TASK_FEATURES:
            raise ValueError(f"unknown observation layout {self.version!r}: "
                             f"one of {tuple(LAYOUT_TASK_FEATURES)}")
        # the block orders as they are when the layout is made
        features = LAYOUT_TASK_FEATURES[self.version]
        object.__setattr__(self, "self_offsets", _offsets(SELF_FEATURES, {"target": self.max_tasks}))
        object.__setattr__(self, "task_features", features)
        object.__setattr__(self, "task_index", {name: i for i, name in enumerate(features)})
        object.__setattr__(self, "neighbor_offsets",
                           _offsets(NEIGHBOR_FEATURES, {"previous_target": self.max_tasks + 1}))

    @classmethod
    def of(cls, config: SwarmConfig) -> ObservationLayout:
        return cls(config.max_tasks, config.alpha, config.obs_layout)

    @property
    def self_width(self) -> int:
        return max(s.stop for s in self.self_offsets.values())

    @property
    def task_width(self) -> int:
        return len(self.task_features)

    @property
    def neighbor_width(self) -> int:
        return max(s.stop for s in self.neighbor_offsets.values())

    @property
    def tasks_start(self) -> int:
        return self.self_width

    @property
    def neighbors_start(self) -> int:
        return self.tasks_start + self.max_tasks * self.task_width

    @property
    def size(self) -> int:
        """Length of one robot's observation; independent of ``n_robots``."""
        return self.neighbors_start + self.alpha * self.neighbor_width

    def self_index(self, name: str) -> int:
        """Index of a one-float self feature."""
        return self.self_offsets[name].start

    def blocks(self) -> dict[str, slice]:
        """Named slices of the whole vector: each self feature, ``tasks`` and ``neighbors``."""
        return {**{f"self_{name}": s for name, s in self.self_offsets.items()},
                "tasks": slice(self.tasks_start, self.neighbors_start),
                "neighbors": slice(self.neighbors_start, self.size)}


def layouts_of_size(obs_dim: int, *, max_tasks: int | None = None,
                    alpha: int | None = None) -> list[ObservationLayout]:
    """Every layout (any version) whose observations have ``obs_dim`` floats, given
    ``max_tasks`` or ``alpha`` or both (the other is solved for), newest version first."""
    if max_tasks is None and alpha is None:
        raise ValueError("give max_tasks or alpha")
    fits = []
    for version in sorted(LAYOUT_TASK_FEATURES, reverse=True):
        if max_tasks is not None and alpha is not None:
            candidates = [(max_tasks, alpha)]
        elif max_tasks is not None:
            empty = ObservationLayout(max_tasks, 0, version)
            rest, width = obs_dim - empty.size, ObservationLayout(max_tasks, 1, version).neighbor_width
            candidates = [(max_tasks, rest // width)] if rest >= 0 and rest % width == 0 else []
        else:
            candidates = [(t, alpha) for t in range(1, obs_dim + 1)
                          if ObservationLayout(t, alpha, version).size == obs_dim]
        fits += [ObservationLayout(t, a, version) for t, a in candidates
                 if ObservationLayout(t, a, version).size == obs_dim]
    return fits


def observation_layout(config: SwarmConfig) -> dict[str, slice]:
    """Named slices of a robot's observation vector (layout ``config.obs_layout``).

    ``self_*`` entries describe the robot, ``tasks`` holds ``max_tasks`` blocks of
    ``LAYOUT_TASK_FEATURES[config.obs_layout]``, ``neighbors`` holds ``alpha`` blocks of
    :data:`NEIGHBOR_FEATURES`.

    Layout v2 differs from v1 in the task block: ``bound_fraction`` is clipped to 1 (v1's
    reached 5 when every robot bound one task) and ``room`` is the task's remaining room
    ``min(capacity - bound, alpha) / alpha``, comparable with counts of observed neighbours.
    """
    return ObservationLayout.of(config).blocks()


def observation_size(config: SwarmConfig) -> int:
    """Length of one robot's observation; independent of ``n_robots``."""
    return ObservationLayout.of(config).size
