"""Actor, LIA critic and policy of LIA_MADDPG (paper section 3, docs/design.md §4)."""

from __future__ import annotations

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


class Geometry(NamedTuple):
    """What the related sets of one batch of swarm steps need of the positions alone."""

    distances: th.Tensor  # (B, N, N)
    nearest: th.Tensor  # (B, N, lia_alpha) indices, nearest first


class LIACritic(nn.Module):
    """The shared critic G(o_i, a_i, phi_i(o), phi_i(a)) with a switchable context.

    ``critic_input``: ``"lia"`` (eq. 14-16 over the related set), ``"global_mean"``
    (uniform mean of all other robots), ``"joint"`` (plain MADDPG: an embedding of every
    robot's observation and action, for a fixed ``n_robots``), ``"none"`` (independent).
    ``critic_obs="full"`` feeds it (and aggregates) whole observations, as the paper;
    ``"compact"`` only each robot's self block (position, speed, heading, free flag), which
    learns faster. With both extra inputs off it is the paper's G(o_i, a_i, phi_i(o), phi_i(a)).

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
                 min_distance: float, n_robots: int | None, critic_obs: str = "full",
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
        if critic_obs not in ("full", "compact"):
            raise ValueError(f"critic_obs={critic_obs!r}: must be 'full' or 'compact'")
        self.critic_obs = critic_obs
        self.task_features, self.use_competition = bool(task_features), competition
        obs_dim = obs_dim if critic_obs == "full" else 6
        t = view.max_tasks
        if critic_input in ("lia", "global_mean"):
            context_dim = obs_dim + t
        elif critic_input == "joint":
            context_dim = hidden
            self.joint_embed = nn.Linear(n_robots * (obs_dim + t), hidden)
        else:
            context_dim = 0
        chosen_dim = view.per_task_input - 6 if self.task_features else 0
        self.q_net = ResidualMLP(obs_dim + t + chosen_dim + context_dim + int(competition), 1,
                                 hidden, n_hidden, normalization)

    def features(self, obs: th.Tensor) -> th.Tensor:
        """What the critic reads of a robot's observation (``critic_obs``)."""
        return obs if self.critic_obs == "full" else obs[..., 0:6]

    def geometry(self, obs: th.Tensor) -> Geometry | None:
        """Distances and nearest robots of a batch of swarm steps (B, N, obs_dim), computed once
        per batch: every action the batch is scored with reuses them."""
        if self.critic_input != "lia":
            return None
        distances = pairwise_distances(self.view.positions(obs))
        return Geometry(distances, nearest_robots(distances, self.lia_alpha))

    def context(self, obs: th.Tensor, actions: th.Tensor, geometry: Geometry | None,
                row_actions: th.Tensor | None = None,
                row_onehot: th.Tensor | None = None) -> th.Tensor | None:
        """(B, N, C) context of every robot from the joint swarm data.

        Parameters
        ----------
        obs
            (B, N, obs_dim) observations.
        actions
            (B, N) effective (stored) task index of every robot.
        geometry
            From :meth:`geometry`.
        row_actions, row_onehot
            Robot i's own replacement action (index and differentiable one-hot), for the
            actor update; the others keep ``actions``.
        """
        if self.critic_input == "none":
            return None
        parts = [self.aggregates(obs, actions, geometry, row_actions, row_onehot)]
        if self.use_competition:
            parts.append(self.competition(obs, actions, row_actions))
        return th.cat(parts, dim=-1)

    def aggregates(self, obs: th.Tensor, actions: th.Tensor, geometry: Geometry | None,
                   row_actions: th.Tensor | None = None,
                   row_onehot: th.Tensor | None = None) -> th.Tensor:
        """(B, N, C) phi_i(o), phi_i(a): eq. 14-16 over the related set (``"lia"``), the mean of
        all others (``"global_mean"``) or the joint embedding (``"joint"``); arguments as
        :meth:`context`."""
        t = self.view.max_tasks
        onehot = nn.functional.one_hot(actions, t).to(obs.dtype)
        if self.critic_input == "joint":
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
        if self.critic_input == "global_mean":
            weights = mean_weights(obs.shape[0], obs.shape[1], obs.device)
        else:
            mask = related_set(geometry.distances, actions, self.lia_alpha, row_actions,
                               geometry.nearest)
            weights = lia_weights(geometry.distances, mask, self.lia_beta, self.min_distance)
        return aggregate(weights, values)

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
        parts = [self.features(obs), action_onehot]
        if self.task_features:
            parts.append((self.view.per_task(obs)[..., 6:] * action_onehot[..., None]).sum(-2))
        if context is not None:
            parts.append(context)
        return self.q_net(th.cat(parts, dim=-1))[..., 0]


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
        Width of the actor; ``None``: 64 for the ``per_task`` and ``set`` actors (they run once
        per task slot, so they cost ``max_tasks`` times a flat one), ``hidden`` for ``mlp``.
    normalization
        ``"layer"`` or ``"batch"``.
    actor_arch
        ``"per_task"``, ``"set"`` (per task, plus a set encoder of the neighbours relative to
        the task) or ``"mlp"`` (the paper's flat actor); see ``SwarmActor``.
    critic_input, lia_alpha, lia_beta, min_distance
        Critic context and the LIA parameters (eq. 16).
    critic_obs
        ``"full"`` (the paper: whole observations) or ``"compact"`` (self blocks only).
    critic_task_features, critic_competition
        The critic's extra inputs (:class:`LIACritic` ``task_features`` and ``competition``);
        both off: the paper's critic.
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
                 optimizer_kwargs: dict[str, Any] | None = None,
                 critic_task_features: bool = True,
                 critic_competition: bool | None = None,
                 bind_distance: float = DEFAULT_BIND_DISTANCE) -> None:
        super().__init__(observation_space, action_space, max_tasks, obs_alpha, actor_learning_rate,
                         hidden, n_hidden, actor_hidden, normalization, lia_alpha, lia_beta,
                         min_distance, optimizer_class, optimizer_kwargs, squash_output=True,
                         bind_distance=bind_distance)
        self.actor_arch, self.critic_input, self.critic_obs = actor_arch, critic_input, critic_obs
        self.critic_task_features, self.critic_competition = critic_task_features, critic_competition
        self.n_robots = n_robots if critic_input == "joint" else None
        self._build(lr_schedule)

    def _make_actor(self, obs_dim: int) -> SwarmActor:
        width = self.actor_hidden or (64 if self.actor_arch != "mlp" else self.hidden)
        return SwarmActor(self.view, obs_dim, width, self.n_hidden, self.normalization,
                          self.actor_arch)

    def _make_critic(self, obs_dim: int) -> LIACritic:
        return LIACritic(self.view, obs_dim, self.hidden, self.n_hidden, self.normalization,
                         self.critic_input, self.lia_alpha, self.lia_beta, self.min_distance,
                         self.n_robots, self.critic_obs, self.critic_task_features,
                         self.critic_competition)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(actor_arch=self.actor_arch, critic_input=self.critic_input,
                    critic_obs=self.critic_obs, n_robots=self.n_robots,
                    critic_task_features=self.critic_task_features,
                    critic_competition=self.critic_competition)
        return data

    def _predict(self, observation: th.Tensor, deterministic: bool = False) -> th.Tensor:
        return self.actor(observation)


MlpPolicy = LIAPolicy
