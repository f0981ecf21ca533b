"""The joint replay buffer of LIA_MADDPG: whole swarm steps, observations stored once."""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import BaseBuffer


class JointSamples(NamedTuple):
    """B sampled swarm steps (B x N transitions)."""

    observations: th.Tensor  # (B, N, obs_dim)
    actions: th.Tensor  # (B, N, action_dim)
    next_observations: th.Tensor  # (B, N, obs_dim)
    rewards: th.Tensor  # (B, N)
    terminated: th.Tensor  # (B,) the episode ended by termination (not by a time limit)
    discounts: th.Tensor  # (B,) gamma ** (steps to next_observations)
    weights: th.Tensor  # (B,) importance weights (ones without prioritised replay)
    indices: np.ndarray  # (B,) flat entry indices, for priority updates


class JointReplayBuffer(BaseBuffer):
    """One entry per swarm copy and time step, holding every robot's data.

    The VecEnv's sub-envs are copy-major (``copy * N + robot``), so a VecEnv step of
    ``n_envs = copies * N`` becomes ``copies`` entries. The next observation of an entry is
    the following entry of the same copy; terminal observations are kept apart, so memory
    stays near the raw observation size. ``buffer_size`` counts robot transitions, as in SB3.

    Parameters
    ----------
    n_robots
        N, the robots of one swarm copy.
    prioritized
        Proportional prioritised replay over swarm steps (priority = mean |TD| of the step).
    priority_alpha, priority_beta
        Exponents of the priorities and of the importance weights.
    n_steps, gamma
        Rewards are summed over up to ``n_steps`` swarm steps (stopping at the episode end
        and at the newest entry); ``next_observations`` is the observation after them and
        ``discounts`` is ``gamma`` to the number of steps summed.
    optimize_memory_usage
        SB3's signature (its off-policy base passes it); this buffer always stores each
        observation once, which is what the option asks of SB3's ``ReplayBuffer``.
    """

    def __init__(self, buffer_size: int, observation_space: spaces.Space,
                 action_space: spaces.Space, device: th.device | str = "auto", n_envs: int = 1,
                 optimize_memory_usage: bool = False, handle_timeout_termination: bool = True,
                 n_robots: int = 1, prioritized: bool = False, priority_alpha: float = 0.6,
                 priority_beta: float = 0.4, n_steps: int = 1, gamma: float = 0.99) -> None:
        super().__init__(buffer_size, observation_space, action_space, device, n_envs=n_envs)
        if n_envs % n_robots:
            raise ValueError(f"n_envs={n_envs} is not a multiple of n_robots={n_robots}")
        self.n_robots = n_robots
        self.n_copies = n_envs // n_robots
        self.buffer_size = max(buffer_size // n_envs, 2)
        shape = (self.buffer_size, self.n_copies, n_robots)
        self.observations = np.zeros((*shape, *self.obs_shape), dtype=np.float32)
        self.actions = np.zeros((*shape, self.action_dim), dtype=np.float32)
        self.rewards = np.zeros(shape, dtype=np.float32)
        self.ended = np.zeros(shape[:2], dtype=bool)
        self.terminated = np.zeros(shape[:2], dtype=bool)
        self.terminal_observations: dict[tuple[int, int], np.ndarray] = {}
        self.handle_timeout_termination = handle_timeout_termination
        self.prioritized = prioritized
        self.priority_alpha, self.priority_beta = priority_alpha, priority_beta
        self.priorities = np.zeros(shape[:2], dtype=np.float64)
        self._max_priority = 1.0
        if not isinstance(n_steps, int) or n_steps < 1:
            raise ValueError(f"n_steps={n_steps!r}: must be an integer >= 1")
        self.n_steps, self.gamma = n_steps, gamma

    def nbytes(self) -> int:
        """Bytes held by the stored data."""
        arrays = (self.observations, self.actions, self.rewards, self.ended, self.terminated,
                  self.priorities)
        return sum(a.nbytes for a in arrays) + sum(
            v.nbytes for v in self.terminal_observations.values())

    def add(self, obs: np.ndarray, next_obs: np.ndarray, action: np.ndarray, reward: np.ndarray,
            done: np.ndarray, infos: list[dict[str, Any]]) -> None:
        c, n = self.n_copies, self.n_robots
        pos = self.pos
        for copy in range(c):
            self.terminal_observations.pop((pos, copy), None)
        self.observations[pos] = np.asarray(obs).reshape(c, n, *self.obs_shape)
        self.actions[pos] = np.asarray(action).reshape(c, n, self.action_dim)
        self.rewards[pos] = np.asarray(reward).reshape(c, n)
        copy_done = np.asarray(done).reshape(c, n).any(axis=1)
        timeout = np.array([bool(infos[copy * n].get("TimeLimit.truncated", False))
                            for copy in range(c)]) if self.handle_timeout_termination else \
            np.zeros(c, dtype=bool)
        self.ended[pos] = copy_done
        self.terminated[pos] = copy_done & ~timeout
        next_obs = np.asarray(next_obs).reshape(c, n, *self.obs_shape)
        for copy in np.flatnonzero(copy_done):
            self.terminal_observations[(pos, int(copy))] = next_obs[copy].copy()
        self.newest_next_obs = next_obs.copy()
        self.priorities[pos] = self._max_priority
        self.pos += 1
        if self.pos == self.buffer_size:
            self.full = True
            self.pos = 0

    def end_open_episodes(self) -> None:
        """End the newest entry of every copy whose episode was in progress as a time-limit
        truncation, bootstrapping from the observation that followed it: for a resumed run,
        which starts from a reset (without this the entry's successor would be taken from the
        next episode's first step)."""
        next_obs = getattr(self, "newest_next_obs", None)
        if next_obs is None or (self.pos == 0 and not self.full):
            return
        newest = (self.pos - 1) % self.buffer_size
        for copy in np.flatnonzero(~self.ended[newest]):
            self.ended[newest, copy] = True
            self.terminated[newest, copy] = False
            self.terminal_observations[(newest, int(copy))] = next_obs[copy].copy()

    def _valid_positions(self) -> np.ndarray:
        """Positions whose successor is stored (the newest entry's is not, unless it ended)."""
        newest = (self.pos - 1) % self.buffer_size
        if self.full:
            positions = np.arange(self.buffer_size)
        else:
            positions = np.arange(self.pos)
        return positions[positions != newest] if positions.size > 1 else positions

    def sample(self, batch_size: int, env=None) -> JointSamples:
        positions = self._valid_positions()
        flat_candidates = (positions[:, None] * self.n_copies + np.arange(self.n_copies)).ravel()
        if self.prioritized:
            prio = self.priorities.ravel()[flat_candidates] ** self.priority_alpha
            prob = prio / prio.sum()
            choice = np.random.choice(flat_candidates.size, size=batch_size, p=prob)
            weights = (flat_candidates.size * prob[choice]) ** (-self.priority_beta)
            weights = weights / weights.max()
        else:
            choice = np.random.randint(0, flat_candidates.size, size=batch_size)
            weights = np.ones(batch_size)
        flat = flat_candidates[choice]
        return self._get_samples(flat, weights)

    def _get_samples(self, flat: np.ndarray, weights: np.ndarray, env=None) -> JointSamples:
        pos, copy = np.divmod(flat, self.n_copies)
        newest = (self.pos - 1) % self.buffer_size
        rewards = np.zeros((len(flat), self.n_robots), dtype=np.float32)
        discounts = np.ones(len(flat), dtype=np.float32)
        last = pos.copy()  # entry whose successor is the bootstrap observation
        open_ = np.ones(len(flat), dtype=bool)
        for k in range(self.n_steps):
            at = (pos + k) % self.buffer_size
            rewards[open_] += discounts[open_, None] * self.rewards[at[open_], copy[open_]]
            discounts[open_] *= self.gamma
            last[open_] = at[open_]
            open_ &= ~self.ended[at, copy] & (at != newest) & ((at + 1) % self.buffer_size != newest)
        obs = self.observations[pos, copy]
        next_obs = self.observations[(last + 1) % self.buffer_size, copy]
        ended = self.ended[last, copy]
        for k in np.flatnonzero(ended):
            next_obs[k] = self.terminal_observations[(int(last[k]), int(copy[k]))]
        to = lambda array: th.as_tensor(array, device=self.device)
        return JointSamples(
            observations=to(obs), actions=to(self.actions[pos, copy]), next_observations=to(next_obs),
            rewards=to(rewards), terminated=to(self.terminated[last, copy].astype(np.float32)),
            discounts=to(discounts), weights=to(weights.astype(np.float32)), indices=flat)

    def update_priorities(self, indices: np.ndarray, td_errors: np.ndarray) -> None:
        """Set the priorities of sampled swarm steps from their mean absolute TD error."""
        priority = np.abs(td_errors) + 1e-6
        self.priorities.reshape(-1)[indices] = priority
        self._max_priority = max(self._max_priority, float(priority.max()))


def uniform_valid_tasks(valid: np.ndarray) -> np.ndarray:
    """(n,) a uniformly drawn valid task per robot from an (n, T) validity mask (warm-up actions)."""
    return np.where(valid, np.random.random(valid.shape), -1.0).argmax(-1)
