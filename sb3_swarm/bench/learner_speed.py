"""Training throughput: swarm steps per second of each learner (env step plus its gradient work)
against the world alone, at N30-M5, N60-M10 and N300-M10 (``sb3-swarm benchmark train``)."""

from __future__ import annotations

import time

import numpy as np
import torch as th

from sb3_swarm.algorithms import ALGORITHMS
from sb3_swarm.envs import make_config, make_swarm_vec_env
from sb3_swarm.envs.world import SwarmWorld

SCALES = ("N30-M5", "N60-M10", "N300-M10")
NETWORKS = {"policy_kwargs": {"hidden": 128, "n_hidden": 2}}
OFF_POLICY = {"learning_rate": 1e-3, "tau": 0.01, "batch_size": 32, "gamma": 1.0, "n_steps": 25,
              "train_freq": 1, "gradient_steps": 1, **NETWORKS}
#: The updates-to-data settings of the README snippet and the zoo_configs/ N60-M10 entries:
#: one gradient step on ``batch_size`` sampled swarm steps per env step off-policy; rollouts of
#: 150 swarm steps, 5 epochs, minibatches of 2250 robot transitions for (LIA_)MAPPO.
RECIPES: dict[str, dict] = {
    "lia_maddpg": {**OFF_POLICY, "actor_learning_rate": 2e-3, "exploration_sigma": 0.1,
                   "exploration_epsilon": 0.02, "actor_update": "expected", "gumbel_temperature": 0.3},
    "maddpg": {**OFF_POLICY, "critic_input": "joint", "actor_learning_rate": 2e-3,
               "actor_update": "expected", "gumbel_temperature": 0.3},
    "lia_mappo": {"n_steps": 150, "batch_size": 2250, "n_epochs": 5, "learning_rate": 5e-4,
                  "gamma": 1.0, "ent_coef": 0.01, "value_normalization": True, **NETWORKS},
    "maac": {**OFF_POLICY, "batch_size": 16, "actor_learning_rate": 2e-3, "attention_heads": 4},
    "lia_maac": {**OFF_POLICY, "batch_size": 16, "actor_learning_rate": 2e-3, "attention_heads": 4},
    "qmix": {**OFF_POLICY, "learning_rate": 5e-4, "n_steps": 10, "gamma": 0.99},
    "linda_qmix": {**OFF_POLICY, "learning_rate": 5e-4, "n_steps": 10, "gamma": 0.99},
}
#: Swarm steps of uniform warm-up before the off-policy learners start updating.
WARMUP_STEPS = 40


def world_steps_per_s(preset: str, steps: int = 300) -> float:
    """Swarm steps per second of the world alone (``step`` + ``observe``, uniform choices)."""
    world = SwarmWorld(make_config(preset=preset))
    rng = np.random.default_rng(0)
    world.reset(0)
    start = time.perf_counter()
    for episode_step in range(steps):
        if world.done:
            world.reset(episode_step)
        world.step(rng.integers(0, world.n_tasks, world.n_robots))
        world.observe()
    return steps / (time.perf_counter() - start)


def learner_steps_per_s(algo: str, preset: str, steps: int) -> float:
    """Swarm steps per second of ``learn`` of ``algo`` with its recipe, after a warm-up (the
    replay's uniform steps and one timed-out update, or one whole rollout and its epochs)."""
    spec = ALGORITHMS[algo]
    kwargs = dict(RECIPES[algo])
    env = make_swarm_vec_env(preset=preset, seed=0, action_type=spec.action_type,
                             reward_mode="utility", phi3=0.0)
    n = env.num_envs
    if "n_epochs" in kwargs:
        warmup, steps = kwargs["n_steps"], max(steps // kwargs["n_steps"], 1) * kwargs["n_steps"]
    else:
        kwargs.update(learning_starts=WARMUP_STEPS * n, buffer_size=n * 4000)
        warmup = WARMUP_STEPS + 5
    model = spec.cls("MlpPolicy", env, seed=0, **kwargs)
    model.learn(warmup * n)
    start = time.perf_counter()
    model.learn(steps * n, reset_num_timesteps=False)
    return steps / (time.perf_counter() - start)


def run_learner_benchmark(scales=SCALES, algos=tuple(RECIPES), steps: int = 30,
                          rollout_steps: int = 300) -> list[dict]:
    """Every (algorithm, scale): swarm steps/s, the world's in the same run and their ratio, and
    the growth of the learner's cost per swarm step from the first scale."""
    th.set_num_threads(1)
    rows = []
    for preset in scales:
        world = world_steps_per_s(preset)
        for algo in algos:
            budget = rollout_steps if "n_epochs" in RECIPES[algo] else steps
            rate = learner_steps_per_s(algo, preset, budget)
            rows.append({"algo": algo, "scale": preset, "steps_per_s": rate,
                         "world_steps_per_s": world, "vs_world": rate / world})
    for row in rows:
        first = next(r for r in rows if r["algo"] == row["algo"])
        row["cost_growth"] = first["steps_per_s"] / row["steps_per_s"]
    return rows


def format_learner_table(rows: list[dict]) -> str:
    lines = ["| learner | scale | swarm steps/s | world alone | vs world | cost per step vs first scale |",
             "|---|---|---|---|---|---|"]
    lines += [f"| {r['algo']} | {r['scale']} | {r['steps_per_s']:.1f} | {r['world_steps_per_s']:.0f} | "
              f"{r['vs_world']:.4f} | {r['cost_growth']:.2f}x |" for r in rows]
    return "\n".join(lines)
