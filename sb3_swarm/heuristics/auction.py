"""The decentralized rungs of the ladder: ``local_auction`` and ``cbaa`` (docs/design.md §5).

Both act on the world's arrays but read only what a robot may know: its own state, every
task's state and remaining room, its ``alpha`` nearest robots (their positions and previous
targets), and, for ``cbaa``, the messages those neighbours send it.
"""

from __future__ import annotations

import numpy as np

from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.heuristics.policies import greedy_scores, keep_bound_targets


def closer_competitors(world: SwarmWorld) -> np.ndarray:
    """(N, M) count, per robot and task, of its observed neighbours that last chose the
    task, are free, and are closer to it than the robot itself."""
    n, m = world.n_robots, world.n_tasks
    neighbors, _ = world.neighbors()
    valid = neighbors >= 0
    safe = np.where(valid, neighbors, 0)
    previous = world.robot_target[safe]  # (N, alpha)
    task = np.maximum(previous, 0)
    distances = world.distances()
    theirs = distances[safe, task]
    mine = np.take_along_axis(distances, task, axis=1)
    ahead = valid & (previous >= 0) & ~world.robot_bound[safe] & (theirs < mine)
    rows = np.broadcast_to(np.arange(n)[:, None], ahead.shape)
    return np.bincount((rows * m + task)[ahead], minlength=n * m).reshape(n, m)


def local_auction_choices(world: SwarmWorld) -> np.ndarray:
    """(N,) choices of the communication-free rule: skip a task when at least its remaining
    room of closer observed competitors already head for it; best utility among the rest
    (``greedy_utility`` when every task is skipped)."""
    utility = greedy_scores(world, 1.0)
    room = np.maximum(world.capacity - world.task_bound, 0)
    skip = closer_competitors(world) >= room[None, :]
    masked = np.where(skip, -np.inf, utility)
    choices = np.argmax(masked, axis=1)
    all_skipped = skip.all(axis=1)
    if all_skipped.any():
        choices = np.where(all_skipped, np.argmax(utility, axis=1), choices)
    return keep_bound_targets(world, choices)


class LocalAuctionPolicy:
    """``local_auction``: the decentralized rule a learned policy is judged against first.

    It needs no communication: everything it reads is in the robot's observation (layout
    v2: task positions and rewards, each task's room, the neighbours' positions and
    previous targets).
    """

    needs_obs = False
    reward_mode = "paper"  # what policy improvement matches: a heuristic counts as paper

    def reset(self, seed: int) -> None:
        pass

    def act(self, world: SwarmWorld, obs: np.ndarray | None) -> np.ndarray:
        return local_auction_choices(world)


class CBAAPolicy:
    """``cbaa``: the consensus-based auction (Choi, Brunet, How, IEEE T-RO 2009) over slots.

    Every step each task's remaining room becomes that many identical slots. Each free robot
    keeps its own copy of every slot's winning bid and winner; a round is (1) bidding: a
    robot that holds no slot bids its utility ``r_ij - d_ij / L`` on the weakest-held slot
    of its best task among those where it outbids the holder; (2) consensus: each robot
    takes, slot by slot, the highest bid among its own and its ``alpha`` nearest robots'
    lists (ties to the lower robot index) and drops its slot if it was outbid. After
    ``rounds`` rounds a robot keeps the slot it still believes it wins; one that wins none
    takes ``local_auction``'s choice.

    Communication: per round, each robot receives from each of its ``alpha`` nearest robots
    their lists of winning bids and winners over all slots (``2 * sum(room)`` numbers per
    message); bound robots relay lists but do not bid.

    Parameters
    ----------
    rounds
        Bidding-and-consensus rounds per step (>= 1).
    """

    needs_obs = False
    reward_mode = "paper"

    def __init__(self, rounds: int = 10) -> None:
        if isinstance(rounds, bool) or not isinstance(rounds, (int, np.integer)) or rounds < 1:
            raise ValueError(f"cbaa: rounds={rounds!r} must be an integer >= 1")
        self.rounds = int(rounds)

    def reset(self, seed: int) -> None:
        pass

    def act(self, world: SwarmWorld, obs: np.ndarray | None) -> np.ndarray:
        return cbaa_choices(world, greedy_scores(world, 1.0), local_auction_choices(world),
                            self.rounds)


def cbaa_choices(world: SwarmWorld, bids: np.ndarray, fallback: np.ndarray,
                 rounds: int) -> np.ndarray:
    """(N,) choices after ``rounds`` CBAA rounds in which robot i bids ``bids[i, j]`` (N, M) on
    any slot of task j; a free robot that wins no slot takes ``fallback`` (N,); bound robots
    keep their target."""
    room = np.maximum(world.capacity - world.task_bound, 0)
    slot_task = np.repeat(np.arange(world.n_tasks), room)
    if slot_task.size == 0:
        return keep_bound_targets(world, fallback)
    won = auction_slots(world, slot_task, rounds, bids)
    free = ~world.robot_bound
    choices = np.where(free & (won >= 0), slot_task[np.maximum(won, 0)], fallback)
    return keep_bound_targets(world, choices)


def auction_slots(world: SwarmWorld, slot_task: np.ndarray, rounds: int,
                  bids: np.ndarray) -> np.ndarray:
    """(N,) slot each robot believes it wins after ``rounds`` CBAA rounds, -1 for none;
    ``bids`` (N, M): robot i's bid on any slot of task j.

    ``winning_bid[i, s]`` and ``winner[i, s]`` are what robot i believes of slot s.
    """
    n, s = world.n_robots, slot_task.size
    rows = np.arange(n)
    bids = np.asarray(bids, dtype=np.float32)
    starts = np.flatnonzero(np.r_[True, slot_task[1:] != slot_task[:-1]])
    tasks = slot_task[starts]
    own = bids[:, tasks]  # (N, tasks with room)
    free = ~world.robot_bound
    neighbors, _ = world.neighbors()
    # each robot hears its valid neighbours (a missing neighbour: itself again)
    senders = np.where(neighbors >= 0, neighbors, rows[:, None]).T  # (alpha, N)
    sender_columns = senders[:, :, None].astype(np.int32)
    winning_bid = np.full((n, s), -np.inf, dtype=np.float32)
    winner = np.full((n, s), -1, dtype=np.int64)
    held = np.full(n, -1, dtype=np.int64)
    for _ in range(rounds):
        # (1) bidding: a free robot without a slot takes, on its best task among those whose
        # weakest-held slot it outbids, that weakest-held slot
        weakest = np.minimum.reduceat(winning_bid, starts, axis=1)  # (N, tasks with room)
        outbids = (free & (held < 0))[:, None] & (own > weakest)
        bidders = np.flatnonzero(outbids.any(axis=1))
        if bidders.size:
            task = tasks[np.argmax(np.where(outbids[bidders], own[bidders], -np.inf), axis=1)]
            on_task = slot_task[None, :] == task[:, None]
            slot = np.argmin(np.where(on_task, winning_bid[bidders], np.inf), axis=1)
            held[bidders] = slot
            winning_bid[bidders, slot] = bids[bidders, slot_task[slot]]
            winner[bidders, slot] = bidders
        # (2) consensus: slot by slot, the highest bid among the robot's own list and those
        # it hears (a tie keeps the earlier list)
        new_bid = winning_bid.copy()
        source = np.broadcast_to(rows[:, None], (n, s)).astype(np.int32)  # whose list it is
        for heard, column in zip(senders, sender_columns):
            their_bid = winning_bid[heard]
            better = their_bid > new_bid
            np.copyto(new_bid, their_bid, where=better)
            np.copyto(source, column, where=better)
        new_winner = winner[source, np.arange(s)]
        lost = (held >= 0) & (new_winner[rows, np.maximum(held, 0)] != rows)
        held[lost] = -1
        changed = not np.array_equal(new_winner, winner)
        winning_bid, winner = new_bid, new_winner
        if not bidders.size and not lost.any() and not changed:
            break  # a fixed point: further rounds change nothing
    return held
