"""MAPPO and LIA_MAPPO: PPO with a shared masked actor and a centralised value function.

The rollout is joint: sub-env ``c * N + i`` of the swarm VecEnv is robot ``i`` of swarm copy
``c``, so each step's observations reshape to (copies, N, obs_dim) and the value context of
every robot (pooled global state, or LIA aggregates) is computed from its copy at acting
time and stored with the transition. The practices that make MAPPO work are on by default:
value normalisation (PopArt-style running statistics), advantage normalisation and a clipped
value loss (``clip_range_vf``, in normalised units). Bound robots are out of the learning
problem: their value is 0 (a robot that binds earns nothing more) and their transitions are
left out of the minibatches.
"""

from __future__ import annotations

import warnings
from typing import Any, ClassVar, NamedTuple, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import explained_variance, obs_as_tensor
from stable_baselines3.common.vec_env import VecEnv

from sb3_swarm.common.loading import SwarmLoadMixin
from sb3_swarm.mappo.policies import CENTRALIZED_VALUES, MAPPOPolicy, context_size

SelfMAPPO = TypeVar("SelfMAPPO", bound="MAPPO")
#: Robot pairs (swarm steps x N x N) per chunk of a rollout's batched value evaluation.
EVALUATION_PAIRS = 1 << 17
#: The minibatch statistics logged (means over the minibatches), by their logger keys.
MINIBATCH_STATS = {"policy_loss": "policy_gradient_loss", "value_loss": "value_loss",
                   "entropy_loss": "entropy_loss", "clip_fraction": "clip_fraction",
                   "approx_kl": "approx_kl"}


class MAPPORolloutSamples(NamedTuple):
    observations: th.Tensor
    actions: th.Tensor
    old_values: th.Tensor
    old_log_prob: th.Tensor
    advantages: th.Tensor
    returns: th.Tensor
    contexts: th.Tensor
    per_task: th.Tensor | None


class MAPPORolloutBuffer(RolloutBuffer):
    """SB3's rollout buffer plus each transition's value context, free flag and the actor's
    per-task features; minibatches are drawn from the transitions of free robots only.

    Steps are added without their values: the policy does not change while it collects, so
    the values, contexts and free flags of the whole rollout are set at its end, at once
    (:meth:`set_values`). The per-task features the actor scored each step on are kept when
    given (so that the updates do not recompute them).

    Parameters
    ----------
    context_dim
        Width of a robot's value context.
    (others)
        As :class:`~stable_baselines3.common.buffers.RolloutBuffer`.
    """

    contexts: np.ndarray
    free: np.ndarray
    per_task: np.ndarray | None

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        gae_lambda: float = 1,
        gamma: float = 0.99,
        n_envs: int = 1,
        context_dim: int = 0,
    ) -> None:
        self.context_dim = context_dim
        super().__init__(buffer_size, observation_space, action_space, device, gae_lambda, gamma,
                         n_envs)

    def reset(self) -> None:
        self.contexts = np.zeros((self.buffer_size, self.n_envs, self.context_dim), dtype=np.float32)
        self.free = np.zeros((self.buffer_size, self.n_envs), dtype=bool)
        self.per_task = None  # allocated by the first step that brings them
        super().reset()

    def add(self, obs, action, reward, episode_start, log_prob, *,
            per_task: th.Tensor | None = None) -> None:  # type: ignore[override]
        """Add one step (with the actor's (n_envs, max_tasks, per_task_input) features, or
        ``None``); its values come with :meth:`set_values` once the rollout is full."""
        if per_task is not None:
            if self.per_task is None:
                self.per_task = np.zeros((self.buffer_size, *per_task.shape), dtype=np.float32)
            self.per_task[self.pos] = per_task.cpu().numpy()
        super().add(obs, action, reward, episode_start, th.zeros(self.n_envs), log_prob)

    def set_values(self, values: th.Tensor, contexts: th.Tensor, free: th.Tensor) -> None:
        """Set the (buffer_size, n_envs) values and free flags and the (buffer_size, n_envs,
        context_dim) value contexts of every step (before the returns are computed)."""
        self.values[:] = values.cpu().numpy()
        self.contexts[:] = contexts.cpu().numpy()
        self.free[:] = free.cpu().numpy()

    def get(self, batch_size: int | None = None):  # type: ignore[override]
        assert self.full, "the rollout buffer is not full"
        if not self.generator_ready:
            names = ["observations", "actions", "values", "log_probs", "advantages", "returns",
                     "contexts"] + ([] if self.per_task is None else ["per_task"])
            for name in names:
                self.__dict__[name] = self.swap_and_flatten(self.__dict__[name])
            self.free = self.free.swapaxes(0, 1).reshape(-1)
            self.generator_ready = True
        indices = np.flatnonzero(self.free)
        if indices.size == 0:
            return
        indices = np.random.permutation(indices)
        batch_size = indices.size if batch_size is None else batch_size
        for start in range(0, indices.size, batch_size):
            yield self._get_samples(indices[start:start + batch_size])

    def _get_samples(self, batch_inds: np.ndarray, env=None) -> MAPPORolloutSamples:  # type: ignore[override]
        def rows(array: np.ndarray) -> th.Tensor:  # np.take: twice as fast as fancy indexing
            return self.to_torch(array.take(batch_inds, axis=0))

        data = (self.observations, self.actions, self.values[:, 0], self.log_probs[:, 0],
                self.advantages[:, 0], self.returns[:, 0], self.contexts)
        return MAPPORolloutSamples(*map(rows, data),
                                   None if self.per_task is None else rows(self.per_task))


class MAPPO(SwarmLoadMixin, PPO):
    """MAPPO: PPO with a shared actor on o_i and a centralised value function.

    ``centralized_value="global"`` (MAPPO) feeds the value head o_i with the mean and max
    of the copy's observations; ``"lia"`` (:class:`LIA_MAPPO`) o_i with the LIA aggregates
    phi_i(o), phi_i(a) of the related robots. Both sizes are independent of N, so a model
    runs and trains at any swarm size.

    Units as in SB3: ``total_timesteps`` counts robot transitions, ``n_steps`` VecEnv steps
    (swarm steps) per rollout, ``batch_size`` transitions per minibatch (drawn from free
    robots' transitions only).

    :param policy: ``"MlpPolicy"`` or a :class:`MAPPOPolicy` subclass
    :param env: a swarm VecEnv from :func:`sb3_swarm.make_swarm_vec_env` with
        ``action_type="discrete"`` (no observation normalisation)
    :param learning_rate: Adam learning rate (actor and value head)
    :param n_steps: swarm steps per rollout (150: one episode at the default ``max_cycles``)
    :param batch_size: transitions per minibatch
    :param n_epochs: passes over the rollout
    :param gamma: discount factor
    :param gae_lambda: GAE lambda
    :param clip_range: PPO ratio clipping
    :param clip_range_vf: value clipping around the rollout's values, in normalised units
        (``None``: unclipped); the loss is the max of the clipped and unclipped errors
    :param normalize_advantage: normalise advantages per minibatch
    :param ent_coef: entropy bonus
    :param vf_coef: weight of the value loss
    :param max_grad_norm: gradient-norm clip, applied to actor and value head separately
    :param target_kl: early-stopping KL (``None``: off)
    :param centralized_value: ``"global"`` or ``"lia"``; ``None``: the class default
    :param lia_alpha: nearest robots in the related set G_i (``"lia"``)
    :param lia_beta: exponent of eq. 16 (< 0: closer robots weigh more)
    :param value_normalization: learn values in normalised units (running mean/std of the
        value targets, PopArt-style output preservation)
    :param value_norm_beta: decay of the normaliser's running moments per rollout
    :param actor_learning_starts: timesteps before the policy loss is applied; until then only
        the value function learns (for fine-tuning an actor pre-trained by imitation, whose
        choices a random value function would otherwise undo)
    :param stats_window_size: episodes averaged in the rollout logs
    :param tensorboard_log: tensorboard folder (None: no logging)
    :param policy_kwargs: extra :class:`MAPPOPolicy` arguments (``net_arch``, ``hidden``, ``actor_arch``, ...)
    :param verbose: 0 silent, 1 info, 2 debug
    :param seed: random seed
    :param device: torch device
    :param _init_setup_model: build the networks at construction
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": MAPPOPolicy}
    algo_name: ClassVar[str] = "mappo"  # the name its zips carry (sb3_swarm.algorithms)
    action_type: ClassVar[str] = "discrete"
    default_centralized_value: ClassVar[str] = "global"
    policy: MAPPOPolicy
    rollout_buffer: MAPPORolloutBuffer

    def __init__(
        self,
        policy: str | type[MAPPOPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 5e-4,
        n_steps: int = 150,
        batch_size: int = 1024,
        n_epochs: int = 5,
        gamma: float = 0.99,
        gae_lambda: float = 0.95,
        clip_range: float | Schedule = 0.2,
        clip_range_vf: float | Schedule | None = 0.2,
        normalize_advantage: bool = True,
        ent_coef: float = 0.01,
        vf_coef: float = 0.5,
        max_grad_norm: float = 0.5,
        target_kl: float | None = None,
        centralized_value: str | None = None,
        lia_alpha: int = 10,
        lia_beta: float = -1.0,
        value_normalization: bool = True,
        value_norm_beta: float = 0.95,
        actor_learning_starts: int = 0,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ) -> None:
        centralized_value = centralized_value or self.default_centralized_value
        if centralized_value not in CENTRALIZED_VALUES:
            raise ValueError(f"centralized_value={centralized_value!r}: must be one of "
                             f"{CENTRALIZED_VALUES}")
        if env is not None and not isinstance(env, str):
            self._swarm_config_of(env)
        with warnings.catch_warnings():
            # PPO's advice on batch_size against n_steps * n_envs does not apply: MAPPO's
            # minibatches are drawn from the free robots' transitions only
            warnings.filterwarnings("ignore", message=".*mini-batch size.*")
            super().__init__(
                policy, env, learning_rate=learning_rate, n_steps=n_steps, batch_size=batch_size,
                n_epochs=n_epochs, gamma=gamma, gae_lambda=gae_lambda, clip_range=clip_range,
                clip_range_vf=clip_range_vf, normalize_advantage=normalize_advantage,
                ent_coef=ent_coef, vf_coef=vf_coef, max_grad_norm=max_grad_norm,
                target_kl=target_kl, stats_window_size=stats_window_size,
                tensorboard_log=tensorboard_log, policy_kwargs=policy_kwargs, verbose=verbose,
                seed=seed, device=device, _init_setup_model=False)
        self.centralized_value = centralized_value
        self.lia_alpha, self.lia_beta = lia_alpha, lia_beta
        self.value_normalization = value_normalization
        self.value_norm_beta = value_norm_beta
        if isinstance(actor_learning_starts, bool) or not isinstance(actor_learning_starts, int) \
                or actor_learning_starts < 0:
            raise ValueError(f"actor_learning_starts={actor_learning_starts!r}: must be an integer >= 0")
        self.actor_learning_starts = actor_learning_starts
        if _init_setup_model:
            self._setup_model()

    # ------------------------------------------------------------------ setup
    def _setup_model(self) -> None:
        self._bind_swarm_metadata()
        max_tasks = self.swarm_metadata["max_tasks"]
        self.policy_kwargs = {**self.policy_kwargs, **self._observation_kwargs(),
                              "centralized_value": self.centralized_value,
                              "lia_alpha": self.lia_alpha, "lia_beta": self.lia_beta,
                              "value_norm_beta": self.value_norm_beta}
        self.rollout_buffer_class = MAPPORolloutBuffer
        self.rollout_buffer_kwargs = {"context_dim": context_size(
            self.centralized_value, self.observation_space.shape[0], max_tasks)}
        super()._setup_model()

    # ------------------------------------------------------------------ rollouts
    def _joint(self, obs: th.Tensor) -> th.Tensor:
        """(copies * N, ...) -> (copies, N, ...)."""
        return obs.reshape(-1, self.n_robots, *obs.shape[1:])

    def _terminal_values(self, dones: np.ndarray, infos: list[dict]) -> dict[int, float]:
        """Values of the terminal observations of time-limit-truncated robots, computed with
        the contexts of their whole swarm copy (all its robots end together)."""
        truncated = [i for i in np.flatnonzero(dones)
                     if infos[i].get("TimeLimit.truncated", False)
                     and infos[i].get("terminal_observation") is not None]
        if not truncated:
            return {}
        n = self.n_robots
        copies = sorted({i // n for i in truncated})
        joint = []
        for copy in copies:
            rows = []
            for robot in range(copy * n, (copy + 1) * n):
                terminal = infos[robot].get("terminal_observation")
                rows.append(terminal if terminal is not None else self._last_obs[robot])
            joint.append(np.stack(rows))
        with th.no_grad():
            values = self.policy.joint_values(obs_as_tensor(np.stack(joint), self.device))
        values = values.cpu().numpy()
        return {i: float(values[copies.index(i // n), i % n]) for i in truncated}

    def collect_rollouts(self, env: VecEnv, callback: BaseCallback,
                         rollout_buffer: RolloutBuffer, n_rollout_steps: int) -> bool:
        """Collect ``n_rollout_steps`` joint swarm steps; each robot's value context comes from
        the observations of its copy at the same step. Acting needs the actor only: the values
        and contexts of every step are computed once the rollout is full
        (:meth:`_evaluate_rollout`), with the same policy."""
        assert self._last_obs is not None, "No previous observation was provided"
        self.policy.set_training_mode(False)
        n_steps = 0
        rollout_buffer.reset()
        callback.on_rollout_start()
        while n_steps < n_rollout_steps:
            with th.no_grad():
                obs_tensor = obs_as_tensor(self._last_obs, self.device)
                per_task = self.policy.per_task(obs_tensor)
                actions, log_probs = self.policy.act(obs_tensor, per_task)
            actions = actions.cpu().numpy()
            new_obs, rewards, dones, infos = env.step(actions)
            self.num_timesteps += env.num_envs
            callback.update_locals(locals())
            if not callback.on_step():
                return False
            self._update_info_buffer(infos, dones)
            n_steps += 1
            # bootstrap time-limit truncation with the value of the terminal observation
            for index, value in self._terminal_values(dones, infos).items():
                rewards[index] += self.gamma * value
            rollout_buffer.add(self._last_obs, actions.reshape(-1, 1), rewards,
                               self._last_episode_starts, log_probs, per_task=per_task)
            self._last_obs = new_obs
            self._last_episode_starts = dones
        with th.no_grad():
            self._evaluate_rollout(rollout_buffer)
            obs_tensor = obs_as_tensor(new_obs, self.device)
            last_values = self.policy.joint_values(self._joint(obs_tensor)).flatten()
        rollout_buffer.compute_returns_and_advantage(last_values=last_values, dones=dones)
        callback.update_locals(locals())
        callback.on_rollout_end()
        return True

    def _evaluate_rollout(self, buffer: MAPPORolloutBuffer) -> None:
        """Set the value contexts, values and free flags of every step of a full rollout, in
        chunks of about ``EVALUATION_PAIRS`` robot pairs."""
        obs = obs_as_tensor(buffer.observations, self.device)  # (steps, n_envs, obs_dim)
        joint = obs.reshape(-1, self.n_robots, obs.shape[-1])  # (steps * copies, N, obs_dim)
        contexts, values = [], []
        for part in joint.split(max(1, EVALUATION_PAIRS // self.n_robots ** 2)):
            contexts.append(self.policy.context(part))
            values.append(self.policy.values(part, contexts[-1]))
        buffer.set_values(th.cat(values).reshape(obs.shape[:2]),
                          th.cat(contexts).reshape(*obs.shape[:2], -1), self.policy.view.free(obs))

    # ------------------------------------------------------------------ training
    def train(self) -> None:
        """PPO update on the free robots' transitions: clipped surrogate, normalised
        advantages, clipped value loss in normalised units, separate gradient clipping."""
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        clip_range = self.clip_range(self._current_progress_remaining)
        clip_range_vf = None if self.clip_range_vf is None else \
            self.clip_range_vf(self._current_progress_remaining)
        buffer = self.rollout_buffer
        normalizer = self.policy.value_normalizer
        free = buffer.free.copy()
        explained_var = explained_variance(buffer.values[free], buffer.returns[free])
        if self.value_normalization:
            self.policy.update_value_normalizer(th.as_tensor(buffer.returns[free]))

        history: dict[str, list[float]] = {name: [] for name in MINIBATCH_STATS}
        stats = {"loss": 0.0}
        continue_training = True
        for _ in range(self.n_epochs):
            history["approx_kl"] = []  # the last epoch's are logged
            for data in buffer.get(self.batch_size):
                stats = self._minibatch_gradients(data, clip_range, clip_range_vf)
                for name, series in history.items():
                    series.append(stats[name])
                if self.target_kl is not None and stats["approx_kl"] > 1.5 * self.target_kl:
                    continue_training = False
                    if self.verbose >= 1:
                        print(f"Early stopping at step {self._n_updates} due to reaching max kl: "
                              f"{stats['approx_kl']:.2f}")
                    break
                th.nn.utils.clip_grad_norm_(self.policy.actor.parameters(), self.max_grad_norm)
                th.nn.utils.clip_grad_norm_(self.policy.value_net.parameters(), self.max_grad_norm)
                self.policy.optimizer.step()
            self._n_updates += 1
            if not continue_training:
                break

        for name, key in MINIBATCH_STATS.items():
            self.logger.record(f"train/{key}", float(np.mean(history[name] or [np.nan])))
        self.logger.record("train/loss", stats["loss"])
        self.logger.record("train/explained_variance", explained_var)
        self.logger.record("train/value_norm_mean", normalizer.mean.item())
        self.logger.record("train/value_norm_std", normalizer.std.item())
        self.logger.record("train/free_fraction", float(free.mean()))
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/clip_range", clip_range)
        if clip_range_vf is not None:
            self.logger.record("train/clip_range_vf", clip_range_vf)

    def _minibatch_gradients(self, data: MAPPORolloutSamples, clip_range: float,
                             clip_range_vf: float | None) -> dict[str, float]:
        """Set the gradients of one minibatch's loss; returns its :data:`MINIBATCH_STATS` and
        ``loss`` (read back from the device at once)."""
        normalizer = self.policy.value_normalizer
        values, log_prob, entropy = self.policy.evaluate_actions(
            data.observations, data.contexts, data.actions.long().flatten(), data.per_task)
        advantages = data.advantages
        if self.normalize_advantage and len(advantages) > 1:
            advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        log_ratio = log_prob - data.old_log_prob
        ratio = th.exp(log_ratio)
        policy_loss = -th.min(advantages * ratio,
                              advantages * th.clamp(ratio, 1 - clip_range, 1 + clip_range)).mean()
        returns = normalizer.normalize(data.returns)
        error = (values - returns).pow(2)
        if clip_range_vf is not None:
            old_values = normalizer.normalize(data.old_values)
            clipped = old_values + th.clamp(values - old_values, -clip_range_vf, clip_range_vf)
            error = th.max(error, (clipped - returns).pow(2))
        value_loss = error.mean()
        entropy_loss = -th.mean(entropy)
        loss = self.vf_coef * value_loss
        if self.num_timesteps >= self.actor_learning_starts:
            loss = loss + policy_loss + self.ent_coef * entropy_loss
        self.policy.optimizer.zero_grad()
        loss.backward()
        with th.no_grad():
            stats = th.stack([policy_loss, value_loss, entropy_loss,
                              th.mean((th.abs(ratio - 1) > clip_range).float()),
                              th.mean((ratio - 1) - log_ratio), loss])
        return dict(zip([*MINIBATCH_STATS, "loss"], stats.tolist()))

    def learn(self: SelfMAPPO, total_timesteps: int, callback: MaybeCallback = None,
              log_interval: int = 1, tb_log_name: str | None = None,
              reset_num_timesteps: bool = True, progress_bar: bool = False) -> SelfMAPPO:
        return super().learn(total_timesteps=total_timesteps, callback=callback,
                             log_interval=log_interval,
                             tb_log_name=tb_log_name or self.algo_name.upper(),
                             reset_num_timesteps=reset_num_timesteps, progress_bar=progress_bar)


class LIA_MAPPO(MAPPO):
    """LIA_MAPPO: :class:`MAPPO` whose value head sees o_i and the LIA aggregates
    phi_i(o), phi_i(a) (paper eq. 14-16) of the related robots G_i: the ``lia_alpha``
    nearest robots plus every robot whose effective target (own-target slot) equals i's.
    """

    algo_name: ClassVar[str] = "lia_mappo"
    default_centralized_value: ClassVar[str] = "lia"
