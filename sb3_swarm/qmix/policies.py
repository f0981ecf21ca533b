"""Agent Q network, monotonic mixer and policy of QMIX (Rashid et al. 2018) for the swarm.

Every robot shares one agent network Q_i(o_i, .) over the task slots; a monotonic mixer
turns the chosen Q_i of the free robots of one swarm copy into Q_tot. The mixer works at
any N: its global state is pooled (mean and max) over robot embeddings, and each robot's
first-layer mixing weights come from a hypernetwork of (state, that robot's embedding).
"""

from __future__ import annotations

from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import Schedule
from torch import nn

from sb3_swarm.common.net_arch import resolve_net_arch
from sb3_swarm.common.observation import DEFAULT_BIND_DISTANCE, ObservationView
from sb3_swarm.common.torch_layers import ResidualMLP

Q_ARCHS = ("per_task", "mlp")
#: Rows of the no-gradient agent network per slice (its activations stay in the CPU's cache).
SCORE_ROWS = 1024


class AgentQNetwork(nn.Module):
    """The shared agent network Q_i(o_i, j) for every task slot j.

    ``arch="per_task"`` scores each task slot with one network on that task's features
    (as :class:`~sb3_swarm.lia_maddpg.policies.SwarmActor`: it transfers across M);
    ``"mlp"`` maps the whole observation to ``max_tasks`` values. ``extra_dim`` widens the
    input by a per-robot vector (LINDA's awareness), given to every task slot.
    """

    def __init__(self, view: ObservationView, obs_dim: int, hidden: int, n_hidden: int,
                 normalization: str, arch: str, extra_dim: int = 0) -> None:
        super().__init__()
        if arch not in Q_ARCHS:
            raise ValueError(f"q_arch={arch!r}: must be one of {Q_ARCHS}")
        self.view, self.arch, self.normalization = view, arch, normalization
        in_dim, out_dim = (view.per_task_input, 1) if arch == "per_task" else (obs_dim, view.max_tasks)
        self.net = ResidualMLP(in_dim + extra_dim, out_dim, hidden, n_hidden, normalization)

    def _run(self, inputs: th.Tensor, from_input_layer: bool = False) -> th.Tensor:
        """The network on (..., in) rows (``from_input_layer``: rows of its input layer's
        output); without gradients (and without batch statistics) in slices of
        ``SCORE_ROWS`` rows that stay in the CPU's cache."""
        net = self.net.after_input_layer if from_input_layer else self.net
        if th.is_grad_enabled() or (self.training and self.normalization == "batch"):
            return net(inputs)
        flat = inputs.reshape(-1, inputs.shape[-1])
        q = th.cat([net(part) for part in flat.split(SCORE_ROWS)])
        return q.view(*inputs.shape[:-1], q.shape[-1])

    def per_task(self, obs: th.Tensor) -> th.Tensor | None:
        """The view's per-task features of ``obs`` that ``arch="per_task"`` reads (``None``
        for ``"mlp"``), to compute once for several passes over the same observations."""
        return self.view.per_task(obs) if self.arch == "per_task" else None

    def forward(self, obs: th.Tensor, extra: th.Tensor | None = None,
                actions: th.Tensor | None = None, per_task: th.Tensor | None = None) -> th.Tensor:
        """(..., max_tasks) Q-values (padded slots unmasked: see :func:`masked_q`), or with
        (...) ``actions`` only theirs (``per_task`` then scores one slot instead of all);
        ``per_task``: :meth:`per_task` of ``obs`` where the caller has it."""
        if self.arch == "per_task":
            inputs = self.view.per_task(obs) if per_task is None else per_task
            if actions is not None:
                index = actions[..., None, None].expand(*inputs.shape[:-2], 1, inputs.shape[-1])
                inputs = inputs.gather(-2, index)
            if extra is None:
                q = self._run(inputs)[..., 0]
            else:  # the input layer summed term by term, the per-robot ``extra`` once per robot
                weight, width = self.net.inp.weight, inputs.shape[-1]
                own = nn.functional.linear(extra, weight[:, width:], self.net.inp.bias)
                pre = nn.functional.linear(inputs, weight[:, :width]) + own[..., None, :]
                q = self._run(pre, from_input_layer=True)[..., 0]
            return q[..., 0] if actions is not None else q
        q = self._run(obs if extra is None else th.cat([obs, extra], dim=-1))
        return q if actions is None else q.gather(-1, actions[..., None])[..., 0]


def masked_q(view: ObservationView, obs: th.Tensor, q: th.Tensor) -> th.Tensor:
    """``q`` with ``-inf`` on the padded task slots of ``obs`` (for argmax and max)."""
    return q.masked_fill(~view.valid_tasks(obs), float("-inf"))


class MonotonicMixer(nn.Module):
    """Q_tot of a swarm step, monotonic in every free robot's Q_i, for any N.

    Robot embeddings ``e_i = relu(W o_i)``; the global state ``s = [mean_i e_i, max_i e_i]``
    does not grow with N. With ``n`` the number of free robots and ``m_i`` their flags::

        h     = elu( sum_i m_i q_i |W1(s, e_i)| / n + b1(s) )
        Q_tot = n * ( |w2(s)| . h + V(s) )

    ``|W1|`` and ``|w2|`` are non-negative (absolute values of hypernetwork outputs) and elu
    increases, so ``dQ_tot / dq_i >= 0``. The mix is a weighted mean scaled by ``n``: an
    identity-like mix is the sum of the Q_i, Q_tot's scale follows the team reward (the sum
    of the robots' rewards) at every N, and the mixing at N=300 sees the same ranges as at 30.
    """

    def __init__(self, obs_dim: int, state_embed: int = 64, mixing_embed: int = 32,
                 hypernet_embed: int = 64) -> None:
        super().__init__()
        state_dim = 2 * state_embed
        self.embed = nn.Linear(obs_dim, state_embed)
        hyper = lambda in_dim, out_dim: nn.Sequential(
            nn.Linear(in_dim, hypernet_embed), nn.ReLU(), nn.Linear(hypernet_embed, out_dim))
        self.hyper_w1 = hyper(state_dim + state_embed, mixing_embed)
        self.hyper_b1 = nn.Linear(state_dim, mixing_embed)
        self.hyper_w2 = hyper(state_dim, mixing_embed)
        self.hyper_v = hyper(state_dim, 1)

    def forward(self, agent_q: th.Tensor, obs: th.Tensor, free: th.Tensor) -> th.Tensor:
        """(B,) Q_tot from (B, N) chosen Q_i, (B, N, obs_dim) observations, (B, N) free flags."""
        embedding = th.relu(self.embed(obs))
        state = th.cat([embedding.mean(1), embedding.amax(1)], dim=-1)
        per_robot = th.cat([state[:, None, :].expand(-1, obs.shape[1], -1), embedding], dim=-1)
        w1 = self.hyper_w1(per_robot).abs()
        n_free = free.sum(1, keepdim=True).clamp_min(1.0)
        mixed = th.einsum("bn,bnm->bm", agent_q * free, w1) / n_free
        hidden = nn.functional.elu(mixed + self.hyper_b1(state))
        w2 = self.hyper_w2(state).abs()
        return n_free[:, 0] * ((hidden * w2).sum(-1) + self.hyper_v(state)[:, 0])


class QMIXPolicy(BasePolicy):
    """Agent Q network, mixer and their targets for QMIX.

    Parameters
    ----------
    observation_space, action_space
        Per-robot spaces (swarm observations of any layout version, ``Discrete(max_tasks)``).
    lr_schedule
        Learning-rate schedule (one Adam over agent network and mixer).
    max_tasks, obs_alpha
        Observation fields of the swarm (set by the algorithm from the env).
    net_arch
        SB3's ``net_arch`` of the agent network, a list ``[width] * depth`` (as DQN's: the
        policy has one network), the same as ``hidden=width, n_hidden=depth``
        (:mod:`sb3_swarm.common.net_arch`). Give it or ``hidden`` / ``n_hidden``.
    hidden, n_hidden
        Width and depth of the agent network (``None``: 2 x 128 as the paper's networks).
    q_arch
        ``"per_task"`` (one shared scorer per task slot) or ``"mlp"``.
    normalization
        ``"layer"`` or ``"batch"`` (of the residual MLP).
    state_embed, mixing_embed, hypernet_embed
        Widths of the mixer's robot embedding, mixing layer and hypernetworks (QMIX: 32, 64).
    """

    def __init__(self, observation_space: spaces.Box, action_space: spaces.Discrete,
                 lr_schedule: Schedule, max_tasks: int, obs_alpha: int, hidden: int | None = None,
                 n_hidden: int | None = None, q_arch: str = "per_task", normalization: str = "layer",
                 state_embed: int = 64, mixing_embed: int = 32, hypernet_embed: int = 64,
                 optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
                 optimizer_kwargs: dict[str, Any] | None = None,
                 bind_distance: float = DEFAULT_BIND_DISTANCE,
                 net_arch: list[int] | None = None) -> None:
        if not isinstance(action_space, spaces.Discrete) or int(action_space.n) != max_tasks:
            raise ValueError(f"QMIX needs Discrete({max_tasks}) actions (action_type='discrete'), "
                             f"got {action_space}")
        super().__init__(observation_space, action_space, optimizer_class=optimizer_class,
                         optimizer_kwargs=optimizer_kwargs)
        self.max_tasks, self.obs_alpha = max_tasks, obs_alpha
        sizes = resolve_net_arch(net_arch, critic_key=None, policy=type(self).__name__,
                                 hidden=hidden, n_hidden=n_hidden)
        self.hidden, self.n_hidden, self.q_arch = sizes.hidden, sizes.n_hidden, q_arch
        self.normalization = normalization
        self.state_embed, self.mixing_embed = state_embed, mixing_embed
        self.hypernet_embed = hypernet_embed
        self.view = ObservationView(max_tasks, obs_alpha, observation_space.shape[0], bind_distance)
        self.obs_dim = observation_space.shape[0]
        self.q_net, self.q_net_target = self._make_q_net(), self._make_q_net()
        self.mixer, self.mixer_target = self._make_mixer(), self._make_mixer()
        self.q_net_target.load_state_dict(self.q_net.state_dict())
        self.mixer_target.load_state_dict(self.mixer.state_dict())
        self.q_net_target.train(False)
        self.mixer_target.train(False)
        self.optimizer = optimizer_class(self.trained_parameters(), lr=lr_schedule(1),
                                         **self.optimizer_kwargs)

    def _make_q_net(self) -> nn.Module:
        return AgentQNetwork(self.view, self.obs_dim, self.hidden, self.n_hidden,
                             self.normalization, self.q_arch)

    def _make_mixer(self) -> MonotonicMixer:
        return MonotonicMixer(self.obs_dim, self.state_embed, self.mixing_embed, self.hypernet_embed)

    def trained_parameters(self) -> list[nn.Parameter]:
        """What the optimizer updates (the targets are copies)."""
        return [*self.q_net.parameters(), *self.mixer.parameters()]

    def target_pairs(self) -> list[tuple[nn.Module, nn.Module]]:
        """(online, target) modules that the target update copies."""
        return [(self.q_net, self.q_net_target), (self.mixer, self.mixer_target)]

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(max_tasks=self.max_tasks, obs_alpha=self.obs_alpha, hidden=self.hidden,
                    n_hidden=self.n_hidden, q_arch=self.q_arch, normalization=self.normalization,
                    state_embed=self.state_embed, mixing_embed=self.mixing_embed,
                    hypernet_embed=self.hypernet_embed, bind_distance=self.view.bind_distance,
                    lr_schedule=self._dummy_schedule,
                    optimizer_class=self.optimizer_class, optimizer_kwargs=self.optimizer_kwargs)
        return data

    def training_q(self, obs: th.Tensor, actions: th.Tensor,
                   free: th.Tensor) -> tuple[th.Tensor, th.Tensor | None]:
        """(B, N) online Q-values of the robots' ``actions`` in a batch of swarm steps for the
        TD loss, run for the ``free`` robots only (the mixer reads no other: the bound get
        0), and an auxiliary loss to add to it (``None`` here; LINDA's awareness KL)."""
        chosen = self.q_net(obs[free], actions=actions[free])
        return chosen.new_zeros(free.shape).index_put(free.nonzero(as_tuple=True), chosen), None

    @th.no_grad()
    def double_q(self, obs: th.Tensor) -> th.Tensor:
        """(...) Q of the target agent network at the online network's greedy valid task, for
        (..., obs_dim) observations (the per-task features computed once for both)."""
        per_task = self.q_net.per_task(obs)
        greedy = masked_q(self.view, obs, self.q_net(obs, per_task=per_task)).argmax(-1)
        return self.q_net_target(obs, actions=greedy, per_task=per_task)

    def _predict(self, observation: th.Tensor, deterministic: bool = False) -> th.Tensor:
        """The greedy valid task of every robot (exploration is the algorithm's)."""
        return masked_q(self.view, observation, self.q_net(observation)).argmax(-1)

    def set_training_mode(self, mode: bool) -> None:
        self.q_net.train(mode)
        self.mixer.train(mode)
        self.training = mode


MlpPolicy = QMIXPolicy
