"""A distributed price auction over capacity slots (Bertsekas' auction run by consensus on
prices, Zavlanos, Spesivtsev and Pappas, CDC 2008): it approaches the assignment that
maximises the swarm's total value, where cbaa settles for the best pair first."""

from __future__ import annotations

import numpy as np

from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.heuristics.auction import local_auction_choices
from sb3_swarm.heuristics.policies import greedy_scores, keep_bound_targets

#: Price increment on top of each bid's margin, as a share of the spread of the values.
EPSILON = 0.1
#: Rounds per step: the price auction needs more than cbaa's 10 to pay (benchmarks/RESULTS.md).
ROUNDS = 30


def price_auction_slots(world: SwarmWorld, slot_task: np.ndarray, values: np.ndarray,
                        rounds: int, increment: float) -> np.ndarray:
    """(N,) the slot each free robot believes it holds after ``rounds`` rounds, -1 for none.

    ``values`` (N, tasks of ``slot_task``): robot i's value of any slot of task j. A round is
    (1) bidding: every free robot that holds no slot takes the slot of the best value net of
    its believed price and raises that price by its margin over the second best plus
    ``increment`` (> 0); (2) consensus: each robot
    keeps, slot by slot, the highest price among its own list and its ``alpha`` nearest
    robots' (ties to the higher bidder index, as in the paper) and drops its slot if another
    robot now holds it.
    """
    n, s = world.n_robots, slot_task.size
    rows = np.arange(n)
    slot_values = values[:, slot_task]  # (N, S)
    free = ~world.robot_bound
    neighbors, _ = world.neighbors()
    senders = np.where(neighbors >= 0, neighbors, rows[:, None]).T  # (alpha, N)
    price = np.zeros((n, s))
    holder = np.full((n, s), -1, dtype=np.int64)
    held = np.full(n, -1, dtype=np.int64)
    # identical slots of one task at one price: each robot prefers its own one of them (by far
    # less than an increment), so that several bidders for a task spread over its slots at once
    spread_ties = ((rows[:, None] * 7919 + np.arange(s) * 104729) % 997) * (1e-6 * increment)
    for _ in range(rounds):
        bidders = np.flatnonzero(free & (held < 0))
        if bidders.size:
            net = slot_values[bidders] - price[bidders]
            best = np.argmax(net - spread_ties[bidders], axis=1)
            best_net = net[np.arange(bidders.size), best]
            net[np.arange(bidders.size), best] = -np.inf
            second = net.max(axis=1) if s > 1 else best_net
            price[bidders, best] += best_net - second + increment
            holder[bidders, best] = bidders
            held[bidders] = best
        new_price, new_holder = price.copy(), holder.copy()
        for heard in senders:
            their_price, their_holder = price[heard], holder[heard]
            better = (their_price > new_price) | ((their_price == new_price) & (their_holder > new_holder))
            np.copyto(new_price, their_price, where=better)
            np.copyto(new_holder, their_holder, where=better)
        price, holder = new_price, new_holder
        lost = (held >= 0) & (holder[rows, np.maximum(held, 0)] != rows)
        held[lost] = -1
    return held


def price_auction_choices(world: SwarmWorld, values: np.ndarray, fallback: np.ndarray,
                          rounds: int, epsilon: float = EPSILON) -> np.ndarray:
    """(N,) choices after ``rounds`` rounds of :func:`price_auction_slots` with robot i valuing
    any slot of task j at ``values[i, j]`` (N, M); ``epsilon`` is a share of the spread of the
    free robots' values. Surplus robots (more free robots than slots) compete for "no task"
    slots valued under every task; a robot that ends on one, or on none, takes ``fallback`` (N,)."""
    n, m = world.n_robots, world.n_tasks
    room = np.maximum(world.capacity - world.task_bound, 0)
    free = ~world.robot_bound
    if room.sum() == 0 or not free.any():
        return keep_bound_targets(world, fallback)
    values = np.asarray(values, dtype=np.float64)[:, :m]
    spread = float(np.ptp(values[free])) or 1.0
    surplus = max(int(free.sum()) - int(room.sum()), 0)
    slot_task = np.repeat(np.arange(m + 1), np.r_[room, surplus])
    values = np.c_[values, np.full(n, values[free].min() - spread)]
    held = price_auction_slots(world, slot_task, values, rounds, epsilon * spread)
    task = slot_task[np.maximum(held, 0)]
    choices = np.where(free & (held >= 0) & (task != m), task, fallback)
    return keep_bound_targets(world, choices)


class PriceAuctionPolicy:
    """``price_auction``: :func:`price_auction_choices` on the utility ``r_ij - d_ij / L``,
    re-run every step; a robot that wins no slot takes ``local_auction``'s choice.

    Communication as cbaa's: per round, each robot receives from each of its ``alpha``
    nearest robots their lists of prices and holders over all slots.

    Parameters
    ----------
    rounds
        Bidding-and-consensus rounds per step (>= 1).
    epsilon
        Price increment beyond each bid's margin, as a share of the spread of the values (> 0).
    """

    needs_obs = False
    reward_mode = "paper"

    def __init__(self, rounds: int = ROUNDS, epsilon: float = EPSILON) -> None:
        if isinstance(rounds, bool) or not isinstance(rounds, (int, np.integer)) or rounds < 1:
            raise ValueError(f"price_auction: rounds={rounds!r} must be an integer >= 1")
        if not epsilon > 0:
            raise ValueError(f"price_auction: epsilon={epsilon!r} must be > 0")
        self.rounds, self.epsilon = int(rounds), float(epsilon)

    def reset(self, seed: int) -> None:
        pass

    def act(self, world: SwarmWorld, obs: np.ndarray | None) -> np.ndarray:
        return price_auction_choices(world, greedy_scores(world, 1.0), local_auction_choices(world),
                                     self.rounds, self.epsilon)
