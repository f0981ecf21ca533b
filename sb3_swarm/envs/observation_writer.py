"""Writes the world's observations by feature name, where :mod:`sb3_swarm.envs.layout` says."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from sb3_swarm.envs.config import SwarmConfig
from sb3_swarm.envs.layout import OBS_BOUND, SPEED_SCALE, ObservationLayout

if TYPE_CHECKING:
    from sb3_swarm.envs.world import SwarmWorld

#: Task features the writer computes (:meth:`ObservationWriter._task_values`).
KNOWN_TASK_FEATURES = frozenset({"rel_x", "rel_y", "rel_vx", "rel_vy", "cos_dheading",
                                 "sin_dheading", "distance", "bound_fraction", "reward", "room",
                                 "valid"})
MOTION = ("rel_x", "rel_y", "rel_vx", "rel_vy")  # the neighbour features of ``state`` rows


class ObservationWriter:
    """The (N, obs_size) float32 observations of one world, written in place feature by feature.

    Every feature is computed in float64 and rounded to float32 once, when it is written.
    Robot-task features are computed on (M, N) arrays and neighbour features on
    (feature, alpha, N) arrays, so that no numpy call broadcasts over a short trailing axis.
    """

    def __init__(self, config: SwarmConfig) -> None:
        self.config, self.layout = config, ObservationLayout.of(config)
        unknown = set(self.layout.task_features) - KNOWN_TASK_FEATURES
        if unknown:
            raise ValueError(f"the world computes no task feature named {sorted(unknown)}")
        n, layout = config.n_robots, self.layout
        self.obs = np.zeros((n, layout.size), dtype=np.float32)
        rows = np.arange(n) * layout.size
        # flat offsets of each robot's own-target one-hot and of each neighbour slot's
        # previous-target one-hot: one-hots are set with ``np.put``
        self._target_offset = rows + layout.self_offsets["target"].start
        self._neighbor_offset = (rows[:, None] + layout.neighbors_start
                                 + layout.neighbor_offsets["previous_target"].start
                                 + np.arange(config.alpha) * layout.neighbor_width)
        self._hot = np.zeros(0, dtype=np.int64)
        self._neighbor_scale = np.array([config.field_size] * 2 + [SPEED_SCALE] * 2)[:, None, None]
        # v2 keeps every feature in [-OBS_BOUND, OBS_BOUND]; only speeds and relative velocities
        # can leave it, and only for speeds above the defaults', so they are clipped only then
        fastest = max(config.robot_speed[1], config.task_speed[1])
        self._clip_speeds = config.obs_layout == "v2" and 2 * fastest / SPEED_SCALE > OBS_BOUND

    def clear(self) -> None:
        """Zero the observations (a new scenario)."""
        self.obs.fill(0.0)
        self._hot = np.zeros(0, dtype=np.int64)

    def write(self, world: SwarmWorld) -> np.ndarray:
        """The observations of ``world``'s current state (the array is reused by the next call)."""
        cfg, n, m, t = self.config, world.n_robots, world.n_tasks, self.config.max_tasks
        layout, obs, size = self.layout, self.obs, cfg.field_size
        # every entry but the one-hots is overwritten below: clear only last call's ones
        np.put(obs, self._hot, 0.0)
        own = layout.self_index
        pos, heading = world.robot_pos, world.robot_heading
        obs[:, own("x")] = pos[:, 0] / size
        obs[:, own("y")] = pos[:, 1] / size
        speed = obs[:, own("speed")]
        speed[:] = world.robot_speed / SPEED_SCALE
        if self._clip_speeds:
            np.clip(speed, -OBS_BOUND, OBS_BOUND, out=speed)
        cos_h, sin_h = np.cos(heading), np.sin(heading)
        obs[:, own("cos_heading")] = cos_h
        obs[:, own("sin_heading")] = sin_h
        obs[:, own("free")] = ~world.robot_bound
        has_target = world.robot_target >= 0
        hot_targets = (self._target_offset + world.robot_target)[has_target]
        np.put(obs, hot_targets, 1.0)
        self._hot = hot_targets
        # tasks: feature f of task j for robot i is tasks_t[f, j, i]
        nf = layout.task_width
        tasks = obs[:, layout.tasks_start:layout.neighbors_start].reshape(n, t, nf)[:, :m]
        tasks_t = tasks.transpose(2, 1, 0)
        for name, value in self._task_values(world, cos_h, sin_h).items():
            if name in layout.task_index:
                tasks_t[layout.task_index[name]] = value
        if self._clip_speeds:
            for name in ("rel_vx", "rel_vy"):
                row = tasks_t[layout.task_index[name]]
                np.clip(row, -OBS_BOUND, OBS_BOUND, out=row)
        if cfg.alpha > 0:
            self._write_neighbors(world, obs)
        return obs

    def _task_values(self, world: SwarmWorld, cos_h: np.ndarray,
                     sin_h: np.ndarray) -> dict[str, np.ndarray | float]:
        """Every task feature as an (M, N) array, or (M, 1) / a scalar that broadcasts to one."""
        size, pos, vel = self.config.field_size, world.robot_pos, world.robot_vel
        rel_x = (world.task_pos[:, 0, None] - pos[:, 0]) / size
        rel_y = (world.task_pos[:, 1, None] - pos[:, 1]) / size
        cos_t, sin_t = np.cos(world.task_heading)[:, None], np.sin(world.task_heading)[:, None]
        bound_fraction = world.task_bound / world.capacity
        if self.layout.version != "v1":  # v1's reached 5 when every robot bound one task
            bound_fraction = np.minimum(bound_fraction, 1.0)
        cap = max(self.config.alpha, 1)
        room = np.minimum(np.maximum(world.capacity - world.task_bound, 0), cap) / cap
        return {
            "rel_x": rel_x,
            "rel_y": rel_y,
            "rel_vx": (world.task_speed[:, None] * cos_t - vel[:, 0]) / SPEED_SCALE,
            "rel_vy": (world.task_speed[:, None] * sin_t - vel[:, 1]) / SPEED_SCALE,
            # cos and sin of (task heading - robot heading) by the angle-difference identities
            "cos_dheading": cos_t * cos_h + sin_t * sin_h,
            "sin_dheading": sin_t * cos_h - cos_t * sin_h,
            "distance": np.sqrt(rel_x * rel_x + rel_y * rel_y),
            "bound_fraction": bound_fraction[:, None],
            "reward": world.reward.T,
            "room": room[:, None],
            "valid": 1.0,
        }

    def _write_neighbors(self, world: SwarmWorld, obs: np.ndarray) -> None:
        """Relative position and velocity, previous-target one-hot and valid flag of each slot."""
        layout, n, alpha = self.layout, world.n_robots, self.config.alpha
        offsets = layout.neighbor_offsets
        neigh = obs[:, layout.neighbors_start:layout.size].reshape(n, alpha, layout.neighbor_width)
        neigh_t = neigh.transpose(2, 1, 0)  # feature f of slot k of robot i is neigh_t[f, k, i]
        idx, _ = world.neighbors()
        valid = idx >= 0
        all_valid = valid.all()
        safe = idx if all_valid else np.where(valid, idx, 0)
        state = np.concatenate((world.robot_pos, world.robot_vel), axis=1).T  # (4, N): x, y, vx, vy
        rel = (state.take(safe.T, axis=1) - state[:, None, :]) / self._neighbor_scale
        if not all_valid:
            rel *= valid.T
        for row, name in enumerate(MOTION):
            neigh_t[offsets[name].start] = rel[row]
        prev = world.robot_target.take(safe)
        prev[prev < 0] = self.config.max_tasks
        flat = self._neighbor_offset + prev
        hot_neighbors = flat if all_valid else flat[valid]
        np.put(obs, hot_neighbors, 1.0)
        self._hot = np.concatenate((self._hot, hot_neighbors.ravel()))
        neigh_t[offsets["valid"].start] = valid.T
        if self._clip_speeds:
            for name in ("rel_vx", "rel_vy"):
                column = neigh_t[offsets[name].start]
                np.clip(column, -OBS_BOUND, OBS_BOUND, out=column)
