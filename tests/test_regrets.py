"""The oracle's regrets (sb3_swarm.heuristics.regrets) and DAgger on their soft targets."""

import numpy as np
import pytest
import torch as th
from scipy.optimize import linear_sum_assignment

from sb3_swarm.envs import make_config
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.heuristics import make_heuristic
from sb3_swarm.heuristics.policies import greedy_scores
from sb3_swarm.heuristics.regrets import oracle_chains, oracle_prices, oracle_regrets, regret_targets
from sb3_swarm.imitation.dagger import DAggerConfig, collect, dagger, fit_swarms
from sb3_swarm.imitation.losses import imitation_loss, price_loss
from tests.test_imitation import new_actor
from tests.test_messages import comm_actor


def forced_regrets(world):
    """The definition, by brute force: one assignment per (free robot, task with room), the robot
    held to one slot of the task and the others re-assigned at best."""
    utility = greedy_scores(world, 1.0)
    free = np.flatnonzero(~world.robot_bound)
    room = np.maximum(world.capacity - world.task_bound, 0)
    slots = np.repeat(np.arange(world.n_tasks), room)
    value = utility[free][:, slots]

    def best(matrix):
        rows, cols = linear_sum_assignment(matrix, maximize=True)
        return matrix[rows, cols].sum()

    total = best(value)
    regrets = np.full((free.size, world.n_tasks), np.inf)
    for f in range(free.size):
        others = np.delete(value, f, axis=0)
        for task in np.flatnonzero(room):
            slot = np.flatnonzero(slots == task)[0]
            regrets[f, task] = total - value[f, slot] - best(np.delete(others, slot, axis=1))
    return free, regrets


def states(config, seeds, every=4):
    """Worlds every ``every`` steps through greedy_utility episodes (robots binding as they go)."""
    policy = make_heuristic("greedy_utility")
    for seed in seeds:
        world = SwarmWorld(config)
        world.reset(seed)
        step = 0
        while not world.done:
            if step % every == 0:
                yield world
            world.step(policy.act(world, None))
            step += 1


@pytest.mark.parametrize("n_robots,n_tasks", [(30, 5), (20, 8), (12, 6)])
def test_regrets_equal_the_best_reassignment_with_the_robot_held_to_each_task(n_robots, n_tasks):
    """Robots outnumbering the slots (N30-M5), slots outnumbering the robots (N12-M6) and both in
    turn as robots bind: the shortest chains give what one assignment per pair gives."""
    checked = 0
    for world in states(make_config(n_robots=n_robots, n_tasks=n_tasks), [0, 1]):
        free, regrets = oracle_regrets(world)
        expected_free, expected = forced_regrets(world)
        np.testing.assert_array_equal(free, expected_free)
        np.testing.assert_array_equal(np.isinf(regrets), np.isinf(expected))
        finite = np.isfinite(expected)
        np.testing.assert_allclose(regrets[finite], expected[finite], atol=1e-9)
        checked += int(finite.sum())
    assert checked > 200


def test_the_oracles_choice_costs_nothing_and_a_full_task_is_out():
    config = make_config(n_robots=30, n_tasks=5)
    oracle = make_heuristic("oracle")
    for world in states(config, [2]):
        free, regrets = oracle_regrets(world)
        if not free.size:
            continue
        room = world.capacity - world.task_bound
        assert np.isinf(regrets[:, room <= 0]).all() and (regrets[:, room > 0] >= 0).all()
        choices = oracle.act(world, None)[free]
        slots_exist = room[choices] > 0
        np.testing.assert_allclose(regrets[slots_exist, choices[slots_exist]], 0.0, atol=1e-9)


def test_regret_targets_are_a_softmax_over_the_tasks_with_room():
    regrets = np.array([[0.0, 0.1, np.inf], [0.2, 0.2, 0.0]])
    targets = regret_targets(regrets, 0.1, 5)
    assert targets.shape == (2, 5) and targets.dtype == np.float32
    np.testing.assert_allclose(targets.sum(1), 1.0, rtol=1e-6)
    np.testing.assert_allclose(targets[0, :2], [1 / (1 + np.exp(-1)), np.exp(-1) / (1 + np.exp(-1))],
                               rtol=1e-6)
    assert targets[0, 2:].sum() == 0 and targets[1, 3:].sum() == 0
    assert targets[1, 2] > targets[1, 0] == targets[1, 1]
    with pytest.raises(ValueError, match="temperature"):
        regret_targets(regrets, 0.0, 5)
    no_room = regret_targets(np.array([[np.inf, np.inf], [0.0, np.inf]]), 0.1, 3)
    np.testing.assert_array_equal(no_room, [[0, 0, 0], [1, 0, 0]])


def test_soft_loss_is_the_cross_entropy_on_the_targets():
    logits = th.randn(7, 6, generator=th.Generator().manual_seed(0))
    labels = th.tensor([0, 1, 5, 2, 2, 3, 4])
    one_hot = th.nn.functional.one_hot(labels, 6).float()
    th.testing.assert_close(imitation_loss(logits, one_hot), th.nn.functional.cross_entropy(logits, labels))
    soft = th.zeros(7, 6)
    soft[:, 0], soft[:, 3] = 0.75, 0.25
    logits[:, 5] = -1e8  # a masked task slot of target 0 takes no part
    expected = -(0.75 * th.log_softmax(logits, -1)[:, 0] + 0.25 * th.log_softmax(logits, -1)[:, 3]).mean()
    th.testing.assert_close(imitation_loss(logits, soft), expected)


def test_collect_keeps_the_regret_targets_beside_the_oracles_labels():
    config = make_config(n_robots=20, n_tasks=4, max_tasks=6)
    steps = collect(new_actor(config), make_heuristic("oracle"), config, 5, teacher_drives=True,
                    label_temperature=0.05)
    assert steps.targets.shape == (*steps.free.shape, 6)
    free_targets = steps.targets[steps.free]
    np.testing.assert_allclose(free_targets.sum(1), 1.0, rtol=1e-5)
    assert (steps.targets[~steps.free] == 0).all() and (free_targets[:, 4:] == 0).all()
    # the oracle's choice is a task of largest target (regret 0) wherever it has a slot for it
    labels = steps.labels[steps.free]
    best = free_targets.max(1)
    assert np.mean(free_targets[np.arange(len(labels)), labels] == best) > 0.9
    obs, learned = steps.free_rows()
    assert learned.shape == (len(obs), 6) and learned.dtype == np.float32
    assert steps.without_first(5).targets.shape[0] < steps.targets.shape[0]


def test_soft_targets_need_the_oracle_and_a_temperature_of_at_least_zero():
    config = make_config(n_robots=8, n_tasks=2)
    with pytest.raises(ValueError, match="label_temperature"):
        DAggerConfig(label_temperature=-0.1)
    with pytest.raises(ValueError, match="teacher='oracle'"):
        dagger(new_actor(config), [config], "cbaa", DAggerConfig(rounds=1, episodes=1,
                                                                  label_temperature=0.05))


@pytest.mark.parametrize("n_robots,n_tasks", [(30, 5), (12, 6), (60, 10)])
def test_prices_support_the_oracles_plan(n_robots, n_tasks):
    """At the prices every free robot's task in the oracle's plan is one of its best net of
    price (an unassigned robot's, worth 0 at price 0, too); a task without room has none."""
    checked = 0
    for world in states(make_config(n_robots=n_robots, n_tasks=n_tasks), [0, 1]):
        prices = oracle_prices(world)
        free, value, assigned, _ = oracle_chains(world)
        room = world.capacity > world.task_bound
        np.testing.assert_array_equal(np.isnan(prices), ~room)
        if not free.size or not room.any():
            continue
        net = value[:, :n_tasks][:, room] - prices[room]
        own = np.where(assigned < n_tasks, value[np.arange(free.size), assigned]
                       - np.nan_to_num(prices, nan=0.0)[np.minimum(assigned, n_tasks - 1)], 0.0)
        assert (own[:, None] >= net - 1e-9).all()
        checked += free.size
    assert checked > 100


def test_price_loss_ignores_a_common_constant_and_the_tasks_without_room():
    prices = th.tensor([[0.3, np.nan, -0.2, 0.5], [0.0, 0.1, np.nan, np.nan]])
    exact = th.nan_to_num(prices) + th.tensor([[2.0], [-1.0]]) + th.tensor([[0, 9.0, 0, 0], [0, 0, 5.0, 7.0]])
    assert price_loss(exact, prices).item() == pytest.approx(0.0, abs=1e-12)
    swapped = exact[:, [2, 1, 0, 3]]
    assert price_loss(swapped, prices).item() > 0.05


def test_collect_keeps_the_oracles_prices_which_support_its_labels():
    config = make_config(n_robots=20, n_tasks=4, max_tasks=6)
    steps = collect(new_actor(config), make_heuristic("oracle"), config, 6, teacher_drives=True,
                    prices=True)
    assert steps.prices.shape == (len(steps.free), 6) and np.isnan(steps.prices[:, 4:]).all()
    world = SwarmWorld(config)
    world.reset(6)
    for step in range(len(steps.free)):
        np.testing.assert_array_equal(steps.prices[step, :4], oracle_prices(world).astype(np.float32))
        world.step(steps.labels[step])
    assert steps.without_first(5).prices.shape[0] < steps.prices.shape[0]


def test_price_weight_needs_per_task_messages():
    config = make_config(n_robots=8, n_tasks=2)
    with pytest.raises(ValueError, match="per-task messages"):
        dagger(new_actor(config), [config], "oracle", DAggerConfig(rounds=1, episodes=1, price_weight=1.0))
    with pytest.raises(ValueError, match="price_weight"):
        DAggerConfig(price_weight=-1.0)


def test_the_price_term_fits_a_readout_of_the_message_states_to_the_prices():
    """fit_swarms with a price head: its error on the episode's prices falls to under half
    (the messages and the readout learn them); without the term the untouched head stays."""
    config = make_config(n_robots=20, n_tasks=4)
    steps = collect(new_actor(config), make_heuristic("oracle"), config, 3, teacher_drives=True,
                    prices=True)

    def head_error(actor, head):
        with th.no_grad():
            obs = th.as_tensor(steps.observations)
            free = th.as_tensor(steps.free)
            state = actor.messages(obs, actor.view.per_task(obs))
            prices = th.as_tensor(steps.prices)[:, None].expand(*free.shape, -1)[free]
            return price_loss(head(state[free])[..., 0], prices).item()

    errors = {}
    for weight in (0.0, 50.0):
        actor = comm_actor(config, scope="task")
        th.manual_seed(1)
        head = th.nn.Linear(actor.messages.hidden, 1)
        before = head_error(actor, head)
        optimizer = th.optim.Adam([*actor.parameters(), *head.parameters()], lr=3e-3)
        settings = DAggerConfig(epochs=10, batch_size=256, price_weight=weight)
        fit_swarms(actor, [steps], settings, optimizer, np.random.default_rng(0), head)
        errors[weight] = (before, head_error(actor, head))
    before, after = errors[50.0]
    assert after < 0.5 * before, errors
    assert errors[0.0][1] > 0.8 * errors[0.0][0], errors


def test_price_messages_learn_the_prices_in_every_round():
    """message_scope="price": the price term fits every round's own estimates (no readout);
    the last round's error falls to under half with it and stays without it."""
    config = make_config(n_robots=20, n_tasks=4)
    steps = collect(new_actor(config), make_heuristic("oracle"), config, 3, teacher_drives=True,
                    prices=True)

    def last_round_error(actor):
        with th.no_grad():
            obs = th.as_tensor(steps.observations)
            free = th.as_tensor(steps.free)
            prices = th.as_tensor(steps.prices)[:, None].expand(*free.shape, -1)[free]
            _, vectors = actor.messages.rounds_of(obs)
            return price_loss(vectors[-1][free][..., 0], prices).item()

    errors = {}
    for weight in (0.0, 50.0):
        actor = comm_actor(config, rounds=3, scope="price")
        before = last_round_error(actor)
        optimizer = th.optim.Adam(actor.parameters(), lr=3e-3)
        settings = DAggerConfig(epochs=10, batch_size=256, price_weight=weight)
        fit_swarms(actor, [steps], settings, optimizer, np.random.default_rng(0))
        errors[weight] = (before, last_round_error(actor))
    before, after = errors[50.0]
    assert after < 0.5 * before, errors
    assert errors[0.0][1] > 0.5 * errors[0.0][0], errors
