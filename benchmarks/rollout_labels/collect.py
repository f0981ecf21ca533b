"""Rollout labels of the shipped student on its own episodes, saved for offline fits (fit.py):
each labelled state's every task with room and its commitment value, the student's and the
oracle's choice, and every 4th step's free-robot observations (the KL anchor's rows).

python benchmarks/rollout_labels/collect.py ZIP OUT.npz EPISODES LABEL_EVERY
    (episodes alternate N30-M5 / N60-M10, seeds 50000+; 2 processes)
"""
import multiprocessing
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import torch as th

from sb3_swarm import LIA_MADDPG
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.heuristics import make_heuristic
from sb3_swarm.imitation.rollout import commitment_values, student_step
from sb3_swarm.storage.metadata import preset_configs


def start_episode(metadata: dict, scale: str, seed: int, salt: int):
    """A world of ``scale`` (with the model's observation fields) reset to ``seed``, the
    oracle reset with it, and a label-drawing generator of ``(seed, salt)``."""
    (cfg,) = preset_configs(metadata, [scale])
    oracle = make_heuristic("oracle")
    w = SwarmWorld(cfg)
    w.reset(seed)
    oracle.reset(seed)
    return w, oracle, np.random.default_rng([seed, salt])


def episode(args):
    zip_, scale, seed, every = args
    th.set_num_threads(1)
    m = LIA_MADDPG.load(zip_)
    actor = m.policy.actor
    w, oracle, rng = start_episode(m.swarm_metadata, scale, seed, 11)
    L = dict(obs=[], tasks=[], values=[], student=[], oracle=[], allobs=[])
    while not w.done:
        obs = w.observe().copy()
        free = ~w.robot_bound
        _, choices = student_step(actor, w, obs)
        room = w.capacity > w.task_bound
        if w.step_count % 4 == 0:
            L["allobs"].append(obs[free])
        if w.step_count % every == 0 and free.any() and room.sum() > 1:
            row = int(rng.integers(free.sum()))
            robot = int(np.flatnonzero(free)[row])
            tasks = np.flatnonzero(room)
            values = commitment_values(actor, w, robot, tasks, 150)
            pad_t = np.full(10, -1)
            pad_v = np.full(10, np.nan)
            pad_t[: len(tasks)] = tasks
            pad_v[: len(tasks)] = values
            L["obs"].append(obs[robot])
            L["tasks"].append(pad_t)
            L["values"].append(pad_v)
            L["student"].append(choices[robot])
            L["oracle"].append(oracle.act(w, None)[robot])
        w.step(choices)
    return {k: np.array(v) if k != "allobs" else np.concatenate(v) for k, v in L.items()}


if __name__ == "__main__":
    zip_, out, n, every = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    jobs = [(zip_, ["N30-M5", "N60-M10"][e % 2], 50000 + e, every) for e in range(n)]
    with ProcessPoolExecutor(2, multiprocessing.get_context("spawn")) as pool:
        res = list(pool.map(episode, jobs))
    np.savez_compressed(
        out,
        **{k: np.concatenate([r[k] for r in res]) for k in res[0]},
        scale=np.concatenate([[j[1]] * len(r["obs"]) for j, r in zip(jobs, res)]),
    )
    print("saved", sum(len(r["obs"]) for r in res))
