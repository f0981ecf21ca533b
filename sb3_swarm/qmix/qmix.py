"""QMIX (Rashid et al. 2018) on the joint replay buffer: a baseline of the paper's Table I."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch as th
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, Schedule
from stable_baselines3.common.utils import LinearSchedule, get_parameters_by_name, polyak_update

from sb3_swarm.common.buffers import JointSamples, uniform_valid_tasks
from sb3_swarm.common.off_policy import SwarmOffPolicyAlgorithm
from sb3_swarm.qmix.policies import QMIXPolicy


class QMIX(SwarmOffPolicyAlgorithm):
    """QMIX: a shared agent Q network, a monotonic mixer of the free robots' Q-values into
    Q_tot (:class:`~sb3_swarm.qmix.policies.MonotonicMixer`, any N), double-Q targets.

    The team reward of a swarm step is the sum of its robots' rewards; Q_tot regresses on
    ``sum_i r_i + gamma^k Q_tot'(s', argmax_a' Q_i(o'_i, a'))`` (the argmax of the online
    agent network, valued by the target networks). Bound robots are out of the mix: their
    effective action is their target and their Q-values get no gradient. The TD error is
    divided by N, so the loss is in per-robot units at every swarm size.

    Units as in SB3 (docs/design.md §4): ``total_timesteps``, ``learning_starts``, ``buffer_size``
    and ``target_update_interval`` count robot transitions; ``batch_size`` counts sampled
    swarm steps (each N transitions).

    :param policy: ``"MlpPolicy"`` or a :class:`QMIXPolicy` subclass
    :param env: a swarm VecEnv from :func:`sb3_swarm.make_swarm_vec_env` with
        ``action_type="discrete"`` (no observation normalisation)
    :param learning_rate: Adam learning rate of agent network and mixer (QMIX: 5e-4)
    :param buffer_size: replay capacity in robot transitions
    :param learning_starts: robot transitions collected with uniform valid tasks first
    :param batch_size: sampled swarm steps per gradient step (QMIX: 32 episodes)
    :param tau: target update coefficient (1.0: hard copies, as QMIX)
    :param gamma: discount factor
    :param train_freq: update every ``train_freq`` VecEnv steps
    :param gradient_steps: gradient steps per update (-1: as many as VecEnv steps collected)
    :param n_steps: rewards summed over up to ``n_steps`` swarm steps before bootstrapping
    :param target_update_interval: timesteps between target updates
    :param exploration_fraction: share of the training over which epsilon decays
    :param exploration_initial_eps: initial chance that a robot takes a uniform valid task
    :param exploration_final_eps: final epsilon (QMIX: 0.05)
    :param max_grad_norm: gradient-norm clip (QMIX: 10)
    :param stats_window_size: episodes averaged in the rollout logs
    :param tensorboard_log: tensorboard folder (None: no logging)
    :param policy_kwargs: extra :class:`QMIXPolicy` arguments (``net_arch``, ``hidden``, ``q_arch``, ...)
    :param verbose: 0 silent, 1 info, 2 debug
    :param seed: random seed of the networks, the exploration and the buffer sampling
    :param device: torch device
    :param _init_setup_model: build the networks at construction
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": QMIXPolicy}
    #: The name this class's zips carry.
    algo_name: ClassVar[str] = "qmix"
    action_type: ClassVar[str] = "discrete"
    policy: QMIXPolicy
    exploration_schedule: Schedule

    def __init__(
        self,
        policy: str | type[QMIXPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 5e-4,
        buffer_size: int = 1_000_000,
        learning_starts: int = 10_000,
        batch_size: int = 32,
        tau: float = 1.0,
        gamma: float = 0.99,
        train_freq: int | tuple[int, str] = 1,
        gradient_steps: int = 1,
        n_steps: int = 1,
        target_update_interval: int = 10_000,
        exploration_fraction: float = 0.3,
        exploration_initial_eps: float = 1.0,
        exploration_final_eps: float = 0.05,
        max_grad_norm: float = 10.0,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ) -> None:
        super().__init__(policy, env, learning_rate, buffer_size, learning_starts, batch_size,
                         tau, gamma, train_freq, gradient_steps, n_steps, max_grad_norm,
                         stats_window_size, tensorboard_log, policy_kwargs, verbose, seed, device)
        if not 0.0 <= exploration_final_eps <= exploration_initial_eps <= 1.0:
            raise ValueError("exploration epsilons must satisfy 0 <= exploration_final_eps <= "
                             f"exploration_initial_eps <= 1, got {exploration_final_eps} and "
                             f"{exploration_initial_eps}")
        if not isinstance(target_update_interval, int) or target_update_interval < 1:
            raise ValueError(f"target_update_interval={target_update_interval!r}: must be an "
                             "integer >= 1 (timesteps)")
        self.target_update_interval = target_update_interval
        self.exploration_fraction = exploration_fraction
        self.exploration_initial_eps = exploration_initial_eps
        self.exploration_final_eps = exploration_final_eps
        self.exploration_rate = exploration_initial_eps
        self._n_calls = 0
        if _init_setup_model:
            self._setup_model()

    # ------------------------------------------------------------------ setup
    def _setup_model(self) -> None:
        super()._setup_model()
        self.exploration_schedule = LinearSchedule(
            self.exploration_initial_eps, self.exploration_final_eps, self.exploration_fraction)

    # ------------------------------------------------------------------ acting
    def _sample_action(self, learning_starts: int, action_noise=None,
                       n_envs: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """A uniform valid task per robot during warm-up, then epsilon-greedy per robot."""
        valid = self.view.valid_tasks(th.as_tensor(self._last_obs)).cpu().numpy()
        uniform = uniform_valid_tasks(valid)
        if self.num_timesteps < learning_starts:
            return uniform, uniform
        explore = np.random.random(n_envs) < self.exploration_rate
        greedy, _ = self.predict(self._last_obs, deterministic=True)
        actions = np.where(explore, uniform, greedy)
        return actions, actions

    def _on_step(self) -> None:
        """After each VecEnv step: target update every ``target_update_interval`` timesteps,
        epsilon from its schedule."""
        self._n_calls += 1
        if self._n_calls % max(self.target_update_interval // self.n_envs, 1) == 0:
            for online, target in self.policy.target_pairs():
                polyak_update(online.parameters(), target.parameters(), self.tau)
                # BatchNorm running statistics are copied (SB3's DQN, GH issue #996)
                polyak_update(get_parameters_by_name(online, ["running_"]),
                              get_parameters_by_name(target, ["running_"]), 1.0)
        self.exploration_rate = self.exploration_schedule(self._current_progress_remaining)
        self.logger.record("rollout/exploration_rate", self.exploration_rate)

    # ------------------------------------------------------------------ training
    def train(self, gradient_steps: int, batch_size: int = 32) -> None:
        """TD regression of Q_tot on the team reward with double-Q targets."""
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        losses, auxiliary, q_totals = [], [], []
        for _ in range(gradient_steps):
            self._n_updates += 1
            data: JointSamples = self.replay_buffer.sample(batch_size)
            obs, next_obs = data.observations, data.next_observations
            free = self.view.free(obs)
            actions = self._effective_actions(obs, data.actions)
            with th.no_grad():
                next_free = self.view.free(next_obs)
                # the agent networks run for the free robots only: the mixer reads no other
                next_q = data.rewards.new_zeros(next_free.shape).index_put(
                    next_free.nonzero(as_tuple=True), self.policy.double_q(next_obs[next_free]))
                next_free = next_free.float()
                next_total = self.policy.mixer_target(next_q, next_obs, next_free)
                # a swarm step with every robot bound has no future (the episode ended)
                continues = (1.0 - data.terminated) * (next_free.sum(1) > 0).float()
                target = data.rewards.sum(1) + data.discounts * continues * next_total
            chosen, aux_loss = self.policy.training_q(obs, actions, free)
            q_total = self.policy.mixer(chosen, obs, free.float())
            td = (q_total - target) / obs.shape[1]
            loss = (data.weights * td.pow(2)).mean()
            if aux_loss is not None:
                loss = loss + aux_loss
                auxiliary.append(aux_loss.item())
            losses.append(self._optimizer_step(self.policy.optimizer, loss,
                                               self.policy.trained_parameters()))
            q_totals.append(q_total.mean().item())

        self._record(loss=losses, q_total=q_totals, auxiliary_loss=auxiliary)
