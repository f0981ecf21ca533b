import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sb3_swarm.envs import ConfigError, SwarmWorld, make_config, observation_size
from sb3_swarm.heuristics import GreedyPolicy, RandomPolicy


def run(world, policy, seed):
    world.reset(seed)
    policy.reset(seed)
    trace = []
    while not world.done:
        rewards = world.step(policy.act(world, None))
        trace.append((world.robot_pos.copy(), rewards.copy(), world.observe().copy()))
    return trace


def test_same_seed_same_episode_bit_for_bit(small_config):
    a = run(SwarmWorld(small_config), RandomPolicy(), 7)
    b = run(SwarmWorld(small_config), RandomPolicy(), 7)
    assert len(a) == len(b)
    for (pa, ra, oa), (pb, rb, ob) in zip(a, b):
        assert np.array_equal(pa, pb) and np.array_equal(ra, rb) and np.array_equal(oa, ob)
    c = run(SwarmWorld(small_config), RandomPolicy(), 8)
    assert not np.array_equal(a[0][0], c[0][0])


def test_task_paths_do_not_depend_on_robots(small_config):
    w1, w2 = SwarmWorld(small_config), SwarmWorld(small_config)
    run(w1, RandomPolicy(), 3)
    run(w2, GreedyPolicy(), 3)
    steps = min(w1.step_count, w2.step_count)
    assert np.array_equal(w1.task_path[:steps], w2.task_path[:steps])


def test_scenario_independent_of_observation_fields(small_config):
    w1 = SwarmWorld(small_config)
    w2 = SwarmWorld(small_config.replace(max_tasks=6, alpha=4))
    w1.reset(11)
    w2.reset(11)
    assert np.array_equal(w1.robot_pos, w2.robot_pos)
    assert np.array_equal(w1.task_path, w2.task_path)
    assert np.array_equal(w1.reward, w2.reward)


def test_observation_size_independent_of_n():
    sizes = {observation_size(make_config(n_robots=n, n_tasks=4)) for n in (3, 30, 300)}
    assert len(sizes) == 1


@pytest.mark.parametrize("motion", ["random", "horizontal", "vertical", "circular"])
def test_tasks_stay_in_field(motion):
    cfg = make_config(n_robots=5, n_tasks=6, motion=motion, max_cycles=150,
                      task_speed=(5.0, 8.0))
    world = SwarmWorld(cfg)
    world.reset(0)
    assert (world.task_path >= 0).all() and (world.task_path <= cfg.field_size).all()
    if motion == "horizontal":
        assert np.allclose(world.task_path[1:, :, 1], world.task_path[0, :, 1])


@given(seed=st.integers(0, 10_000), n=st.integers(1, 25), m=st.integers(1, 6),
       greedy=st.booleans())
def test_invariants(seed, n, m, greedy):
    cfg = make_config(n_robots=n, n_tasks=m, max_cycles=80)
    world = SwarmWorld(cfg)
    policy = GreedyPolicy() if greedy else RandomPolicy()
    world.reset(seed)
    policy.reset(seed)
    total_moved = np.zeros(n)
    while not world.done:
        before_pos = world.robot_pos.copy()
        was_bound = world.robot_bound.copy()
        target_before = world.robot_target.copy()
        offset = before_pos - world.task_pos[np.maximum(target_before, 0)]
        world.step(policy.act(world, None))
        step = np.linalg.norm(world.robot_pos - before_pos, axis=1)
        free = ~was_bound
        assert np.all(step[free] <= world.robot_speed[free] * cfg.tau + 1e-9)
        total_moved += np.where(free, step, 0.0)
        # a bound robot stays bound, keeps its target and its offset to the task
        assert world.robot_bound[was_bound].all()
        assert np.array_equal(world.robot_target[was_bound], target_before[was_bound])
        new_offset = world.robot_pos - world.task_pos[world.robot_target]
        assert np.allclose(new_offset[was_bound], offset[was_bound])
        # payments never exceed capacity; task bound counts agree with robots
        paid_per_task = np.bincount(world.robot_target[world.paid], minlength=m)
        assert np.all(paid_per_task <= world.capacity)
        bound_per_task = np.bincount(world.robot_target[world.robot_bound], minlength=m)
        assert np.array_equal(bound_per_task, world.task_bound)
        assert (world.task_pos >= 0).all() and (world.task_pos <= cfg.field_size).all()
    snap = world.snapshot()
    expected = np.where(snap.paid, snap.reward[np.arange(n), np.maximum(snap.robot_target, 0)], 0.0) \
        - snap.robot_path / cfg.field_size
    assert np.allclose(world.utility(), expected)
    assert np.allclose(snap.robot_path, total_moved)


def test_utility_reward_sums_to_utility():
    cfg = make_config(n_robots=10, n_tasks=3, reward_mode="utility", phi3=0.0)
    world = SwarmWorld(cfg)
    world.reset(5)
    policy = GreedyPolicy("utility")
    total = np.zeros(cfg.n_robots)
    while not world.done:
        total += world.step(policy.act(world, None))
    assert np.allclose(total, cfg.phi1 * world.utility())


def test_binding_pays_closest_first():
    cfg = make_config(n_robots=3, n_tasks=1, task_speed=(0.0, 0.0), robot_speed=(5.0, 5.0))
    world = SwarmWorld(cfg)
    world.reset(0)
    task = world.task_pos[0].copy()
    world.robot_pos = np.array([task + [20.0, 0], task + [10.0, 0], task + [25.0, 0]])
    world.capacity = np.array([2])
    world.step(np.zeros(3, dtype=int))
    assert world.robot_bound.all()
    assert world.paid.tolist() == [True, True, False]
    assert world.task_bound[0] == 3


def one_task_binding(reward_mode):
    """One task with room 2; robot 0 binds now, robots 1 and 3 (100 m, 200 m) and 2 (300 m) head there."""
    cfg = make_config(n_robots=4, n_tasks=1, task_speed=(0.0, 0.0), robot_speed=(5.0, 5.0),
                      reward_mode=reward_mode, phi3=0.0)
    world = SwarmWorld(cfg)
    world.reset(0)
    task = world.task_pos[0].copy()
    world.robot_pos = task + np.array([[20.0, 0], [100.0, 0], [300.0, 0], [200.0, 0]])
    world.capacity = np.array([2])
    world.reward = np.array([[0.5], [0.9], [0.7], [0.2]])
    rewards = world.step(np.zeros(4, dtype=int))
    assert world.paid.tolist() == [True, False, False, False]
    return world, rewards


def test_difference_reward_charges_the_displaced_robots_pay():
    """reward_mode="difference": a paid binding earns phi1 (r_ij - r_kj), k the robot heading for
    the task that the claim leaves without a slot (the next in line past the remaining room)."""
    world, rewards = one_task_binding("difference")
    # one slot left after robot 0: robot 1 (nearest) will take it, robot 3 (next) is displaced
    assert np.isclose(world.reward_terms["task"][0], world.config.phi1 * (0.5 - 0.2))
    assert np.isclose(rewards[0], world.reward_terms["task"][0] + world.reward_terms["travel"][0])
    plain, plain_rewards = one_task_binding("utility")
    assert np.isclose(plain.reward_terms["task"][0], plain.config.phi1 * 0.5)
    assert np.allclose(rewards[1:], plain_rewards[1:]), "only the paid binding is charged"


def test_snapshot_is_read_only(small_config):
    world = SwarmWorld(small_config)
    world.reset(0)
    snap = world.snapshot()
    with pytest.raises(ValueError):
        snap.robot_pos[0, 0] = 1.0
    assert snap["step"] == 0 and snap.capacity.shape == (3,)


@pytest.mark.parametrize("bad", [np.zeros(11, int), np.full(12, 3), np.full(12, -1),
                                 np.zeros(12, float)])
def test_bad_choices_raise(small_config, bad):
    world = SwarmWorld(small_config)
    world.reset(0)
    with pytest.raises(ValueError):
        world.step(bad)


@pytest.mark.parametrize("field,value", [("n_robots", 0), ("n_tasks", -1), ("max_tasks", 1),
                                         ("tau", 0.0), ("motion", "zigzag"), ("alpha", 1.5),
                                         ("reward_mode", "x"), ("robot_speed", (5, 2)),
                                         ("d_bind", float("nan"))])
def test_invalid_config_names_field(field, value):
    with pytest.raises(ConfigError, match=field):
        make_config(**{"n_robots": 10, "n_tasks": 3, field: value})


def test_unknown_field_and_preset():
    with pytest.raises(ConfigError, match="n_robot"):
        make_config(n_robot=3)
    with pytest.raises(ConfigError, match="preset"):
        make_config(preset="N10")
    assert make_config(preset="N17-M4").capacity == 5


def test_neighbors_ordered_by_distance_then_index():
    cfg = make_config(n_robots=80, n_tasks=2, alpha=5)
    world = SwarmWorld(cfg)
    world.reset(1)
    idx, dist = world.neighbors()
    full = np.linalg.norm(world.robot_pos[:, None] - world.robot_pos[None], axis=2)
    np.fill_diagonal(full, np.inf)
    expected = np.lexsort((np.broadcast_to(np.arange(80), (80, 80)), full), axis=1)[:, :5]
    assert np.array_equal(idx, expected)
    assert np.all(np.diff(dist, axis=1) >= 0)


def test_fewer_robots_than_alpha_are_padded():
    world = SwarmWorld(make_config(n_robots=3, n_tasks=2, alpha=5))
    world.reset(0)
    idx, dist = world.neighbors()
    assert (idx[:, 2:] == -1).all() and np.isinf(dist[:, 2:]).all()
    assert (idx[:, :2] >= 0).all()
