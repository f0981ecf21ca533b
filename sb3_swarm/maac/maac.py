"""MAAC and LIA_MAAC: Actor-Attention-Critic (Iqbal & Sha 2019) on the swarm.

A shared soft (entropy-regularised) discrete actor pi(a|o_i) and a shared attention critic
Q(o, a_-i, a) that scores every choice of robot i, so the actor follows MAAC's counterfactual
advantage Q(a_i) - sum_a pi(a|o_i) Q(a). Off-policy on whole swarm steps (the joint replay
buffer of LIA_MADDPG); a bound robot's effective action is its target and its transitions
are left out of the losses.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch as th
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, Schedule
from stable_baselines3.common.utils import polyak_update

from sb3_swarm.common.buffers import JointSamples, uniform_valid_tasks
from sb3_swarm.common.off_policy import SwarmOffPolicyAlgorithm
from sb3_swarm.common.torch_layers import SwarmActor
from sb3_swarm.maac.policies import ATTENTIONS, AttentionCritic, MAACPolicy, log_softmax_of


class MAAC(SwarmOffPolicyAlgorithm):
    """MAAC: a shared soft actor and a shared multi-head attention critic over the other robots.

    Units as in SB3: ``total_timesteps``, ``learning_starts`` and ``buffer_size`` count robot
    transitions; ``batch_size`` counts sampled swarm steps (each N transitions).

    :param policy: ``"MlpPolicy"`` or a :class:`MAACPolicy` subclass
    :param env: a swarm VecEnv from :func:`sb3_swarm.make_swarm_vec_env` with
        ``action_type="discrete"``
    :param learning_rate: critic learning rate (the paper: 1e-3)
    :param actor_learning_rate: actor learning rate (the paper: 2e-3)
    :param buffer_size: replay capacity in robot transitions
    :param learning_starts: robot transitions collected with uniform valid tasks first
    :param batch_size: sampled swarm steps per gradient step
    :param tau: soft update coefficient eta (the paper: 0.01)
    :param gamma: discount factor
    :param train_freq: update every ``train_freq`` VecEnv steps
    :param gradient_steps: gradient steps per update (-1: as many as VecEnv steps collected)
    :param n_steps: rewards summed over up to ``n_steps`` swarm steps before bootstrapping
    :param ent_coef: entropy temperature of the soft actor and of the soft value target
        (MAAC: 1 with rewards scaled by 100, i.e. 0.01)
    :param attention: ``"dense"`` (MAAC, all other robots) or ``"lia"`` (the related set G_i);
        ``None``: the class default
    :param attention_heads: heads of the critic's attention (MAAC: 4)
    :param lia_alpha: nearest robots in the related set G_i (``"lia"``)
    :param lia_beta: exponent of eq. 16 (< 0: closer robots weigh more)
    :param logit_regularization: weight of the squared-logit penalty of the actor loss (MAAC: 1e-3)
    :param max_grad_norm: gradient clipping of actor and critic
    :param stats_window_size: episodes averaged in the rollout logs
    :param tensorboard_log: tensorboard folder (None: no logging)
    :param policy_kwargs: extra :class:`MAACPolicy` arguments (``net_arch``, ``hidden``, ``actor_hidden``...)
    :param verbose: 0 silent, 1 info, 2 debug
    :param seed: random seed of the networks, the action sampling and the buffer sampling
    :param device: torch device
    :param _init_setup_model: build the networks at construction
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": MAACPolicy}
    algo_name: ClassVar[str] = "maac"  # the name its zips carry (sb3_swarm.algorithms)
    default_attention: ClassVar[str] = "dense"
    action_type: ClassVar[str] = "discrete"
    policy_parts: ClassVar[tuple[str, ...]] = ("actor", "actor_target", "critic", "critic_target",
                                               "view")
    optimizers: ClassVar[tuple[str, ...]] = ("actor.optimizer", "critic.optimizer")
    policy: MAACPolicy
    actor: SwarmActor
    actor_target: SwarmActor
    critic: AttentionCritic
    critic_target: AttentionCritic

    def __init__(
        self,
        policy: str | type[MAACPolicy],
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
        ent_coef: float = 0.01,
        attention: str | None = None,
        attention_heads: int = 4,
        lia_alpha: int = 10,
        lia_beta: float = -1.0,
        logit_regularization: float = 1e-3,
        max_grad_norm: float = 10.0,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ) -> None:
        attention = attention or self.default_attention
        if attention not in ATTENTIONS:
            raise ValueError(f"attention={attention!r}: must be one of {ATTENTIONS}")
        if ent_coef < 0:
            raise ValueError(f"ent_coef={ent_coef!r}: must be >= 0")
        super().__init__(policy, env, learning_rate, buffer_size, learning_starts, batch_size,
                         tau, gamma, train_freq, gradient_steps, n_steps, max_grad_norm,
                         stats_window_size, tensorboard_log, policy_kwargs, verbose, seed, device)
        self.actor_learning_rate, self.ent_coef = actor_learning_rate, ent_coef
        self.attention, self.attention_heads = attention, attention_heads
        self.lia_alpha, self.lia_beta = lia_alpha, lia_beta
        self.logit_regularization = logit_regularization
        if _init_setup_model:
            self._setup_model()

    # ------------------------------------------------------------------ setup
    def _policy_options(self) -> dict[str, Any]:
        return {"actor_learning_rate": self.actor_learning_rate, "attention": self.attention,
                "attention_heads": self.attention_heads, "lia_alpha": self.lia_alpha,
                "lia_beta": self.lia_beta}

    # ------------------------------------------------------------------ acting
    def _sample_action(self, learning_starts: int, action_noise=None,
                       n_envs: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """A uniform valid task per robot during warm-up, then a draw from the actor."""
        if self.num_timesteps < learning_starts:
            valid = self.view.valid_tasks(th.as_tensor(self._last_obs)).numpy()
            actions = uniform_valid_tasks(valid)
        else:
            actions, _ = self.predict(self._last_obs, deterministic=False)
        return actions, actions

    # ------------------------------------------------------------------ training
    @th.no_grad()
    def _target_q(self, data: JointSamples) -> th.Tensor:
        """(B, N) soft TD targets; the target actor and the Q head run for the robots free at
        the next step (a robot that binds earns nothing more: its own episode ends there),
        the target critic's attention over every robot."""
        next_obs = data.next_observations
        free = self.view.free(next_obs)
        index = free.nonzero(as_tuple=True)
        per_task = self.view.per_task(next_obs)
        log_probs = self.policy.log_probs(self.actor_target, next_obs[free], per_task[free])
        choices = self.policy.sample(log_probs.new_zeros(*free.shape, log_probs.shape[-1])
                                     .index_put(index, log_probs))  # one draw per robot
        mixed, tasks = self.critic_target.context(next_obs, self._effective(next_obs, choices), per_task)
        next_q = self.critic_target.score(mixed[free], tasks[free])
        next_v = th.zeros_like(data.rewards).index_put(
            index, (log_probs.exp() * (next_q - self.ent_coef * log_probs)).sum(-1))
        return self._bellman_targets(data, next_v)

    def _critic_step(self, obs: th.Tensor, actions: th.Tensor, per_task: th.Tensor,
                     target_q: th.Tensor, free: th.Tensor, n_free: th.Tensor) -> tuple[float, float]:
        """One critic update on the Q of the taken actions only; returns loss and mean Q."""
        mixed, tasks = self.critic.context(obs, actions, per_task)
        chosen = tasks.gather(-2, actions[..., None, None].expand(-1, -1, 1, tasks.shape[-1]))
        q = self.critic.score(mixed, chosen)[..., 0]
        critic_loss = (free * (q - target_q).pow(2)).sum() / n_free
        loss = self._optimizer_step(self.critic.optimizer, critic_loss, self.critic.parameters())
        return loss, ((q * free).sum() / n_free).item()

    def _actor_step(self, obs: th.Tensor, per_task: th.Tensor, free: th.Tensor,
                    n_free: th.Tensor) -> tuple[float, float]:
        """One actor update on the counterfactual advantage (the critic after its step, its
        Q head on the free robots); one actor pass gives the policy and the logits of the
        regularisation. Returns loss and mean entropy."""
        logits = self.actor.logits(obs, per_task)
        log_probs = log_softmax_of(logits)
        mask = free > 0
        with th.no_grad():
            probs = log_probs.exp()
            sampled = self._effective(obs, self.policy.sample(log_probs))
            mixed, tasks = self.critic.context(obs, sampled, per_task)
            q_all = self.critic.score(mixed[mask], tasks[mask])
            baseline = (probs[mask] * q_all).sum(-1)  # b = sum_a pi(a|o_i) Q(o, a_-i, a)
            advantage = th.zeros_like(free).index_put(
                mask.nonzero(as_tuple=True), q_all.gather(-1, sampled[mask][..., None])[..., 0] - baseline)
        log_pi = log_probs.gather(-1, sampled[..., None])[..., 0]
        actor_loss = (free * log_pi * (self.ent_coef * log_pi - advantage).detach()).sum() / n_free
        actor_loss = actor_loss + self.logit_regularization * \
            logits.masked_fill(~th.isfinite(logits), 0.0).pow(2).mean()
        loss = self._optimizer_step(self.actor.optimizer, actor_loss, self.actor.parameters())
        entropy = -(free * (probs * log_probs.detach()).sum(-1)).sum() / n_free
        return loss, entropy.item()

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """Soft TD targets for the attention critic, counterfactual-advantage actor updates;
        the per-task features of each sampled batch are computed once."""
        self.policy.set_training_mode(True)
        self._update_learning_rate([self.critic.optimizer])
        critic_losses, actor_losses, q_values, entropies = [], [], [], []
        for _ in range(gradient_steps):
            self._n_updates += 1
            data: JointSamples = self.replay_buffer.sample(batch_size)
            obs = data.observations
            free = self.view.free(obs).float()
            n_free = free.sum().clamp_min(1.0)
            actions = self._effective_actions(obs, data.actions)
            per_task = self.view.per_task(obs)
            critic_loss, q_value = self._critic_step(obs, actions, per_task, self._target_q(data),
                                                     free, n_free)
            actor_loss, entropy = self._actor_step(obs, per_task, free, n_free)
            polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
            polyak_update(self.actor.parameters(), self.actor_target.parameters(), self.tau)
            critic_losses.append(critic_loss)
            actor_losses.append(actor_loss)
            q_values.append(q_value)
            entropies.append(entropy)

        self._record(critic_loss=critic_losses, actor_loss=actor_losses, q_value=q_values,
                     entropy=entropies)


class LIA_MAAC(MAAC):
    """MAAC whose critic attends only to the LIA related set G_i, with the eq. 16 weights as a
    log-prior on the attention logits (``attention="lia"``); its cost grows with N x |G_i|."""

    algo_name: ClassVar[str] = "lia_maac"
    default_attention: ClassVar[str] = "lia"
