"""LIA_MADDPG: MADDPG with a shared critic on Local Information Aggregation (Algorithm 1)."""

from __future__ import annotations

import copy
from typing import Any, ClassVar

import numpy as np
import torch as th
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, Schedule
from stable_baselines3.common.utils import polyak_update
from torch.nn import functional as F

from sb3_swarm.common.buffers import JointSamples
from sb3_swarm.common.off_policy import SwarmOffPolicyAlgorithm
from sb3_swarm.common.torch_layers import SwarmActor
from sb3_swarm.lia_maddpg.policies import CRITIC_INPUTS, CriticBatch, LIACritic, LIAPolicy
from sb3_swarm.storage.metadata import ModelMismatchError


class LIA_MADDPG(SwarmOffPolicyAlgorithm):
    """LIA_MADDPG (paper section 3): a shared deterministic actor over task scores and a
    shared critic G(o_i, a_i, phi_i(o), phi_i(a)) on the locally related robots.

    Units as in SB3: ``total_timesteps``, ``learning_starts`` and ``buffer_size`` count robot
    transitions; ``batch_size`` counts sampled swarm steps (each N transitions).

    :param policy: ``"MlpPolicy"`` or a :class:`LIAPolicy` subclass
    :param env: a swarm VecEnv from :func:`sb3_swarm.make_swarm_vec_env` (continuous actions)
    :param learning_rate: critic learning rate (the paper: 1e-3)
    :param actor_learning_rate: actor learning rate (the paper: 2e-3)
    :param buffer_size: replay capacity in robot transitions
    :param learning_starts: robot transitions collected with uniform random scores first
    :param batch_size: sampled swarm steps per gradient step
    :param tau: soft update coefficient eta (the paper: 0.01)
    :param gamma: discount factor
    :param train_freq: update every ``train_freq`` VecEnv steps
    :param gradient_steps: gradient steps per update (-1: as many as VecEnv steps collected)
    :param n_steps: rewards summed over up to ``n_steps`` swarm steps before bootstrapping
    :param critic_input: ``"lia"``, ``"global_mean"``, ``"joint"`` (plain MADDPG) or ``"none"``
    :param critic_task_features: the critic also reads the per-task features of the task its
        action picks (this project's addition; ``False``: the paper's G(o, a, phi(o), phi(a)))
    :param critic_competition: the critic also reads how many free robots acting on that task
        are closer to it (this project's addition; not with ``"none"``); ``None``: only with
        ``"lia"``, as models saved before the option
    :param lia_alpha: nearest neighbours in the related set G_i
    :param lia_beta: exponent of eq. 16 (< 0: closer robots weigh more)
    :param exploration_sigma: std of the Gaussian noise added to the actor's scores each step
    :param exploration_epsilon: chance that a robot takes uniform random scores instead
    :param actor_update: ``"gumbel"`` (the paper's discrete MADDPG: the critic's Q of a
        straight-through Gumbel-softmax action) or ``"expected"`` (the expected Q over a
        softmax of every task, each scored by the critic; T critic passes, no critic gradient)
    :param gumbel_temperature: temperature of the Gumbel-softmax / softmax of the actor update
    :param entropy_coefficient: entropy bonus of the ``"expected"`` actor update
    :param logit_regularization: weight of the squared-logit penalty of the actor loss
    :param actor_learning_starts: timesteps before the actor is updated; until then only the
        critic learns (for fine-tuning an actor pre-trained by imitation, which updates through
        an untrained critic would undo)
    :param teacher_kl: weight of KL(teacher || actor) of the free robots' softmax choices in the
        actor loss (kickstarting); the teacher is a frozen copy of the actor as it was at its
        first update (after imitation: the imitation policy), saved with the model
    :param teacher_kl_decay: timesteps over which ``teacher_kl`` falls linearly to 0 from the
        teacher's copy (0: it stays)
    :param max_grad_norm: gradient clipping of actor and critic
    :param prioritized_replay: prioritised replay over swarm steps
    :param priority_alpha: priority exponent
    :param priority_beta: importance-weight exponent
    :param stats_window_size: episodes averaged in the rollout logs
    :param tensorboard_log: tensorboard folder (None: no logging)
    :param policy_kwargs: extra :class:`LIAPolicy` arguments (``net_arch``, ``normalization``, ...)
    :param verbose: 0 silent, 1 info, 2 debug
    :param seed: random seed of the networks, the exploration and the buffer sampling
    :param device: torch device
    :param _init_setup_model: build the networks at construction
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": LIAPolicy}
    algo_name: ClassVar[str] = "lia_maddpg"  # the name its zips carry (sb3_swarm.algorithms)
    action_type: ClassVar[str] = "continuous"  # per-task scores
    policy_parts: ClassVar[tuple[str, ...]] = ("actor", "actor_target", "critic", "critic_target",
                                               "view")
    optimizers: ClassVar[tuple[str, ...]] = ("actor.optimizer", "critic.optimizer")
    policy: LIAPolicy
    actor: SwarmActor
    actor_target: SwarmActor
    critic: LIACritic
    critic_target: LIACritic

    def __init__(
        self,
        policy: str | type[LIAPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 1e-3,
        actor_learning_rate: float = 2e-3,
        buffer_size: int = 1_000_000,
        learning_starts: int = 10_000,
        batch_size: int = 64,
        tau: float = 0.01,
        gamma: float = 0.95,
        train_freq: int | tuple[int, str] = 1,
        gradient_steps: int = 1,
        n_steps: int = 1,
        critic_input: str = "lia",
        critic_task_features: bool = True,
        critic_competition: bool | None = None,
        lia_alpha: int = 10,
        lia_beta: float = -1.0,
        exploration_sigma: float = 0.1,
        exploration_epsilon: float = 0.02,
        actor_update: str = "gumbel",
        gumbel_temperature: float = 1.0,
        entropy_coefficient: float = 0.01,
        logit_regularization: float = 1e-3,
        actor_learning_starts: int = 0,
        teacher_kl: float = 0.0,
        teacher_kl_decay: int = 0,
        max_grad_norm: float = 10.0,
        prioritized_replay: bool = False,
        priority_alpha: float = 0.6,
        priority_beta: float = 0.4,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ) -> None:
        if critic_input not in CRITIC_INPUTS:
            raise ValueError(f"critic_input={critic_input!r}: must be one of {CRITIC_INPUTS}")
        if critic_competition and critic_input == "none":
            raise ValueError("critic_competition counts other robots' actions: it needs "
                             "critic_input 'lia', 'global_mean' or 'joint', not 'none'")
        super().__init__(policy, env, learning_rate, buffer_size, learning_starts, batch_size,
                         tau, gamma, train_freq, gradient_steps, n_steps, max_grad_norm,
                         stats_window_size, tensorboard_log, policy_kwargs, verbose, seed, device)
        self.actor_learning_rate = actor_learning_rate
        self.critic_input = critic_input
        self.critic_task_features, self.critic_competition = critic_task_features, critic_competition
        self.lia_alpha, self.lia_beta = lia_alpha, lia_beta
        self.exploration_sigma, self.exploration_epsilon = exploration_sigma, exploration_epsilon
        if actor_update not in ("gumbel", "expected"):
            raise ValueError(f"actor_update={actor_update!r}: must be 'gumbel' or 'expected'")
        self.actor_update = actor_update
        self.gumbel_temperature = gumbel_temperature
        self.entropy_coefficient = entropy_coefficient
        self.logit_regularization = logit_regularization
        if isinstance(actor_learning_starts, bool) or not isinstance(actor_learning_starts, int) \
                or actor_learning_starts < 0:
            raise ValueError(f"actor_learning_starts={actor_learning_starts!r}: must be an integer >= 0")
        self.actor_learning_starts = actor_learning_starts
        if not teacher_kl >= 0 or isinstance(teacher_kl_decay, bool) or \
                not isinstance(teacher_kl_decay, int) or teacher_kl_decay < 0:
            raise ValueError(f"teacher_kl={teacher_kl!r}, teacher_kl_decay={teacher_kl_decay!r}: "
                             "must be >= 0 (and an integer number of timesteps)")
        self.teacher_kl, self.teacher_kl_decay = float(teacher_kl), teacher_kl_decay
        self.teacher_start: int | None = None  # the timestep of the teacher's copy
        self.prioritized_replay = prioritized_replay
        self.priority_alpha, self.priority_beta = priority_alpha, priority_beta
        if _init_setup_model:
            self._setup_model()

    # ------------------------------------------------------------------ setup
    def _policy_options(self) -> dict[str, Any]:
        trained, n_robots = self.swarm_metadata["trained_n_robots"], self.n_robots
        if self.critic_input == "joint" and self.env is not None and trained != n_robots:
            raise ModelMismatchError(f"a joint-critic (MADDPG) model is built for n_robots="
                                     f"{trained}; the env has {n_robots}")
        options = {"actor_learning_rate": self.actor_learning_rate,
                   "critic_input": self.critic_input, "lia_alpha": self.lia_alpha,
                   "lia_beta": self.lia_beta, "critic_task_features": self.critic_task_features,
                   "critic_competition": self.critic_competition}
        if self.critic_input == "joint":
            options["n_robots"] = trained
        return options

    def _replay_options(self) -> dict[str, Any]:
        return {"prioritized": self.prioritized_replay, "priority_alpha": self.priority_alpha,
                "priority_beta": self.priority_beta}

    def _setup_model(self) -> None:
        super()._setup_model()
        self.teacher = None if self.teacher_start is None else self._frozen_copy(self.actor)

    @staticmethod
    def _frozen_copy(actor: SwarmActor) -> SwarmActor:
        teacher = copy.deepcopy(actor).train(False)
        teacher.optimizer = None
        return teacher.requires_grad_(False)

    def _teacher_weight(self) -> float:
        """The weight of the KL term now (``teacher_kl``, decayed); takes the teacher's copy
        of the actor at its first update."""
        if self.teacher_kl == 0.0:
            return 0.0
        if self.teacher is None:
            self.teacher, self.teacher_start = self._frozen_copy(self.actor), self.num_timesteps
        if self.teacher_kl_decay == 0:
            return self.teacher_kl
        elapsed = self.num_timesteps - self.teacher_start
        return self.teacher_kl * max(0.0, 1.0 - elapsed / self.teacher_kl_decay)

    def _teacher_kl(self, obs: th.Tensor, per_task: th.Tensor, logits: th.Tensor,
                    free: th.Tensor) -> th.Tensor:
        """Mean over the ``free`` robots of (B, N) swarm steps of KL(teacher || actor) between
        softmax(logits / temperature) over the valid tasks (``logits``: the free robots')."""
        with th.no_grad():
            teacher = self.teacher.logits(obs, per_task, where=free)
            teacher = th.log_softmax(teacher / self.gumbel_temperature, -1)
        mine = th.log_softmax(logits / self.gumbel_temperature, -1)
        valid = th.isfinite(logits)
        return th.where(valid, teacher.exp() * (teacher - mine), 0.0).sum(-1).mean()

    # ------------------------------------------------------------------ acting
    def _sample_action(self, learning_starts: int, action_noise=None,
                       n_envs: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """Scores for every robot: uniform during warm-up, then the actor's scores plus
        Gaussian noise, with an ``exploration_epsilon`` chance of uniform scores."""
        shape = (n_envs, self.action_space.shape[0])
        uniform = np.random.uniform(-1.0, 1.0, shape).astype(np.float32)
        if self.num_timesteps < learning_starts:
            return uniform, uniform
        scores, _ = self.predict(self._last_obs, deterministic=True)
        noisy = np.clip(scores + self.exploration_sigma * np.random.randn(*shape), -1.0, 1.0)
        explore = np.random.random(n_envs) < self.exploration_epsilon
        actions = np.where(explore[:, None], uniform, noisy).astype(np.float32)
        return actions, actions

    # ------------------------------------------------------------------ training
    def _choices(self, obs: th.Tensor, scores: th.Tensor) -> th.Tensor:
        """(B, N) each robot's argmax over its valid tasks of stored scores."""
        return scores.masked_fill(~self.view.valid_tasks(obs), -float("inf")).argmax(-1)

    def _gumbel_q(self, batch: CriticBatch, logits: th.Tensor, free: th.Tensor) -> th.Tensor:
        """(F,) Q of each free robot's straight-through Gumbel-softmax action (``logits``: the
        free robots'), the others' kept (discrete MADDPG)."""
        own = F.gumbel_softmax(logits, tau=self.gumbel_temperature, hard=True)
        index = free.nonzero(as_tuple=True)
        rows = batch.actions.index_put(index, own.argmax(-1))
        rows_onehot = batch.onehot.index_put(index, own)
        return self.critic.score(batch, rows[..., None], rows_onehot[:, :, None], where=free)[:, 0]

    def _expected_q(self, batch: CriticBatch, logits: th.Tensor, free: th.Tensor) -> th.Tensor:
        """(F,) expected advantage of each free robot under softmax(logits / temperature) over
        every task (``logits``: the free robots'), each task's Q scored by the critic with the
        others' actions kept, plus a small entropy bonus; the critic is not differentiated."""
        n_tasks = logits.shape[-1]
        with th.no_grad():
            every_task = th.arange(n_tasks, device=logits.device).expand(*free.shape, n_tasks)
            rows = th.where(free[..., None], every_task, batch.actions[..., None])
            q_all = self.critic.score(batch, rows, where=free).masked_fill(~th.isfinite(logits), 0.0)
            advantage = q_all - q_all.max(-1, keepdim=True).values
        probs = th.softmax(logits / self.gumbel_temperature, -1)
        entropy = -(probs * th.log(probs.clamp_min(1e-8))).sum(-1)
        return (probs * advantage).sum(-1) + self.entropy_coefficient * entropy

    @th.no_grad()
    def _target_q(self, data: JointSamples, actions: th.Tensor) -> th.Tensor:
        """(B, N) Bellman targets (eq. 18-19): the target critic at the next step, its context
        (related sets, eq. 14-16) recomputed from the next positions and the next actions;
        the target actor and critic run for the robots still free there."""
        next_obs = data.next_observations
        per_task = self.view.per_task(next_obs)
        free = self.view.free(next_obs)
        # the effective actions: the target actor's choices for the robots still free
        choices = self.actor_target.logits(next_obs, per_task, where=free).argmax(-1)
        next_actions = self.view.own_target(next_obs).index_put(free.nonzero(as_tuple=True), choices)
        batch = self.critic_target.encode(next_obs, next_actions, per_task=per_task)
        # a robot that binds earns nothing more: its own episode ends there
        continues = free & (data.terminated[:, None] == 0)
        next_q = th.zeros_like(data.rewards).index_put(
            continues.nonzero(as_tuple=True),
            self.critic_target.score(batch, next_actions[..., None], where=continues)[:, 0])
        return self._bellman_targets(data, next_q)

    def _actor_step(self, obs: th.Tensor, actions: th.Tensor, per_task: th.Tensor,
                    geometry, free: th.Tensor) -> float:
        """One actor update through the critic (``actor_update``) on the free robots (whose
        actions are their choices); returns the actor loss."""
        logits = self.actor.logits(obs, per_task, where=free)
        with th.no_grad():  # the critic after its step, without gradients of its own
            batch = self.critic.encode(obs, actions, geometry, per_task)
        if self.actor_update == "expected":
            actor_objective = self._expected_q(batch, logits, free)
        else:
            actor_objective = self._gumbel_q(batch, logits, free)
        finite_logits = logits.masked_fill(~th.isfinite(logits), 0.0)
        actor_loss = -actor_objective.mean() + self.logit_regularization * finite_logits.pow(2).mean()
        kl_weight = self._teacher_weight()
        if kl_weight > 0:
            actor_loss = actor_loss + kl_weight * self._teacher_kl(obs, per_task, logits, free)
        return self._optimizer_step(self.actor.optimizer, actor_loss, self.actor.parameters())

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """Algorithm 1: critic on the Bellman target of eq. 18, actor through the critic; every
        loss is over the robots free at the sampled step (a bound robot's episode is over)."""
        self.policy.set_training_mode(True)
        self._update_learning_rate([self.critic.optimizer])
        critic_losses, actor_losses, q_values = [], [], []
        for _ in range(gradient_steps):
            self._n_updates += 1
            data: JointSamples = self.replay_buffer.sample(batch_size)
            obs = data.observations
            free = self.view.free(obs)
            if not free.any():
                continue
            actions = self._effective_actions(obs, data.actions)
            target_q = self._target_q(data, actions)[free]
            per_task = self.view.per_task(obs)
            geometry = self.critic.geometry(obs)
            batch = self.critic.encode(obs, actions, geometry, per_task)
            q = self.critic.score(batch, actions[..., None], where=free)[:, 0]
            td = q - target_q
            weights = data.weights[:, None].expand_as(free)[free]
            critic_loss = (weights * td.pow(2)).mean()
            critic_losses.append(self._optimizer_step(self.critic.optimizer, critic_loss,
                                                      self.critic.parameters()))
            q_values.append(q.mean().item())
            if self.prioritized_replay:
                step = free.nonzero(as_tuple=True)[0]
                step_td = th.zeros(len(obs), device=td.device).index_add_(0, step, td.detach().abs())
                step_td = step_td / free.sum(1).clamp_min(1)
                self.replay_buffer.update_priorities(data.indices, step_td.cpu().numpy())

            if self.num_timesteps >= self.actor_learning_starts:
                actor_losses.append(self._actor_step(obs, actions, per_task, geometry, free))
            polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
            polyak_update(self.actor.parameters(), self.actor_target.parameters(), self.tau)

        self._record(critic_loss=critic_losses, q_value=q_values, actor_loss=actor_losses)

    # ------------------------------------------------------------------ save / load
    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "teacher"]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        saved, _ = super()._get_torch_save_params()
        return [*saved, *([] if self.teacher_start is None else ["teacher"])], []
