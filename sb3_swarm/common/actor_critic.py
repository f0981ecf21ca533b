"""The frame of the off-policy actor-critic swarm policies (LIA_MADDPG's, MAAC's)."""

from __future__ import annotations

from abc import abstractmethod
from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import Schedule
from torch import nn

from sb3_swarm.common.net_arch import resolve_net_arch
from sb3_swarm.common.observation import DEFAULT_BIND_DISTANCE, ObservationView


class TargetActorCriticPolicy(BasePolicy):
    """Actor, critic, their frozen targets and an optimiser each: the frame of the off-policy
    actor-critic policies (:class:`LIAPolicy`, ``MAACPolicy``).

    A subclass stores its own fields, calls :meth:`_build` and defines ``_make_actor`` and
    ``_make_critic``; the fields here are those every such policy saves.

    The network sizes come from SB3's ``net_arch`` (a list, or ``dict(pi=[...], qf=[...])``:
    :func:`~sb3_swarm.common.net_arch.resolve_net_arch`) or from ``hidden`` / ``n_hidden``
    (the critic's width and depth, and the actor's depth), ``actor_hidden`` and
    ``actor_n_hidden`` (the actor's width and depth); ``None``: not given. The resolved sizes
    are what the policy saves.
    """

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Space,
                 max_tasks: int, obs_alpha: int, actor_learning_rate: float, hidden: int | None,
                 n_hidden: int | None, actor_hidden: int | None, normalization: str, lia_alpha: int,
                 lia_beta: float, min_distance: float,
                 optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
                 optimizer_kwargs: dict[str, Any] | None = None, squash_output: bool = False,
                 bind_distance: float = DEFAULT_BIND_DISTANCE, actor_n_hidden: int | None = None,
                 net_arch: list[int] | dict[str, list[int]] | None = None) -> None:
        super().__init__(observation_space, action_space, optimizer_class=optimizer_class,
                         optimizer_kwargs=optimizer_kwargs, squash_output=squash_output)
        sizes = resolve_net_arch(net_arch, critic_key="qf", policy=type(self).__name__,
                                 hidden=hidden, n_hidden=n_hidden, actor_hidden=actor_hidden,
                                 actor_n_hidden=actor_n_hidden)
        self.max_tasks, self.obs_alpha = max_tasks, obs_alpha
        self.actor_learning_rate = actor_learning_rate
        self.hidden, self.n_hidden, self.normalization = sizes.hidden, sizes.n_hidden, normalization
        self.actor_hidden, self.actor_n_hidden = sizes.actor_hidden, sizes.actor_n_hidden
        self.lia_alpha, self.lia_beta, self.min_distance = lia_alpha, lia_beta, min_distance
        self.view = ObservationView(max_tasks, obs_alpha, observation_space.shape[0], bind_distance)

    @abstractmethod
    def _make_actor(self, obs_dim: int) -> nn.Module:
        """A new actor for ``obs_dim``-wide observations."""

    @abstractmethod
    def _make_critic(self, obs_dim: int) -> nn.Module:
        """A new critic for ``obs_dim``-wide observations."""

    @property
    def actor_depth(self) -> int:
        """Normalised hidden layers of the actor (``actor_n_hidden``, else ``n_hidden``)."""
        return self.n_hidden if self.actor_n_hidden is None else self.actor_n_hidden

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
                    actor_n_hidden=self.actor_n_hidden, normalization=self.normalization,
                    lia_alpha=self.lia_alpha,
                    lia_beta=self.lia_beta, min_distance=self.min_distance,
                    bind_distance=self.view.bind_distance,
                    lr_schedule=self._dummy_schedule, optimizer_class=self.optimizer_class,
                    optimizer_kwargs=self.optimizer_kwargs)
        return data

    def set_training_mode(self, mode: bool) -> None:
        self.actor.train(mode)
        self.critic.train(mode)
        self.training = mode
