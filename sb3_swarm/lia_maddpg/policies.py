"""Actor, LIA critic and policy of LIA_MADDPG (paper section 3, docs/design.md §4)."""

from __future__ import annotations

import itertools
from typing import Any, NamedTuple

import torch as th
from gymnasium import spaces
from stable_baselines3.common.type_aliases import Schedule
from torch import nn

from sb3_swarm.common.actor_critic import TargetActorCriticPolicy
from sb3_swarm.common.observation import DEFAULT_BIND_DISTANCE, ObservationView
from sb3_swarm.common.torch_layers import ResidualMLP, SwarmActor
from sb3_swarm.lia import (
    aggregate,
    lia_weights,
    mean_weights,
    nearest_robots,
    pairwise_distances,
    related_set,
)

CRITIC_INPUTS = ("lia", "global_mean", "joint", "none")
COMPETITION_SCALE = 10.0
#: Rows of candidate actions scored at once without gradients (about 2 MB of activations).
SCORE_ROWS = 4096


class Geometry(NamedTuple):
    """What the related sets of one batch of swarm steps need of the positions alone."""

    distances: th.Tensor  # (B, N, N)
    nearest: th.Tensor  # (B, N, lia_alpha) indices, nearest first


class CriticBatch(NamedTuple):
    """What the critic computes once per batch of swarm steps and its stored actions, however
    many actions of robot i it then scores (:meth:`LIACritic.encode`, :meth:`LIACritic.score`).

    The critic's input layer is linear in the concatenation of its inputs, so its output is a
    sum of one term per input: the observation's term is computed once per batch, the action's
    and its task features' once per scored action, and the aggregates' term through the
    aggregated robots' projected values (eq. 14-15 commute with the layer).
    """

    actions: th.Tensor  # (B, N) stored effective actions
    onehot: th.Tensor  # (B, N, T) of them
    base: th.Tensor  # (B, N, H) the observation's term plus the bias
    task_features: th.Tensor | None  # (B, N, T, C) what the critic reads of each task
    projected: th.Tensor | None  # (B, N, H) each robot's aggregated values, projected
    geometry: Geometry | None
    ahead: th.Tensor | None  # (B, N, T) competition on every task


class LIACritic(nn.Module):
    """The shared critic G(o_i, a_i, phi_i(o), phi_i(a)) with a switchable context.

    ``critic_input``: ``"lia"`` (eq. 14-16 over the related set), ``"global_mean"``
    (uniform mean of all other robots), ``"joint"`` (plain MADDPG: an embedding of every
    robot's observation and action, for a fixed ``n_robots``), ``"none"`` (independent).
    It reads (and aggregates) whole observations, as the paper. With both extra inputs off it
    is the paper's G(o_i, a_i, phi_i(o), phi_i(a)),
    one network on ``[o_i, a_i, task features of a_i, phi_i(o), phi_i(a), competition]``,
    evaluated as :class:`CriticBatch` says.

    Parameters
    ----------
    task_features
        Also feed the per-task features of the task ``a_i`` picks (this project's addition).
    competition
        Also feed :meth:`competition` (this project's addition; not with ``"none"``).
        ``None``: only with ``"lia"``, as models saved before the option.
    """

    def __init__(self, view: ObservationView, obs_dim: int, hidden: int, n_hidden: int,
                 normalization: str, critic_input: str, lia_alpha: int, lia_beta: float,
                 min_distance: float, n_robots: int | None,
                 task_features: bool = True, competition: bool | None = None) -> None:
        super().__init__()
        if critic_input not in CRITIC_INPUTS:
            raise ValueError(f"critic_input={critic_input!r}: must be one of {CRITIC_INPUTS}")
        if critic_input == "joint" and not n_robots:
            raise ValueError("critic_input='joint' needs a fixed n_robots")
        competition = critic_input == "lia" if competition is None else bool(competition)
        if competition and critic_input == "none":
            raise ValueError("critic_competition counts other robots' actions: it needs "
                             "critic_input 'lia', 'global_mean' or 'joint', not 'none'")
        self.view, self.critic_input = view, critic_input
        self.lia_alpha, self.lia_beta, self.min_distance = lia_alpha, lia_beta, min_distance
        self.n_robots = n_robots
        self.task_features, self.use_competition = bool(task_features), competition
        t = view.max_tasks
        if critic_input in ("lia", "global_mean"):
            context_dim = obs_dim + t
        elif critic_input == "joint":
            context_dim = hidden
            self.joint_embed = nn.Linear(n_robots * (obs_dim + t), hidden)
        else:
            context_dim = 0
        chosen_dim = view.per_task_input - view.self_width if self.task_features else 0
        # the input layer's column blocks, in the order of the concatenated input
        widths = {"obs": obs_dim, "action": t, "chosen": chosen_dim, "context": context_dim,
                  "competition": int(competition)}
        starts = [0, *itertools.accumulate(widths.values())]
        self.columns = {name: slice(a, b) for name, a, b in zip(widths, starts, starts[1:])}
        self.q_net = ResidualMLP(starts[-1], 1, hidden, n_hidden, normalization)

    def _weight(self, name: str) -> th.Tensor:
        """(H, width) the input layer's columns of one input."""
        return self.q_net.inp.weight[:, self.columns[name]]

    def geometry(self, obs: th.Tensor) -> Geometry | None:
        """Distances and nearest robots of a batch of swarm steps (B, N, obs_dim), computed once
        per batch: every action the batch is scored with reuses them."""
        if self.critic_input != "lia":
            return None
        distances = pairwise_distances(self.view.positions(obs))
        return Geometry(distances, nearest_robots(distances, self.lia_alpha))

    def encode(self, obs: th.Tensor, actions: th.Tensor, geometry: Geometry | None = None,
               per_task: th.Tensor | None = None) -> CriticBatch:
        """The action-independent part of the critic on (B, N, obs_dim) observations whose
        robots act on ``actions`` (B, N) (``geometry``: :meth:`geometry` of ``obs``, computed
        here if not given; ``per_task``: the view's per-task features of ``obs``, likewise)."""
        t, hidden = self.view.max_tasks, self.q_net.inp.out_features
        onehot = nn.functional.one_hot(actions, t).to(obs.dtype)
        task_features = None
        if self.task_features:
            per_task = self.view.per_task(obs) if per_task is None else per_task
            task_features = self.view.task_part(per_task)
        projected = None
        if self.critic_input in ("lia", "global_mean"):
            # the observation's term and the aggregated values' observation part in one product
            context = self._weight("context")
            width = obs.shape[-1]
            both = obs @ th.cat([self._weight("obs"), context[:, :width]]).T
            base, projected = both[..., :hidden], both[..., hidden:]
            projected = projected + nn.functional.embedding(actions, context[:, width:].T)
            if self.critic_input == "lia" and geometry is None:
                geometry = self.geometry(obs)
        else:
            base = obs @ self._weight("obs").T
        base = base + self.q_net.inp.bias
        if self.critic_input == "joint":
            batch, n = actions.shape
            if n != self.n_robots:
                raise ValueError(f"joint critic built for {self.n_robots} robots, got {n}")
            joint = th.cat([obs, onehot], dim=-1).reshape(batch, -1)
            base = base + (self.joint_embed(joint) @ self._weight("context").T)[:, None, :]
        ahead = self.competition(obs, actions) if self.use_competition else None
        return CriticBatch(actions, onehot, base, task_features, projected, geometry, ahead)

    def score(self, batch: CriticBatch, rows: th.Tensor, rows_onehot: th.Tensor | None = None,
              where: th.Tensor | None = None) -> th.Tensor:
        """(B, N, K) Q of robot i taking each of its K candidate actions ``rows`` (B, N, K), the
        others keeping their stored actions (discrete MADDPG): the related set, the joint
        embedding and the competition follow robot i's candidate.

        Parameters
        ----------
        rows_onehot
            (B, N, K, T) a differentiable (straight-through) one-hot of ``rows`` for the actor
            update; the Q is then differentiable in it.
        where
            (B, N) bool: score only these robots; the result is then (F, K) in their order.
        """
        context = self._context_term(batch, rows, rows_onehot)
        base, task_features, ahead = batch.base, batch.task_features, batch.ahead
        if where is not None:
            rows, base = rows[where], base[where]
            context = None if context is None else context[where]
            rows_onehot = None if rows_onehot is None else rows_onehot[where]
            task_features = None if task_features is None else task_features[where]
            ahead = None if ahead is None else ahead[where]
        # the terms of robot i's own candidate (its one-hot, its task's features, its
        # competition) in one product with their columns of the input layer
        own = [nn.functional.one_hot(rows, self.view.max_tasks).to(base.dtype)
               if rows_onehot is None else rows_onehot]
        columns = [self._weight("action")]
        if task_features is not None:
            if rows_onehot is None:
                index = rows[..., None].expand(*rows.shape, task_features.shape[-1])
                own.append(task_features.gather(-2, index))
            else:
                own.append(rows_onehot @ task_features)
            columns.append(self._weight("chosen"))
        if ahead is not None:
            own.append(ahead.gather(-1, rows)[..., None])
            columns.append(self._weight("competition"))
        fixed = base[..., None, :] if context is None else context + base[..., None, :]
        fixed = fixed.expand(*rows.shape, -1).reshape(-1, fixed.shape[-1])
        own_input = th.cat(own, -1)
        pre = th.addmm(fixed, own_input.reshape(-1, own_input.shape[-1]), th.cat(columns, 1).T)
        pre = pre.view(*rows.shape, pre.shape[-1])
        batch_statistics = self.training and isinstance(self.q_net.norms[0], nn.BatchNorm1d)
        if th.is_grad_enabled() or batch_statistics:
            return self.q_net.after_input_layer(pre)[..., 0]
        # without gradients (and without batch statistics), in slices that stay in the CPU's cache
        flat = pre.reshape(-1, pre.shape[-1])
        q = th.cat([self.q_net.after_input_layer(part) for part in flat.split(SCORE_ROWS)])
        return q.view(rows.shape)

    def _context_term(self, batch: CriticBatch, rows: th.Tensor,
                      rows_onehot: th.Tensor | None) -> th.Tensor | None:
        """(B, N, K, H) the input layer's term of the context (eq. 14-16, the mean of the others,
        or the joint embedding's change) for each candidate; ``None`` without context."""
        if self.critic_input == "lia":
            distances = batch.geometry.distances
            mask = related_set(distances, batch.actions, self.lia_alpha, rows, batch.geometry.nearest)
            weights = lia_weights(distances[:, :, None, :], mask, self.lia_beta, self.min_distance)
            return aggregate(weights.flatten(1, 2), batch.projected).unflatten(1, rows.shape[1:])
        if self.critic_input == "global_mean":
            batch_size, n = batch.projected.shape[:2]
            weights = mean_weights(batch_size, n, batch.projected.device)
            return aggregate(weights, batch.projected)[:, :, None, :].expand(*rows.shape, -1)
        if self.critic_input == "joint":
            t = self.view.max_tasks
            onehot = nn.functional.one_hot(rows, t).to(batch.onehot.dtype) if rows_onehot is None \
                else rows_onehot
            width = self.columns["obs"].stop
            embed = self.joint_embed.weight.view(-1, self.n_robots, width + t)
            per_robot = th.einsum("he,ent->nth", self._weight("context"), embed[:, :, width:])
            return th.einsum("bnkt,nth->bnkh", onehot - batch.onehot[:, :, None, :], per_robot)
        return None

    def competition(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """(B, N, T): for robot i and each task j, the free robots acting on j that are closer
        to it than i (they bind first and use its capacity), over ``COMPETITION_SCALE``."""
        task_distance = self.view.task_distances(obs).transpose(1, 2)  # (B, T, N)
        rivals = (actions[:, None, :] == th.arange(self.view.max_tasks, device=obs.device)[:, None]) \
            & self.view.free(obs)[:, None, :]  # [b, j, k]: free robot k acts on task j
        ranked = task_distance.masked_fill(~rivals, float("inf")).sort(-1).values.contiguous()
        ahead = th.searchsorted(ranked, task_distance.contiguous())  # rivals strictly closer
        return ahead.transpose(1, 2).to(obs.dtype) / COMPETITION_SCALE

    def forward(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """(B, N) Q of every robot on its own action ``actions`` (B, N)."""
        return self.score(self.encode(obs, actions), actions[..., None])[..., 0]


class LIAPolicy(TargetActorCriticPolicy):
    """Actor, critic and their targets for LIA_MADDPG.

    Parameters
    ----------
    observation_space, action_space
        Per-robot spaces (swarm observations of any layout version, ``Box(-1, 1, (max_tasks,))`` scores).
    lr_schedule
        Critic learning-rate schedule.
    max_tasks, obs_alpha
        Observation fields of the swarm (set by the algorithm from the env).
    actor_learning_rate
        Actor learning rate (the paper: 2e-3).
    net_arch
        SB3's ``net_arch``: a list ``[width] * depth`` sets what ``hidden`` and ``n_hidden``
        set; ``dict(pi=[...], qf=[...])`` the actor's and the critic's sizes apart
        (:mod:`sb3_swarm.common.net_arch`). Give it or the keywords below.
    hidden, n_hidden
        Width and depth of the critic, and depth of the actor (the paper: 2 x 128; ``None``:
        128 and 2).
    actor_hidden
        Width of the actor; ``None``: 64 for the ``per_task`` and ``set`` actors (they run once
        per task slot, so they cost ``max_tasks`` times a flat one), ``hidden`` for ``mlp``.
    actor_n_hidden
        Depth of the actor; ``None``: ``n_hidden``.
    normalization
        ``"layer"`` or ``"batch"``.
    actor_arch
        ``"per_task"``, ``"set"`` (per task, plus a set encoder of the neighbours relative to
        the task), ``"mlp"`` (the paper's flat actor) or ``"comm"`` (``"set"``, plus the
        robot's state after rounds of learned messages with its observed neighbours; it
        acts on whole swarms); see ``SwarmActor``.
    comm_rounds, message_width, message_scope, message_tied
        Message rounds per decision step, floats per message, ``"robot"`` (one message
        per robot), ``"task"`` (one per task slot), ``"price"`` (per task slot a short vector
        led by a price estimate) or ``"bids"`` (per task slot the highest bids heard, the bids
        being the actor's log-probabilities), and one round's weights for every round, of the
        ``"comm"`` actor.
    critic_input, lia_alpha, lia_beta, min_distance
        Critic context and the LIA parameters (eq. 16).
    critic_task_features, critic_competition
        The critic's extra inputs (:class:`LIACritic` ``task_features`` and ``competition``);
        both off: the paper's critic.
    n_robots
        Swarm size, needed only by the ``joint`` critic.
    """

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Box,
                 lr_schedule: Schedule, max_tasks: int, obs_alpha: int,
                 actor_learning_rate: float = 2e-3, hidden: int | None = None,
                 n_hidden: int | None = None,
                 actor_hidden: int | None = None, normalization: str = "layer", actor_arch: str = "per_task",
                 critic_input: str = "lia", lia_alpha: int = 10,
                 lia_beta: float = -1.0, min_distance: float = 1e-3, n_robots: int | None = None,
                 optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
                 optimizer_kwargs: dict[str, Any] | None = None,
                 critic_task_features: bool = True,
                 critic_competition: bool | None = None,
                 bind_distance: float = DEFAULT_BIND_DISTANCE, actor_n_hidden: int | None = None,
                 net_arch: list[int] | dict[str, list[int]] | None = None,
                 comm_rounds: int = 2, message_width: int = 32,
                 message_scope: str = "robot", message_tied: bool = False) -> None:
        super().__init__(observation_space, action_space, max_tasks, obs_alpha, actor_learning_rate,
                         hidden, n_hidden, actor_hidden, normalization, lia_alpha, lia_beta,
                         min_distance, optimizer_class, optimizer_kwargs, squash_output=True,
                         bind_distance=bind_distance, actor_n_hidden=actor_n_hidden,
                         net_arch=net_arch)
        self.actor_arch, self.critic_input = actor_arch, critic_input
        self.comm_rounds, self.message_width = comm_rounds, message_width
        self.message_scope, self.message_tied = message_scope, message_tied
        self.critic_task_features, self.critic_competition = critic_task_features, critic_competition
        self.n_robots = n_robots if critic_input == "joint" else None
        self._build(lr_schedule)

    def _make_actor(self, obs_dim: int) -> SwarmActor:
        width = self.actor_hidden or (64 if self.actor_arch != "mlp" else self.hidden)
        return SwarmActor(self.view, obs_dim, width, self.actor_depth, self.normalization,
                          self.actor_arch, self.comm_rounds, self.message_width,
                          self.message_scope, self.message_tied)

    def _make_critic(self, obs_dim: int) -> LIACritic:
        return LIACritic(self.view, obs_dim, self.hidden, self.n_hidden, self.normalization,
                         self.critic_input, self.lia_alpha, self.lia_beta, self.min_distance,
                         self.n_robots, self.critic_task_features,
                         self.critic_competition)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        if self.actor_arch == "comm":
            data.update(comm_rounds=self.comm_rounds, message_width=self.message_width,
                        message_scope=self.message_scope, message_tied=self.message_tied)
        data.update(actor_arch=self.actor_arch, critic_input=self.critic_input,
                    n_robots=self.n_robots,
                    critic_task_features=self.critic_task_features,
                    critic_competition=self.critic_competition)
        return data

    def _predict(self, observation: th.Tensor, deterministic: bool = False) -> th.Tensor:
        return self.actor(observation)


MlpPolicy = LIAPolicy
