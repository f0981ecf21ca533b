"""The validated configuration of a swarm world (docs/design.md §2) and its presets."""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from typing import Any

from sb3_swarm.errors import SwarmError

MOTIONS = ("random", "horizontal", "vertical", "circular")
REWARD_MODES = ("paper", "utility", "difference")
ACTION_TYPES = ("discrete", "continuous")
OBS_LAYOUTS = ("v1", "v2")

#: Fields that shape observations and actions: a saved model must match them.
OBSERVATION_FIELDS = ("max_tasks", "alpha", "field_size", "action_type", "obs_layout")

PRESETS: dict[str, tuple[int, int]] = {
    "N30-M5": (30, 5),
    "N60-M10": (60, 10),
    "N90-M10": (90, 10),
    "N100-M8": (100, 8),
    "N300-M10": (300, 10),
}
_PRESET_PATTERN = re.compile(r"^N(\d+)-M(\d+)$")


class ConfigError(SwarmError, ValueError):
    """A configuration value is invalid; the message names the field."""


@dataclass(frozen=True)
class SwarmConfig:
    """Everything that defines a swarm world; refused at construction if invalid.

    Parameters
    ----------
    n_robots, n_tasks
        Swarm size N and number of tasks M.
    max_tasks
        Task slots in observations and actions (>= n_tasks); ``None`` means ``n_tasks``.
    field_size
        Side L of the square field [0, L]^2, in metres.
    tau
        Decision step in seconds.
    max_cycles
        Steps after which the episode is truncated.
    d_bind
        Binding distance in metres.
    alpha
        Number of nearest neighbours each robot observes.
    perception_radius
        Neighbours further than this (m) are not observed; ``None`` for unlimited.
    robot_speed, task_speed
        Uniform ranges (m/s) of robot and task speeds.
    motion
        Task motion pattern: ``random``, ``horizontal``, ``vertical`` or ``circular``.
    turn
        Half-width of the random heading change per step (rad), ``random`` motion.
    circle_radius
        Radius (m) of ``circular`` motion; its angular rate is speed / radius.
    phi1, phi2, phi3
        Reward constants of eq. 7-9.
    reward_mode
        ``paper`` (eq. 7-9 with the congestion term clipped), ``utility`` (docs/design.md §2)
        or ``difference`` (``utility``, a paid binding charged what the robot it displaces
        would have been paid: the swarm's gain from the claim, a difference reward).
    clip_congestion
        ``False`` restores the paper's unclipped eq. 8.
    action_type
        ``discrete`` (one task index) or ``continuous`` (per-task scores in [-1, 1]).
    obs_layout
        Observation layout: ``v2`` (default: each task's remaining room, every feature
        inside the observation space) or ``v1`` (for models saved before v2).
    """

    n_robots: int = 30
    n_tasks: int = 5
    max_tasks: int | None = None
    field_size: float = 1000.0
    tau: float = 3.0
    max_cycles: int = 150
    d_bind: float = 30.0
    alpha: int = 10
    perception_radius: float | None = None
    robot_speed: tuple[float, float] = (2.0, 5.0)
    task_speed: tuple[float, float] = (0.5, 1.0)
    motion: str = "random"
    turn: float = math.pi / 8
    circle_radius: float = 100.0
    phi1: float = 10.0
    phi2: float = 0.001
    phi3: float = 1.0
    reward_mode: str = "paper"
    clip_congestion: bool = True
    action_type: str = "continuous"
    obs_layout: str = "v2"
    capacity: int = field(init=False)

    def __post_init__(self) -> None:
        if self.max_tasks is None:
            object.__setattr__(self, "max_tasks", self.n_tasks)
        self._validate()
        object.__setattr__(self, "robot_speed", tuple(float(v) for v in self.robot_speed))
        object.__setattr__(self, "task_speed", tuple(float(v) for v in self.task_speed))
        object.__setattr__(self, "capacity", math.ceil(self.n_robots / self.n_tasks))

    def _validate(self) -> None:
        def need(ok: bool, name: str, what: str) -> None:
            if not ok:
                raise ConfigError(f"SwarmConfig.{name}={getattr(self, name)!r}: {what}")

        for name in ("n_robots", "n_tasks", "max_tasks", "max_cycles", "alpha"):
            value = getattr(self, name)
            need(isinstance(value, int) and not isinstance(value, bool), name, "must be an integer")
        need(self.n_robots >= 1, "n_robots", "must be >= 1")
        need(self.n_tasks >= 1, "n_tasks", "must be >= 1")
        need(self.max_tasks >= self.n_tasks, "max_tasks", f"must be >= n_tasks={self.n_tasks}")
        need(self.max_cycles >= 1, "max_cycles", "must be >= 1")
        need(self.alpha >= 0, "alpha", "must be >= 0")
        for name in ("field_size", "tau", "d_bind", "turn", "circle_radius",
                     "phi1", "phi2", "phi3"):
            value = getattr(self, name)
            need(isinstance(value, (int, float)) and not isinstance(value, bool)
                 and math.isfinite(value), name, "must be a finite number")
        for name in ("field_size", "tau", "d_bind", "circle_radius"):
            need(getattr(self, name) > 0, name, "must be > 0")
        for name in ("turn", "phi1", "phi2", "phi3"):
            need(getattr(self, name) >= 0, name, "must be >= 0")
        need(self.perception_radius is None or (
            isinstance(self.perception_radius, (int, float)) and self.perception_radius > 0),
            "perception_radius", "must be None or a number > 0")
        for name in ("robot_speed", "task_speed"):
            value = getattr(self, name)
            ok = (isinstance(value, (tuple, list)) and len(value) == 2
                  and all(isinstance(v, (int, float)) and math.isfinite(v) for v in value)
                  and 0 <= value[0] <= value[1])
            need(ok, name, "must be a range (low, high) with 0 <= low <= high")
        need(self.robot_speed[1] > 0, "robot_speed", "robots must be able to move")
        need(self.motion in MOTIONS, "motion", f"must be one of {MOTIONS}")
        need(self.reward_mode in REWARD_MODES, "reward_mode", f"must be one of {REWARD_MODES}")
        need(self.action_type in ACTION_TYPES, "action_type", f"must be one of {ACTION_TYPES}")
        need(self.obs_layout in OBS_LAYOUTS, "obs_layout", f"must be one of {OBS_LAYOUTS}")
        need(isinstance(self.clip_congestion, bool), "clip_congestion", "must be a bool")

    def replace(self, **changes: Any) -> SwarmConfig:
        """A copy with some fields changed (validated again)."""
        return make_config(**{**self.to_dict(), **changes})

    def to_dict(self) -> dict[str, Any]:
        """The constructor fields as a plain dict."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.init}


def parse_preset(name: str) -> tuple[int, int]:
    """``(n_robots, n_tasks)`` of a preset name such as ``N60-M10``."""
    if name in PRESETS:
        return PRESETS[name]
    match = _PRESET_PATTERN.match(name) if isinstance(name, str) else None
    if match is None:
        raise ConfigError(
            f"unknown preset {name!r}: use one of {sorted(PRESETS)} or 'N<robots>-M<tasks>'")
    return int(match.group(1)), int(match.group(2))


def make_config(preset: str | None = None, **fields: Any) -> SwarmConfig:
    """Build a SwarmConfig from an optional preset and field overrides.

    Unknown field names raise :class:`ConfigError` naming them.
    """
    known = {f.name for f in dataclasses.fields(SwarmConfig) if f.init}
    unknown = sorted(set(fields) - known)
    if unknown:
        raise ConfigError(f"unknown SwarmConfig field(s) {unknown}; known: {sorted(known)}")
    if preset is not None:
        n_robots, n_tasks = parse_preset(preset)
        fields = {"n_robots": n_robots, "n_tasks": n_tasks, **fields}
    if isinstance(fields.get("robot_speed"), list):
        fields["robot_speed"] = tuple(fields["robot_speed"])
    if isinstance(fields.get("task_speed"), list):
        fields["task_speed"] = tuple(fields["task_speed"])
    return SwarmConfig(**fields)
