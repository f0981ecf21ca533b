"""The one off-policy base of this project's learners on whole swarm steps (LIA_MADDPG, MAAC,
QMIX and their variants): the joint replay buffer with n-step returns, the env contract, the
optimizer step, the effective actions of bound robots, and what a zip saves."""

from __future__ import annotations

import pickle
import warnings
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.save_util import load_from_pkl
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule

from sb3_swarm.common.buffers import JointReplayBuffer, JointSamples
from sb3_swarm.common.loading import SwarmLoadMixin
from sb3_swarm.common.observation import ObservationView
from sb3_swarm.envs.config import SwarmConfig
from sb3_swarm.storage.metadata import ModelMismatchError

SelfSwarmOffPolicy = TypeVar("SelfSwarmOffPolicy", bound="SwarmOffPolicyAlgorithm")
ACTION_SPACES = {"discrete": spaces.Discrete, "continuous": spaces.Box}


class SwarmOffPolicyAlgorithm(SwarmLoadMixin, OffPolicyAlgorithm):
    """SB3's off-policy algorithm on a :class:`~sb3_swarm.common.buffers.JointReplayBuffer`
    of whole swarm steps; a subclass gives ``action_type``, ``algo_name``, its policy, ``train``
    and, where it needs them, :meth:`_policy_options`, :meth:`_replay_options` and
    :meth:`_choices`.

    Units as in SB3: ``total_timesteps``, ``learning_starts`` and ``buffer_size`` count robot
    transitions; ``batch_size`` counts sampled swarm steps (each N transitions). ``n_steps``
    sums rewards over up to that many swarm steps before bootstrapping; ``max_grad_norm``
    clips every gradient step.
    """

    #: Attributes that are parts of the policy (left out of the pickled data).
    policy_parts: ClassVar[tuple[str, ...]] = ("view",)
    #: The optimizers a zip saves, by attribute path.
    optimizers: ClassVar[tuple[str, ...]] = ("policy.optimizer",)
    replay_buffer: JointReplayBuffer
    view: ObservationView

    def __init__(self, policy: Any, env: GymEnv | str | None, learning_rate: float | Schedule,
                 buffer_size: int, learning_starts: int, batch_size: int, tau: float, gamma: float,
                 train_freq: int | tuple[int, str], gradient_steps: int, n_steps: int,
                 max_grad_norm: float, stats_window_size: int, tensorboard_log: str | None,
                 policy_kwargs: dict[str, Any] | None, verbose: int, seed: int | None,
                 device: th.device | str) -> None:
        if env is not None and not isinstance(env, str):
            self._swarm_config_of(env)
        super().__init__(policy, env, learning_rate, buffer_size, learning_starts, batch_size,
                         tau, gamma, train_freq, gradient_steps, action_noise=None,
                         replay_buffer_class=JointReplayBuffer, policy_kwargs=policy_kwargs,
                         stats_window_size=stats_window_size, tensorboard_log=tensorboard_log,
                         verbose=verbose, device=device, seed=seed, sde_support=False,
                         supported_action_spaces=(ACTION_SPACES[self.action_type],),
                         support_multi_env=True)
        self.n_steps, self.max_grad_norm = n_steps, max_grad_norm

    # ------------------------------------------------------------------ setup
    def _setup_model(self) -> SwarmConfig | None:
        config = self._bind_swarm_metadata()
        self.policy_kwargs = {**self.policy_kwargs, **self._observation_kwargs(),
                              **self._policy_options()}
        self.replay_buffer_kwargs = {"n_robots": self.n_robots, "n_steps": self.n_steps,
                                     "gamma": self.gamma, **self._replay_options()}
        with warnings.catch_warnings():
            # SB3 warns that it does not set up n-step returns itself: the joint buffer does
            warnings.filterwarnings("ignore", message=".*n_steps.*is ignored")
            super()._setup_model()
        for name in self.policy_parts:
            setattr(self, name, getattr(self.policy, name))
        return config

    def _policy_options(self) -> dict[str, Any]:
        """The algorithm's own policy kwargs (beside the observation's)."""
        return {}

    def _replay_options(self) -> dict[str, Any]:
        """The algorithm's own replay-buffer kwargs (beside ``n_robots``, ``n_steps``, ``gamma``)."""
        return {}

    # ------------------------------------------------------------------ training
    def _choices(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """(B, N) task each robot chose, from stored (B, N, action_dim) actions (discrete)."""
        return actions[..., 0].long()

    def _effective(self, obs: th.Tensor, choices: th.Tensor) -> th.Tensor:
        """(B, N) task each robot acts on: its choice if free, else its target."""
        return th.where(self.view.free(obs), choices, self.view.own_target(obs))

    def _effective_actions(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """(B, N) task each robot acts on, from stored actions (:meth:`_choices`)."""
        return self._effective(obs, self._choices(obs, actions))

    @staticmethod
    def _bellman_targets(data: JointSamples, next_values: th.Tensor) -> th.Tensor:
        """(B, N) n-step targets ``r + gamma^k V(s')`` of each robot; ``next_values`` must be 0
        where a robot's own episode ended (it bound); a terminated swarm step has none."""
        continues = 1.0 - data.terminated[:, None]
        return data.rewards + data.discounts[:, None] * continues * next_values

    def _optimizer_step(self, optimizer: th.optim.Optimizer, loss: th.Tensor,
                        parameters: Any) -> float:
        """One step of ``optimizer`` on ``loss`` with the gradient norm clipped; the loss."""
        optimizer.zero_grad()
        loss.backward()
        th.nn.utils.clip_grad_norm_(parameters, self.max_grad_norm)
        optimizer.step()
        return loss.item()

    def _record(self, **means: list[float]) -> None:
        """Log the number of updates and the mean of each non-empty list as ``train/<name>``."""
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        for name, values in means.items():
            if values:
                self.logger.record(f"train/{name}", float(np.mean(values)))

    def learn(self: SelfSwarmOffPolicy, total_timesteps: int, callback: MaybeCallback = None,
              log_interval: int = 4, tb_log_name: str | None = None,
              reset_num_timesteps: bool = True, progress_bar: bool = False) -> SelfSwarmOffPolicy:
        return super().learn(total_timesteps=total_timesteps, callback=callback,
                             log_interval=log_interval,
                             tb_log_name=tb_log_name or self.algo_name.upper(),
                             reset_num_timesteps=reset_num_timesteps, progress_bar=progress_bar)

    # ------------------------------------------------------------------ save / load
    def load_replay_buffer(self, path: Any, truncate_last_traj: bool = True) -> None:
        """Load a joint replay buffer saved by ``save_replay_buffer``, refusing one that does not
        fit (the one resume path: ``sb3-swarm train`` resumes through it too).

        ``truncate_last_traj`` (SB3's meaning): the episodes in progress at the save end there
        as time-limit truncations (:meth:`JointReplayBuffer.end_open_episodes`), as a resumed
        ``learn`` starts from a reset; ``False`` keeps them open.
        """
        try:
            buffer = load_from_pkl(path, self.verbose)
        except (pickle.UnpicklingError, EOFError, AttributeError, TypeError) as error:
            raise ValueError(f"cannot read the replay buffer {path}: {error}") from None
        if not isinstance(buffer, JointReplayBuffer):
            raise ValueError(f"{path} holds a {type(buffer).__name__}, not a JointReplayBuffer")
        if buffer.n_envs != self.n_envs or buffer.n_robots != self.n_robots:
            raise ModelMismatchError(
                f"replay buffer of {buffer.n_copies} x {buffer.n_robots} robots does not fit "
                f"this model's {self.n_envs // self.n_robots} x {self.n_robots}")
        for name in ("obs_shape", "action_dim"):
            if getattr(buffer, name) != getattr(self.replay_buffer, name):
                raise ModelMismatchError(f"replay buffer {path} does not fit the env: {name} "
                                         f"{getattr(buffer, name)!r} != "
                                         f"{getattr(self.replay_buffer, name)!r}")
        if truncate_last_traj:
            buffer.end_open_episodes()
        buffer.device = self.device
        self.replay_buffer = buffer

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), *self.policy_parts]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        return ["policy", *self.optimizers], []
