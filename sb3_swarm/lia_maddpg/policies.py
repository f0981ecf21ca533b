"""Actor, LIA critic and policy of LIA_MADDPG (paper section 3, DESIGN §4)."""

from __future__ import annotations

from abc import abstractmethod
from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import Schedule
from torch import nn

from sb3_swarm.lia import aggregate, lia_weights, mean_weights, pairwise_distances, related_set

CRITIC_INPUTS = ("lia", "global_mean", "joint", "none")
COMPETITION_SCALE = 10.0
TASK_DISTANCE = 6  # index of the distance / L feature inside a task block (every layout)
PER_TASK_EXTRA = 3  # is-my-target, neighbour share, closer competitors


class ObservationView:
    """Named views of swarm observations (..., obs_dim), for ``max_tasks`` and ``alpha``.

    The layout (v1: 10 task features, v2: 11) is read off ``obs_dim``.
    """

    def __init__(self, max_tasks: int, alpha: int, obs_dim: int, bind_distance: float = 0.03) -> None:
        self.max_tasks, self.alpha = max_tasks, alpha
        self.bind_distance = bind_distance
        task_part = obs_dim - 6 - max_tasks - alpha * (max_tasks + 6)
        if task_part <= 0 or task_part % max_tasks:
            raise ValueError(f"observations of size {obs_dim} fit no swarm layout with "
                             f"max_tasks={max_tasks}, alpha={alpha}")
        self.task_features = task_part // max_tasks
        self.per_task_input = 6 + self.task_features + PER_TASK_EXTRA
        self.tasks_start = 6 + max_tasks
        self.neighbors_start = self.tasks_start + max_tasks * self.task_features

    def positions(self, obs: th.Tensor) -> th.Tensor:
        return obs[..., 0:2]

    def free(self, obs: th.Tensor) -> th.Tensor:
        return obs[..., 5] > 0.5

    def own_target(self, obs: th.Tensor) -> th.Tensor:
        """Index of the robot's current target (0 if it has none yet)."""
        return obs[..., 6:6 + self.max_tasks].argmax(-1)

    def tasks(self, obs: th.Tensor) -> th.Tensor:
        stop = self.neighbors_start
        return obs[..., self.tasks_start:stop].unflatten(-1, (self.max_tasks, self.task_features))

    def valid_tasks(self, obs: th.Tensor) -> th.Tensor:
        return self.tasks(obs)[..., -1] > 0.5

    def task_distances(self, obs: th.Tensor) -> th.Tensor:
        """(..., max_tasks) distance / L from the robot to each task slot."""
        return self.tasks(obs)[..., TASK_DISTANCE]

    def per_task(self, obs: th.Tensor) -> th.Tensor:
        """(..., max_tasks, per_task_input): self block, task block, is-my-target, the share of my
        neighbours whose previous target is the task, and the share of those that are
        closer to it than I am and not yet bound there (they would take its slots first)."""
        t = self.max_tasks
        self_block = obs[..., None, 0:6].expand(*obs.shape[:-1], t, 6)
        is_target = obs[..., 6:6 + t, None]
        tasks = self.tasks(obs)
        if self.alpha > 0:
            width = 4 + t + 2
            neigh = obs[..., self.neighbors_start:self.neighbors_start + self.alpha * width]
            neigh = neigh.unflatten(-1, (self.alpha, width))
            heading = neigh[..., 4:4 + t]  # (..., alpha, T) previous-target one-hot
            share = heading.sum(-2)[..., None] / self.alpha
            offset = tasks[..., None, :, 0:2] - neigh[..., :, None, 0:2]  # (..., alpha, T, 2)
            their_distance = offset.pow(2).sum(-1).sqrt()
            mine = tasks[..., None, :, TASK_DISTANCE]
            ahead = heading * (their_distance < mine) * (their_distance > self.bind_distance)
            closer = ahead.sum(-2)[..., None] / self.alpha
        else:
            share = closer = th.zeros_like(is_target)
        return th.cat([self_block, tasks, is_target, share, closer], dim=-1)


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
        h = th.relu(self._norm(0, self.inp(x)))
        for index, layer in enumerate(self.layers, start=1):
            h = h + th.relu(self._norm(index, layer(h)))
        return self.out(h)


class SwarmActor(nn.Module):
    """The shared actor mu(o_i): one score per task slot, argmax over valid tasks is the choice.

    ``arch="per_task"`` scores every task with one shared network on that task's features
    (the same weights for every slot, so it transfers across ``M``); ``arch="mlp"`` is the
    paper's flat network on the whole observation.
    """

    def __init__(self, view: ObservationView, obs_dim: int, hidden: int, n_hidden: int,
                 normalization: str, arch: str) -> None:
        super().__init__()
        if arch not in ("per_task", "mlp"):
            raise ValueError(f"actor_arch={arch!r}: must be 'per_task' or 'mlp'")
        self.view, self.arch = view, arch
        in_dim, out_dim = (view.per_task_input, 1) if arch == "per_task" else (obs_dim, view.max_tasks)
        self.net = ResidualMLP(in_dim, out_dim, hidden, n_hidden, normalization)

    def logits(self, obs: th.Tensor) -> th.Tensor:
        """(..., max_tasks) logits, ``-inf`` on padded task slots."""
        if self.arch == "per_task":
            raw = self.net(self.view.per_task(obs))[..., 0]
        else:
            raw = self.net(obs)
        return raw.masked_fill(~self.view.valid_tasks(obs), float("-inf"))

    def forward(self, obs: th.Tensor) -> th.Tensor:
        """Scores in [-1, 1] (tanh of the logits; padded slots -1)."""
        return th.tanh(self.logits(obs))


class LIACritic(nn.Module):
    """The shared critic G(o_i, a_i, phi_i(o), phi_i(a)) with a switchable context.

    ``critic_input``: ``"lia"`` (eq. 14-16 over the related set), ``"global_mean"``
    (uniform mean of all other robots), ``"joint"`` (plain MADDPG: an embedding of every
    robot's observation and action, for a fixed ``n_robots``), ``"none"`` (independent).
    The critic also sees the features of the task that ``a_i`` picks. ``critic_obs="full"``
    feeds it (and aggregates) whole observations, as the paper; ``"compact"`` only each
    robot's self block (position, speed, heading, free flag), which learns faster.
    """

    def __init__(self, view: ObservationView, obs_dim: int, hidden: int, n_hidden: int,
                 normalization: str, critic_input: str, lia_alpha: int, lia_beta: float,
                 min_distance: float, n_robots: int | None, critic_obs: str = "full") -> None:
        super().__init__()
        if critic_input not in CRITIC_INPUTS:
            raise ValueError(f"critic_input={critic_input!r}: must be one of {CRITIC_INPUTS}")
        if critic_input == "joint" and not n_robots:
            raise ValueError("critic_input='joint' needs a fixed n_robots")
        self.view, self.critic_input = view, critic_input
        self.lia_alpha, self.lia_beta, self.min_distance = lia_alpha, lia_beta, min_distance
        self.n_robots = n_robots
        if critic_obs not in ("full", "compact"):
            raise ValueError(f"critic_obs={critic_obs!r}: must be 'full' or 'compact'")
        self.critic_obs = critic_obs
        obs_dim = obs_dim if critic_obs == "full" else 6
        t = view.max_tasks
        if critic_input == "lia":
            context_dim = obs_dim + t + 1
        elif critic_input == "global_mean":
            context_dim = obs_dim + t
        elif critic_input == "joint":
            context_dim = hidden
            self.joint_embed = nn.Linear(n_robots * (obs_dim + t), hidden)
        else:
            context_dim = 0
        self.q_net = ResidualMLP(obs_dim + t + view.per_task_input - 6 + context_dim, 1, hidden,
                                 n_hidden, normalization)

    def features(self, obs: th.Tensor) -> th.Tensor:
        """What the critic reads of a robot's observation (``critic_obs``)."""
        return obs if self.critic_obs == "full" else obs[..., 0:6]

    def geometry(self, obs: th.Tensor) -> th.Tensor | None:
        """Pairwise distances of a batch of swarm steps (B, N, obs_dim), computed once per batch."""
        if self.critic_input != "lia":
            return None
        return pairwise_distances(self.view.positions(obs))

    def context(self, obs: th.Tensor, actions: th.Tensor, distances: th.Tensor | None,
                row_actions: th.Tensor | None = None,
                row_onehot: th.Tensor | None = None) -> th.Tensor | None:
        """(B, N, C) context of every robot from the joint swarm data.

        Parameters
        ----------
        obs
            (B, N, obs_dim) observations.
        actions
            (B, N) effective (stored) task index of every robot.
        distances
            From :meth:`geometry`.
        row_actions, row_onehot
            Robot i's own replacement action (index and differentiable one-hot), for the
            actor update; the others keep ``actions``.
        """
        mode = self.critic_input
        if mode == "none":
            return None
        t = self.view.max_tasks
        onehot = nn.functional.one_hot(actions, t).to(obs.dtype)
        if mode == "joint":
            batch, n = actions.shape
            if n != self.n_robots:
                raise ValueError(f"joint critic built for {self.n_robots} robots, got {n}")
            features = self.features(obs)
            joint = th.cat([features, onehot], dim=-1).reshape(batch, -1)
            embedding = self.joint_embed(joint)[:, None, :].expand(batch, n, -1)
            if row_onehot is None:
                return embedding
            width = features.shape[-1]
            weight = self.joint_embed.weight.view(-1, n, width + t)[:, :, width:]
            delta = th.einsum("hnt,bnt->bnh", weight, row_onehot - onehot)
            return embedding + delta
        values = th.cat([self.features(obs), onehot], dim=-1)
        if mode == "global_mean":
            weights = mean_weights(obs.shape[0], obs.shape[1], obs.device)
            return aggregate(weights, values)
        mask = related_set(distances, actions, self.lia_alpha, row_actions)
        weights = lia_weights(distances, mask, self.lia_beta, self.min_distance)
        return th.cat([aggregate(weights, values),
                       self.competition(obs, actions, row_actions)], dim=-1)

    def competition(self, obs: th.Tensor, actions: th.Tensor,
                    row_actions: th.Tensor | None = None) -> th.Tensor:
        """(B, N, 1): free robots of the related set that act on i's task and are closer to
        it than i (they bind first and use its capacity), over ``COMPETITION_SCALE``."""
        row_actions = actions if row_actions is None else row_actions
        task_distance = self.view.task_distances(obs)  # (B, N, T)
        index = row_actions[:, None, :].expand(-1, obs.shape[1], -1)  # [b, k, i] = a_i
        theirs = task_distance.gather(-1, index).transpose(1, 2)  # [b, i, k] = d(k, a_i)
        mine = task_distance.gather(-1, row_actions[..., None])  # [b, i, 1]
        same = row_actions[:, :, None] == actions[:, None, :]
        free = self.view.free(obs)[:, None, :]
        ahead = same & free & (theirs < mine)
        return ahead.sum(-1, keepdim=True).to(obs.dtype) / COMPETITION_SCALE

    def forward(self, obs: th.Tensor, action_onehot: th.Tensor,
                context: th.Tensor | None) -> th.Tensor:
        """(B, N) Q-values of robot i taking ``action_onehot`` (one-hot or straight-through)."""
        chosen = (self.view.per_task(obs)[..., 6:] * action_onehot[..., None]).sum(-2)
        parts = [self.features(obs), action_onehot, chosen] + ([context] if context is not None else [])
        return self.q_net(th.cat(parts, dim=-1))[..., 0]


class TargetActorCriticPolicy(BasePolicy):
    """Actor, critic, their frozen targets and an optimiser each: the frame of the off-policy
    actor-critic policies (:class:`LIAPolicy`, ``MAACPolicy``).

    A subclass stores its own fields, calls :meth:`_build` and defines ``_make_actor`` and
    ``_make_critic``; the fields here are those every such policy saves.
    """

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Space,
                 max_tasks: int, obs_alpha: int, actor_learning_rate: float, hidden: int,
                 n_hidden: int, actor_hidden: int | None, normalization: str, lia_alpha: int,
                 lia_beta: float, min_distance: float,
                 optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
                 optimizer_kwargs: dict[str, Any] | None = None, squash_output: bool = False) -> None:
        super().__init__(observation_space, action_space, optimizer_class=optimizer_class,
                         optimizer_kwargs=optimizer_kwargs, squash_output=squash_output)
        self.max_tasks, self.obs_alpha = max_tasks, obs_alpha
        self.actor_learning_rate = actor_learning_rate
        self.hidden, self.n_hidden, self.normalization = hidden, n_hidden, normalization
        self.actor_hidden = actor_hidden
        self.lia_alpha, self.lia_beta, self.min_distance = lia_alpha, lia_beta, min_distance
        self.view = ObservationView(max_tasks, obs_alpha, observation_space.shape[0])

    @abstractmethod
    def _make_actor(self, obs_dim: int) -> nn.Module:
        """A new actor for ``obs_dim``-wide observations."""

    @abstractmethod
    def _make_critic(self, obs_dim: int) -> nn.Module:
        """A new critic for ``obs_dim``-wide observations."""

    def _build(self, lr_schedule: Schedule) -> None:
        """Actor and critic, their targets (copies, in eval mode) and their optimisers."""
        obs_dim = self.observation_space.shape[0]
        self.actor, self.actor_target = self._make_actor(obs_dim), self._make_actor(obs_dim)
        self.actor_target.load_state_dict(self.actor.state_dict())
        self.critic, self.critic_target = self._make_critic(obs_dim), self._make_critic(obs_dim)
        self.critic_target.load_state_dict(self.critic.state_dict())
        self.actor_target.train(False)
        self.critic_target.train(False)
        self.actor.optimizer = self.optimizer_class(self.actor.parameters(), lr=self.actor_learning_rate,
                                                    **self.optimizer_kwargs)
        self.critic.optimizer = self.optimizer_class(self.critic.parameters(), lr=lr_schedule(1),
                                                     **self.optimizer_kwargs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(max_tasks=self.max_tasks, obs_alpha=self.obs_alpha,
                    actor_learning_rate=self.actor_learning_rate, hidden=self.hidden,
                    n_hidden=self.n_hidden, actor_hidden=self.actor_hidden,
                    normalization=self.normalization, lia_alpha=self.lia_alpha,
                    lia_beta=self.lia_beta, min_distance=self.min_distance,
                    lr_schedule=self._dummy_schedule, optimizer_class=self.optimizer_class,
                    optimizer_kwargs=self.optimizer_kwargs)
        return data

    def set_training_mode(self, mode: bool) -> None:
        self.actor.train(mode)
        self.critic.train(mode)
        self.training = mode


class LIAPolicy(TargetActorCriticPolicy):
    """Actor, critic and their targets for LIA_MADDPG.

    Parameters
    ----------
    observation_space, action_space
        Per-robot spaces (layout v1 observations, ``Box(-1, 1, (max_tasks,))`` scores).
    lr_schedule
        Critic learning-rate schedule.
    max_tasks, obs_alpha
        Observation fields of the swarm (set by the algorithm from the env).
    actor_learning_rate
        Actor learning rate (the paper: 2e-3).
    hidden, n_hidden
        Width and depth of actor and critic (the paper: 2 x 128).
    actor_hidden
        Width of the actor; ``None``: 64 for the ``per_task`` actor (it runs once per task
        slot, so it costs ``max_tasks`` times a flat one), ``hidden`` for ``mlp``.
    normalization
        ``"layer"`` or ``"batch"``.
    actor_arch
        ``"per_task"`` or ``"mlp"``.
    critic_input, lia_alpha, lia_beta, min_distance
        Critic context and the LIA parameters (eq. 16).
    critic_obs
        ``"full"`` (the paper: whole observations) or ``"compact"`` (self blocks only).
    n_robots
        Swarm size, needed only by the ``joint`` critic.
    """

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Box,
                 lr_schedule: Schedule, max_tasks: int, obs_alpha: int,
                 actor_learning_rate: float = 2e-3, hidden: int = 128, n_hidden: int = 2,
                 actor_hidden: int | None = None, normalization: str = "layer", actor_arch: str = "per_task",
                 critic_input: str = "lia", critic_obs: str = "full", lia_alpha: int = 10,
                 lia_beta: float = -1.0, min_distance: float = 1e-3, n_robots: int | None = None,
                 optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
                 optimizer_kwargs: dict[str, Any] | None = None) -> None:
        super().__init__(observation_space, action_space, max_tasks, obs_alpha, actor_learning_rate,
                         hidden, n_hidden, actor_hidden, normalization, lia_alpha, lia_beta,
                         min_distance, optimizer_class, optimizer_kwargs, squash_output=True)
        self.actor_arch, self.critic_input, self.critic_obs = actor_arch, critic_input, critic_obs
        self.n_robots = n_robots if critic_input == "joint" else None
        self._build(lr_schedule)

    def _make_actor(self, obs_dim: int) -> SwarmActor:
        width = self.actor_hidden or (64 if self.actor_arch == "per_task" else self.hidden)
        return SwarmActor(self.view, obs_dim, width, self.n_hidden, self.normalization,
                          self.actor_arch)

    def _make_critic(self, obs_dim: int) -> LIACritic:
        return LIACritic(self.view, obs_dim, self.hidden, self.n_hidden, self.normalization,
                         self.critic_input, self.lia_alpha, self.lia_beta, self.min_distance,
                         self.n_robots, self.critic_obs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(actor_arch=self.actor_arch, critic_input=self.critic_input,
                    critic_obs=self.critic_obs, n_robots=self.n_robots)
        return data

    def _predict(self, observation: th.Tensor, deterministic: bool = False) -> th.Tensor:
        return self.actor(observation)


MlpPolicy = LIAPolicy
