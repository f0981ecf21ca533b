"""``price_auction`` and ``ZIP+price``: a distributed price auction over capacity slots."""

from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from sb3_swarm.envs import make_config
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.evaluation import evaluate_methods, resolve_method
from sb3_swarm.evaluation.methods import LearnedBidAuction, ModelPolicy
from sb3_swarm.heuristics import (
    PriceAuctionPolicy,
    cbaa_choices,
    greedy_scores,
    make_heuristic,
    price_auction_choices,
)
from tests.test_learned_bids import FixedLogits, two_robots_one_contested_task


def assigned_utility(world: SwarmWorld, choices: np.ndarray) -> float:
    """Total utility of the free robots' choices where no task gets more than its room
    (an over-full task: its best holders count), as the assignment it stands for."""
    utility = greedy_scores(world, 1.0)
    room = np.maximum(world.capacity - world.task_bound, 0)
    free = np.flatnonzero(~world.robot_bound)
    total = 0.0
    for task in range(world.n_tasks):
        heading = np.sort(utility[free[choices[free] == task], task])[::-1]
        total += heading[: room[task]].sum()
    return float(total)


def optimal_utility(world: SwarmWorld) -> float:
    """The oracle's total: the exact assignment of free robots to slots."""
    utility = greedy_scores(world, 1.0)
    free = np.flatnonzero(~world.robot_bound)
    room = np.maximum(world.capacity - world.task_bound, 0)
    slots = np.repeat(np.arange(world.n_tasks), room)
    rows, cols = linear_sum_assignment(utility[free][:, slots], maximize=True)
    return float(utility[free][rows, slots[cols]].sum())


def test_the_price_auction_finds_the_assignment_that_the_best_pair_first_misses():
    """Robot 0 values task 0 most, but robot 1 values it nearly as much and task 1 far less:
    the best pair first (cbaa) gives robot 0 task 0 (total 11); the optimum swaps (18)."""
    world = two_robots_one_contested_task()
    values = np.array([[10.0, 9.0], [9.0, 1.0]])
    fallback = np.array([0, 0])
    np.testing.assert_array_equal(cbaa_choices(world, values, fallback, 10), [0, 1])
    np.testing.assert_array_equal(price_auction_choices(world, values, fallback, 10), [1, 0])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_on_a_connected_graph_the_price_auction_reaches_the_optimal_assignment(seed):
    """Every robot hears every other: within the auction's epsilon of the exact assignment's
    utility (F robots, each within epsilon x spread), and as good as cbaa's best pair first."""
    world = SwarmWorld(make_config(n_robots=16, n_tasks=4, alpha=15))
    world.reset(seed)
    epsilon = 0.002
    choices = price_auction_choices(world, greedy_scores(world, 1.0), np.zeros(16, int), 400, epsilon)
    free = ~world.robot_bound
    spread = np.ptp(greedy_scores(world, 1.0)[free])
    best = optimal_utility(world)
    assert assigned_utility(world, choices) >= best - free.sum() * epsilon * spread - 1e-9
    greedy_first = cbaa_choices(world, greedy_scores(world, 1.0), np.zeros(16, int), 40)
    assert assigned_utility(world, choices) >= assigned_utility(world, greedy_first) - 1e-9


def test_surplus_robots_fall_back_and_no_task_gets_more_than_its_room():
    world = SwarmWorld(make_config(n_robots=30, n_tasks=3, alpha=29))
    world.reset(3)
    world.capacity = np.array([4, 5, 6])
    room = np.maximum(world.capacity - world.task_bound, 0)
    assert (~world.robot_bound).sum() > room.sum()  # more free robots than slots
    fallback = np.full(30, -1)
    choices = price_auction_choices(world, greedy_scores(world, 1.0), fallback, 300)
    won = choices[choices >= 0]
    assert (np.bincount(won, minlength=3) <= room).all()
    assert (choices == -1).sum() == 30 - room.sum()


def test_zip_price_auctions_the_models_log_probabilities():
    """``ZIP+price`` runs the price auction on the log-softmax of the model's logits (30
    rounds), the model's argmax as the fallback; its choices differ from ``ZIP+cbaa``'s."""
    world = SwarmWorld(make_config(n_robots=24, n_tasks=4, alpha=5))
    world.reset(7)
    table = np.random.default_rng(0).normal(0.0, 2.0, (24, 4))
    model = SimpleNamespace(policy=SimpleNamespace(actor=FixedLogits(table)), device="cpu")
    by_price = LearnedBidAuction(ModelPolicy(model, {"reward_mode": "utility"}), protocol="price")
    by_cbaa = LearnedBidAuction(ModelPolicy(model, {"reward_mode": "utility"}))
    bids = table - np.log(np.exp(table).sum(1, keepdims=True))
    expected = price_auction_choices(world, bids, bids.argmax(1), 30)
    obs = np.zeros((24, 1))
    np.testing.assert_array_equal(by_price.act(world, obs), expected)
    assert (by_price.act(world, obs) != by_cbaa.act(world, obs)).any()
    with pytest.raises(ValueError, match="protocol"):
        LearnedBidAuction(ModelPolicy(model, {}), protocol="vickrey")


def test_price_auction_beats_cbaa_at_equal_rounds_where_slots_are_contested():
    """Behaviour, not timing: 30 rounds each at N30-M5 on 4 validation scenarios, where the
    price auction reaches 0.809 and cbaa 0.719 of the bound (30 scenarios: 0.812 and 0.756)."""
    config = make_config(preset="N30-M5")
    _, summary = evaluate_methods(["price_auction", "cbaa:rounds=30"], config, n_scenarios=4,
                                  first_seed=90_000)
    natu = {row["method"]: row["natu_mean"] for row in summary}
    assert natu["price_auction"] > natu["cbaa:rounds=30"] + 0.03, natu


@pytest.mark.parametrize("spec,field", [("price_auction:rounds=0", "rounds"),
                                        ("price_auction:epsilon=0", "epsilon"),
                                        ("price_auction:epsilon=nan", "epsilon")])
def test_bad_price_auction_options_name_the_field(spec, field):
    with pytest.raises(ValueError, match=field):
        make_heuristic(spec)


def test_price_suffix_needs_a_model():
    with pytest.raises(ValueError, match=r"\+price"):
        resolve_method("price_auction+price", make_config(preset="N30-M5"))
    assert isinstance(resolve_method("price_auction", make_config(preset="N30-M5"))[0],
                      PriceAuctionPolicy)


def test_the_bid_trained_zips_bids_gain_more_in_the_price_auction_than_in_cbaa():
    """Behaviour, not timing: the shipped bid-trained zip on 5 validation scenarios at N30-M5
    (seeds 90000+), +price (30 rounds) against +cbaa (10 rounds): 0.832 against 0.791 on an AMD
    EPYC with its AVX2 kernels and with ATEN_CPU_CAPABILITY=default alike (30 scenarios: 0.825
    against 0.799; 100 held-out: 0.823 against 0.795, winning 84 % of them)."""
    zip_path = "policies/lia_maddpg-bids-N60-M10.zip"
    _, summary = evaluate_methods([f"{zip_path}+price", f"{zip_path}+cbaa"], make_config(preset="N30-M5"),
                                  n_scenarios=5, first_seed=90_000)
    natu = {row["method"]: row["natu_mean"] for row in summary}
    assert natu[f"{zip_path}+price"] > natu[f"{zip_path}+cbaa"] + 0.02, natu
