"""Heuristic swarm policies on the world's arrays (docs/design.md §5) and the policy interface."""

from __future__ import annotations

from typing import Protocol

import numpy as np
from scipy.optimize import linear_sum_assignment

from sb3_swarm.envs.world import SwarmWorld


class SwarmPolicy(Protocol):
    """What ``evaluate`` runs: one choice per robot per step.

    ``reset(seed)`` is called at the start of each scenario with its seed;
    ``act(world, obs)`` returns (N,) task indices in ``[0, n_tasks)``; ``obs`` is
    ``world.observe()`` when ``needs_obs`` is true, else ``None``.
    """

    needs_obs: bool
    reward_mode: str

    def reset(self, seed: int) -> None: ...

    def act(self, world: SwarmWorld, obs: np.ndarray | None) -> np.ndarray: ...


def greedy_scores(world: SwarmWorld, reward_weight: float) -> np.ndarray:
    """(N, M) greedy scores ``reward_weight * r_ij - d_ij / L``."""
    return reward_weight * world.reward - world.distances() / world.config.field_size


def keep_bound_targets(world: SwarmWorld, choices: np.ndarray) -> np.ndarray:
    """Bound robots keep their target; free robots take ``choices``."""
    return np.where(world.robot_bound, world.robot_target, choices)


class RandomPolicy:
    """A uniform task per robot per step, from a stream seeded by the scenario seed."""

    needs_obs = False
    reward_mode = "paper"

    def __init__(self) -> None:
        self._rng = np.random.default_rng(0)

    def reset(self, seed: int) -> None:
        self._rng = np.random.default_rng([seed, 1])

    def act(self, world: SwarmWorld, obs: np.ndarray | None) -> np.ndarray:
        return keep_bound_targets(world, self._rng.integers(0, world.n_tasks, world.n_robots))


class GreedyPolicy:
    """Each free robot picks ``argmax_j w * r_ij - d_ij / L``.

    Parameters
    ----------
    mode
        ``"paper"``: the paper's greedy, ``w = phi1``; ``"utility"``: ``w = 1``, the
        utility itself (``greedy_utility``).
    """

    needs_obs = False
    reward_mode = "paper"  # what policy improvement matches: a heuristic counts as paper

    def __init__(self, mode: str = "paper") -> None:
        if mode not in ("paper", "utility"):
            raise ValueError(f"mode={mode!r}: must be 'paper' or 'utility'")
        self.mode = mode

    def reset(self, seed: int) -> None:
        pass

    def weight(self, world: SwarmWorld) -> float:
        return world.config.phi1 if self.mode == "paper" else 1.0

    def act(self, world: SwarmWorld, obs: np.ndarray | None) -> np.ndarray:
        choices = np.argmax(greedy_scores(world, self.weight(world)), axis=1)
        return keep_bound_targets(world, choices)


def oracle_assignment(utility: np.ndarray, room: np.ndarray) -> np.ndarray:
    """(F,) the task of each row of ``utility`` (F, M) in the best assignment to ``room`` (M,)
    slots per task (at most one robot a slot, as many pairs as rows or slots allow), M for a
    row left without a slot."""
    slots = np.repeat(np.arange(room.size), room)
    assigned = np.full(utility.shape[0], room.size)
    if slots.size and utility.shape[0]:
        rows, cols = linear_sum_assignment(utility[:, slots], maximize=True)
        assigned[rows] = slots[cols]
    return assigned


class OraclePolicy:
    """Centralized, capacity-aware: an exact assignment of all free robots to the remaining
    ``capacity - bound`` slots of each task on utility ``r_ij - d_ij / L``, re-planned every
    step; robots left without a slot take their greedy_utility task."""

    needs_obs = False
    reward_mode = "paper"

    def reset(self, seed: int) -> None:
        pass

    def act(self, world: SwarmWorld, obs: np.ndarray | None) -> np.ndarray:
        utility = greedy_scores(world, 1.0)
        choices = np.argmax(utility, axis=1)
        free = np.flatnonzero(~world.robot_bound)
        assigned = oracle_assignment(utility[free], np.maximum(world.capacity - world.task_bound, 0))
        choices[free] = np.where(assigned < world.n_tasks, assigned, choices[free])
        return keep_bound_targets(world, choices)


def deviation_probability(world: SwarmWorld, choices: np.ndarray) -> np.ndarray:
    """Eq. 26: ``delta_i = exp(-(h_bar (x) h)_j * (alpha_i - beta_i))`` for choice j of robot i.

    ``h_bar (x) h = max(capacity - bound, 0)``; ``alpha_i`` counts valid neighbours,
    ``beta_i`` those whose previous target equals robot i's choice.
    """
    room = np.maximum(world.capacity - world.task_bound, 0)[choices]
    neighbors, _ = world.neighbors()
    valid = neighbors >= 0
    previous = world.robot_target[np.where(valid, neighbors, 0)]
    alpha = valid.sum(axis=1)
    beta = (valid & (previous == choices[:, None])).sum(axis=1)
    return np.exp(-room * (alpha - beta).astype(float))


class PolicyImprovement:
    """Algorithm 2 (the ``+pi`` suffix) around any policy.

    A free robot whose draw falls under :func:`deviation_probability` switches to the
    greedy of the base policy's reward mode, over tasks that still have room.

    Parameters
    ----------
    base
        The wrapped :class:`SwarmPolicy`.
    """

    def __init__(self, base: SwarmPolicy) -> None:
        self.base = base
        self.needs_obs = base.needs_obs
        self.reward_mode = base.reward_mode
        self._greedy = GreedyPolicy("paper" if base.reward_mode == "paper" else "utility")
        self._rng = np.random.default_rng(0)

    def reset(self, seed: int) -> None:
        self.base.reset(seed)
        self._rng = np.random.default_rng([seed, 2])

    def act(self, world: SwarmWorld, obs: np.ndarray | None) -> np.ndarray:
        choices = np.asarray(self.base.act(world, obs))
        deviate = (self._rng.random(world.n_robots) < deviation_probability(world, choices))
        deviate &= ~world.robot_bound
        room = world.capacity - world.task_bound > 0
        if deviate.any() and room.any():
            scores = greedy_scores(world, self._greedy.weight(world))
            scores = np.where(room[None, :], scores, -np.inf)
            choices = np.where(deviate, np.argmax(scores, axis=1), choices)
        return choices
