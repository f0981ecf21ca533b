"""Does a fine-tuning run's LIA critic rank a robot's tasks as exact rollouts do?

python benchmarks/rollout_labels/critic_ranks.py STUDENT.zip CRITIC.zip PRESET EPISODES LABEL_EVERY

The student (``STUDENT.zip``'s actor) drives episodes of ``PRESET`` (seeds 50000+, 2
processes); every ``LABEL_EVERY`` steps one free robot drawn at random gets, for every task
with room, its commitment value (the swarm's utility at the episode's end when it heads for
that task and everyone else follows the student: ``commitment_values``) and the Q that
``CRITIC.zip``'s critic gives it for that task (the other robots' effective actions being the
student's choices). Printed: how often the critic's best task, the student's choice and the
oracle's choice are the rollouts' best, and the mean rank correlation of critic and rollouts.
"""
import multiprocessing
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import torch as th
from collect import start_episode  # benchmarks/rollout_labels/collect.py
from scipy.stats import spearmanr

from sb3_swarm import LIA_MADDPG
from sb3_swarm.imitation.rollout import commitment_values, student_step


def episode(args: tuple) -> list[tuple]:
    """(rollout values, critic Q, student choice, oracle choice) of each labelled state."""
    student_zip, critic_zip, preset, seed, every = args
    th.set_num_threads(1)
    actor = LIA_MADDPG.load(student_zip, device="cpu").policy.actor
    model = LIA_MADDPG.load(critic_zip, device="cpu")
    world, oracle, rng = start_episode(model.swarm_metadata, preset, seed, 12)
    labels = []
    while not world.done:
        obs = world.observe().copy()
        free = ~world.robot_bound
        _, choices = student_step(actor, world, obs)
        room = np.flatnonzero(world.capacity > world.task_bound)
        if world.step_count % every == 0 and free.any() and len(room) > 1:
            robot = int(rng.choice(np.flatnonzero(free)))
            values = commitment_values(actor, world, robot, room, 150)
            with th.no_grad():
                joint = th.as_tensor(obs)[None]
                actions = model._effective(joint, th.as_tensor(choices)[None].long())
                rows = actions[..., None].repeat(1, 1, len(room))
                rows[0, robot] = th.as_tensor(room)
                q = model.critic.score(model.critic.encode(joint, actions), rows)[0, robot].numpy()
            labels.append((values, q, int(choices[robot]), int(oracle.act(world, None)[robot]), room))
        world.step(choices)
    return labels


def main() -> None:
    student_zip, critic_zip, preset = sys.argv[1:4]
    episodes, every = int(sys.argv[4]), int(sys.argv[5])
    jobs = [(student_zip, critic_zip, preset, 50000 + e, every) for e in range(episodes)]
    with ProcessPoolExecutor(2, multiprocessing.get_context("spawn")) as pool:
        labels = [label for result in pool.map(episode, jobs) for label in result]
    informative = [lab for lab in labels if np.ptp(lab[0]) > 1e-9]
    best = [lab[4][np.argmax(lab[0])] for lab in informative]
    critic = np.mean([lab[4][np.argmax(lab[1])] == b for lab, b in zip(informative, best)])
    student = np.mean([lab[2] == b for lab, b in zip(informative, best)])
    oracle = np.mean([lab[3] == b for lab, b in zip(informative, best)])
    chance = np.mean([1 / len(lab[4]) for lab in informative])
    rho = np.nanmean([spearmanr(lab[0], lab[1]).statistic for lab in informative])
    print(f"{preset}: {len(labels)} labelled states, {len(informative)} where the task matters; "
          f"the rollouts' best task is the critic's best in {critic:.2f}, the student's choice in "
          f"{student:.2f}, the oracle's in {oracle:.2f} (chance {chance:.2f}); Spearman rank "
          f"correlation of critic and rollouts {rho:.2f}")


if __name__ == "__main__":
    main()
