"""Named views of swarm observations in torch, shared by every algorithm's networks."""

from __future__ import annotations

import torch as th

from sb3_swarm.envs.config import SwarmConfig
from sb3_swarm.envs.layout import layouts_of_size

PER_TASK_EXTRA = 3  # is-my-target, neighbour share, closer competitors
#: Features of one (task, neighbour) pair in :meth:`ObservationView.neighbor_task`.
NEIGHBOR_TASK_FEATURES = 8
#: The binding distance in observation units (``d_bind / field_size``) of the default world.
DEFAULT_BIND_DISTANCE = 0.03
#: The robot's own features every per-task input starts with (:meth:`ObservationView.per_task`).
SELF_SCALARS = ("x", "y", "speed", "cos_heading", "sin_heading", "free")


def bind_distance_of(config: SwarmConfig) -> float:
    """The binding distance in observation units: positions are divided by ``field_size``."""
    return config.d_bind / config.field_size


def _take(obs: th.Tensor, index: list[int]) -> th.Tensor:
    """``obs[..., index]``, as a view when the indices are consecutive."""
    if index == list(range(index[0], index[0] + len(index))):
        return obs[..., index[0]:index[0] + len(index)]
    return obs[..., index]


class ObservationView:
    """Named views of swarm observations (..., obs_dim), for ``max_tasks`` and ``alpha``.

    Every offset comes from :class:`~sb3_swarm.envs.layout.ObservationLayout`, whose version is
    read off ``obs_dim``; ``bind_distance`` is the world's in observation units
    (:func:`bind_distance_of`).
    """

    def __init__(self, max_tasks: int, alpha: int, obs_dim: int,
                 bind_distance: float = DEFAULT_BIND_DISTANCE) -> None:
        fits = layouts_of_size(obs_dim, max_tasks=max_tasks, alpha=alpha)
        if not fits:
            raise ValueError(f"observations of size {obs_dim} fit no swarm layout with "
                             f"max_tasks={max_tasks}, alpha={alpha}")
        self.layout = layout = fits[0]
        self.max_tasks, self.alpha = max_tasks, alpha
        self.bind_distance = bind_distance
        self.task_features = layout.task_width
        self.self_width = len(SELF_SCALARS)
        self.per_task_input = self.self_width + self.task_features + PER_TASK_EXTRA
        self.tasks_start, self.neighbors_start = layout.tasks_start, layout.neighbors_start
        self._self_index = [layout.self_index(name) for name in SELF_SCALARS]
        self._target = layout.self_offsets["target"]
        self._task = layout.task_index
        self._neighbor = layout.neighbor_offsets

    def task_feature(self, name: str) -> int:
        """Index of the task feature ``name`` inside a task block (:meth:`tasks`)."""
        return self._task[name]

    def positions(self, obs: th.Tensor) -> th.Tensor:
        return _take(obs, [self.layout.self_index("x"), self.layout.self_index("y")])

    def free(self, obs: th.Tensor) -> th.Tensor:
        return obs[..., self.layout.self_index("free")] > 0.5

    def self_block(self, obs: th.Tensor) -> th.Tensor:
        """(..., len(SELF_SCALARS)) the robot's own features, in :data:`SELF_SCALARS` order."""
        return _take(obs, self._self_index)

    def targets(self, obs: th.Tensor) -> th.Tensor:
        """(..., max_tasks) one-hot of the robot's current target (zeros if it has none)."""
        return obs[..., self._target]

    def own_target(self, obs: th.Tensor) -> th.Tensor:
        """Index of the robot's current target (0 if it has none yet)."""
        return self.targets(obs).argmax(-1)

    def tasks(self, obs: th.Tensor) -> th.Tensor:
        """(..., max_tasks, task_features) the task blocks, in the layout's feature order."""
        stop = self.neighbors_start
        return obs[..., self.tasks_start:stop].unflatten(-1, (self.max_tasks, self.task_features))

    def valid_tasks(self, obs: th.Tensor) -> th.Tensor:
        return self.tasks(obs)[..., self._task["valid"]] > 0.5

    def task_distances(self, obs: th.Tensor) -> th.Tensor:
        """(..., max_tasks) distance / L from the robot to each task slot."""
        return self.tasks(obs)[..., self._task["distance"]]

    def utilities(self, obs: th.Tensor) -> th.Tensor:
        """(..., max_tasks) the robot's utility ``r_ij - d_ij / L`` of each task slot (the
        world's :func:`~sb3_swarm.heuristics.policies.greedy_scores` at reward weight 1)."""
        return self.tasks(obs)[..., self._task["reward"]] - self.task_distances(obs)

    def neighbors(self, obs: th.Tensor) -> th.Tensor:
        """(..., alpha, neighbor width) the neighbour blocks."""
        width = self.layout.neighbor_width
        block = obs[..., self.neighbors_start:self.neighbors_start + self.alpha * width]
        return block.unflatten(-1, (self.alpha, width))

    def neighbor_feature(self, neigh: th.Tensor, name: str) -> th.Tensor:
        """Feature ``name`` of :meth:`neighbors` blocks: (..., alpha) for a one-float feature,
        (..., alpha, max_tasks + 1) for ``previous_target``."""
        where = self._neighbor[name]
        return neigh[..., where] if where.stop - where.start > 1 else neigh[..., where.start]

    def previous_targets(self, neigh: th.Tensor) -> th.Tensor:
        """(..., alpha, max_tasks) one-hot of each neighbour's previous target (its "none" apart)."""
        return self.neighbor_feature(neigh, "previous_target")[..., :self.max_tasks]

    def per_task(self, obs: th.Tensor) -> th.Tensor:
        """(..., max_tasks, per_task_input): self block, task block, is-my-target, the share of my
        neighbours whose previous target is the task, and the share of those that are
        closer to it than I am and not yet bound there (they would take its slots first)."""
        t = self.max_tasks
        own = self.self_block(obs)
        self_block = own[..., None, :].expand(*own.shape[:-1], t, own.shape[-1])
        is_target = self.targets(obs)[..., None]
        tasks = self.tasks(obs)
        if self.alpha > 0:
            neigh = self.neighbors(obs)
            heading = self.previous_targets(neigh)  # (..., alpha, T)
            share = heading.sum(-2)[..., None] / self.alpha
            rel_x, rel_y = self._task["rel_x"], self._task["rel_y"]
            their_distance = th.hypot(
                tasks[..., None, :, rel_x] - self.neighbor_feature(neigh, "rel_x")[..., :, None],
                tasks[..., None, :, rel_y] - self.neighbor_feature(neigh, "rel_y")[..., :, None])
            mine = tasks[..., None, :, self._task["distance"]]
            ahead = heading * ((their_distance < mine) & (their_distance > self.bind_distance))
            closer = ahead.sum(-2)[..., None] / self.alpha
        else:
            share = closer = th.zeros_like(is_target)
        return th.cat([self_block, tasks, is_target, share, closer], dim=-1)

    def task_part(self, per_task: th.Tensor) -> th.Tensor:
        """:meth:`per_task` features without the self block: (..., per_task_input - self_width)."""
        return per_task[..., self.self_width:]

    def neighbor_task(self, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """Every observed neighbour expressed relative to every task, for a set encoder.

        Returns ``(features, valid)``: (..., max_tasks, alpha, NEIGHBOR_TASK_FEATURES) and
        (..., max_tasks, alpha) bool. Features of neighbour k for task j: its distance to j,
        that distance minus mine, whether j was its previous target, whether it had none, its
        distance to me, its relative velocity (2), and whether it sits within binding
        distance of j (bound there, or about to be).
        """
        neigh = self.neighbors(obs)
        tasks = self.tasks(obs)
        motion = [self._neighbor[name].start for name in ("rel_x", "rel_y", "rel_vx", "rel_vy")]
        position, velocity = _take(neigh, motion[:2]), _take(neigh, motion[2:])
        task_position = _take(tasks, [self._task["rel_x"], self._task["rel_y"]])
        offset = task_position[..., :, None, :] - position[..., None, :, :]  # (..., T, alpha, 2)
        theirs = offset.pow(2).sum(-1).add(1e-12).sqrt()
        mine = tasks[..., :, None, self._task["distance"]].expand_as(theirs)
        previous = self.neighbor_feature(neigh, "previous_target")
        chose = previous[..., :self.max_tasks].transpose(-1, -2)  # (..., T, alpha): k chose j
        shape = theirs.shape
        none = previous[..., None, :, self.max_tasks].expand(shape)
        apart = position[..., None, :, :].pow(2).sum(-1).add(1e-12).sqrt().expand(shape)
        velocity = velocity[..., None, :, :].expand(*shape, 2)
        near = (theirs <= self.bind_distance).to(obs.dtype)
        features = th.cat([th.stack([theirs, theirs - mine, chose, none, apart], -1),
                           velocity, near[..., None]], dim=-1)
        valid = (self.neighbor_feature(neigh, "valid")[..., None, :] > 0.5).expand(shape)
        return features, valid

    def neighbor_rows(self, obs: th.Tensor, tolerance: float = 1e-4) -> th.Tensor:
        """Which row of a batch of whole swarms each neighbour slot observes.

        Robot i's slot k holds ``rel_ik = (p_k - p_i) / L`` and every robot's own block holds
        ``x_i = p_i / L``, so neighbour k is the row whose own position equals ``x_i + rel_ik``
        (to about 1e-7 in float32). Among rows within ``tolerance`` (max norm, units of L) a row
        whose own target equals the slot's previous target is preferred (co-located robots),
        then the nearest; two slots of one robot that match the same co-located robots get
        different ones. Rows are matched within each leading batch element only, so a batch
        may hold several swarm copies (a VecEnv's, copy-major): copies are different scenarios,
        and two robots of different copies within 1e-4 L of each other, with the same target,
        are practically impossible.

        Parameters
        ----------
        obs
            (..., R, obs_dim): every robot of each swarm copy.
        tolerance
            Largest position mismatch of a match.

        Returns
        -------
        (..., R, alpha) long: the row (within the same leading batch element) of each valid
        neighbour slot, -1 for invalid slots.

        Raises
        ------
        ValueError
            When a valid slot has no row within ``tolerance``: ``obs`` is not whole swarms.
        """
        lead, rows, alpha = obs.shape[:-2], obs.shape[-2], self.alpha
        if alpha == 0 or rows == 0:
            return th.full((*lead, rows, alpha), -1, dtype=th.long, device=obs.device)
        flat = obs.reshape(-1, rows, obs.shape[-1])
        neigh = self.neighbors(flat)
        valid = self.neighbor_feature(neigh, "valid") > 0.5  # (B, R, alpha)
        rel = _take(neigh, [self._neighbor["rel_x"].start, self._neighbor["rel_y"].start])
        position = self.positions(flat)
        query = (position[:, :, None, :] + rel).flatten(1, 2)  # (B, R * alpha, 2)
        # a robot's target as one code (max_tasks: none), and each slot's previous target
        has_target = self.targets(flat).amax(-1) > 0.5
        code = th.where(has_target, self.own_target(flat), self.max_tasks)
        slot_code = self.neighbor_feature(neigh, "previous_target").argmax(-1).flatten(1)
        # candidates: the rows whose x lies within tolerance of the query's, by a sorted search
        xs, order = position[..., 0].sort(-1)
        low = th.searchsorted(xs, query[..., 0].contiguous() - tolerance)
        high = th.searchsorted(xs, query[..., 0].contiguous() + tolerance, right=True)
        width = max(int((high - low).max()), 1)
        window = low[..., None] + th.arange(width, device=obs.device)  # (B, Q, width)
        inside = window < high[..., None]
        candidate = order.gather(-1, window.clamp_max(rows - 1).flatten(1)).unflatten(1, window.shape[1:])
        batch = th.arange(len(flat), device=obs.device)[:, None, None]
        gap = (query[..., None, :] - position[batch, candidate]).abs().amax(-1)
        self_row = th.arange(rows, device=obs.device).repeat_interleave(alpha)[:, None]
        pair = gap / tolerance + 2.0 * (slot_code[..., None] != code[batch, candidate])
        pair = pair.masked_fill(~inside | (gap > tolerance) | (candidate == self_row), float("inf"))
        keep = min(alpha, width)
        cost, found = pair.topk(keep, -1, largest=False)  # best first
        cost = cost.unflatten(1, (rows, alpha))  # (B, R, alpha, keep)
        index = candidate.gather(-1, found).unflatten(1, (rows, alpha))
        missing = valid & ~th.isfinite(cost[..., 0])
        if missing.any():
            b, i, k = (int(v) for v in missing.nonzero()[0])
            raise ValueError(
                f"observations are not whole swarms: neighbour slot {k} of row {i} (batch "
                f"element {b}) has no robot within {tolerance:g} of where it is observed — pass "
                "every robot of each swarm copy, copy-major")
        # slots of one robot that matched the same best row take its next equal candidates
        best = index[..., 0]
        same = (best[..., :, None] == best[..., None, :]) & valid[..., None, :]
        rank = th.tril(same, diagonal=-1).sum(-1).clamp_max(keep - 1)
        ranked_cost = cost.gather(-1, rank[..., None])[..., 0]
        equal = th.isfinite(ranked_cost) & ((ranked_cost // 2) == (cost[..., 0] // 2))
        chosen = th.where(equal, index.gather(-1, rank[..., None])[..., 0], best)
        return th.where(valid, chosen, -1).reshape(*lead, rows, alpha)
