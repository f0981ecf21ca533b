"""The swarm world of docs/design.md §2: N robots, M moving capacity-limited tasks, in numpy.

Nothing here knows torch, SB3 or PettingZoo. One :class:`SwarmWorld` holds one scenario;
:meth:`SwarmWorld.step` advances every robot at once with array operations only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from sb3_swarm.envs.config import SwarmConfig
from sb3_swarm.envs.observation_writer import ObservationWriter


@dataclass(frozen=True)
class WorldSnapshot:
    """A read-only copy of the world's state (metres, seconds, counts)."""

    robot_pos: np.ndarray
    robot_speed: np.ndarray
    robot_target: np.ndarray
    robot_bound: np.ndarray
    robot_path: np.ndarray
    robot_bind_step: np.ndarray
    task_pos: np.ndarray
    task_speed: np.ndarray
    task_heading: np.ndarray
    task_bound: np.ndarray
    capacity: np.ndarray
    reward: np.ndarray
    paid: np.ndarray
    step: int

    def __getitem__(self, key: str):
        return getattr(self, key)


def _wrap_angle(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2 * np.pi) - np.pi


class SwarmWorld:
    """One scenario of robot-swarm dynamic task allocation.

    Parameters
    ----------
    config
        The world's :class:`SwarmConfig`.
    """

    def __init__(self, config: SwarmConfig) -> None:
        self.config = config
        self.n_robots = config.n_robots
        self.n_tasks = config.n_tasks
        self._writer = ObservationWriter(config)
        self.obs_size = self._writer.layout.size
        self._arange = np.arange(self.n_robots)
        self._seeded = False

    # ------------------------------------------------------------------ scenario
    def reset(self, seed: int | None = None) -> None:
        """Draw the scenario of ``seed``: robots, tasks, rewards and every task path.

        The scenario depends on ``seed``, ``n_robots``, ``n_tasks`` and the dynamics
        fields only, never on observation fields such as ``max_tasks`` or ``alpha``.
        """
        cfg = self.config
        init_seq, motion_seq = np.random.SeedSequence(seed).spawn(2)
        rng = np.random.default_rng(init_seq)
        n, m, size = self.n_robots, self.n_tasks, cfg.field_size
        self.robot_pos = rng.uniform(0.0, size, (n, 2))
        self.robot_speed = rng.uniform(*cfg.robot_speed, n)
        self.robot_heading = rng.uniform(-np.pi, np.pi, n)
        self.reward = rng.uniform(0.0, 1.0, (n, m))
        task_pos0 = rng.uniform(0.0, size, (m, 2))
        self.task_speed = rng.uniform(*cfg.task_speed, m)
        task_heading0 = rng.uniform(-np.pi, np.pi, m)
        self.task_path, self.task_heading_path = self._task_paths(
            task_pos0, task_heading0, np.random.default_rng(motion_seq))
        self.capacity = np.full(m, cfg.capacity, dtype=np.int64)
        self.robot_target = np.full(n, -1, dtype=np.int64)
        self.robot_bound = np.zeros(n, dtype=bool)
        self.robot_path = np.zeros(n)
        self.robot_bind_step = np.full(n, -1, dtype=np.int64)
        self.robot_vel = np.zeros((n, 2))
        self.paid = np.zeros(n, dtype=bool)
        self.task_bound = np.zeros(m, dtype=np.int64)
        self.step_count = 0
        self.moved = np.zeros(n)
        self.reward_terms = {key: np.zeros(n) for key in ("travel", "congestion", "task")}
        self._neighbors_cache = None
        self._writer.clear()
        self._seeded = True

    def _task_paths(self, pos0: np.ndarray, heading0: np.ndarray,
                    rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Every task's position and heading for steps 0..max_cycles, from its own stream."""
        cfg = self.config
        steps, m, size = cfg.max_cycles, self.n_tasks, cfg.field_size
        if cfg.motion == "horizontal":
            heading0 = np.where(rng.random(m) < 0.5, 0.0, np.pi)
        elif cfg.motion == "vertical":
            heading0 = np.where(rng.random(m) < 0.5, np.pi / 2, -np.pi / 2)
        spin = np.where(rng.random(m) < 0.5, 1.0, -1.0) * self.task_speed * cfg.tau / cfg.circle_radius
        turns = rng.uniform(-cfg.turn, cfg.turn, (steps, m))
        path = np.empty((steps + 1, m, 2))
        headings = np.empty((steps + 1, m))
        heading = heading0.copy()
        path[0], headings[0] = pos0, heading
        # x and y are updated as separate (M,) arrays (the same operations per element as
        # on an (M, 2) array); the reflection at the field's border is computed only on
        # the steps where some task left the field
        px, py = pos0[:, 0].copy(), pos0[:, 1].copy()
        stride = self.task_speed * cfg.tau
        random, circular = cfg.motion == "random", cfg.motion == "circular"
        for k in range(steps):
            if random:
                heading = heading + turns[k]
            elif circular:
                heading = heading + spin
            px = px + stride * np.cos(heading)
            py = py + stride * np.sin(heading)
            if min(px.min(), py.min()) < 0.0 or max(px.max(), py.max()) > size:
                low_x, high_x, low_y, high_y = px < 0.0, px > size, py < 0.0, py > size
                px = np.where(low_x, -px, np.where(high_x, 2 * size - px, px))
                py = np.where(low_y, -py, np.where(high_y, 2 * size - py, py))
                heading = np.where(low_x | high_x, np.pi - heading, heading)
                heading = np.where(low_y | high_y, -heading, heading)
            heading = _wrap_angle(heading)
            path[k + 1, :, 0], path[k + 1, :, 1], headings[k + 1] = px, py, heading
        return path, headings

    # ------------------------------------------------------------------ state
    @property
    def task_pos(self) -> np.ndarray:
        return self.task_path[self.step_count]

    @property
    def task_heading(self) -> np.ndarray:
        return self.task_heading_path[self.step_count]

    @property
    def all_bound(self) -> bool:
        return bool(self.robot_bound.all())

    @property
    def truncated(self) -> bool:
        return self.step_count >= self.config.max_cycles and not self.all_bound

    @property
    def done(self) -> bool:
        return self.all_bound or self.step_count >= self.config.max_cycles

    def utility(self) -> np.ndarray:
        """Per-robot utility of eq. 4: ``r_ij * [paid] - path_i / L``."""
        chosen = self.reward[self._arange, np.maximum(self.robot_target, 0)]
        return np.where(self.paid, chosen, 0.0) - self.robot_path / self.config.field_size

    def distances(self) -> np.ndarray:
        """(N, M) distances in metres from every robot to every task now."""
        diff = self.task_pos[None, :, :] - self.robot_pos[:, None, :]
        return np.sqrt(np.einsum("nmk,nmk->nm", diff, diff))

    def snapshot(self) -> WorldSnapshot:
        """A read-only copy of the current state."""
        self._require_reset()
        arrays = dict(
            robot_pos=self.robot_pos, robot_speed=self.robot_speed,
            robot_target=self.robot_target, robot_bound=self.robot_bound,
            robot_path=self.robot_path, robot_bind_step=self.robot_bind_step,
            task_pos=self.task_pos, task_speed=self.task_speed,
            task_heading=self.task_heading, task_bound=self.task_bound,
            capacity=self.capacity, reward=self.reward, paid=self.paid)
        frozen = {}
        for key, value in arrays.items():
            copy = np.array(value, copy=True)
            copy.flags.writeable = False
            frozen[key] = copy
        return WorldSnapshot(step=self.step_count, **frozen)

    def _require_reset(self) -> None:
        if not self._seeded:
            raise RuntimeError("SwarmWorld.reset(seed) must be called before use")

    # ------------------------------------------------------------------ dynamics
    def step(self, choices: np.ndarray) -> np.ndarray:
        """Advance one decision step (docs/design.md §2 order) and return each robot's reward.

        Parameters
        ----------
        choices
            (N,) task index per robot in ``[0, n_tasks)``; bound robots' entries are ignored.
        """
        self._require_reset()
        if self.done:
            raise RuntimeError("the episode is over: call reset() first")
        choices = np.asarray(choices)
        if choices.shape != (self.n_robots,) or not np.issubdtype(choices.dtype, np.integer):
            raise ValueError(f"choices must be an integer array of shape ({self.n_robots},), "
                             f"got {choices.dtype} {choices.shape}")
        if choices.min() < 0 or choices.max() >= self.n_tasks:
            raise ValueError(f"choices must lie in [0, {self.n_tasks}), got "
                             f"[{choices.min()}, {choices.max()}]")
        return self._step(choices)

    def _step(self, choices: np.ndarray) -> np.ndarray:
        """:meth:`step` without its checks: ``choices`` are valid (as from
        :meth:`choices_from_actions`) and the episode is running."""
        cfg = self.config
        free = ~self.robot_bound
        # (1) choices become targets of free robots
        self.robot_target = np.where(free, choices, self.robot_target)
        target = self.robot_target
        # (2) tasks move
        old_task_pos = self.task_pos
        self.step_count += 1
        task_pos = self.task_pos
        # (3) robots move
        move, remaining_dist = self._advance_robots(target, free, old_task_pos, task_pos)
        self.robot_path = self.robot_path + move
        self.moved = move
        # (4) binding, paid closest-first per task up to the remaining capacity
        binding = free & (remaining_dist <= cfg.d_bind)
        paid_now = np.zeros(self.n_robots, dtype=bool)
        if binding.any():
            idx = np.flatnonzero(binding)
            order = idx[np.lexsort((idx, remaining_dist[idx], target[idx]))]
            groups = target[order]
            first = np.searchsorted(groups, groups, side="left")
            rank = np.arange(order.size) - first
            room = np.maximum(self.capacity - self.task_bound, 0)
            paid_now[order] = rank < room[groups]
            self.task_bound = self.task_bound + np.bincount(groups, minlength=self.n_tasks)
            self.robot_bound = self.robot_bound | binding
            self.robot_bind_step = np.where(binding, self.step_count, self.robot_bind_step)
            self.paid = self.paid | paid_now
        # (5) rewards of the robots that were free at the start of the step
        load = np.bincount(target, minlength=self.n_tasks)
        congestion = (self.capacity - load)[target].astype(float)
        if cfg.clip_congestion:
            congestion = np.minimum(congestion, 0.0)
        congestion = cfg.phi3 * congestion * free
        task_reward = cfg.phi1 * self.reward.take(self._arange * self.n_tasks + target) * paid_now
        if cfg.reward_mode == "difference" and paid_now.any():
            displaced = self._displaced_reward(target, remaining_dist)[target]
            task_reward = task_reward - cfg.phi1 * displaced * paid_now
        if cfg.reward_mode == "paper":
            travel = -cfg.phi2 * free
        else:
            travel = -cfg.phi1 * move / cfg.field_size
        self.reward_terms = {"travel": travel, "congestion": congestion, "task": task_reward}
        self._neighbors_cache = None
        return travel + congestion + task_reward

    def _displaced_reward(self, target: np.ndarray, remaining_dist: np.ndarray) -> np.ndarray:
        """(M,) what the robot that a paid binding on each task displaces would have been paid:
        of the robots still free after this step's bindings and heading for the task, ranked
        by (distance, index) as bindings are, the one just past the task's remaining room (it
        would have had the slot); 0 where there is none. Removing any one paid binder frees one
        slot, which goes to that robot: the difference reward of ``reward_mode="difference"``."""
        idx = np.flatnonzero(~self.robot_bound)
        value = np.zeros(self.n_tasks)
        if idx.size == 0:
            return value
        order = idx[np.lexsort((idx, remaining_dist[idx], target[idx]))]
        groups = target[order]
        rank = np.arange(order.size) - np.searchsorted(groups, groups, side="left")
        room = np.maximum(self.capacity - self.task_bound, 0)
        displaced = order[rank == room[groups]]
        value[target[displaced]] = self.reward[displaced, target[displaced]]
        return value

    def _advance_robots(self, target: np.ndarray, free: np.ndarray, old_task_pos: np.ndarray,
                        task_pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Step (3): move the robots over one decision step; the hook of other backends.

        Free robots go straight toward their target's new position, ``min(v * tau, distance)``;
        bound robots move by their task's displacement. Updates ``robot_pos``, ``robot_vel``
        and ``robot_heading``; returns ``(move, remaining_dist)``: the distance each robot
        travelled while free (0 for bound robots) and each robot's distance to its target
        afterwards (used for the free robots only).
        """
        cfg = self.config
        goal = task_pos.take(target, axis=0)
        delta = goal - self.robot_pos
        dist = np.sqrt(np.einsum("nk,nk->n", delta, delta))
        move = np.minimum(self.robot_speed * cfg.tau, dist) * free
        unit = delta / np.maximum(dist, 1e-12)[:, None]
        displacement = np.where(free[:, None], unit * move[:, None],
                                (task_pos - old_task_pos).take(target, axis=0))
        self.robot_pos = self.robot_pos + displacement
        self.robot_vel = displacement / cfg.tau
        moving = move > 0
        self.robot_heading = np.where(moving, np.arctan2(unit[:, 1], unit[:, 0]), self.robot_heading)
        return move, dist - move

    # ------------------------------------------------------------------ actions
    def valid_tasks(self) -> np.ndarray:
        """(max_tasks,) bool mask of the task slots that hold a real task."""
        return np.arange(self.config.max_tasks) < self.n_tasks

    def choices_from_actions(self, actions: np.ndarray) -> np.ndarray:
        """Turn env actions into task choices, raising ``ValueError`` on invalid input.

        Discrete actions index ``max_tasks`` slots; a padded slot keeps the robot's
        previous target (its nearest task if it has none). Continuous actions are
        per-slot scores in [-1, 1]; the argmax over real tasks is the choice.
        """
        cfg = self.config
        actions = np.asarray(actions)
        n, t = self.n_robots, cfg.max_tasks
        if cfg.action_type == "discrete":
            if actions.shape != (n,) or not (np.issubdtype(actions.dtype, np.integer) or (
                    np.issubdtype(actions.dtype, np.floating) and np.all(np.isfinite(actions))
                    and np.all(actions == np.round(actions)))):
                raise ValueError(f"discrete actions must be {n} integers, got "
                                 f"{actions.dtype} {actions.shape}")
            actions = actions.astype(np.int64)
            if actions.min() < 0 or actions.max() >= t:
                raise ValueError(f"discrete actions must lie in [0, {t}), got "
                                 f"[{actions.min()}, {actions.max()}]")
            padded = actions >= self.n_tasks
            if padded.any():
                fallback = np.where(self.robot_target >= 0, self.robot_target,
                                    np.argmin(self.distances(), axis=1))
                actions = np.where(padded, fallback, actions)
            return actions
        if actions.shape != (n, t):
            raise ValueError(f"continuous actions must have shape ({n}, {t}), got {actions.shape}")
        if not np.all(np.isfinite(actions)):
            raise ValueError("continuous actions contain NaN or inf")
        if actions.min() < -1.0 or actions.max() > 1.0:
            raise ValueError(f"continuous actions must lie in [-1, 1], got "
                             f"[{actions.min():.3g}, {actions.max():.3g}]")
        return np.argmax(actions[:, : self.n_tasks], axis=1)

    # ------------------------------------------------------------------ observations
    def neighbors(self) -> tuple[np.ndarray, np.ndarray]:
        """The alpha nearest robots of each robot, ordered by (distance, index).

        Returns ``(indices, distances)``, both (N, alpha); missing entries are -1 / inf.
        The result is cached until the next :meth:`step`.
        """
        if self._neighbors_cache is not None:
            return self._neighbors_cache
        cfg, n = self.config, self.n_robots
        alpha = cfg.alpha
        k = min(alpha + 1, n)
        if alpha == 0 or n == 1:
            self._neighbors_cache = (np.full((n, alpha), -1, dtype=np.int64), np.full((n, alpha), np.inf))
            return self._neighbors_cache
        if n <= 64:  # brute force beats the k-d tree here
            x, y = self.robot_pos[:, 0], self.robot_pos[:, 1]
            dx, dy = x[:, None] - x, y[:, None] - y
            dist_all = np.sqrt(dx * dx + dy * dy)
            idx = np.argpartition(dist_all, k - 1, axis=1)[:, :k] if k < n else \
                np.broadcast_to(self._arange, (n, n)).copy()
            dist = dist_all[self._arange[:, None], idx]
        else:
            # an unbalanced, non-compact tree builds faster and answers the same
            tree = cKDTree(self.robot_pos, balanced_tree=False, compact_nodes=False)
            dist, idx = tree.query(self.robot_pos, k=k)
        idx, dist = self._order_neighbors(idx, dist, alpha)
        valid = np.isfinite(dist)
        if cfg.perception_radius is not None:
            valid &= dist <= cfg.perception_radius
        width = idx.shape[1]
        if width == alpha and valid.all():
            indices = np.ascontiguousarray(idx, dtype=np.int64)
            distances = np.ascontiguousarray(dist, dtype=np.float64)
        else:
            indices = np.full((n, alpha), -1, dtype=np.int64)
            distances = np.full((n, alpha), np.inf)
            indices[:, :width] = np.where(valid, idx, -1)
            distances[:, :width] = np.where(valid, dist, np.inf)
        self._neighbors_cache = (indices, distances)
        return self._neighbors_cache

    def _order_neighbors(self, idx: np.ndarray, dist: np.ndarray,
                         alpha: int) -> tuple[np.ndarray, np.ndarray]:
        """Drop each robot itself from its (N, k) candidates and order them by (distance, index).

        Returns at most ``alpha`` columns; a robot's own entry, if kept, has distance inf.
        The k-d tree (and, for small rows, ``argpartition``) returns candidates sorted by
        distance with the robot itself first; when that holds without ties, dropping the
        first column is the whole job, otherwise the candidates are sorted explicitly.
        """
        if (idx[:, 0] == self._arange).all() and (dist[:, 2:] > dist[:, 1:-1]).all():
            return idx[:, 1:alpha + 1], dist[:, 1:alpha + 1]
        dist = np.where(idx == self._arange[:, None], np.inf, dist)
        order = np.lexsort((idx, dist), axis=1)[:, :alpha]
        return np.take_along_axis(idx, order, axis=1), np.take_along_axis(dist, order, axis=1)

    def observe(self) -> np.ndarray:
        """(N, obs_size) float32 observations in the layout of :func:`observation_layout`
        (:class:`~sb3_swarm.envs.observation_writer.ObservationWriter`).

        The returned array is reused by the next call; copy it to keep it.
        """
        self._require_reset()
        return self._writer.write(self)
