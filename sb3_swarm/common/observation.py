"""Named views of swarm observations in torch, shared by every algorithm's networks."""

from __future__ import annotations

import torch as th

from sb3_swarm.envs.config import SwarmConfig

TASK_DISTANCE = 6  # index of the distance / L feature inside a task block (every layout)
PER_TASK_EXTRA = 3  # is-my-target, neighbour share, closer competitors
#: Features of one (task, neighbour) pair in :meth:`ObservationView.neighbor_task`.
NEIGHBOR_TASK_FEATURES = 8
#: The binding distance in observation units (``d_bind / field_size``) of the default world.
DEFAULT_BIND_DISTANCE = 0.03


def bind_distance_of(config: SwarmConfig) -> float:
    """The binding distance in observation units: positions are divided by ``field_size``."""
    return config.d_bind / config.field_size


class ObservationView:
    """Named views of swarm observations (..., obs_dim), for ``max_tasks`` and ``alpha``.

    The layout (v1: 10 task features, v2: 11) is read off ``obs_dim``; ``bind_distance`` is
    the world's in observation units (:func:`bind_distance_of`).
    """

    def __init__(self, max_tasks: int, alpha: int, obs_dim: int,
                 bind_distance: float = DEFAULT_BIND_DISTANCE) -> None:
        self.max_tasks, self.alpha = max_tasks, alpha
        self.bind_distance = bind_distance
        task_part = obs_dim - 6 - max_tasks - alpha * (max_tasks + 6)
        if task_part <= 0 or task_part % max_tasks:
            raise ValueError(f"observations of size {obs_dim} fit no swarm layout with "
                             f"max_tasks={max_tasks}, alpha={alpha}")
        self.task_features = task_part // max_tasks
        self.per_task_input = 6 + self.task_features + PER_TASK_EXTRA
        self.tasks_start = 6 + max_tasks
        self.neighbors_start = self.tasks_start + max_tasks * self.task_features

    def positions(self, obs: th.Tensor) -> th.Tensor:
        return obs[..., 0:2]

    def free(self, obs: th.Tensor) -> th.Tensor:
        return obs[..., 5] > 0.5

    def own_target(self, obs: th.Tensor) -> th.Tensor:
        """Index of the robot's current target (0 if it has none yet)."""
        return obs[..., 6:6 + self.max_tasks].argmax(-1)

    def tasks(self, obs: th.Tensor) -> th.Tensor:
        stop = self.neighbors_start
        return obs[..., self.tasks_start:stop].unflatten(-1, (self.max_tasks, self.task_features))

    def valid_tasks(self, obs: th.Tensor) -> th.Tensor:
        return self.tasks(obs)[..., -1] > 0.5

    def task_distances(self, obs: th.Tensor) -> th.Tensor:
        """(..., max_tasks) distance / L from the robot to each task slot."""
        return self.tasks(obs)[..., TASK_DISTANCE]

    def per_task(self, obs: th.Tensor) -> th.Tensor:
        """(..., max_tasks, per_task_input): self block, task block, is-my-target, the share of my
        neighbours whose previous target is the task, and the share of those that are
        closer to it than I am and not yet bound there (they would take its slots first)."""
        t = self.max_tasks
        self_block = obs[..., None, 0:6].expand(*obs.shape[:-1], t, 6)
        is_target = obs[..., 6:6 + t, None]
        tasks = self.tasks(obs)
        if self.alpha > 0:
            width = 4 + t + 2
            neigh = obs[..., self.neighbors_start:self.neighbors_start + self.alpha * width]
            neigh = neigh.unflatten(-1, (self.alpha, width))
            heading = neigh[..., 4:4 + t]  # (..., alpha, T) previous-target one-hot
            share = heading.sum(-2)[..., None] / self.alpha
            their_distance = th.hypot(tasks[..., None, :, 0] - neigh[..., :, None, 0],
                                      tasks[..., None, :, 1] - neigh[..., :, None, 1])  # (..., alpha, T)
            mine = tasks[..., None, :, TASK_DISTANCE]
            ahead = heading * ((their_distance < mine) & (their_distance > self.bind_distance))
            closer = ahead.sum(-2)[..., None] / self.alpha
        else:
            share = closer = th.zeros_like(is_target)
        return th.cat([self_block, tasks, is_target, share, closer], dim=-1)

    def neighbor_task(self, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """Every observed neighbour expressed relative to every task, for a set encoder.

        Returns ``(features, valid)``: (..., max_tasks, alpha, NEIGHBOR_TASK_FEATURES) and
        (..., max_tasks, alpha) bool. Features of neighbour k for task j: its distance to j,
        that distance minus mine, whether j was its previous target, whether it had none, its
        distance to me, its relative velocity (2), and whether it sits within binding
        distance of j (bound there, or about to be).
        """
        t, alpha = self.max_tasks, self.alpha
        width = 4 + t + 2
        neigh = obs[..., self.neighbors_start:self.neighbors_start + alpha * width]
        neigh = neigh.unflatten(-1, (alpha, width))
        tasks = self.tasks(obs)
        offset = tasks[..., :, None, 0:2] - neigh[..., None, :, 0:2]  # (..., T, alpha, 2)
        theirs = offset.pow(2).sum(-1).add(1e-12).sqrt()
        mine = tasks[..., :, None, TASK_DISTANCE].expand_as(theirs)
        previous = neigh[..., 4:4 + t].transpose(-1, -2)  # (..., T, alpha): k chose j
        shape = theirs.shape
        none = neigh[..., None, :, 4 + t].expand(shape)
        apart = neigh[..., None, :, 0:2].pow(2).sum(-1).add(1e-12).sqrt().expand(shape)
        velocity = neigh[..., None, :, 2:4].expand(*shape, 2)
        near = (theirs <= self.bind_distance).to(obs.dtype)
        features = th.cat([th.stack([theirs, theirs - mine, previous, none, apart], -1),
                           velocity, near[..., None]], dim=-1)
        valid = (neigh[..., None, :, -1] > 0.5).expand(shape)
        return features, valid
