"""A VecMonitor whose ``monitor.csv`` has one row per swarm episode, as rl-zoo users read it."""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from stable_baselines3.common.monitor import ResultsWriter
from stable_baselines3.common.vec_env import VecEnv, VecMonitor

#: Columns after SB3's ``r, l, t``.
SWARM_COLUMNS = ("timesteps", "utility", "bound_rate")


class SwarmVecMonitor(VecMonitor):
    """SB3's ``VecMonitor`` over a swarm VecEnv (sub-env ``c * N + i`` is robot ``i`` of copy ``c``).

    The robots' ``info["episode"]`` stay as SB3 makes them (each robot's return and length, for
    the logger's ``rollout/ep_rew_mean``), but the CSV file, written as SB3's ``Monitor`` writes
    it (header ``{"t_start", "env_id"}``, then ``r, l, t``), has one row per swarm episode:
    ``r`` the swarm's return (every robot's reward summed), ``l`` its length in swarm steps,
    ``t`` the wall-clock since the start, and ``timesteps`` (``l`` x N, SB3's robot transitions:
    their cumulative sum is ``num_timesteps``), ``utility`` (the swarm's total utility) and
    ``bound_rate``. ``stable_baselines3.common.monitor.load_results`` reads it.

    Parameters
    ----------
    venv
        The swarm VecEnv (it has ``n_robots``).
    filename
        Path of the CSV (``.monitor.csv`` is appended, as SB3 does); ``None``: no file.
    env_id
        Written in the header, e.g. ``"N60-M10"``.
    info_keywords
        Per-robot info keys SB3's VecMonitor copies into ``info["episode"]``.
    """

    def __init__(self, venv: VecEnv, filename: str | None = None, env_id: str | None = None,
                 info_keywords: tuple[str, ...] = ()) -> None:
        super().__init__(venv, filename=None, info_keywords=info_keywords)
        self.n_robots = int(venv.n_robots)
        self.n_copies = venv.num_envs // self.n_robots
        self.swarm_returns = np.zeros(self.n_copies)
        self.swarm_lengths = np.zeros(self.n_copies, dtype=int)
        self.swarm_writer = None
        if filename is not None:
            self.swarm_writer = ResultsWriter(filename, header={"t_start": self.t_start,
                                                                "env_id": str(env_id)},
                                              extra_keys=SWARM_COLUMNS)

    def reset(self) -> np.ndarray:
        obs = super().reset()
        self.swarm_returns[:] = 0.0
        self.swarm_lengths[:] = 0
        return obs

    def step_wait(self):
        obs, rewards, dones, infos = super().step_wait()
        self.swarm_returns += np.asarray(rewards).reshape(self.n_copies, self.n_robots).sum(axis=1)
        self.swarm_lengths += 1
        # every robot of a copy ends its episode in the same step (docs/design.md §2, episode end)
        for copy in np.flatnonzero(np.asarray(dones).reshape(self.n_copies, self.n_robots).any(axis=1)):
            self._write_row(copy, infos[copy * self.n_robots])
            self.swarm_returns[copy] = 0.0
            self.swarm_lengths[copy] = 0
        return obs, rewards, dones, infos

    def _write_row(self, copy: int, info: dict[str, Any]) -> None:
        if self.swarm_writer is None:
            return
        length = int(self.swarm_lengths[copy])
        self.swarm_writer.write_row({
            "r": round(float(self.swarm_returns[copy]), 6), "l": length,
            "t": round(time.time() - self.t_start, 6), "timesteps": length * self.n_robots,
            "utility": round(float(info.get("swarm_episode_total_utility", np.nan)), 6),
            "bound_rate": round(float(info.get("swarm_episode_bound_rate", np.nan)), 6)})

    def close(self) -> None:
        super().close()
        if self.swarm_writer is not None:
            self.swarm_writer.close()
