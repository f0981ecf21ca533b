"""The PyBullet backend: agreement with the numpy world, physics options, env, rendering."""

import pickle

import numpy as np
import pytest

pytest.importorskip("pybullet")

from sb3_swarm.envs import SwarmWorld, make_config, parallel_env  # noqa: E402
from sb3_swarm.envs.pybullet_world import PyBulletSwarmWorld  # noqa: E402
from sb3_swarm.envs.render import task_colors  # noqa: E402
from sb3_swarm.heuristics import GreedyPolicy  # noqa: E402

#: Largest allowed distance (m) between a robot in the numpy world and in the PyBullet world
#: with unlimited acceleration and no collisions. PyBullet integrates in double precision
#: and the controller stops on the target, so they agree to about 1e-10 m (measured over
#: whole greedy episodes at N = 12, 30, 300); 1e-6 m leaves room without hiding a bug, and
#: keeps every robot far from a binding-threshold ambiguity (targets and bindings must be equal).
POSITION_TOLERANCE = 1e-6


@pytest.fixture
def tiny_config():
    return make_config(n_robots=12, n_tasks=3, max_cycles=40)


@pytest.fixture
def pb_world(tiny_config):
    world = PyBulletSwarmWorld(tiny_config)
    yield world
    world.close()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_matches_numpy_world(tiny_config, pb_world, seed):
    ref = SwarmWorld(tiny_config)
    ref.reset(seed)
    pb_world.reset(seed)
    policy = GreedyPolicy()
    assert np.array_equal(ref.robot_pos, pb_world.robot_pos)
    for _ in range(20):
        if ref.done:
            break
        choices = policy.act(ref, None)
        assert np.array_equal(choices, policy.act(pb_world, None))
        r_ref, r_pb = ref.step(choices), pb_world.step(choices)
        assert np.abs(ref.robot_pos - pb_world.robot_pos).max() <= POSITION_TOLERANCE
        assert np.abs(ref.robot_path - pb_world.robot_path).max() <= POSITION_TOLERANCE
        assert np.array_equal(ref.robot_bound, pb_world.robot_bound)
        assert np.array_equal(ref.paid, pb_world.paid)
        np.testing.assert_allclose(r_pb, r_ref, atol=1e-9)
        np.testing.assert_allclose(pb_world.observe(), ref.observe(), atol=1e-5)
    assert ref.robot_bound.any()  # the compared steps include bindings
    np.testing.assert_allclose(pb_world.utility(), ref.utility(), atol=1e-9)


def test_bodies_reused_across_resets(pb_world):
    pb_world.reset(0)
    ids = list(pb_world._robot_ids)
    pb_world.reset(1)
    assert pb_world._robot_ids == ids


@pytest.mark.parametrize("accel_limit", [None, 0.5, 3.0])
@pytest.mark.parametrize("seed", [0, 1])
def test_free_robot_stops_on_its_target(accel_limit, seed):
    cfg = make_config(n_robots=1, n_tasks=1, field_size=20.0, d_bind=0.5, task_speed=(0.0, 0.0),
                      max_cycles=20)
    with PyBulletSwarmWorld(cfg, accel_limit=accel_limit) as world:
        world.reset(seed)
        start_distance = np.linalg.norm(world.robot_pos[0] - world.task_pos[0])
        while not world.done:
            world.step(np.zeros(1, dtype=np.int64))
        remaining = np.linalg.norm(world.robot_pos[0] - world.task_pos[0])
        assert world.robot_bound[0]
        assert remaining <= cfg.d_bind
        # no overshoot: the path is the straight approach, never beyond the target
        assert world.robot_path[0] <= start_distance + 1e-9
        np.testing.assert_allclose(world.robot_path[0] + remaining, start_distance, atol=1e-6)


def test_accel_limit_bounds_speed_changes():
    cfg = make_config(n_robots=10, n_tasks=2, max_cycles=30)
    accel = 0.5
    with PyBulletSwarmWorld(cfg, accel_limit=accel) as world:
        world.reset(0)
        world.step(GreedyPolicy().act(world, None))
        # from rest, a robot covers at most a * dt^2 * S (S + 1) / 2 = a * tau * (tau + dt) / 2
        # in the first step (S substeps of dt, velocity set before each)
        assert (world.moved <= 0.5 * accel * cfg.tau * (cfg.tau + world.dt) + 1e-9).all()
        assert (world.moved > 0).all()
        previous = world._cmd_vel.copy()
        for _ in range(5):
            world.step(GreedyPolicy().act(world, None))
            velocity = world._cmd_vel
            speed = np.linalg.norm(velocity, axis=1)
            assert (speed <= world.robot_speed + 1e-9).all()
            change = np.linalg.norm(velocity - previous, axis=1)
            assert (change[~world.robot_bound] <= accel * cfg.tau + 1e-9).all()
            previous = velocity.copy()


def test_collisions_keep_robots_apart():
    cfg = make_config(n_robots=16, n_tasks=1, field_size=60.0, d_bind=1.0, robot_speed=(2.0, 3.0),
                      task_speed=(0.0, 0.0), max_cycles=20)
    radius = 0.5
    gaps = {}
    for collisions in (False, True):
        with PyBulletSwarmWorld(cfg, collisions=collisions, robot_radius=radius) as world:
            world.reset(4)
            d0 = np.linalg.norm(world.robot_pos[:, None] - world.robot_pos[None], axis=-1)
            assert (d0 + np.eye(16) * 1e9).min() > 2 * radius  # no robot starts inside another
            for _ in range(10):
                if world.done:
                    break
                world.step(np.zeros(16, dtype=np.int64))
            d = np.linalg.norm(world.robot_pos[:, None] - world.robot_pos[None], axis=-1)
            gaps[collisions] = (d + np.eye(16) * 1e9).min()
    assert gaps[False] < 0.1  # without collisions they all reach the task's centre
    assert gaps[True] > 0.8 * 2 * radius  # with them, spheres barely interpenetrate


def test_bad_arguments():
    cfg = make_config(n_robots=3, n_tasks=2)
    for kwargs in ({"accel_limit": -1.0}, {"accel_limit": float("nan")}, {"physics_hz": 0},
                   {"collisions": "yes"}, {"robot_radius": 0}):
        with pytest.raises(ValueError, match=next(iter(kwargs))):
            PyBulletSwarmWorld(cfg, **kwargs)


def test_physics_rate_sets_substeps():
    cfg = make_config(n_robots=3, n_tasks=2)
    with PyBulletSwarmWorld(cfg, physics_hz=10) as world:
        assert world.substeps == 30 and world.dt == pytest.approx(0.1)
    with PyBulletSwarmWorld(cfg) as world:
        assert world.substeps == 60 and world.dt == pytest.approx(0.05)


def test_close_is_safe_and_reset_reconnects(tiny_config):
    world = PyBulletSwarmWorld(tiny_config)
    world.reset(0)
    world.close()
    world.close()
    with pytest.raises(RuntimeError, match="closed"):
        world.step(np.zeros(12, dtype=np.int64))
    world.reset(0)  # reconnects and rebuilds
    world.step(GreedyPolicy().act(world, None))
    assert world.physics_client is not None
    with pytest.raises(TypeError, match="pickled"):
        pickle.dumps(world)
    del world  # __del__ disconnects


# ---------------------------------------------------------------------- env


def test_env_pybullet_backend():
    from pettingzoo.test import parallel_api_test

    kwargs = dict(n_robots=6, n_tasks=2, max_cycles=25)
    env = parallel_env(backend="pybullet", **kwargs)
    ref = parallel_env(**kwargs)
    assert isinstance(env.world, PyBulletSwarmWorld)
    obs, _ = env.reset(seed=5)
    obs_ref, _ = ref.reset(seed=5)
    for agent in env.agents:
        assert obs[agent].shape == obs_ref[agent].shape == env.observation_space(agent).shape
    actions = {agent: env.action_space(agent).sample() for agent in env.agents}
    out, out_ref = env.step(actions), ref.step(actions)
    for agent in env.agents:
        np.testing.assert_allclose(out[0][agent], out_ref[0][agent], atol=1e-5)
        assert out[1][agent] == pytest.approx(out_ref[1][agent], abs=1e-9)
    parallel_api_test(env, num_cycles=10)
    env.close()


def test_env_bad_backend():
    with pytest.raises(ValueError, match="backend"):
        parallel_env(n_robots=4, n_tasks=2, backend="bullet")
    with pytest.raises(ValueError, match="backend"):
        parallel_env(n_robots=4, n_tasks=2, backend=None)
    with pytest.raises(ValueError, match="pybullet"):
        parallel_env(n_robots=4, n_tasks=2, collisions=True)


def test_env_render_pybullet():
    env = parallel_env(n_robots=6, n_tasks=2, backend="pybullet", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (480, 480, 3) and frame.dtype == np.uint8
    env.close()


# ---------------------------------------------------------------------- rendering


def _distinct_colors(frame: np.ndarray) -> int:
    return len({tuple(c) for c in frame.reshape(-1, 3)[::7] // 32})


def test_render_changes_over_time_and_shows_colours():
    cfg = make_config(n_robots=40, n_tasks=5, max_cycles=30)
    with PyBulletSwarmWorld(cfg) as world:
        world.reset(0)
        policy = GreedyPolicy()
        frames = [world.render_rgb()]
        for _ in range(6):
            world.step(policy.act(world, None))
            frames.append(world.render_rgb())
    for frame in frames:
        assert frame.shape == (480, 480, 3) and frame.dtype == np.uint8
    assert all(np.any(a != b) for a, b in zip(frames, frames[1:]))
    # the task colours all appear (cubes and robots), beside white and grey
    palette = task_colors(5).astype(int)
    last = frames[-1].reshape(-1, 3).astype(int)
    for color in palette:
        assert (np.abs(last - color).sum(axis=1) < 30).sum() > 20
    assert _distinct_colors(frames[-1]) >= 6


def test_robot_colour_follows_its_target():
    cfg = make_config(n_robots=4, n_tasks=3, max_cycles=30)
    palette = task_colors(3).astype(int)
    with PyBulletSwarmWorld(cfg) as world:
        world.reset(3)
        world.render_rgb()
        assert (world.robot_colors() == 90).all()  # grey before a first choice
        for step, choice in enumerate((0, 2, 1)):
            world.step(np.full(4, choice, dtype=np.int64))
            frame = world.render_rgb().astype(int)
            free = ~world.robot_bound
            assert free.any()
            assert (world.robot_colors()[free] == palette[choice]).all()
            pixels = world.world_to_pixel(world.robot_pos[free])
            drawn = frame[pixels[:, 1], pixels[:, 0]]
            nearest = np.argmin(np.abs(drawn[:, None, :] - palette[None]).sum(axis=2), axis=1)
            assert (nearest == choice).all(), (step, drawn)


def test_recolours_only_changed_robots(monkeypatch):
    cfg = make_config(n_robots=8, n_tasks=2, max_cycles=30)
    with PyBulletSwarmWorld(cfg) as world:
        world.reset(0)
        calls = []
        original = world._p.changeVisualShape

        def counting(*args, **kwargs):
            calls.append(args[0])
            return original(*args, **kwargs)

        monkeypatch.setattr(world._p, "changeVisualShape", counting)
        world.step(np.zeros(8, dtype=np.int64))
        world.render_rgb()
        first = len(calls)
        assert first >= 8 - int(world.robot_bound.sum())
        calls.clear()
        world.render_rgb()
        assert calls == []  # nothing changed, nothing recoloured


def test_physics_benchmark_smoke(capsys):
    from sb3_swarm.bench.physics_speed import physics_benchmark

    rows = physics_benchmark(scales=((6, 2),), steps=2, render_frames=1)
    assert rows[0]["pybullet_steps_per_s"] > 0 and rows[0]["render_fps"] > 0
    assert "decision steps/s" in capsys.readouterr().out
