"""Policy iteration by rollouts (sb3_swarm.imitation.rollout): exact commitment values, labels
that only raise the swarm's utility, settings checked."""

import copy

import numpy as np
import pytest
import torch as th
from test_imitation import new_actor

from sb3_swarm.envs import make_config
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.imitation.rollout import (
    RolloutConfig,
    collect_improvements,
    commitment_values,
    rollout_iteration,
    student_choices,
)


def test_commitment_values_are_the_swarms_utility_after_heading_there():
    """Each value is the utility of a hand-run copy in which the robot heads for the task while
    it is free and the task has room; the world itself does not move."""
    config = make_config(n_robots=12, n_tasks=3)
    actor = new_actor(config, arch="set")
    world = SwarmWorld(config)
    world.reset(4)
    for _ in range(2):
        world.step(student_choices(actor, world, world.observe()))
    before = world.snapshot()
    values = commitment_values(actor, world, robot=2, tasks=[0, 1, 2], horizon=40)
    for task, value in enumerate(values):
        future = copy.deepcopy(world)
        for _ in range(40):
            if future.done:
                break
            choices = student_choices(actor, future, future.observe())
            if not future.robot_bound[2] and future.capacity[task] > future.task_bound[task]:
                choices[2] = task
            future.step(choices)
        assert value == future.utility().sum()
    assert np.ptp(values) > 0  # the robot's choice matters in this state
    assert world.step_count == before.step and np.array_equal(world.robot_pos, before.robot_pos)


def test_rollout_labels_only_raise_the_swarms_utility():
    """A labelled robot's label is its best commitment, the student's own choice among the
    candidates: no gain is negative, some are positive and change the label; unlabelled free
    robots keep the student's choice; the same seed gives the same labels."""
    config = make_config(n_robots=12, n_tasks=3)
    actor = new_actor(config, arch="set")
    settings = RolloutConfig(label_every=4, candidates=3, horizon=60)
    steps = collect_improvements(actor, config, 7, settings)
    again = collect_improvements(actor, config, 7, settings)
    assert np.array_equal(steps.labels, again.labels) and np.array_equal(steps.gains, again.gains)
    assert steps.improved.sum() == len(steps.gains) > 5
    assert steps.gains.min() >= 0 and steps.gains.max() > 0
    changed = steps.labels != steps.student
    assert changed[steps.improved].any() and not changed[~steps.improved].any()
    assert (changed[steps.improved] == (steps.gains > 0)).all()


@pytest.mark.parametrize("field, value", [("rounds", 0), ("candidates", 1.5), ("horizon", True),
                                          ("learning_rate", 0.0)])
def test_bad_rollout_settings_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        RolloutConfig(**{field: value})


def test_rollout_iteration_fits_the_actor_the_same_with_two_workers():
    """One round on two episodes moves the actor, reports its labels, and gives the same
    actor whether one process collects the episodes or two."""
    config = make_config(n_robots=8, n_tasks=2, max_cycles=30)
    settings = RolloutConfig(rounds=1, episodes=2, label_every=3, candidates=2, horizon=30)
    actors = [new_actor(config, arch="set") for _ in range(3)]
    histories = [rollout_iteration(actor, [config], settings, seed=3, workers=workers)
                 for actor, workers in zip(actors[1:], (1, 2))]
    assert histories[0][0]["labels"] > 0 and histories[0] == [
        {**histories[1][0], "seconds": histories[0][0]["seconds"]}]
    before, one, two = ([p.detach() for p in actor.parameters()] for actor in actors)
    assert all(th.equal(a, b) for a, b in zip(one, two))
    assert not all(th.equal(a, b) for a, b in zip(before, one))
