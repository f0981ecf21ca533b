"""Policy of MAPPO and LIA_MAPPO: a decentralised masked actor and a centralised value head.

The actor sees its own observation o_i only (parameters shared by every robot) and scores
the task slots; padded slots are masked from the observation's task-valid flags. The value
head sees o_i and a *context* computed from the observations of every robot of the same
swarm copy at the same time step:

- ``"global"`` (MAPPO): the mean and the max of all the copy's observations, a pooled
  global state whose size does not depend on N;
- ``"lia"`` (LIA_MAPPO): the LIA aggregates phi_i(o) and phi_i(a) (paper eq. 14-16) over the
  related set G_i (the alpha nearest robots plus every robot with the same effective target),
  the effective targets read from the observations' own-target slots.

Values are learned in normalised units (:class:`ValueNormalizer`, PopArt-style: updating
the statistics rescales the output layer so that the denormalised values are unchanged).
"""

from __future__ import annotations

from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.distributions import CategoricalDistribution
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import Schedule
from torch import nn

from sb3_swarm.common.net_arch import resolve_net_arch
from sb3_swarm.common.observation import DEFAULT_BIND_DISTANCE, ObservationView
from sb3_swarm.common.torch_layers import MASKED_LOGIT, ResidualMLP, SwarmActor
from sb3_swarm.lia import aggregate, lia_weights, pairwise_distances, related_set

CENTRALIZED_VALUES = ("global", "lia")


def context_size(centralized_value: str, obs_dim: int, max_tasks: int) -> int:
    """Width of the value head's context for one robot (independent of N)."""
    if centralized_value == "global":
        return 2 * obs_dim
    if centralized_value == "lia":
        return obs_dim + max_tasks
    raise ValueError(f"centralized_value={centralized_value!r}: must be one of {CENTRALIZED_VALUES}")


class ValueNormalizer(nn.Module):
    """Running mean and variance of the value targets (exponential, debiased, as MAPPO's
    ValueNorm). Before the first update it is the identity.

    Parameters
    ----------
    beta
        Decay of the running moments per update (one update per rollout).
    min_variance
        Floor of the variance.
    """

    def __init__(self, beta: float = 0.95, min_variance: float = 1e-2) -> None:
        super().__init__()
        if not 0.0 <= beta < 1.0:
            raise ValueError(f"value_norm_beta={beta!r}: must be in [0, 1)")
        self.beta, self.min_variance = beta, min_variance
        self.register_buffer("running_mean", th.zeros(()))
        self.register_buffer("running_mean_sq", th.zeros(()))
        self.register_buffer("debias", th.zeros(()))

    @property
    def mean(self) -> th.Tensor:
        if self.debias.item() < 1e-8:
            return th.zeros_like(self.running_mean)
        return self.running_mean / self.debias

    @property
    def std(self) -> th.Tensor:
        if self.debias.item() < 1e-8:
            return th.ones_like(self.running_mean)
        var = self.running_mean_sq / self.debias - self.mean.pow(2)
        return var.clamp_min(self.min_variance).sqrt()

    @th.no_grad()
    def update(self, targets: th.Tensor) -> None:
        targets = targets.to(self.running_mean.device, th.float32).flatten()
        if targets.numel() == 0:
            return
        b = self.beta
        self.running_mean.mul_(b).add_((1 - b) * targets.mean())
        self.running_mean_sq.mul_(b).add_((1 - b) * targets.pow(2).mean())
        self.debias.mul_(b).add_(1 - b)

    def normalize(self, x: th.Tensor) -> th.Tensor:
        return (x - self.mean) / self.std

    def denormalize(self, x: th.Tensor) -> th.Tensor:
        return x * self.std + self.mean


class MAPPOPolicy(BasePolicy):
    """Masked categorical actor on o_i and centralised value head on (o_i, context).

    Parameters
    ----------
    observation_space, action_space
        Per-robot spaces (swarm observations of any layout version, ``Discrete(max_tasks)``).
    lr_schedule
        Learning-rate schedule (one Adam over actor and value head, as SB3's PPO).
    max_tasks, obs_alpha
        Observation fields of the swarm (set by the algorithm from the env).
    centralized_value
        ``"global"`` (MAPPO: pooled mean and max of the copy's observations) or ``"lia"``
        (LIA_MAPPO: LIA aggregates of the related robots).
    net_arch
        SB3's ``net_arch``: a list ``[width] * depth`` sets what ``hidden`` and ``n_hidden``
        set; ``dict(pi=[...], vf=[...])`` the actor's and the value head's sizes apart
        (:mod:`sb3_swarm.common.net_arch`). Give it or the keywords below.
    hidden, n_hidden
        Width and depth of the value head (``None``: 128 and 2), the actor's depth (and the
        ``mlp`` actor's width).
    actor_hidden
        Width of the actor; ``None``: 64 for ``per_task`` and ``set`` (they run once per task
        slot), ``hidden`` for ``mlp``.
    actor_n_hidden
        Depth of the actor; ``None``: ``n_hidden``.
    actor_arch
        ``"per_task"`` (one shared scorer per task slot: transfers across M), ``"set"`` (plus a
        set encoder of the neighbours relative to each task) or ``"mlp"``; see ``SwarmActor``.
    normalization
        ``"layer"`` or ``"batch"`` (of the residual MLPs).
    lia_alpha, lia_beta, min_distance
        LIA parameters of the ``"lia"`` context (nearest robots, eq. 16 exponent, floor).
    value_norm_beta
        Decay of the value normaliser's running moments.
    use_sde
        Refused (discrete actions); accepted for SB3's constructor call.
    """

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Discrete,
                 lr_schedule: Schedule, max_tasks: int, obs_alpha: int,
                 centralized_value: str = "global", hidden: int | None = None,
                 n_hidden: int | None = None,
                 actor_hidden: int | None = None, actor_arch: str = "per_task",
                 normalization: str = "layer", lia_alpha: int = 10, lia_beta: float = -1.0,
                 min_distance: float = 1e-3, value_norm_beta: float = 0.95,
                 use_sde: bool = False,
                 optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
                 optimizer_kwargs: dict[str, Any] | None = None,
                 bind_distance: float = DEFAULT_BIND_DISTANCE, actor_n_hidden: int | None = None,
                 net_arch: list[int] | dict[str, list[int]] | None = None) -> None:
        if use_sde:
            raise ValueError("use_sde is for continuous actions; MAPPO's actions are discrete")
        if not isinstance(action_space, spaces.Discrete) or int(action_space.n) != max_tasks:
            raise ValueError(f"MAPPO needs Discrete({max_tasks}) actions (action_type='discrete'), "
                             f"got {action_space}")
        if centralized_value not in CENTRALIZED_VALUES:
            raise ValueError(f"centralized_value={centralized_value!r}: must be one of "
                             f"{CENTRALIZED_VALUES}")
        super().__init__(observation_space, action_space, optimizer_class=optimizer_class,
                         optimizer_kwargs=optimizer_kwargs)
        self.max_tasks, self.obs_alpha = max_tasks, obs_alpha
        self.centralized_value = centralized_value
        sizes = resolve_net_arch(net_arch, critic_key="vf", policy=type(self).__name__,
                                 hidden=hidden, n_hidden=n_hidden, actor_hidden=actor_hidden,
                                 actor_n_hidden=actor_n_hidden)
        self.hidden, self.n_hidden, self.actor_hidden = sizes.hidden, sizes.n_hidden, sizes.actor_hidden
        self.actor_n_hidden = sizes.actor_n_hidden
        self.actor_arch, self.normalization = actor_arch, normalization
        self.lia_alpha, self.lia_beta, self.min_distance = lia_alpha, lia_beta, min_distance
        self.value_norm_beta = value_norm_beta
        self.view = ObservationView(max_tasks, obs_alpha, observation_space.shape[0], bind_distance)
        obs_dim = observation_space.shape[0]
        width = self.actor_hidden or (64 if actor_arch != "mlp" else self.hidden)
        self.actor = SwarmActor(self.view, obs_dim, width, sizes.actor_depth, normalization, actor_arch)
        self.context_dim = context_size(centralized_value, obs_dim, max_tasks)
        self.value_net = ResidualMLP(obs_dim + self.context_dim, 1, self.hidden, self.n_hidden,
                                     normalization)
        self.value_normalizer = ValueNormalizer(value_norm_beta)
        self.action_dist = CategoricalDistribution(max_tasks)
        self.optimizer = optimizer_class(self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(max_tasks=self.max_tasks, obs_alpha=self.obs_alpha,
                    centralized_value=self.centralized_value, hidden=self.hidden,
                    n_hidden=self.n_hidden, actor_hidden=self.actor_hidden,
                    actor_n_hidden=self.actor_n_hidden, actor_arch=self.actor_arch,
                    normalization=self.normalization,
                    lia_alpha=self.lia_alpha, lia_beta=self.lia_beta,
                    min_distance=self.min_distance, value_norm_beta=self.value_norm_beta,
                    bind_distance=self.view.bind_distance,
                    lr_schedule=self._dummy_schedule, optimizer_class=self.optimizer_class,
                    optimizer_kwargs=self.optimizer_kwargs)
        return data

    # ------------------------------------------------------------------ actor
    def per_task(self, obs: th.Tensor) -> th.Tensor | None:
        """(..., max_tasks, per_task_input) features the actor scores the task slots on
        (``None`` for the ``mlp`` actor, which reads ``obs`` whole). They depend on ``obs``
        only, so a rollout computes them once for acting and keeps them for its updates."""
        return None if self.actor_arch == "mlp" else self.view.per_task(obs)

    def masked_logits(self, obs: th.Tensor, per_task: th.Tensor | None = None) -> th.Tensor:
        """(..., max_tasks) logits of the actor, :data:`MASKED_LOGIT` on padded slots;
        ``per_task``: :meth:`per_task` of ``obs`` where the caller has it already."""
        logits = self.actor.logits(obs, per_task)
        return th.where(self.view.valid_tasks(obs), logits, th.full_like(logits, MASKED_LOGIT))

    def get_distribution(self, obs: th.Tensor,
                         per_task: th.Tensor | None = None) -> CategoricalDistribution:
        return self.action_dist.proba_distribution(action_logits=self.masked_logits(obs, per_task))

    def _predict(self, observation: th.Tensor, deterministic: bool = False) -> th.Tensor:
        return self.get_distribution(observation).get_actions(deterministic=deterministic)

    # ------------------------------------------------------------------ centralised value
    def context(self, joint_obs: th.Tensor) -> th.Tensor:
        """(B, N, context_dim) value context of every robot from (B, N, obs_dim) swarm steps."""
        if self.centralized_value == "global":
            n = joint_obs.shape[1]
            pooled = th.cat([joint_obs.mean(1), joint_obs.amax(1)], dim=-1)
            return pooled[:, None, :].expand(-1, n, -1)
        slots = self.view.targets(joint_obs)
        has_target = slots.sum(-1) > 0.5
        index = th.arange(joint_obs.shape[1], device=joint_obs.device).expand(joint_obs.shape[:2])
        # a robot without a target yet relates to nobody by action: a sentinel of its own
        actions = th.where(has_target, slots.argmax(-1), -1 - index)
        distances = pairwise_distances(self.view.positions(joint_obs))
        mask = related_set(distances, actions, self.lia_alpha)
        weights = lia_weights(distances, mask, self.lia_beta, self.min_distance)
        onehot = (slots > 0.5).to(joint_obs.dtype)
        return th.cat([aggregate(weights, joint_obs), aggregate(weights, onehot)], dim=-1)

    def normalized_values(self, obs: th.Tensor, context: th.Tensor) -> th.Tensor:
        """(...) raw output of the value head (normalised units)."""
        return self.value_net(th.cat([obs, context], dim=-1))[..., 0]

    def values(self, obs: th.Tensor, context: th.Tensor) -> th.Tensor:
        """(...) values in reward units; 0 for bound robots (they earn nothing more)."""
        values = self.value_normalizer.denormalize(self.normalized_values(obs, context))
        return values * self.view.free(obs).to(values.dtype)

    def joint_values(self, joint_obs: th.Tensor) -> th.Tensor:
        """(B, N) values of every robot of (B, N, obs_dim) swarm steps, in reward units."""
        return self.values(joint_obs, self.context(joint_obs))

    @th.no_grad()
    def update_value_normalizer(self, targets: th.Tensor) -> None:
        """Update the normaliser with value targets and rescale the value head's output
        layer so that the denormalised values stay the same (PopArt)."""
        normalizer = self.value_normalizer
        old_mean, old_std = normalizer.mean.clone(), normalizer.std.clone()
        normalizer.update(targets)
        new_mean, new_std = normalizer.mean, normalizer.std
        out = self.value_net.out
        out.weight.mul_(old_std / new_std)
        out.bias.mul_(old_std).add_(old_mean - new_mean).div_(new_std)

    # ------------------------------------------------------------------ PPO interface
    def act(self, obs: th.Tensor, per_task: th.Tensor | None = None,
            deterministic: bool = False) -> tuple[th.Tensor, th.Tensor]:
        """Actions and their log-probabilities for a batch of robots (their values need the
        contexts: :meth:`values`)."""
        distribution = self.get_distribution(obs, per_task)
        actions = distribution.get_actions(deterministic=deterministic)
        return actions, distribution.log_prob(actions)

    def evaluate_actions(self, obs: th.Tensor, context: th.Tensor, actions: th.Tensor,
                         per_task: th.Tensor | None = None) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """Normalised values, log-probabilities and entropies for a PPO minibatch."""
        distribution = self.get_distribution(obs, per_task)
        return (self.normalized_values(obs, context), distribution.log_prob(actions),
                distribution.entropy())

    def forward(self, obs: th.Tensor,
                deterministic: bool = False) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """Actions, values and log-probabilities of ``obs`` taken as *one* swarm (N, obs_dim)."""
        actions, log_probs = self.act(obs, deterministic=deterministic)
        return actions, self.joint_values(obs[None])[0], log_probs

    def predict_values(self, obs: th.Tensor) -> th.Tensor:
        """(N, 1) values of ``obs`` taken as one swarm (N, obs_dim), in reward units."""
        return self.joint_values(obs[None])[0][:, None]


MlpPolicy = MAPPOPolicy
