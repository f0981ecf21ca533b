"""SuperSuit's parameter-sharing vectorization of the swarm, as one SB3 VecEnv (docs/design.md §3)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import supersuit as ss
from stable_baselines3.common.vec_env import VecEnv, VecMonitor

from sb3_swarm.envs.config import SwarmConfig, make_config
from sb3_swarm.envs.swarm_env import INFO_LEVELS, SwarmTaskAllocationEnv


def copy_seeds(seed: int, n_swarms: int) -> list[int]:
    """Independent scenario seeds of the swarm copies (``SeedSequence(seed).spawn``)."""
    return [int(child.generate_state(1, np.uint64)[0] >> np.uint64(1))
            for child in np.random.SeedSequence(seed).spawn(n_swarms)]


class SwarmVecEnv(VecEnv):
    """SB3 VecEnv over SuperSuit's gymnasium ``concat_vec_envs_v1`` of swarm copies.

    Sub-env ``c * N + i`` is robot ``i`` of swarm copy ``c``. It keeps SB3 seeding
    (copies get independent seeds), reports time-limit truncation as
    ``TimeLimit.truncated``, and serves ``get_attr`` / ``env_method`` / ``action_masks``.
    """

    def __init__(self, config: SwarmConfig, n_swarms: int = 1, infos: str = "lean") -> None:
        if infos not in INFO_LEVELS:
            raise ValueError(f"infos={infos!r}: must be 'lean' or 'full'")
        if not isinstance(n_swarms, int) or n_swarms < 1:
            raise ValueError(f"n_swarms={n_swarms!r}: must be an integer >= 1")
        self.config = config
        self.n_robots = config.n_robots
        self.n_swarms = n_swarms
        markov = ss.pettingzoo_env_to_vec_env_v1(SwarmTaskAllocationEnv(config, info_level=infos))
        self.venv = ss.concat_vec_envs_v1(markov, n_swarms, num_cpus=0, base_class="gymnasium")
        self.swarm_envs: list[SwarmTaskAllocationEnv] = [v.par_env for v in self.venv.vec_envs]
        super().__init__(n_swarms * self.n_robots, self.venv.observation_space,
                         self.venv.action_space)
        self._actions: np.ndarray | None = None

    # ------------------------------------------------------------------ VecEnv API
    def reset(self) -> np.ndarray:
        seed = self._seeds[0] if self._seeds and self._seeds[0] is not None else None
        seeds = copy_seeds(seed, self.n_swarms) if seed is not None else [None] * self.n_swarms
        observations = []
        for venv, copy_seed in zip(self.venv.vec_envs, seeds):
            obs, _ = venv.reset(seed=copy_seed)
            observations.append(obs)
        self._reset_seeds()
        self._reset_options()
        return np.concatenate(observations, axis=0)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, rewards, terminations, truncations, infos = self.venv.step(self._actions)
        dones = terminations | truncations
        for index in np.flatnonzero(dones):
            infos[index]["TimeLimit.truncated"] = bool(truncations[index] and not terminations[index])
        return obs, rewards, dones.astype(bool), infos

    def close(self) -> None:
        self.venv.close()

    def _swarm_of(self, indices) -> list[SwarmTaskAllocationEnv]:
        return [self.swarm_envs[i // self.n_robots] for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(env, attr_name) for env in self._swarm_of(indices)]

    def has_attr(self, attr_name: str) -> bool:
        return attr_name == "action_masks" or hasattr(self.swarm_envs[0], attr_name)

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for env in self._swarm_of(indices):
            setattr(env, attr_name, value)

    def env_method(self, method_name: str, *args, indices=None, **kwargs) -> list[Any]:
        if method_name == "action_masks":
            return list(self.action_masks()[list(self._get_indices(indices))])
        return [getattr(env, method_name)(*args, **kwargs) for env in self._swarm_of(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def _get_indices(self, indices) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return indices

    # ------------------------------------------------------------------ swarm views
    def action_masks(self) -> np.ndarray:
        """(num_envs, max_tasks) bool: the task slots that hold a real task."""
        mask = self.swarm_envs[0].world.valid_tasks()
        return np.broadcast_to(mask, (self.num_envs, mask.size)).copy()

    def worlds(self):
        """The :class:`SwarmWorld` of each swarm copy, in copy order."""
        return [env.world for env in self.swarm_envs]


def make_swarm_vec_env(n_robots: int | None = None, n_tasks: int | None = None,
                       n_swarms: int = 1, action_type: str = "continuous",
                       seed: int | None = None, infos: str = "lean", preset: str | None = None,
                       monitor: bool = True, **config: Any) -> VecEnv:
    """The swarm as one SB3 VecEnv of ``n_swarms * N`` sub-envs, wrapped in a VecMonitor.

    Parameters
    ----------
    n_robots, n_tasks
        Swarm size; or give ``preset``.
    n_swarms
        Independent swarm copies stepped together.
    action_type
        ``"continuous"`` or ``"discrete"``.
    seed
        Seeds the first reset; copies get independent seeds from ``SeedSequence(seed)``.
    infos
        ``"lean"``: only what SB3 needs; ``"full"``: every per-robot info of the env.
    **config
        Any other SwarmConfig field.
    """
    fields = dict(config, action_type=action_type)
    if n_robots is not None:
        fields["n_robots"] = n_robots
    if n_tasks is not None:
        fields["n_tasks"] = n_tasks
    venv: VecEnv = SwarmVecEnv(make_config(preset=preset, **fields), n_swarms=n_swarms, infos=infos)
    if seed is not None:
        venv.seed(seed)
    if monitor:
        venv = VecMonitor(venv)
    return venv
