"""Do a comm actor's per-task message states carry the oracle's task prices? A linear probe.

    python benchmarks/price_probe.py runs/msg_price/comm-K3-w16-task-warm-price1.zip \\
        --scales N30-M5 N60-M10 --episodes 6

For each zip (a LIA_MADDPG with ``actor_arch="comm"``, ``message_scope="task"``) and scale:
episodes the model drives from the validation seeds (90000+), every free robot's message state
for each task with room after the K rounds (``actor.messages``) and the step's task prices that
support the oracle's plan (:func:`~sb3_swarm.heuristics.regrets.oracle_prices`), both centred
over the robot's tasks with room (prices are set up to a constant); a least-squares linear map
from the state to the price is fitted on the first half of the episodes and its R^2 printed on
the second half. R^2 of the initial states (before any message, the robot's own observation
only) beside it: what the messages add.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch as th

from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.evaluation import VALIDATION_FIRST_SEED
from sb3_swarm.heuristics.regrets import oracle_prices
from sb3_swarm.imitation.dagger import ActorPolicy
from sb3_swarm.lia_maddpg import LIA_MADDPG
from sb3_swarm.storage.metadata import preset_configs


def centred_pairs(actor, config, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One model-driven episode: (states after K rounds, initial states, prices), one row per
    (free robot, task with room), each centred over the robot's tasks with room."""
    world = SwarmWorld(config)
    world.reset(seed)
    policy = ActorPolicy(actor)
    rows: list[list[np.ndarray]] = [[], [], []]
    while not world.done:
        obs = world.observe()
        prices = oracle_prices(world)
        free = ~world.robot_bound
        room = np.flatnonzero(~np.isnan(prices))
        if free.any() and room.size > 1:
            with th.no_grad():
                obs_t = th.as_tensor(obs)
                per_task = actor.view.per_task(obs_t)
                final = actor.messages(obs_t, per_task).numpy()[free][:, room]
                first = actor.messages.initial_state(obs_t, per_task).numpy()[free][:, room]
            target = np.broadcast_to(prices[room] - prices[room].mean(), final.shape[:2])
            for store, values in zip(rows, (final - final.mean(1, keepdims=True),
                                            first - first.mean(1, keepdims=True), target)):
                store.append(values.reshape(-1, *values.shape[2:]))
        world.step(policy.act(world, obs))
    return tuple(np.concatenate(store) for store in rows)


def r_squared(features: np.ndarray, target: np.ndarray, train: np.ndarray) -> float:
    """Held-out R^2 of least squares from ``features`` to ``target`` fitted on rows ``train``."""
    weights, *_ = np.linalg.lstsq(features[train], target[train], rcond=None)
    residual = target[~train] - features[~train] @ weights
    return 1.0 - float(np.mean(residual ** 2) / np.mean(target[~train] ** 2))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("models", nargs="+")
    parser.add_argument("--scales", nargs="+", default=["N30-M5", "N60-M10"])
    parser.add_argument("--episodes", type=int, default=6)
    args = parser.parse_args()
    th.set_num_threads(1)
    print("| zip | " + " | ".join(f"R^2 at {s}: after K rounds / before any message" for s in args.scales)
          + " |\n|---|" + "---|" * len(args.scales))
    for path in args.models:
        model = LIA_MADDPG.load(path, device="cpu")
        actor = model.policy.actor
        cells = []
        for config in preset_configs(model.swarm_metadata, args.scales):
            parts = [centred_pairs(actor, config, VALIDATION_FIRST_SEED + e) for e in range(args.episodes)]
            train = np.concatenate([np.full(len(p[2]), e < args.episodes // 2) for e, p in enumerate(parts)])
            final, first, target = (np.concatenate([p[i] for p in parts]) for i in range(3))
            cells.append(f"{r_squared(final, target, train):.3f} / {r_squared(first, target, train):.3f}")
        print(f"| {path} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
