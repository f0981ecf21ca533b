"""Torch building blocks of the swarm policies: residual MLPs and the shared actor."""

from __future__ import annotations

import torch as th
from torch import nn

from sb3_swarm.common.messages import BidConsensus, MessagePassing
from sb3_swarm.common.observation import NEIGHBOR_TASK_FEATURES, ObservationView

ACTOR_ARCHS = ("per_task", "set", "mlp", "comm")
#: Logit of a padded task slot where a finite value is needed (categorical distributions).
MASKED_LOGIT = -1e8


class ResidualMLP(nn.Module):
    """``in -> hidden`` then residual blocks ``x + act(norm(W x))``, then ``hidden -> out``.

    Parameters
    ----------
    normalization
        ``"layer"`` (LayerNorm, default: joint batches are strongly correlated) or
        ``"batch"`` (the paper's BatchNorm).
    """

    def __init__(self, in_dim: int, out_dim: int, hidden: int = 128, n_hidden: int = 2,
                 normalization: str = "layer") -> None:
        super().__init__()
        if normalization not in ("layer", "batch"):
            raise ValueError(f"normalization={normalization!r}: must be 'layer' or 'batch'")
        norm = (lambda: nn.LayerNorm(hidden)) if normalization == "layer" else \
            (lambda: nn.BatchNorm1d(hidden))
        self.inp = nn.Linear(in_dim, hidden)
        self.norms = nn.ModuleList([norm() for _ in range(n_hidden)])
        self.layers = nn.ModuleList([nn.Linear(hidden, hidden) for _ in range(n_hidden - 1)])
        self.out = nn.Linear(hidden, out_dim)

    def _norm(self, index: int, x: th.Tensor) -> th.Tensor:
        norm = self.norms[index]
        if isinstance(norm, nn.BatchNorm1d):
            return norm(x.reshape(-1, x.shape[-1])).reshape(x.shape)
        return norm(x)

    def forward(self, x: th.Tensor) -> th.Tensor:
        return self.after_input_layer(self.inp(x))

    def after_input_layer(self, pre_activation: th.Tensor) -> th.Tensor:
        """The network from the input layer's output on (a critic that sums the input layer's
        terms itself, computing the action-independent ones once, starts here)."""
        h = th.relu(self._norm(0, pre_activation))
        for index, layer in enumerate(self.layers, start=1):
            h = h + th.relu(self._norm(index, layer(h)))
        return self.out(h)


class SwarmActor(nn.Module):
    """The shared actor mu(o_i): one score per task slot, argmax over valid tasks is the choice.

    ``arch="per_task"`` scores every task with one shared network on that task's features
    (the same weights for every slot, so it transfers across ``M``); ``arch="set"`` adds to
    them a :class:`NeighborSetEncoder` summary of the neighbours relative to the task (so it
    can count who is closer and heading there against the task's room); ``arch="mlp"`` is
    the paper's flat network on the whole observation; ``arch="comm"`` scores every task on
    what ``set`` reads and the robot's state after ``comm_rounds`` rounds of learned messages
    of ``message_width`` floats with its observed neighbours (:class:`MessagePassing`; its
    state for that task with ``message_scope`` ``"task"`` or ``"price"``; one round's
    weights for all of them with ``message_tied``); with ``message_scope="bids"`` it scores
    twice: once on what ``set`` reads, and again beside what the robot heard of its
    neighbours' log-probabilities of the first scoring (:class:`BidConsensus`, the same network
    both times, the heard features zero the first time). A ``comm`` actor needs whole swarms
    (``needs_whole_swarm``): the observations of every robot of each swarm copy, (R, obs_dim)
    or (B, R, obs_dim); ``comm_rounds=0`` makes it a message-free ``set`` actor with an
    encoder of the robot's own observation beside it.
    """

    def __init__(self, view: ObservationView, obs_dim: int, hidden: int, n_hidden: int,
                 normalization: str, arch: str, comm_rounds: int = 2,
                 message_width: int = 32, message_scope: str = "robot",
                 message_tied: bool = False) -> None:
        super().__init__()
        if arch not in ACTOR_ARCHS:
            raise ValueError(f"actor_arch={arch!r}: must be one of {ACTOR_ARCHS}")
        self.view, self.arch = view, arch
        self.needs_whole_swarm = arch == "comm"
        in_dim, out_dim = (view.per_task_input, 1) if arch != "mlp" else (obs_dim, view.max_tasks)
        if arch in ("set", "comm"):
            self.neighbors = NeighborSetEncoder(view)
            in_dim += 2 * self.neighbors.width
        if arch == "comm":
            # a per-task state runs max_tasks times per robot: half the width
            width = hidden if message_scope == "robot" else hidden // 2
            if message_scope == "bids":
                if message_tied is not False:
                    raise ValueError(f"message_tied={message_tied!r}: message_scope='bids' has "
                                     "no learned rounds to tie")
                self.messages = BidConsensus(view, comm_rounds, message_width)
            else:
                self.messages = MessagePassing(view, width, comm_rounds, message_width,
                                               message_scope, message_tied)
            in_dim += self.messages.state_width
        self.net = ResidualMLP(in_dim, out_dim, hidden, n_hidden, normalization)

    def logits(self, obs: th.Tensor, per_task: th.Tensor | None = None,
               where: th.Tensor | None = None, state: th.Tensor | None = None) -> th.Tensor:
        """(..., max_tasks) logits, ``-inf`` on padded task slots; ``per_task``: the view's
        :meth:`~ObservationView.per_task` of ``obs`` where the caller has it already;
        ``where`` (a bool mask of ``obs``' leading dimensions): only those robots' logits,
        (F, max_tasks) (a ``comm`` actor still exchanges messages between all robots);
        ``state``: a ``comm`` actor's ``messages(obs, per_task)`` where the caller has it."""
        if self.arch == "mlp":
            obs = obs if where is None else obs[where]
            return self.net(obs).masked_fill(~self.view.valid_tasks(obs), float("-inf"))
        per_task = self.view.per_task(obs) if per_task is None else per_task
        if self.arch == "comm" and self.messages.scope == "bids":
            return self.scorings(obs, per_task, where)[-1]
        if self.arch == "comm" and state is None:
            state = self.messages(obs, per_task)
        if where is not None:
            obs, per_task = obs[where], per_task[where]
            state = None if state is None else state[where]
        if self.arch == "comm":
            if self.messages.scope == "robot":
                state = state[..., None, :].expand(*per_task.shape[:-1], -1)
            per_task = th.cat([per_task, self.neighbors(obs), state], -1)
        elif self.arch == "set":
            per_task = th.cat([per_task, self.neighbors(obs)], -1)
        raw = self.net(per_task)[..., 0]
        return raw.masked_fill(~self.view.valid_tasks(obs), float("-inf"))

    def scorings(self, obs: th.Tensor, per_task: th.Tensor | None = None,
                 where: th.Tensor | None = None, state: th.Tensor | None = None) -> list[th.Tensor]:
        """Every scoring the actor makes of the tasks, the last one its :meth:`logits` (the
        arguments are theirs): with ``message_scope="bids"`` the first scoring (the bids) and
        the second (:meth:`bid_scorings`), else the logits alone."""
        if self.arch != "comm" or self.messages.scope != "bids":
            return [self.logits(obs, per_task, where, state)]
        per_task = self.view.per_task(obs) if per_task is None else per_task
        return [scoring if where is None else scoring[where]
                for scoring in self.bid_scorings(obs, per_task)]

    def bid_scorings(self, obs: th.Tensor, per_task: th.Tensor) -> list[th.Tensor]:
        """``message_scope="bids"``: the logits (..., R, max_tasks) of the first scoring (the
        bids) and of the second (the choice), ``-inf`` on padded task slots."""
        valid = self.view.valid_tasks(obs)
        reads = th.cat([per_task, self.neighbors(obs)], -1)
        unheard = reads.new_zeros(*reads.shape[:-1], self.messages.state_width)
        first = self.net(th.cat([reads, unheard], -1))[..., 0].masked_fill(~valid, float("-inf"))
        heard = self.messages(obs, th.log_softmax(first, -1))
        second = self.net(th.cat([reads, heard], -1))[..., 0].masked_fill(~valid, float("-inf"))
        return [first, second]

    def forward(self, obs: th.Tensor) -> th.Tensor:
        """Scores in [-1, 1] (tanh of the logits; padded slots -1)."""
        return th.tanh(self.logits(obs))


class NeighborSetEncoder(nn.Module):
    """Permutation-invariant summary, per task, of the neighbours relative to that task.

    Each (task, neighbour) pair of :meth:`ObservationView.neighbor_task` goes through one
    shared layer; the valid pairs are pooled by sum (scaled by 1 / alpha: a count of
    competitors) and by max. Output: (..., max_tasks, 2 * width).
    """

    def __init__(self, view: ObservationView, width: int = 32) -> None:
        super().__init__()
        self.view, self.width = view, width
        self.embed = nn.Sequential(nn.Linear(NEIGHBOR_TASK_FEATURES, width), nn.ReLU(),
                                   nn.Linear(width, width), nn.ReLU())

    def forward(self, obs: th.Tensor) -> th.Tensor:
        features, valid = self.view.neighbor_task(obs)
        embedded = self.embed(features) * valid[..., None].to(features.dtype)
        pooled_sum = embedded.sum(-2) / max(self.view.alpha, 1)
        return th.cat([pooled_sum, embedded.amax(-2)], dim=-1)
