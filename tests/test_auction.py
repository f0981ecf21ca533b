"""local_auction, cbaa (the decentralized rungs of the ladder) and observation layout v2."""

import numpy as np
import pytest

from sb3_swarm.cli import main
from sb3_swarm.envs import SwarmTaskAllocationEnv, make_config
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.evaluation import evaluate_methods, resolve_method
from sb3_swarm.heuristics import LADDER, CBAAPolicy, greedy_scores, local_auction_choices


def advance(world: SwarmWorld, steps: int, seed: int = 0) -> None:
    """A few random steps, so robots have previous targets and some are bound."""
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        if world.done:
            break
        world.step(rng.integers(0, world.n_tasks, world.n_robots))


def local_auction_reference(world: SwarmWorld) -> np.ndarray:
    """The rule of docs/design.md §5 written robot by robot, as a reference."""
    distances = world.distances()
    utility = greedy_scores(world, 1.0)
    room = np.maximum(world.capacity - world.task_bound, 0)
    neighbors, _ = world.neighbors()
    choices = world.robot_target.copy()
    for i in range(world.n_robots):
        if world.robot_bound[i]:
            continue
        competitors = np.zeros(world.n_tasks, dtype=int)
        for k in neighbors[i]:
            j = world.robot_target[k] if k >= 0 else -1
            if k >= 0 and j >= 0 and not world.robot_bound[k] and distances[k, j] < distances[i, j]:
                competitors[j] += 1
        allowed = competitors < room
        scores = np.where(allowed, utility[i], -np.inf) if allowed.any() else utility[i]
        choices[i] = int(np.argmax(scores))
    return choices


@pytest.mark.parametrize("seed,steps", [(0, 0), (1, 5), (2, 30), (3, 60)])
def test_local_auction_matches_the_rule_robot_by_robot(seed, steps):
    world = SwarmWorld(make_config(n_robots=40, n_tasks=6, alpha=6))
    world.reset(seed)
    advance(world, steps, seed)
    np.testing.assert_array_equal(local_auction_choices(world), local_auction_reference(world))


def test_local_auction_skips_a_task_its_closer_neighbours_fill():
    world = SwarmWorld(make_config(n_robots=4, n_tasks=2, alpha=3))
    world.reset(0)
    world.robot_pos = np.array([[500.0, 500], [505, 500], [510, 500], [800, 800]])
    world.task_path[:] = np.array([[400.0, 500], [900, 900]])
    world.reward = np.array([[1.0, 0.0]] * 4)
    world.capacity = np.array([2, 2])
    world.robot_target = np.array([0, 0, -1, 1])
    world._neighbors_cache = None
    # robot 2 sees robots 0 and 1 closer to task 0 and heading for it: room 2 is taken
    assert local_auction_choices(world)[2] == 1
    world.capacity = np.array([3, 3])
    assert local_auction_choices(world)[2] == 0


def greedy_pairs_first(world: SwarmWorld) -> np.ndarray:
    """The conflict-free assignment CBAA converges to: best (robot, slot) pair first."""
    utility = greedy_scores(world, 1.0)
    room = np.maximum(world.capacity - world.task_bound, 0).copy()
    choice = np.full(world.n_robots, -1)
    order = np.dstack(np.unravel_index(np.argsort(-utility, axis=None), utility.shape))[0]
    for i, j in order:
        if choice[i] < 0 and room[j] > 0 and not world.robot_bound[i]:
            choice[i], room[j] = j, room[j] - 1
    return choice


def test_cbaa_on_a_connected_graph_reaches_the_greedy_assignment():
    world = SwarmWorld(make_config(n_robots=12, n_tasks=3, alpha=11))
    world.reset(4)
    expected = greedy_pairs_first(world)
    choices = CBAAPolicy(rounds=30).act(world, None)
    np.testing.assert_array_equal(choices, expected)


def test_cbaa_respects_capacity_once_converged():
    world = SwarmWorld(make_config(n_robots=30, n_tasks=4, alpha=29))
    world.reset(5)
    advance(world, 10)
    choices = CBAAPolicy(rounds=40).act(world, None)
    free = ~world.robot_bound
    heading = np.bincount(choices[free], minlength=world.n_tasks)
    assert (heading <= np.maximum(world.capacity - world.task_bound, 0)).all()


def test_cbaa_with_one_round_is_not_converged():
    world = SwarmWorld(make_config(n_robots=30, n_tasks=4, alpha=3))
    world.reset(6)
    one = CBAAPolicy(rounds=1).act(world, None)
    many = CBAAPolicy(rounds=30).act(world, None)
    assert (one != many).any()


def test_ladder_order_on_held_out_scenarios():
    """The ladder of docs/design.md §5 holds at N60-M10 (on 6 scenarios, margins as measured on 30)."""
    config = make_config(preset="N60-M10")
    _, summary = evaluate_methods(["greedy_utility", "local_auction", "cbaa", "oracle"], config,
                                  n_scenarios=6, first_seed=100_000)
    natu = {row["method"]: row["natu_mean"] for row in summary}
    assert natu["local_auction"] >= natu["greedy_utility"] + 0.03
    assert natu["cbaa"] >= natu["local_auction"]
    assert natu["oracle"] >= natu["cbaa"] - 0.01


def test_ladder_names_resolve():
    config = make_config(n_robots=8, n_tasks=2)
    for name in LADDER:
        resolve_method(name, config)
        resolve_method(f"{name}+pi", config)
    assert resolve_method("cbaa:rounds=3", config)[0].rounds == 3


@pytest.mark.parametrize("method,message", [
    ("cbaa:rounds=-1", "rounds"),
    ("cbaa:rounds=two", "rounds"),
    ("cbaa:foo=1", "'foo'"),
    ("local_auction:rounds=3", "no option 'rounds'"),
])
def test_bad_method_options_are_one_line(method, message, capsys):
    assert main(["evaluate", "--env", "N8-M2", "--scenarios", "1", "--methods", method]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err and "Traceback" not in err


def test_v2_observations_stay_in_space_with_every_robot_on_one_task():
    env = SwarmTaskAllocationEnv(n_robots=20, n_tasks=2, alpha=4, action_type="discrete")
    obs, _ = env.reset(seed=0)
    space = env.observation_space(env.agents[0])
    layout = env.observation_layout["tasks"]
    seen_full = False
    while env.agents:
        assert all(space.contains(o) for o in obs.values())
        obs, _, _, _, _ = env.step({agent: 0 for agent in env.agents})
        if env.world.task_bound[0] > env.world.capacity[0]:
            seen_full = True
            task0 = next(iter(obs.values()))[layout][:11]
            assert task0[7] == 1.0 and task0[9] == 0.0  # bound fraction clipped, no room
    assert seen_full


def test_v2_room_feature_counts_remaining_room():
    config = make_config(n_robots=40, n_tasks=2, alpha=5)
    world = SwarmWorld(config)
    world.reset(0)
    world.task_bound = np.array([18, 17])  # capacity 20: room 2 and 3
    tasks = world.observe()[:, config.max_tasks + 6:][:, :22].reshape(-1, 2, 11)
    np.testing.assert_allclose(tasks[:, :, 9], [[2 / 5, 3 / 5]] * 40, rtol=1e-6)


def test_fast_robots_stay_in_space():
    env = SwarmTaskAllocationEnv(n_robots=10, n_tasks=2, robot_speed=(20.0, 30.0))
    obs, _ = env.reset(seed=0)
    space = env.observation_space(env.agents[0])
    for _ in range(3):
        obs, _, _, _, _ = env.step({agent: np.array([1.0, -1.0], np.float32)
                                    for agent in env.agents})
        assert all(space.contains(o) for o in obs.values())


def test_v1_layout_stays_available():
    v1 = SwarmWorld(make_config(n_robots=10, n_tasks=2, obs_layout="v1"))
    v2 = SwarmWorld(make_config(n_robots=10, n_tasks=2))
    v1.reset(0), v2.reset(0)
    assert v2.observe().shape[1] - v1.observe().shape[1] == 2  # one room feature per task
