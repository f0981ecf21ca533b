"""The clairvoyant utility bound U* of a scenario (docs/design.md §5)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from sb3_swarm.envs.world import SwarmWorld


def least_travel(world: SwarmWorld) -> np.ndarray:
    """(N, M) least travel ``d*_ij`` (m) for robot i to bind task j at some step; inf if never.

    Pair (i, j) can bind at step k when ``|T_j(k) - P_i| - d_bind <= v_i * tau * k``;
    its travel then is ``max(0, |T_j(k) - P_i| - d_bind)``. Uses the initial state.
    """
    cfg = world.config
    start = world.robot_pos
    future = world.task_path[1:]  # (K, M, 2), the same realised path for every method
    diff = future[:, None, :, :] - start[None, :, None, :]
    gap = np.sqrt(np.einsum("knmd,knmd->knm", diff, diff)) - cfg.d_bind
    reach = world.robot_speed[None, :, None] * cfg.tau * np.arange(1, len(future) + 1)[:, None, None]
    travel = np.where(gap <= reach, np.maximum(gap, 0.0), np.inf)
    return travel.min(axis=0)


def utility_bound(world: SwarmWorld) -> float:
    """U*: the best capacity-respecting assignment on ``max(0, r_ij - d*_ij / L)``.

    Call right after ``world.reset(seed)``. Each robot may also stay out (worth 0), so no
    executable policy can exceed it.
    """
    value = np.maximum(world.reward - least_travel(world) / world.config.field_size, 0.0)
    slots = np.repeat(np.arange(world.n_tasks), world.capacity)
    rows, cols = linear_sum_assignment(value[:, slots], maximize=True)
    return float(value[rows, slots[cols]].sum())
