"""The observation layout is one edit: reorder every block of ``envs/layout.py`` and the world
writes each feature where the layout says, the views read the same values, and every project
algorithm trains and acts on the valid tasks."""

import numpy as np
import pytest
import torch as th

from sb3_swarm import make_swarm_vec_env
from sb3_swarm.algorithms import ALGORITHMS
from sb3_swarm.common.observation import ObservationView, bind_distance_of
from sb3_swarm.envs import layout as layout_module
from sb3_swarm.envs.config import make_config
from sb3_swarm.envs.layout import ObservationLayout
from sb3_swarm.envs.world import SwarmWorld

FIELDS = {"n_robots": 10, "n_tasks": 3, "max_tasks": 5, "alpha": 4, "max_cycles": 40,
          "field_size": 200.0}
PROJECT = sorted(name for name, entry in ALGORITHMS.items()
                 if entry.cls.__module__.startswith("sb3_swarm"))


def shuffled(features):
    """A fixed order that moves every feature of the blocks (odd ones, then even ones, reversed)."""
    return tuple(reversed(features[1::2] + features[0::2]))


def reorder(monkeypatch):
    """Every block of the layout in another order (the one-hots first, ``valid`` first)."""
    monkeypatch.setitem(layout_module.LAYOUT_TASK_FEATURES, "v2",
                        shuffled(layout_module.LAYOUT_TASK_FEATURES["v2"]))
    monkeypatch.setattr(layout_module, "SELF_FEATURES", shuffled(layout_module.SELF_FEATURES))
    monkeypatch.setattr(layout_module, "NEIGHBOR_FEATURES", shuffled(layout_module.NEIGHBOR_FEATURES))


@pytest.fixture
def reordered(monkeypatch):
    reorder(monkeypatch)


def episode(config):
    """Observations of one scenario, each robot heading for one task, until some have bound."""
    world = SwarmWorld(config)
    world.reset(7)
    targets = np.random.default_rng(0).integers(0, config.n_tasks, config.n_robots)
    observations = [world.observe().copy()]
    while world.robot_bound.mean() < 0.3:
        world.step(targets)
        observations.append(world.observe().copy())
    return np.stack(observations), world


def by_name(obs, layout):
    """Every feature of (..., obs_size) observations under its name."""
    features = {f"self_{name}": obs[..., where] for name, where in layout.self_offsets.items()}
    tasks = obs[..., layout.tasks_start:layout.neighbors_start].reshape(
        *obs.shape[:-1], layout.max_tasks, layout.task_width)
    features |= {f"task_{name}": tasks[..., i] for name, i in layout.task_index.items()}
    neighbors = obs[..., layout.neighbors_start:].reshape(*obs.shape[:-1], layout.alpha,
                                                          layout.neighbor_width)
    features |= {f"neighbor_{name}": neighbors[..., where]
                 for name, where in layout.neighbor_offsets.items()}
    return features


def test_the_world_writes_each_feature_where_the_layout_says(reordered_obs):
    default, reordered = reordered_obs
    config = make_config(**FIELDS)
    assert default["obs"].shape == reordered["obs"].shape
    assert not np.array_equal(default["obs"], reordered["obs"]), "the reorder moved nothing"
    left, right = by_name(default["obs"], default["layout"]), by_name(reordered["obs"], reordered["layout"])
    assert left.keys() == right.keys()
    for name in left:
        np.testing.assert_array_equal(left[name], right[name], err_msg=name)
    assert reordered["layout"].task_index["valid"] == 0
    assert reordered["layout"].self_offsets["target"] == slice(0, config.max_tasks)


def test_the_views_read_the_same_values_by_name(reordered_obs):
    default, reordered = reordered_obs
    views = [side["view"] for side in (default, reordered)]
    assert views[1].layout == reordered["layout"] and views[0].layout != views[1].layout
    obs = [th.as_tensor(side["obs"]) for side in (default, reordered)]
    for method in ("positions", "free", "self_block", "targets", "own_target", "valid_tasks",
                   "task_distances"):
        th.testing.assert_close(getattr(views[0], method)(obs[0]), getattr(views[1], method)(obs[1]),
                                rtol=0, atol=0, msg=method)
    for left, right in zip(views[0].neighbor_task(obs[0]), views[1].neighbor_task(obs[1])):
        th.testing.assert_close(left, right, rtol=0, atol=0)
    per_task = [view.per_task(o) for view, o in zip(views, obs)]
    width = views[0].self_width
    th.testing.assert_close(per_task[0][..., :width], per_task[1][..., :width], rtol=0, atol=0)
    th.testing.assert_close(per_task[0][..., -3:], per_task[1][..., -3:], rtol=0, atol=0)
    for name in layout_module.LAYOUT_TASK_FEATURES["v2"]:
        th.testing.assert_close(per_task[0][..., width + views[0].task_feature(name)],
                                per_task[1][..., width + views[1].task_feature(name)],
                                rtol=0, atol=0, msg=name)


@pytest.fixture
def reordered_obs(monkeypatch):
    """The same episode's observations, layout and view before and after :func:`reorder`."""
    config = make_config(**FIELDS)

    def side():
        obs, world = episode(config)
        assert world.robot_bound.any() and not world.robot_bound.all()
        view = ObservationView(config.max_tasks, config.alpha, obs.shape[-1], bind_distance_of(config))
        return {"obs": obs, "layout": ObservationLayout.of(config), "view": view}

    default = side()
    reorder(monkeypatch)
    return default, side()


@pytest.mark.parametrize("name", PROJECT)
def test_every_algorithm_trains_on_a_reordered_layout_and_reads_it_by_name(name, reordered):
    entry = ALGORITHMS[name]
    env = make_swarm_vec_env(**FIELDS, seed=0, action_type=entry.action_type)
    kwargs = {"critic_input": "joint"} if name == "maddpg" else {}
    if name in ("mappo", "lia_mappo"):
        kwargs |= {"n_steps": 20, "batch_size": 50, "n_epochs": 1}
    else:
        kwargs |= {"learning_starts": 100, "batch_size": 4}
    model = entry.cls("MlpPolicy", env, seed=0, **kwargs)
    model.learn(300)
    obs, world = episode(make_config(**FIELDS, action_type=entry.action_type))
    view = model.policy.view
    assert view.layout == ObservationLayout.of(make_config(**FIELDS))
    last = th.as_tensor(obs[-1])
    np.testing.assert_array_equal(view.free(last).numpy(), ~world.robot_bound)
    np.testing.assert_array_equal(view.valid_tasks(last).numpy()[0],
                                  np.arange(FIELDS["max_tasks"]) < FIELDS["n_tasks"])
    actions, _ = model.predict(obs[-1], deterministic=True)
    chosen = actions if entry.action_type == "discrete" else actions.argmax(-1)
    assert (chosen < FIELDS["n_tasks"]).all(), "a padded task slot was chosen"
