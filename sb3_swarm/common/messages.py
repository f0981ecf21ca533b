"""Learned messages between neighbouring robots within one decision step (issue 22).

A robot's state starts as an embedding of its own observation; then, for each of K rounds,
every robot sends a vector to the robots that observe it, and each robot folds what its
``alpha`` nearest sent into its state. Who a neighbour slot is comes from the observations
themselves (:meth:`~sb3_swarm.common.observation.ObservationView.neighbor_rows`), so the
policy needs every robot of each swarm copy in one batch, and nothing else.

The state is one vector per robot (``scope="robot"``) or one per robot and task slot
(``scope="task"``: a robot sends one message per task, and the receiver folds the messages
about task j into its state for task j; task slots are the world's task indices, the same
for every robot of a swarm). ``scope="price"`` keeps per task only a short vector whose first
float is the robot's estimate of the task's price, rounds updating it from the neighbours'
vectors and the robot's own utilities net of it, as an auction does (:class:`PriceRound`).
``scope="bids"`` (:class:`BidConsensus`) sends, per task, the highest distinct bids a robot has
heard (the bids are the actor's own log-probabilities), so that after K rounds each robot knows
how many of its K-hop neighbours outbid it for a task against the task's room.
"""

from __future__ import annotations

import torch as th
from torch import nn

from sb3_swarm.common.observation import ObservationView

#: Neighbour features read beside each received message: relative position and velocity.
MOTION = ("rel_x", "rel_y", "rel_vx", "rel_vy")
MESSAGE_SCOPES = ("robot", "task", "price", "bids")
#: Temperature of a robot's demand over its tasks in a price round (utility units).
DEMAND_TEMPERATURE = 0.1


def masked_mean_max(values: th.Tensor, valid: th.Tensor, dim: int) -> th.Tensor:
    """Mean and max of ``values`` over dimension ``dim`` where ``valid`` (``values``'
    leading dimensions up to ``dim``; zeros where none is valid), concatenated on the last
    dimension; permutation-invariant over ``dim``."""
    mask = valid.reshape(*valid.shape, *[1] * (values.dim() - valid.dim()))
    mean = (values * mask.to(values.dtype)).sum(dim) / mask.sum(dim).clamp_min(1).to(values.dtype)
    most = values.masked_fill(~mask, float("-inf")).amax(dim)
    return th.cat([mean, th.where(th.isfinite(most), most, 0.0)], -1)


def check_message_sizes(rounds: int, width: int) -> None:
    """Refuse (``ValueError``, naming the option) rounds that are not an integer >= 0 or a
    message width that is not an integer >= 1."""
    for name, value, least in (("comm_rounds", rounds, 0), ("message_width", width, 1)):
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise ValueError(f"{name}={value!r}: must be an integer >= {least}")


def gather_rows(values: th.Tensor, rows: th.Tensor) -> th.Tensor:
    """(B, R, alpha, ...) ``values[b, rows[b, i, k]]`` of (B, R, ...) values; row -1 reads
    row 0 (mask it)."""
    batch, n, alpha = rows.shape
    rest = values.shape[2:]
    index = rows.clamp_min(0).reshape(batch, n * alpha, *[1] * len(rest)).expand(-1, -1, *rest)
    return values.gather(1, index).view(batch, n, alpha, *rest)


class MessageRound(nn.Module):
    """One round of robot messages: each robot j sends ``m_j = W h_j`` (``width`` floats);
    robot i embeds each valid neighbour's message with that neighbour's relative position and
    velocity (a 2-layer MLP of ``[m_j, motion_ij]``), pools the embeddings by mean and max over
    its neighbours, and updates ``h_i <- h_i + MLP([h_i, pooled])``.

    The embedding's first layer is linear in the message, so its message term is computed
    once per sender and then gathered (the same numbers as per receiver, ``alpha`` times
    cheaper).
    """

    def __init__(self, hidden: int, width: int) -> None:
        super().__init__()
        self.send = nn.Linear(hidden, width)
        self.receive = nn.Linear(width, hidden)
        self.motion = nn.Linear(len(MOTION), hidden, bias=False)
        self.edge = nn.Sequential(nn.Linear(hidden, hidden), nn.ReLU())
        self.update = nn.Sequential(nn.Linear(3 * hidden, hidden), nn.LayerNorm(hidden),
                                    nn.ReLU(), nn.Linear(hidden, hidden))

    def forward(self, h: th.Tensor, rows: th.Tensor, motion: th.Tensor, valid: th.Tensor,
                valid_tasks: th.Tensor) -> th.Tensor:
        """``h`` (B, R, hidden), ``rows`` / ``valid`` (B, R, alpha), ``motion`` (B, R, alpha, 4);
        ``valid_tasks`` is not read."""
        received = gather_rows(self.receive(self.send(h)), rows)
        embedded = self.edge(th.relu(received + self.motion(motion)))
        return h + self.update(th.cat([h, masked_mean_max(embedded, valid, dim=2)], -1))


class TaskMessageRound(nn.Module):
    """One round of per-task messages: each robot j sends, for every task slot t,
    ``m_jt = W h_jt`` (``width`` floats); robot i embeds each valid neighbour's message about
    t together with its own state for t, ``e_ijt = relu(A m_jt + B h_it)`` (so it can count the
    neighbours that want t more than it does), pools them per task by sum / alpha and max,
    and updates ``h_it <- h_it + MLP([h_it, pooled_it, mean and max of h_i over its valid
    tasks])``. A sender's message about a task can say how much it wants it (it knows its own
    distance and reward), so no relative position is read beside it.
    """

    def __init__(self, hidden: int, width: int) -> None:
        super().__init__()
        edge = hidden // 2
        self.send = nn.Linear(hidden, width)
        self.receive = nn.Linear(width, edge)
        self.own = nn.Linear(hidden, edge, bias=False)
        self.update = nn.Sequential(nn.Linear(3 * hidden + 2 * edge, hidden),
                                    nn.LayerNorm(hidden), nn.ReLU(), nn.Linear(hidden, hidden))

    def forward(self, h: th.Tensor, rows: th.Tensor, motion: th.Tensor, valid: th.Tensor,
                valid_tasks: th.Tensor) -> th.Tensor:
        """``h`` (B, R, T, hidden), ``rows`` / ``valid`` (B, R, alpha), ``valid_tasks``
        (B, R, T); ``motion`` is not read."""
        received = gather_rows(self.receive(self.send(h)), rows)  # (B, R, alpha, T, edge)
        embedded = th.relu(received + self.own(h)[:, :, None])
        mask = valid[..., None, None]
        pooled = th.cat([(embedded * mask).sum(2) / rows.shape[-1],
                         embedded.masked_fill(~mask, 0.0).amax(2)], -1)
        summary = masked_mean_max(h, valid_tasks, dim=2)[..., None, :].expand(*h.shape[:-1], -1)
        return h + self.update(th.cat([h, pooled, summary], -1))


class PriceRound(nn.Module):
    """One round of price messages: robot j sends its vector ``s_jt`` (``width`` floats, the
    first its price estimate ``p_jt``) for every task t; robot i updates ``s_it <- s_it +
    MLP(s_it, mean and max of its valid neighbours' s_jt, its net utility u_it - p_it and its
    demand softmax_t((u_it - p_it) / DEMAND_TEMPERATURE) over its valid tasks, context_it)`` with
    ``context_it`` a fixed embedding of its own features for t (computed once per step). The
    update is the same for every task slot, so it transfers across ``M``."""

    def __init__(self, hidden: int, width: int) -> None:
        super().__init__()
        self.state = nn.Linear(3 * width + 2, hidden)
        self.update = nn.Sequential(nn.LayerNorm(hidden), nn.ReLU(), nn.Linear(hidden, width))

    def forward(self, s: th.Tensor, context: th.Tensor, utility: th.Tensor, rows: th.Tensor,
                valid: th.Tensor, valid_tasks: th.Tensor) -> th.Tensor:
        """``s`` (B, R, T, width), ``context`` (B, R, T, hidden), ``utility`` / ``valid_tasks``
        (B, R, T), ``rows`` / ``valid`` (B, R, alpha)."""
        neighbours = masked_mean_max(gather_rows(s, rows), valid, dim=2)  # (B, R, T, 2 width)
        net = (utility - s[..., 0]).masked_fill(~valid_tasks, float("-inf"))
        demand = th.softmax(net / DEMAND_TEMPERATURE, -1).nan_to_num()
        net = th.where(valid_tasks, net, 0.0)
        inputs = th.cat([s, neighbours, net[..., None], demand[..., None]], -1)
        return s + self.update(self.state(inputs) + context)


class MessagePassing(nn.Module):
    """A robot's state after ``rounds`` rounds of learned messages with its observed neighbours.

    ``h0`` is an MLP of the robot's own features: its self block and the mean and max over
    its valid task slots of an embedding of :meth:`ObservationView.per_task` (``scope="task"``:
    per task slot, that slot's embedding beside them); each round (:class:`MessageRound`,
    :class:`TaskMessageRound`) then adds what its valid neighbour slots sent. Decentralized
    execution: robot i's state depends only on its own observation and on the messages its
    ``alpha`` nearest robots (the neighbours it observes) send it in that decision step;
    nothing is pooled over the swarm.
    With ``rounds=0`` it is an encoder of the robot's own observation alone.

    Parameters
    ----------
    view
        The observation layout.
    hidden
        Width of the state and of the embeddings.
    rounds
        Message rounds K per decision step (>= 0).
    message_width
        Floats in each message: a robot sends ``rounds * message_width`` floats per step
        (per-task scopes: ``rounds * n_tasks * message_width``).
    scope
        ``"robot"`` (one state and message per robot), ``"task"`` (one per task slot) or
        ``"price"`` (per task slot a ``message_width`` vector led by a price estimate,
        :class:`PriceRound`; the state is ``h0`` per task beside it).
    tied
        One round's weights for every round (a learned update applied ``rounds`` times, as an
        auction repeats its rule) instead of weights of its own per round.
    """

    def __init__(self, view: ObservationView, hidden: int = 64, rounds: int = 2,
                 message_width: int = 32, scope: str = "robot", tied: bool = False) -> None:
        super().__init__()
        check_message_sizes(rounds, message_width)
        if scope not in MESSAGE_SCOPES:
            raise ValueError(f"message_scope={scope!r}: must be one of {MESSAGE_SCOPES}")
        if not isinstance(tied, bool):
            raise ValueError(f"message_tied={tied!r}: must be True or False")
        self.view, self.hidden, self.message_width, self.scope = view, hidden, message_width, scope
        self.task_embed = nn.Sequential(nn.Linear(view.per_task_input, hidden), nn.ReLU(),
                                        nn.Linear(hidden, hidden), nn.ReLU())
        inputs = view.self_width + 2 * hidden + (0 if scope == "robot" else hidden)
        self.initial = nn.Sequential(nn.Linear(inputs, hidden), nn.LayerNorm(hidden), nn.ReLU(),
                                     nn.Linear(hidden, hidden))
        round_class = {"robot": MessageRound, "task": TaskMessageRound, "price": PriceRound}[scope]
        self.n_rounds, self.tied = rounds, tied
        own_weights = min(rounds, 1) if tied else rounds
        self.rounds = nn.ModuleList([round_class(hidden, message_width) for _ in range(own_weights)])
        #: Floats of a robot's state (per task slot with ``scope`` "task" or "price").
        self.state_width = hidden + (message_width if scope == "price" else 0)
        if scope == "price":
            self.start = nn.Linear(hidden, message_width)
            self.context = nn.Linear(hidden, hidden)

    def floats_sent(self, n_tasks: int) -> int:
        """Floats each robot sends per decision step among ``n_tasks`` tasks."""
        return self.n_rounds * self.message_width * (1 if self.scope == "robot" else n_tasks)

    def initial_state(self, obs: th.Tensor, per_task: th.Tensor) -> th.Tensor:
        """``h0``: (..., R, hidden), or (..., R, T, hidden) with per-task scopes."""
        embedded = self.task_embed(per_task)
        valid_tasks = self.view.valid_tasks(obs)
        own = th.cat([self.view.self_block(obs), masked_mean_max(embedded, valid_tasks, dim=-2)], -1)
        if self.scope != "robot":
            own = th.cat([own[..., None, :].expand(*embedded.shape[:-1], -1), embedded], -1)
        return self.initial(own)

    def forward(self, obs: th.Tensor, per_task: th.Tensor | None = None) -> th.Tensor:
        """Every robot's state (``scope="price"``: ``h0`` and the last round's price vectors,
        (..., R, T, state_width); else :meth:`initial_state`'s shape) from (..., R, obs_dim)
        observations of whole swarms (``per_task``: the view's per-task features of ``obs``)."""
        return self.rounds_of(obs, per_task)[0]

    def rounds_of(self, obs: th.Tensor, per_task: th.Tensor | None = None
                  ) -> tuple[th.Tensor, list[th.Tensor]]:
        """:meth:`forward`'s state and, with ``scope="price"``, the price vectors
        (..., R, T, message_width) before the first round and after each (else an empty list)."""
        if obs.dim() < 2:
            raise ValueError(f"learned messages need the observations of whole swarms, "
                             f"(..., robots, obs_dim); got shape {tuple(obs.shape)}")
        view = self.view
        per_task = view.per_task(obs) if per_task is None else per_task
        h = self.initial_state(obs, per_task)
        shape, n = h.shape, obs.shape[-2]
        h = h.reshape(-1, *shape[obs.dim() - 2:])  # one leading dimension of swarm copies
        vectors = [self.start(h)] if self.scope == "price" else []
        if self.n_rounds:
            rows = view.neighbor_rows(obs).reshape(-1, n, view.alpha)
            valid_tasks = view.valid_tasks(obs).reshape(-1, n, view.max_tasks)
            rounds = [self.rounds[0 if self.tied else k] for k in range(self.n_rounds)]
        if self.n_rounds and self.scope == "price":
            context, utility = self.context(h), view.utilities(obs).reshape(valid_tasks.shape)
            for price_round in rounds:
                vectors.append(price_round(vectors[-1], context, utility, rows, rows >= 0, valid_tasks))
        elif self.n_rounds:
            neigh = view.neighbors(obs).reshape(*rows.shape, -1)
            motion = th.stack([view.neighbor_feature(neigh, name) for name in MOTION], -1)
            for message_round in rounds:
                h = message_round(h, rows, motion, rows >= 0, valid_tasks)
        h = h.reshape(shape)
        vectors = [vector.reshape(*shape[:-1], -1) for vector in vectors]
        return (th.cat([h, vectors[-1]], -1) if vectors else h), vectors


def top_distinct(values: th.Tensor, width: int) -> th.Tensor:
    """The ``width`` largest distinct values along the last dimension (at least ``width``
    long), descending (``-inf`` fills); a bid that reaches a robot by several paths is counted
    once."""
    ordered = values.sort(-1, descending=True).values
    repeated = th.zeros_like(ordered, dtype=th.bool)
    repeated[..., 1:] = ordered[..., 1:] == ordered[..., :-1]
    return ordered.masked_fill(repeated, float("-inf")).topk(width, -1).values


class BidConsensus(nn.Module):
    """``scope="bids"``: K rounds of top-bid lists between neighbours (no weights of its own).

    Every free robot bids on each task its actor's log-probability of it (the actor's first
    scoring, without messages); per task it keeps the ``width`` highest distinct bids heard so
    far (its own to start with) and each round replaces them by the highest distinct ones among
    its own list and those of its ``alpha`` nearest robots (max-consensus of a sorted list:
    permutation-invariant, exact over the K-hop neighbourhood). What a robot reads from its
    list for task t (:meth:`forward`, ``state_width`` floats): tanh of its margin over the bid
    that the task's room lets in last (its own bid minus the ``room``-th highest of the
    others; -1 for a full task), its room minus the robots above it (both / alpha), those
    robots / alpha, tanh of every listed bid minus its own, and a flag that the list was
    heard. The actor scores each task again with them: a learned decision on a hand-written
    consensus of learned bids.
    """

    scope = "bids"

    def __init__(self, view: ObservationView, rounds: int = 3, width: int = 11) -> None:
        super().__init__()
        check_message_sizes(rounds, width)
        self.view, self.n_rounds, self.message_width = view, rounds, width
        self.state_width = width + 4

    def floats_sent(self, n_tasks: int) -> int:
        """Floats each robot sends per decision step among ``n_tasks`` tasks."""
        return self.n_rounds * self.message_width * n_tasks

    def lists(self, obs: th.Tensor, bids: th.Tensor) -> th.Tensor:
        """(..., R, T, width) every robot's list after the rounds, from the bids (..., R, T)
        each robot sends (``-inf``: no bid)."""
        n, width = obs.shape[-2], self.message_width
        shape = bids.shape
        heard = nn.functional.pad(bids[..., None], (0, width - 1), value=float("-inf"))
        if self.n_rounds:
            heard = heard.reshape(-1, n, shape[-1], width)
            rows = self.view.neighbor_rows(obs).reshape(-1, n, self.view.alpha)
            for _ in range(self.n_rounds):
                theirs = gather_rows(heard, rows).masked_fill(~(rows >= 0)[..., None, None], float("-inf"))
                theirs = theirs.transpose(2, 3).reshape(*heard.shape[:3], -1)
                heard = top_distinct(th.cat([heard, theirs], -1), width)
        return heard.reshape(*shape, width)

    def forward(self, obs: th.Tensor, log_probs: th.Tensor) -> th.Tensor:
        """(..., R, T, state_width) what each robot reads from the lists, given every robot's
        log-probabilities (..., R, T) (``-inf`` on padded tasks); robots that are not free
        send no bids."""
        view = self.view
        valid = view.valid_tasks(obs)
        sent = log_probs.masked_fill(~(valid & view.free(obs)[..., None]), float("-inf"))
        heard = self.lists(obs, sent)
        own = th.where(valid, log_probs, 0.0)
        above = (heard > own[..., None]).sum(-1).to(own.dtype)
        room = view.tasks(obs)[..., view.task_feature("room")]
        slots = (room * view.alpha).round().long()
        # the room-th highest bid of the others: the list's entry room - 1 when that many
        # outbid the robot, else entry room (the robot's own bid sits before it); beyond the
        # list, nobody (a room wider than the list is taken as enough)
        index = th.where(above >= slots, slots - 1, slots).clamp(0, self.message_width)
        beyond = nn.functional.pad(heard, (0, 1), value=float("-inf"))
        cut = beyond.gather(-1, index[..., None])[..., 0]
        margin = th.where(slots > 0, th.tanh(own - cut), -1.0)
        features = th.cat([margin[..., None], (room - above / view.alpha)[..., None],
                           (above / view.alpha)[..., None], th.tanh(heard - own[..., None]),
                           th.ones_like(own)[..., None]], -1)
        return th.where(valid[..., None], features, 0.0)
