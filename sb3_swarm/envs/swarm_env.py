"""The PettingZoo ParallelEnv over :class:`SwarmWorld` (docs/design.md §3)."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium.utils import EzPickle
from pettingzoo import ParallelEnv
from pettingzoo.utils import parallel_to_aec, wrappers

from sb3_swarm.envs.backends import check_backend, make_world
from sb3_swarm.envs.config import SwarmConfig, make_config
from sb3_swarm.envs.layout import OBS_BOUND, SPEED_SCALE, observation_layout
from sb3_swarm.envs.render import render_frame
from sb3_swarm.envs.world import WorldSnapshot

INFO_LEVELS = ("full", "lean")
#: The episode summary in every robot's infos after the last step (with ``info_level="full"``
#: at every step, the episode so far): flat keys, not SB3's ``"episode"``.
EPISODE_SUMMARY_KEYS = ("swarm_episode_utility", "swarm_episode_bind_step", "swarm_episode_paid",
                        "swarm_episode_total_utility", "swarm_episode_length",
                        "swarm_episode_bound_rate", "swarm_episode_truncated")


class SwarmTaskAllocationEnv(ParallelEnv, EzPickle):
    """Robot-swarm dynamic task allocation as a PettingZoo ParallelEnv.

    Parameters
    ----------
    config
        A :class:`SwarmConfig`; or give ``preset`` and/or its fields as keywords.
    preset
        ``"N60-M10"`` or any ``"N<robots>-M<tasks>"``.
    render_mode
        ``"rgb_array"`` or ``None``.
    info_level
        ``"full"``: every per-robot info of docs/design.md §7; ``"lean"``: only the episode summary.
    backend
        ``"numpy"`` (the vectorized world) or ``"pybullet"`` (robots moved by PyBullet,
        :class:`~sb3_swarm.envs.pybullet_world.PyBulletSwarmWorld`; needs the ``sim`` extra).
    accel_limit, collisions
        PyBullet backend only: the robots' acceleration limit in m/s^2 (``None``: unlimited)
        and whether robots collide with each other.
    **fields
        SwarmConfig fields (``n_robots``, ``n_tasks``, ``max_cycles``, ...).
    """

    metadata = {"render_modes": ["rgb_array"], "name": "swarm_task_allocation_v0",
                "is_parallelizable": True, "render_fps": 10}

    def __init__(self, config: SwarmConfig | None = None, preset: str | None = None,
                 render_mode: str | None = None, info_level: str = "full", backend: str = "numpy",
                 accel_limit: float | None = None, collisions: bool = False, **fields: Any) -> None:
        EzPickle.__init__(self, config=config, preset=preset, render_mode=render_mode,
                          info_level=info_level, backend=backend, accel_limit=accel_limit,
                          collisions=collisions, **fields)
        check_backend(backend)
        if backend == "numpy" and (accel_limit is not None or collisions):
            raise ValueError("accel_limit and collisions need backend='pybullet'")
        self.backend = backend
        self._world_kwargs = ({"accel_limit": accel_limit, "collisions": collisions}
                              if backend == "pybullet" else {})
        if config is None:
            config = make_config(preset=preset, **fields)
        elif preset is not None or fields:
            raise ValueError("give either config or preset/fields, not both")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode={render_mode!r}: supported are None and 'rgb_array'")
        if info_level not in INFO_LEVELS:
            raise ValueError(f"info_level={info_level!r}: must be one of {INFO_LEVELS}")
        self.render_mode = render_mode
        self.info_level = info_level
        self.possible_agents = [f"robot_{i}" for i in range(config.n_robots)]
        self.agents: list[str] = []
        self._set_config(config)
        self._scenario_rng: np.random.Generator | None = None
        self.scenario_seed: int | None = None

    def _set_config(self, config: SwarmConfig) -> None:
        self.config = config
        if getattr(self, "world", None) is not None and hasattr(self.world, "close"):
            self.world.close()
        self.world = make_world(config, self.backend, **self._world_kwargs)
        t = config.max_tasks
        self._obs_space = gymnasium.spaces.Box(-OBS_BOUND, OBS_BOUND, (self.world.obs_size,), np.float32)
        if config.action_type == "discrete":
            self._act_space: gymnasium.Space = gymnasium.spaces.Discrete(t)
        else:
            self._act_space = gymnasium.spaces.Box(-1.0, 1.0, (t,), np.float32)
        n = config.n_robots
        state_size = n * (3 + t + 1) + t * 6 + n * t
        self.state_space = gymnasium.spaces.Box(-2.0, 2.0, (state_size,), np.float32)
        self.observation_layout = observation_layout(config)
        self.observation_layout_version = config.obs_layout

    @property
    def max_cycles(self) -> int:
        return self.config.max_cycles

    @max_cycles.setter
    def max_cycles(self, value: int) -> None:
        self._set_config(self.config.replace(max_cycles=value))
        self.agents = []

    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        return self._obs_space

    def action_space(self, agent: str) -> gymnasium.Space:
        return self._act_space

    # ------------------------------------------------------------------ episode
    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start a scenario; ``seed`` fixes it, later unseeded resets continue its stream."""
        if seed is not None or self._scenario_rng is None:
            self._scenario_rng = np.random.default_rng(np.random.SeedSequence(seed))
        self.scenario_seed = int(self._scenario_rng.integers(2**63 - 1))
        self.world.reset(self.scenario_seed)
        self.agents = self.possible_agents[:]
        obs = self.world.observe()
        observations = dict(zip(self.agents, obs.copy()))
        return observations, self._infos(final=False)

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            raise RuntimeError("the episode is over: call reset() first")
        missing = [agent for agent in self.possible_agents if agent not in actions]
        if missing:
            raise ValueError(f"actions missing for {len(missing)} robot(s), e.g. {missing[0]}")
        try:
            joint = np.asarray([actions[agent] for agent in self.possible_agents])
        except ValueError as error:
            raise ValueError(f"actions have inconsistent shapes: {error}") from None
        if self.config.action_type == "discrete" and joint.ndim == 2 and joint.shape[1] == 1:
            joint = joint[:, 0]
        world = self.world
        # choices_from_actions validates the actions and returns valid choices, so the
        # world's own checks of them (SwarmWorld.step) are skipped
        choices = world.choices_from_actions(joint)
        world._require_reset()
        if world.done:
            raise RuntimeError("the episode is over: call reset() first")
        rewards = world._step(choices)
        terminated = world.all_bound
        timeout = world.step_count >= world.config.max_cycles
        done = terminated or timeout
        truncated = timeout and not terminated
        obs = world.observe().copy()
        agents = self.agents
        observations = dict(zip(agents, obs))
        reward_dict = dict(zip(agents, rewards.tolist()))
        terminations = dict.fromkeys(agents, terminated)
        truncations = dict.fromkeys(agents, truncated)
        infos = self._infos(final=done)
        if done:
            self.agents = []
        return observations, reward_dict, terminations, truncations, infos

    def _infos(self, final: bool) -> dict[str, dict]:
        """Per-robot infos: flat keys of arrays and scalars only (docs/design.md §7), so that
        array-based wrappers (TorchRL's ``PettingZooWrapper``) read them. ``"full"`` gives the
        same keys at every step, the episode summary included (its values so far); ``"lean"``
        gives the summary after the last step only."""
        world = self.world
        if self.info_level == "full":
            neighbors, distances = world.neighbors()
            mask = world.valid_tasks()
            terms = world.reward_terms
            pos, target, bound = world.robot_pos, world.robot_target.tolist(), world.robot_bound.tolist()
            travel, congestion, task = (terms[k].tolist() for k in ("travel", "congestion", "task"))
            # TorchRL masks a categorical action spec with an "action_mask" info; for the
            # continuous scores the valid tasks are no action mask, only "valid_tasks"
            mask_key = ("action_mask",) if self.config.action_type == "discrete" else ()
            infos = {
                agent: {"position": pos[i].copy(), "target": target[i], "bound": bound[i],
                        "neighbors": neighbors[i].copy(), "neighbor_distances": distances[i].copy(),
                        "valid_tasks": mask.copy(), **{key: mask.copy() for key in mask_key},
                        "reward_travel": travel[i], "reward_congestion": congestion[i],
                        "reward_task": task[i]}
                for i, agent in enumerate(self.possible_agents)}
        else:
            infos = {agent: {} for agent in self.possible_agents}
        if final or self.info_level == "full":
            for agent, summary in zip(self.possible_agents, self._episode_summaries()):
                infos[agent].update(summary)
        return infos

    def _episode_summaries(self) -> list[dict[str, Any]]:
        """Every robot's :data:`EPISODE_SUMMARY_KEYS` of the episode so far (after its last
        step: of the episode)."""
        world = self.world
        utility = world.utility()
        swarm = {"swarm_episode_total_utility": float(utility.sum()),
                 "swarm_episode_length": int(world.step_count),
                 "swarm_episode_bound_rate": float(world.robot_bound.mean()),
                 "swarm_episode_truncated": bool(world.truncated)}
        return [{"swarm_episode_utility": float(utility[i]),
                 "swarm_episode_bind_step": int(world.robot_bind_step[i]),
                 "swarm_episode_paid": bool(world.paid[i]), **swarm}
                for i in range(len(self.possible_agents))]

    # ------------------------------------------------------------------ views
    def snapshot(self) -> WorldSnapshot:
        """A read-only copy of the world (docs/design.md §7)."""
        return self.world.snapshot()

    def state(self) -> np.ndarray:
        """Global state: every robot and task, normalised like observations."""
        world, cfg = self.world, self.config
        n, m, t, size = cfg.n_robots, cfg.n_tasks, cfg.max_tasks, cfg.field_size
        robots = np.zeros((n, 3 + t + 1), dtype=np.float32)
        robots[:, 0:2] = world.robot_pos / size
        robots[:, 2] = world.robot_bound
        robots[np.arange(n), 3 + np.where(world.robot_target >= 0, world.robot_target, t)] = 1.0
        tasks = np.zeros((t, 6), dtype=np.float32)
        tasks[:m, 0:2] = world.task_pos / size
        heading = world.task_heading
        tasks[:m, 2] = np.cos(heading) * world.task_speed / SPEED_SCALE
        tasks[:m, 3] = np.sin(heading) * world.task_speed / SPEED_SCALE
        tasks[:m, 4] = world.task_bound / world.capacity
        tasks[:m, 5] = 1.0
        rewards = np.zeros((n, t), dtype=np.float32)
        rewards[:, :m] = world.reward
        return np.concatenate([robots.ravel(), tasks.ravel(), rewards.ravel()])

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without render_mode='rgb_array'")
            return None
        if self.backend == "pybullet":
            return self.world.render_rgb()
        return render_frame(self.world.snapshot(), self.config.field_size, self.config.d_bind)

    def close(self) -> None:
        if hasattr(self.world, "close"):
            self.world.close()


def parallel_env(**kwargs: Any) -> SwarmTaskAllocationEnv:
    """The ParallelEnv; keywords are SwarmConfig fields, ``preset``, ``render_mode``, ``info_level``."""
    return SwarmTaskAllocationEnv(**kwargs)


def raw_env(**kwargs: Any):
    """The AEC form of the env, through PettingZoo's conversion."""
    return parallel_to_aec(parallel_env(**kwargs))


def env(**kwargs: Any):
    """The AEC env with PettingZoo's order-enforcing wrapper."""
    return wrappers.OrderEnforcingWrapper(raw_env(**kwargs))
