"""What each free robot's choice costs the oracle's plan: exact regrets of its assignment.

The oracle (:class:`~sb3_swarm.heuristics.OraclePolicy`) assigns the free robots to the
tasks' remaining slots by the largest total utility ``r_ij - d_ij / L``. The regret of robot i
heading for task j is how much that total falls when i is held to j and every other free robot
is re-assigned at best: 0 for the oracle's own choice, more the costlier the mistake. These are
the oracle's values of a robot's alternatives, which its choice alone (one label) does not
carry; imitation can learn from them (``DAggerConfig.label_temperature``).

Slots of one task are alike, so the assignment is a transportation problem over M tasks (and
an "unassigned" node when robots outnumber slots): holding i (assigned to a) to b moves one
robot too many into b, which the best re-assignment sends back to a along the cheapest chain
of moves ``b -> ... -> a``, each robot moved from task x to task y costing ``u_kx - u_ky``.
So ``regret(i, b) = u_ia - u_ib + D[b, a]`` with D the all-pairs shortest chains over the
M + 1 nodes (Floyd-Warshall): one assignment and a few (M + 1)^3 sums per step instead of
N x M assignments. ``tests/test_regrets.py`` checks it against those assignments.
"""

from __future__ import annotations

import numpy as np

from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.heuristics.policies import greedy_scores, oracle_assignment


def oracle_chains(world: SwarmWorld) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The oracle's plan as a transportation problem: the free robots (F,), their utilities
    (F, M + 1; column M, "unassigned", worth 0), their nodes in the best assignment (F,; M for
    none) and the cheapest chains of moves between the nodes (M + 1, M + 1; inf between nodes
    that cannot take a robot: tasks without room, and "unassigned" when every robot has a slot)."""
    free = np.flatnonzero(~world.robot_bound)
    m = world.n_tasks
    room = np.maximum(world.capacity - world.task_bound, 0)
    value = np.c_[greedy_scores(world, 1.0)[free], np.zeros(free.size)]
    assigned = oracle_assignment(value[:, :m], room)
    own = value[np.arange(free.size), assigned]
    move = own[:, None] - value  # robot k moved from its node to node y
    chain = np.full((m + 1, m + 1), np.inf)
    for node in np.unique(assigned):  # at most M + 1 nodes, one vectorized min each
        chain[node] = move[assigned == node].min(0)
    spare = room > np.bincount(assigned, minlength=m + 1)[:m]
    chain[:m][spare] = np.minimum(chain[:m][spare], 0.0)  # an empty slot takes any robot
    usable = np.r_[room > 0, free.size > room.sum()]
    chain[~usable] = np.inf
    chain[:, ~usable] = np.inf
    np.fill_diagonal(chain, 0.0)
    for via in range(m + 1):  # Floyd-Warshall
        chain = np.minimum(chain, chain[:, via:via + 1] + chain[via:via + 1])
    return free, value, assigned, chain


def oracle_regrets(world: SwarmWorld) -> tuple[np.ndarray, np.ndarray]:
    """The free robots (F,) and their regrets (F, M): how much the oracle's best total utility
    falls when free robot f heads for task j and the others are re-assigned at best; 0 at the
    oracle's choice, inf for a task without room."""
    m = world.n_tasks
    free, value, assigned, chain = oracle_chains(world)
    regrets = value[np.arange(free.size), assigned][:, None] - value[:, :m] + chain[:m, assigned].T
    regrets[:, world.capacity <= world.task_bound] = np.inf
    return free, np.maximum(regrets, 0.0)


def oracle_prices(world: SwarmWorld) -> np.ndarray:
    """(M,) task prices that support the oracle's plan: every free robot's assigned task is one
    of largest ``utility - price`` (a robot left without a slot: none above 0), up to a common
    constant (the lowest such prices with that constant); NaN for a task without room.
    Robots that each take their best task at these prices, with no other coordination, agree
    with the oracle on 91-97 % of the free robots (`benchmarks/price_takers.py`)."""
    m = world.n_tasks
    room = np.maximum(world.capacity - world.task_bound, 0)
    prices = np.full(m, np.nan)
    free, _, _, chain = oracle_chains(world)
    if not free.size or not room.any():
        return prices
    has_room = room > 0
    root = m if free.size > room.sum() else int(np.flatnonzero(has_room)[0])
    prices[has_room] = -chain[root, :m][has_room]
    return prices


def regret_targets(regrets: np.ndarray, temperature: float, width: int) -> np.ndarray:
    """(F, width) float32 soft targets ``softmax(-regret / temperature)`` over the tasks with
    room (zero elsewhere, in the padding columns past M, and in the rows of robots for which no
    task has room)."""
    if not temperature > 0:
        raise ValueError(f"temperature={temperature!r}: must be > 0")
    finite = np.isfinite(regrets)
    some = finite.any(1)
    logits = np.where(finite, -regrets / temperature, -np.inf)[some]
    targets = np.zeros((regrets.shape[0], width), np.float32)
    if some.any():
        weights = np.exp(logits - logits.max(1, keepdims=True))
        targets[some, :regrets.shape[1]] = weights / weights.sum(1, keepdims=True)
    return targets
