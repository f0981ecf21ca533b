"""Actor, attention critic and policy of MAAC and LIA_MAAC (Iqbal & Sha 2019).

The critic of robot i encodes every robot's (o_k, a_k) and robot i's own o_i, lets robot i
attend over the others' encodings (``attention_heads`` heads, shared by every robot) and
scores every task choice of i from its own encoding and what it attended to: Q(o, a_-i, a)
for every a at once, which gives MAAC's counterfactual baseline b = sum_a pi(a|o_i) Q(a).

``attention="dense"`` (MAAC) attends to the N - 1 other robots of the swarm copy: O(N^2).
``attention="lia"`` (LIA_MAAC) attends only to the related set G_i (paper eq. 16: the alpha
nearest robots plus those acting on i's task) with the eq. 16 weights as an additive
log-prior on the attention logits. For large swarms the alpha nearest are gathered by index,
(B, N, alpha, d), and the robots on one task attend to each other in one dense block per task,
so the d-wide work grows with N x |G_i| (alpha N plus sum_j n_j^2 for n_j robots on task j),
not N^2; finding the nearest reads the (B, N, N) distances, a few flops per pair, as
LIA_MADDPG does. Below about 640 robots the masked dense form moves fewer numbers on a CPU
and is used instead (same result).
"""

from __future__ import annotations

import math
from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.type_aliases import Schedule
from torch import nn

from sb3_swarm.common.actor_critic import TargetActorCriticPolicy
from sb3_swarm.common.observation import DEFAULT_BIND_DISTANCE, ObservationView
from sb3_swarm.common.torch_layers import MASKED_LOGIT, ResidualMLP, SwarmActor
from sb3_swarm.lia import nearest_robots, pairwise_distances, related_set

ATTENTIONS = ("dense", "lia")
#: Width of the per-task actor where neither ``actor_hidden`` nor ``net_arch["pi"]`` sets it.
DEFAULT_ACTOR_HIDDEN = 64
#: Attention logit of a robot outside the set attended to (finite: no NaN in empty rows).
OUTSIDE = -1e9
#: Rows of the no-gradient Q head per slice (its activations stay in the CPU's cache).
SCORE_ROWS = 1024


def gather_robots(values: th.Tensor, index: th.Tensor) -> th.Tensor:
    """(B, N, K, F) rows of (B, N, F) ``values`` picked by (B, N, K) robot indices."""
    batch, n, k = index.shape
    flat = index.reshape(batch, n * k, 1).expand(-1, -1, values.shape[-1])
    return values.gather(1, flat).view(batch, n, k, -1)


def task_slots(actions: th.Tensor, n_tasks: int) -> tuple[th.Tensor, int]:
    """Each robot's slot ``task * size + rank`` (rank among the robots on its task, by index),
    and ``size``, the most robots on one task in the batch."""
    onehot = nn.functional.one_hot(actions, n_tasks)
    size = int(onehot.sum(1).max())
    rank = onehot.cumsum(1).gather(-1, actions[..., None])[..., 0] - 1
    return actions * size + rank, size


def to_slots(x: th.Tensor, slot: th.Tensor, n_tasks: int, size: int) -> th.Tensor:
    """(B, N, ...) per robot -> (B, T, size, ...) grouped by task (:func:`task_slots`); empty
    slots are zero."""
    batch, n = slot.shape
    flat = x.reshape(batch, n, -1)
    blocks = flat.new_zeros(batch, n_tasks * size, flat.shape[-1])
    blocks = blocks.scatter(1, slot[..., None].expand_as(flat), flat)
    return blocks.view(batch, n_tasks, size, *x.shape[2:])


def from_slots(blocks: th.Tensor, slot: th.Tensor) -> th.Tensor:
    """(B, T, size, ...) -> (B, N, ...): what each robot's own slot holds."""
    flat = blocks.reshape(blocks.shape[0], -1, math.prod(blocks.shape[3:]))
    picked = flat.gather(1, slot[..., None].expand(-1, -1, flat.shape[-1]))
    return picked.view(*slot.shape, *blocks.shape[3:])


def log_softmax_of(logits: th.Tensor) -> th.Tensor:
    """(..., max_tasks) log-probabilities of actor ``logits`` (``-inf`` on padded slots, which
    get about -1e8: probability 0)."""
    return th.log_softmax(logits.clamp_min(MASKED_LOGIT), -1)


class AttentionCritic(nn.Module):
    """The shared attention critic: (B, N, max_tasks) Q-values of every choice of robot i.

    Parameters
    ----------
    view
        Observation layout.
    obs_dim
        Per-robot observation size.
    hidden, n_hidden, normalization
        Width and depth of the Q head (the paper: 2 x 128) and its normalisation layer.
    attention
        ``"dense"`` (MAAC) or ``"lia"`` (the related set G_i).
    heads
        Attention heads; ``hidden`` must be a multiple of it.
    lia_alpha, lia_beta, min_distance
        Related set and eq. 16 prior (``"lia"`` only).
    """

    def __init__(self, view: ObservationView, obs_dim: int, hidden: int, n_hidden: int,
                 normalization: str, attention: str, heads: int, lia_alpha: int,
                 lia_beta: float, min_distance: float) -> None:
        super().__init__()
        if attention not in ATTENTIONS:
            raise ValueError(f"attention={attention!r}: must be one of {ATTENTIONS}")
        if heads < 1 or hidden % heads:
            raise ValueError(f"attention_heads={heads!r}: must divide hidden={hidden}")
        self.view, self.attention, self.heads = view, attention, heads
        self.normalization = normalization
        self.lia_alpha, self.lia_beta, self.min_distance = lia_alpha, lia_beta, min_distance
        t, task_input = view.max_tasks, view.per_task_input - view.self_width  # without self block
        self.state_encoder = nn.Sequential(nn.Linear(obs_dim, hidden), nn.LeakyReLU())
        self.action_encoder = nn.Sequential(nn.Linear(obs_dim + t + task_input, hidden), nn.LeakyReLU())
        self.query = nn.Linear(hidden, hidden, bias=False)
        self.key = nn.Linear(hidden, hidden, bias=False)
        self.value = nn.Sequential(nn.Linear(hidden, hidden), nn.LeakyReLU())
        self.mix = nn.Sequential(nn.Linear(2 * hidden, hidden), nn.LeakyReLU())
        self.q_head = ResidualMLP(hidden + task_input, 1, hidden, n_hidden, normalization)

    def _split(self, x: th.Tensor) -> th.Tensor:
        return x.unflatten(-1, (self.heads, -1))

    def _dense(self, query: th.Tensor, key: th.Tensor, value: th.Tensor,
               prior: th.Tensor | None = None, inside: th.Tensor | None = None) -> th.Tensor:
        """Attention of every robot over the others; optionally only over ``inside`` (B, N, N),
        with the log-weights ``prior`` (B, N, N) added to the logits."""
        n = query.shape[1]
        logits = th.einsum("bihd,bjhd->bhij", query, key) / math.sqrt(query.shape[-1])
        outside = th.eye(n, dtype=th.bool, device=query.device)
        if inside is not None:
            outside = outside | ~inside[:, None]
            logits = logits + prior[:, None]
        weights = th.softmax(logits.masked_fill(outside, OUTSIDE), -1).masked_fill(outside, 0.0)
        return th.einsum("bhij,bjhd->bihd", weights, value)

    def _prior(self, distances: th.Tensor) -> th.Tensor:
        """Log of eq. 16's ``d_ik^beta`` (its normaliser over G_i cancels in the softmax)."""
        return self.lia_beta * distances.clamp_min(self.min_distance).log()

    def _related(self, obs: th.Tensor, actions: th.Tensor, query: th.Tensor, key: th.Tensor,
                 value: th.Tensor) -> th.Tensor:
        """Attention over G_i with the eq. 16 log-prior, computed whichever way moves fewer
        numbers: :meth:`_related_masked` (N^2 x heads logits) while N is below the
        2 x alpha x d values a robot costs :meth:`_related_gathered` per head (about 640
        robots at the defaults), else :meth:`_related_gathered`."""
        if query.shape[1] < 2 * self.lia_alpha * query.shape[-1]:
            return self._related_masked(obs, actions, query, key, value)
        return self._related_gathered(obs, actions, query, key, value)

    def _related_masked(self, obs: th.Tensor, actions: th.Tensor, query: th.Tensor,
                        key: th.Tensor, value: th.Tensor) -> th.Tensor:
        """Attention over G_i as dense attention masked to the related set, O(N^2)."""
        distances = pairwise_distances(self.view.positions(obs))
        inside = related_set(distances, actions, self.lia_alpha)
        return self._dense(query, key, value, self._prior(distances), inside)

    def _related_gathered(self, obs: th.Tensor, actions: th.Tensor, query: th.Tensor,
                          key: th.Tensor, value: th.Tensor) -> th.Tensor:
        """Attention over G_i in its two parts, one softmax: the alpha nearest robots gathered
        by index, (B, N, alpha, H, d), and the robots acting on i's task as one dense block
        per task, (B, T, n, n) with n the most robots on one task (those of the nearest that
        share i's task are counted there). Its d-wide work grows with N x |G_i|."""
        batch, _, heads, dim = query.shape
        scale = 1.0 / math.sqrt(dim)
        positions = self.view.positions(obs)
        distances = pairwise_distances(positions)
        near = nearest_robots(distances, self.lia_alpha)  # (B, N, k)
        near_inside = gather_robots(actions[..., None], near)[..., 0] != actions[..., None]
        near_keys, near_values = gather_robots(th.cat([key, value], -1).flatten(-2), near) \
            .unflatten(-1, (heads, -1)).chunk(2, -1)  # (B, N, k, H, d)
        near_logits = (query[:, :, None] * near_keys).sum(-1) * scale \
            + self._prior(distances.gather(-1, near))[..., None]  # (B, N, k, H)

        slot, size = task_slots(actions, self.view.max_tasks)
        blocks = lambda x: to_slots(x, slot, self.view.max_tasks, size)  # (B, T, n, ...)
        heads_first = lambda x: blocks(x).transpose(2, 3)  # (B, T, H, n, d)
        block_logits = heads_first(query) @ heads_first(key).transpose(-1, -2) * scale
        block_distances = pairwise_distances(blocks(positions).flatten(0, 1)).unflatten(0, (batch, -1))
        block_logits = block_logits.transpose(2, 3) + self._prior(block_distances)[:, :, :, None]
        occupied = blocks(th.ones_like(actions, dtype=query.dtype)) > 0
        eye = th.eye(size, dtype=th.bool, device=query.device)
        same_inside = from_slots(occupied[:, :, None, :] & ~eye, slot)  # (B, N, n)
        same_logits = from_slots(block_logits, slot)  # (B, N, H, n)

        inside = th.cat([near_inside, same_inside], 2)[:, :, None]
        logits = th.cat([near_logits.transpose(2, 3), same_logits], 3).masked_fill(~inside, OUTSIDE)
        weights = th.softmax(logits, 3).masked_fill(~inside, 0.0)  # (B, N, H, k + n)
        near_weights, same_weights = weights.split([near.shape[-1], size], 3)
        attended = (near_weights.transpose(2, 3)[..., None] * near_values).sum(2)
        same = blocks(same_weights).transpose(2, 3) @ heads_first(value)  # (B, T, H, n, d)
        return attended + from_slots(same.transpose(2, 3), slot)

    def encode(self, obs: th.Tensor, actions: th.Tensor, tasks: th.Tensor) -> tuple[th.Tensor, ...]:
        """State encodings (B, N, hidden) and the attention's queries, keys and values
        (B, N, H, d), from observations, effective actions and per-task features."""
        onehot = nn.functional.one_hot(actions, self.view.max_tasks).to(obs.dtype)
        chosen = tasks.gather(-2, actions[..., None, None].expand(-1, -1, 1, tasks.shape[-1]))[..., 0, :]
        state = self.state_encoder(obs)
        encoded = self.action_encoder(th.cat([obs, onehot, chosen], -1))
        return (state, self._split(self.query(state)), self._split(self.key(encoded)),
                self._split(self.value(encoded)))

    def context(self, obs: th.Tensor, actions: th.Tensor,
                per_task: th.Tensor | None = None) -> tuple[th.Tensor, th.Tensor]:
        """What the Q head of every robot reads besides the task: (B, N, hidden) mix of its
        state encoding and what it attended to, and the (B, N, max_tasks, per_task_input - 6)
        task features.

        Parameters
        ----------
        obs
            (B, N, obs_dim) observations of whole swarm steps.
        actions
            (B, N) effective task index of every robot (bound robots: their target). With
            ``"lia"``, robot i's own entry picks the same-task part of G_i; the Q of its other
            choices keeps that set, as MAAC keeps what robot i attended to.
        per_task
            The view's :meth:`~ObservationView.per_task` of ``obs`` where the caller has it.
        """
        per_task = self.view.per_task(obs) if per_task is None else per_task
        tasks = self.view.task_part(per_task)
        state, query, key, value = self.encode(obs, actions, tasks)
        if self.attention == "dense":
            attended = self._dense(query, key, value)
        else:
            attended = self._related(obs, actions, query, key, value)
        return self.mix(th.cat([state, attended.flatten(-2)], -1)), tasks

    def score(self, mixed: th.Tensor, tasks: th.Tensor) -> th.Tensor:
        """(..., K) Q of choosing each of K tasks from (..., hidden) ``mixed`` and their
        (..., K, per_task_input - 6) features (:meth:`context`, or rows of it: the Q head
        is per robot and per task, so only the rows a loss reads need to be scored).

        The Q head's input layer on ``[mixed, task]`` is summed term by term, the ``mixed``
        term once per robot, not once per task; without gradients (and without batch
        statistics) the rest of the head runs in slices of ``SCORE_ROWS`` rows."""
        inp, width = self.q_head.inp, mixed.shape[-1]
        own = nn.functional.linear(mixed, inp.weight[:, :width], inp.bias)
        pre_activation = own[..., None, :] + nn.functional.linear(tasks, inp.weight[:, width:])
        if th.is_grad_enabled() or (self.training and self.normalization == "batch"):
            return self.q_head.after_input_layer(pre_activation)[..., 0]
        # without gradients, in slices that stay in the CPU's cache
        flat = pre_activation.reshape(-1, pre_activation.shape[-1])
        q = th.cat([self.q_head.after_input_layer(part) for part in flat.split(SCORE_ROWS)])
        return q.view(tasks.shape[:-1])

    def forward(self, obs: th.Tensor, actions: th.Tensor,
                per_task: th.Tensor | None = None) -> th.Tensor:
        """(B, N, max_tasks): Q of robot i choosing each task, the others acting ``actions``
        (arguments as :meth:`context`)."""
        return self.score(*self.context(obs, actions, per_task))


class MAACPolicy(TargetActorCriticPolicy):
    """Stochastic actor, attention critic and their targets for MAAC and LIA_MAAC.

    The actor is LIA_MADDPG's per-task scorer read as softmax logits (padded task slots get
    probability 0), so one network serves any ``M <= max_tasks`` and any N.

    Parameters
    ----------
    observation_space, action_space
        Per-robot spaces (swarm observations of any layout version, ``Discrete(max_tasks)``).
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
        Width and depth of the critic's Q head (the paper: 2 x 128; ``None``: 128 and 2), and
        depth of the actor.
    actor_hidden
        Width of the per-task actor (it runs once per task slot; ``None``: 64).
    actor_n_hidden
        Depth of the actor; ``None``: ``n_hidden``.
    normalization
        ``"layer"`` or ``"batch"`` (the residual networks' normalisation).
    attention, attention_heads, lia_alpha, lia_beta, min_distance
        The critic's attention (:class:`AttentionCritic`).
    optimizer_class, optimizer_kwargs
        Optimiser of actor and critic.
    """

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Discrete,
                 lr_schedule: Schedule, max_tasks: int, obs_alpha: int,
                 actor_learning_rate: float = 2e-3, hidden: int | None = None,
                 n_hidden: int | None = None,
                 actor_hidden: int | None = None, normalization: str = "layer", attention: str = "dense",
                 attention_heads: int = 4, lia_alpha: int = 10, lia_beta: float = -1.0,
                 min_distance: float = 1e-3,
                 optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
                 optimizer_kwargs: dict[str, Any] | None = None,
                 bind_distance: float = DEFAULT_BIND_DISTANCE, actor_n_hidden: int | None = None,
                 net_arch: list[int] | dict[str, list[int]] | None = None) -> None:
        super().__init__(observation_space, action_space, max_tasks, obs_alpha, actor_learning_rate,
                         hidden, n_hidden, actor_hidden, normalization, lia_alpha, lia_beta,
                         min_distance, optimizer_class, optimizer_kwargs, bind_distance=bind_distance,
                         actor_n_hidden=actor_n_hidden, net_arch=net_arch)
        if self.actor_hidden is None:
            self.actor_hidden = DEFAULT_ACTOR_HIDDEN
        self.attention, self.attention_heads = attention, attention_heads
        self._build(lr_schedule)

    def _make_actor(self, obs_dim: int) -> SwarmActor:
        return SwarmActor(self.view, obs_dim, self.actor_hidden, self.actor_depth, self.normalization,
                          "per_task")

    def _make_critic(self, obs_dim: int) -> AttentionCritic:
        return AttentionCritic(self.view, obs_dim, self.hidden, self.n_hidden, self.normalization,
                               self.attention, self.attention_heads, self.lia_alpha,
                               self.lia_beta, self.min_distance)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(attention=self.attention, attention_heads=self.attention_heads)
        return data

    @staticmethod
    def log_probs(actor: SwarmActor, obs: th.Tensor, per_task: th.Tensor | None = None) -> th.Tensor:
        """(..., max_tasks) log pi(a|o_i) of ``actor`` (``per_task``: the view's of ``obs``
        where the caller has it); padded slots about -1e8 (probability 0)."""
        return log_softmax_of(actor.logits(obs, per_task))

    @staticmethod
    def sample(log_probs: th.Tensor) -> th.Tensor:
        """One task index per robot drawn from ``log_probs`` (Gumbel-max)."""
        uniform = th.rand_like(log_probs).clamp(1e-10, 1.0 - 1e-7)
        return (log_probs - th.log(-th.log(uniform))).argmax(-1)

    def _predict(self, observation: th.Tensor, deterministic: bool = False) -> th.Tensor:
        log_probs = self.log_probs(self.actor, observation)
        return log_probs.argmax(-1) if deterministic else self.sample(log_probs)


MlpPolicy = MAACPolicy
