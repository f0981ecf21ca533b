"""The env contract of this project's SB3 algorithms, checked the same way on construction,
``set_env`` and ``load``: a mismatched env is refused, saying what differs."""

from __future__ import annotations

from typing import Any, ClassVar

import torch as th
from stable_baselines3.common.vec_env import VecEnv, unwrap_vec_normalize

from sb3_swarm.common.allocator import retain_freed_memory
from sb3_swarm.common.env_config import swarm_config_of
from sb3_swarm.common.observation import DEFAULT_BIND_DISTANCE, bind_distance_of
from sb3_swarm.envs.config import SwarmConfig
from sb3_swarm.storage.metadata import check_compatible, check_model_file, make_metadata


def refuse_normalized_observations(env: Any, algo: str) -> None:
    """Raise ``ValueError`` for a ``VecNormalize(norm_obs=True)`` env: every project algorithm
    reads positions, flags and one-hots from the raw observations by name."""
    normalizer = unwrap_vec_normalize(env) if isinstance(env, VecEnv) else None
    if normalizer is not None and getattr(normalizer, "norm_obs", False):
        raise ValueError(f"{algo} reads positions and task flags from the raw observations: use "
                         "VecNormalize(norm_obs=False) (reward normalisation is fine)")


class SwarmLoadMixin:
    """Put before the SB3 base class; subclasses set ``action_type``. Also sets the C allocator
    to keep freed memory when training starts (:mod:`sb3_swarm.common.allocator`)."""

    #: The swarm env's ``action_type`` the algorithm needs: ``"discrete"`` or ``"continuous"``.
    action_type: ClassVar[str]
    #: The binding distance the networks' features use (observation units): the env's, set when
    #: an env is bound; a model loaded without env keeps its saved one (old zips: the default).
    bind_distance: float = DEFAULT_BIND_DISTANCE

    @classmethod
    def _swarm_config_of(cls, env: Any) -> SwarmConfig:
        """The env's SwarmConfig if the env fits the algorithm's contract (a swarm VecEnv with
        ``action_type`` actions and raw observations), else a ``ValueError`` naming what not."""
        refuse_normalized_observations(env, cls.__name__)
        return swarm_config_of(env, cls.__name__, cls.action_type)

    def _bind_swarm_metadata(self) -> SwarmConfig | None:
        """In ``_setup_model``: check the env against a loaded model's metadata, or write the
        metadata of a new model (``algo_name``); set ``n_robots`` and ``bind_distance``.
        Returns the env's config (``None`` without env)."""
        saved = getattr(self, "swarm_metadata", None)
        if self.env is None:
            if saved is None:
                raise ValueError(f"{type(self).__name__} needs a swarm env to build its model")
            return None
        config = self._swarm_config_of(self.env)
        self.bind_distance = bind_distance_of(config)  # the env's, for the networks' features
        if saved is not None:
            check_compatible(saved, config)
        else:
            self.swarm_metadata = make_metadata(self.algo_name, config)
        self.n_robots = config.n_robots
        return config

    def _observation_kwargs(self) -> dict[str, Any]:
        """The policy kwargs that describe the observations: the model's ``max_tasks`` and
        ``alpha`` (its metadata) and the bound env's binding distance."""
        return {"max_tasks": self.swarm_metadata["max_tasks"], "obs_alpha": self.swarm_metadata["alpha"],
                "bind_distance": self.bind_distance}

    def set_env(self, env: Any, force_reset: bool = True) -> None:
        """Set a new env (same number of sub-envs); refuses one the model does not fit."""
        config = self._swarm_config_of(self._wrap_env(env, self.verbose))
        check_compatible(self.swarm_metadata, config)
        super().set_env(env, force_reset=force_reset)
        self.n_robots = config.n_robots

    @classmethod
    def load(cls, path, env=None, device: th.device | str = "auto",
             custom_objects: dict[str, Any] | None = None, print_system_info: bool = False,
             force_reset: bool = True, **kwargs: Any):
        """Load a model; with ``env``, refuse one it does not fit, saying what differs.

        A model trained at one N runs (and continues training) at another N, and with
        fewer tasks than its ``max_tasks``.
        """
        if env is not None:
            check_model_file(path, cls._swarm_config_of(env))
        return super().load(path, env=env, device=device, custom_objects=custom_objects,
                            print_system_info=print_system_info, force_reset=force_reset, **kwargs)

    def _setup_learn(self, *args: Any, **kwargs: Any) -> Any:
        retain_freed_memory()
        return super()._setup_learn(*args, **kwargs)
