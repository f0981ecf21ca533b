"""``load`` for this project's SB3 algorithms: a mismatched env is refused, saying what differs."""

from __future__ import annotations

from typing import Any

import torch as th

from sb3_swarm.common.allocator import retain_freed_memory
from sb3_swarm.common.metadata import check_compatible, check_model_file, make_metadata
from sb3_swarm.common.observation import DEFAULT_BIND_DISTANCE, bind_distance_of
from sb3_swarm.envs.config import SwarmConfig


class SwarmLoadMixin:
    """Put before the SB3 base class; subclasses give ``_swarm_config_of(env)``. Also sets the
    C allocator to keep freed memory when training starts (:mod:`sb3_swarm.common.allocator`)."""

    #: The binding distance the networks' features use (observation units): the env's, set when
    #: an env is bound; a model loaded without env keeps its saved one (old zips: the default).
    bind_distance: float = DEFAULT_BIND_DISTANCE

    @classmethod
    def _swarm_config_of(cls, env) -> SwarmConfig:
        raise NotImplementedError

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
