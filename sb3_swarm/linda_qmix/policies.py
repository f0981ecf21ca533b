"""LINDA awareness (Cao et al. 2021) over each robot's alpha nearest neighbours, for QMIX.

Robot i encodes, for each neighbour slot k of its own observation, a Gaussian awareness
vector ``c_ik ~ N(mu_ik, sigma_ik)`` from o_i (LINDA uses a recurrent trajectory encoding;
here the observation, which already holds the neighbours' relative state and previous
targets). The agent network sees the concatenated awareness of the ``alpha`` slots, so its
input does not grow with N. An inference network ``q(c_ik | o_i, o_k)`` that sees neighbour
k's own observation (its private task rewards among them) is fitted with
``KL(p(c_ik | o_i) || q(c_ik | o_i, o_k))``, which pulls the awareness towards what o_k
tells about k. Cost is O(B N alpha) network evaluations; finding k in the joint batch
takes one (B, N, N) distance top-k, no network over all pairs.
"""

from __future__ import annotations

from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.type_aliases import Schedule
from torch import nn

from sb3_swarm.common.observation import DEFAULT_BIND_DISTANCE, ObservationView
from sb3_swarm.lia import pairwise_distances
from sb3_swarm.qmix.policies import AgentQNetwork, QMIXPolicy

LOG_STD_RANGE = (-5.0, 2.0)


def neighbor_slots(view: ObservationView, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
    """(..., alpha, neighbour width) neighbour blocks of the observation and their (..., alpha)
    valid flags."""
    slots = view.neighbors(obs)
    return slots, view.neighbor_feature(slots, "valid") > 0.5


def neighbor_indices(view: ObservationView, obs: th.Tensor) -> th.Tensor:
    """(B, N, min(alpha, N - 1)) index of the robot in each neighbour slot of (B, N, obs_dim)
    swarm steps: slot k holds the k-th nearest other robot of the same copy."""
    n = obs.shape[1]
    distances = pairwise_distances(view.positions(obs))
    distances = distances + th.diag(th.full((n,), float("inf"), device=obs.device))
    return distances.topk(min(view.alpha, n - 1), dim=-1, largest=False).indices


def gaussian(params: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
    """Mean and clamped log-std of a (..., 2 d) Gaussian head."""
    mean, log_std = params.chunk(2, dim=-1)
    return mean, log_std.clamp(*LOG_STD_RANGE)


class AwareQNetwork(nn.Module):
    """Awareness encoder p(c_ik | o_i) over the neighbour slots, the agent Q network on
    (o_i, [c_i1 ... c_i alpha]) (invalid slots give zero awareness), and the inference
    network q(c_ik | o_i, o_k) of the KL term (used in training only).

    Encoder and inference network are MLPs on the concatenation of a robot part and a slot
    part; their first layer is split into one linear map per part, so that the robot parts
    run once per robot and only the slot part runs once per slot.
    """

    def __init__(self, view: ObservationView, obs_dim: int, hidden: int, n_hidden: int,
                 normalization: str, arch: str, awareness_dim: int, awareness_hidden: int) -> None:
        super().__init__()
        self.view, self.awareness_dim = view, awareness_dim
        width, h, out = view.layout.neighbor_width, awareness_hidden, 2 * awareness_dim
        self.own = nn.Linear(obs_dim, h)
        self.encoder_own, self.encoder_slot = nn.Linear(h, h), nn.Linear(width, h, bias=False)
        self.encoder_out = nn.Linear(h, out)
        self.q = AgentQNetwork(view, obs_dim, hidden, n_hidden, normalization, arch,
                               extra_dim=view.alpha * awareness_dim)
        self.teammate = nn.Linear(obs_dim, h)
        self.inference_own, self.inference_slot = nn.Linear(h, h), nn.Linear(width, h, bias=False)
        self.inference_teammate = nn.Linear(h, h, bias=False)
        self.inference_out = nn.Linear(h, out)

    def awareness(self, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor, th.Tensor, th.Tensor]:
        """Embedding of o_i (..., H), awareness mean and log-std (..., alpha, d), valid slots."""
        own = th.relu(self.own(obs))
        slots, valid = neighbor_slots(self.view, obs)
        hidden = th.relu(self.encoder_own(own)[..., None, :] + self.encoder_slot(slots))
        mean, log_std = gaussian(self.encoder_out(hidden))
        return own, mean, log_std, valid

    def per_task(self, obs: th.Tensor) -> th.Tensor | None:
        """The agent network's per-task features of ``obs`` (:meth:`AgentQNetwork.per_task`)."""
        return self.q.per_task(obs)

    def q_values(self, obs: th.Tensor, awareness: th.Tensor, valid: th.Tensor,
                 actions: th.Tensor | None = None, per_task: th.Tensor | None = None) -> th.Tensor:
        """Q-values (as :class:`AgentQNetwork`) given (..., alpha, d) awareness vectors."""
        return self.q(obs, (awareness * valid[..., None]).flatten(-2), actions, per_task)

    def forward(self, obs: th.Tensor, actions: th.Tensor | None = None,
                per_task: th.Tensor | None = None) -> th.Tensor:
        """Q-values with the mean awareness (acting and targets)."""
        _, mean, _, valid = self.awareness(obs)
        return self.q_values(obs, mean, valid, actions, per_task)

    def awareness_kl(self, obs: th.Tensor, free: th.Tensor, own: th.Tensor, mean: th.Tensor,
                     log_std: th.Tensor, valid: th.Tensor) -> th.Tensor:
        """Mean ``KL(p(c_ik | o_i) || q(c_ik | o_i, o_k))`` over the valid neighbour slots of
        the ``free`` robots of (B, N, obs_dim) swarm steps (``own`` ... ``valid``: outputs of
        :meth:`awareness` on ``obs[free]``; the neighbours k are any robots)."""
        n = obs.shape[1]
        # flat rows, so that the backward pass scatters into (B N, H), not (B, N, N, H)
        nearest = neighbor_indices(self.view, obs)
        rows = (nearest + n * th.arange(obs.shape[0], device=obs.device)[:, None, None])[free]
        k = rows.shape[-1]
        teammates = self.inference_teammate(th.relu(self.teammate(obs)))  # once per robot
        slots, _ = neighbor_slots(self.view, obs[free])
        hidden = th.relu(self.inference_own(own)[:, None] + teammates.flatten(0, 1)[rows]
                         + self.inference_slot(slots[:, :k]))
        q_mean, q_log_std = gaussian(self.inference_out(hidden))
        p_mean, p_log_std = mean[:, :k], log_std[:, :k]
        kl = (q_log_std - p_log_std + ((2 * p_log_std).exp() + (p_mean - q_mean).pow(2))
              / (2 * (2 * q_log_std).exp()) - 0.5).sum(-1)
        weight = valid[:, :k].float()
        return (kl * weight).sum() / weight.sum().clamp_min(1.0)


class LINDAPolicy(QMIXPolicy):
    """:class:`QMIXPolicy` whose agent network is :class:`AwareQNetwork`.

    Parameters
    ----------
    awareness_dim
        Size of one awareness vector c_ik (LINDA: 3 to 8).
    awareness_hidden
        Width of the awareness encoder and of the inference network.
    kl_coefficient
        Weight of the awareness KL in the loss (LINDA's lambda).
    (others)
        As :class:`QMIXPolicy`.
    """

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Discrete,
                 lr_schedule: Schedule, max_tasks: int, obs_alpha: int, hidden: int | None = None,
                 n_hidden: int | None = None, q_arch: str = "per_task", normalization: str = "layer",
                 state_embed: int = 64, mixing_embed: int = 32, hypernet_embed: int = 64,
                 awareness_dim: int = 4, awareness_hidden: int = 64, kl_coefficient: float = 1e-3,
                 optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
                 optimizer_kwargs: dict[str, Any] | None = None,
                 bind_distance: float = DEFAULT_BIND_DISTANCE,
                 net_arch: list[int] | None = None) -> None:
        if obs_alpha < 1:
            raise ValueError("LINDA builds awareness of the neighbours in the observation: the "
                             f"env needs alpha >= 1, got alpha={obs_alpha}")
        if awareness_dim < 1 or kl_coefficient < 0:
            raise ValueError(f"awareness_dim={awareness_dim!r} must be >= 1 and "
                             f"kl_coefficient={kl_coefficient!r} >= 0")
        self.awareness_dim, self.awareness_hidden = awareness_dim, awareness_hidden
        self.kl_coefficient = kl_coefficient
        super().__init__(observation_space, action_space, lr_schedule, max_tasks, obs_alpha,
                         hidden, n_hidden, q_arch, normalization, state_embed, mixing_embed,
                         hypernet_embed, optimizer_class, optimizer_kwargs, bind_distance,
                         net_arch=net_arch)

    def _make_q_net(self) -> AwareQNetwork:
        return AwareQNetwork(self.view, self.obs_dim, self.hidden, self.n_hidden,
                             self.normalization, self.q_arch, self.awareness_dim,
                             self.awareness_hidden)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(awareness_dim=self.awareness_dim, awareness_hidden=self.awareness_hidden,
                    kl_coefficient=self.kl_coefficient)
        return data

    def training_q(self, obs: th.Tensor, actions: th.Tensor,
                   free: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """(B, N) Q-values of ``actions`` with sampled awareness (reparameterised) for the
        ``free`` robots (the bound get 0), and the weighted awareness KL; one noise draw per
        robot and neighbour slot of the batch."""
        rows = obs[free]
        own, mean, log_std, valid = self.q_net.awareness(rows)
        noise = th.randn(*free.shape, *mean.shape[1:], dtype=mean.dtype, device=mean.device)[free]
        kl = self.q_net.awareness_kl(obs, free, own, mean, log_std, valid)
        chosen = self.q_net.q_values(rows, mean + log_std.exp() * noise, valid, actions[free])
        q = chosen.new_zeros(free.shape).index_put(free.nonzero(as_tuple=True), chosen)
        return q, self.kl_coefficient * kl


MlpPolicy = LINDAPolicy
