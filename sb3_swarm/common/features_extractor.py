"""The per-task encoder as an SB3 features extractor, for SB3's own DQN, PPO, MaskablePPO, DDPG.

Every MARL method of this project scores each task slot with one shared network on that task's
features (:class:`~sb3_swarm.common.torch_layers.SwarmActor`); this gives SB3's independent
learners the same encoder, so that a comparison with them measures coordination, not
architecture::

    from stable_baselines3 import DQN
    from sb3_swarm.common.features_extractor import PerTaskExtractor

    model = DQN("MlpPolicy", env, policy_kwargs=dict(features_extractor_class=PerTaskExtractor,
                                                       net_arch=[]))

In an rl-zoo yaml (``policy_kwargs`` strings are evaluated where ``importlib`` is in scope)::

    policy_kwargs: "dict(features_extractor_class=importlib.import_module(
        'sb3_swarm.common.features_extractor').PerTaskExtractor, net_arch=[])"
"""

from __future__ import annotations

from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from sb3_swarm.common.observation import DEFAULT_BIND_DISTANCE, ObservationView, bind_distance_of
from sb3_swarm.common.torch_layers import ResidualMLP
from sb3_swarm.envs.config import SwarmConfig
from sb3_swarm.envs.layout import layouts_of_size

OUTPUTS = ("scores", "embeddings")
PADDED_SCORE = -1.0  # the score of a padded task slot (the linear heads need finite features)


def infer_max_tasks(obs_dim: int, alpha: int) -> int:
    """The ``max_tasks`` of a swarm observation of size ``obs_dim`` seen with ``alpha`` neighbours.

    Raises ``ValueError`` when no layout fits or two do.
    """
    fits = {layout.max_tasks for layout in layouts_of_size(obs_dim, alpha=alpha)}
    if len(fits) != 1:
        raise ValueError(f"observations of size {obs_dim} with alpha={alpha} fit "
                         f"{'no' if not fits else 'more than one'} swarm layout: give max_tasks")
    return fits.pop()


class PerTaskExtractor(BaseFeaturesExtractor):
    """One shared residual MLP per task slot on that slot's features (self block, task block,
    is-my-target, neighbour share, closer competitors: :meth:`ObservationView.per_task`).

    Parameters
    ----------
    observation_space
        A swarm robot's observation space.
    max_tasks
        Task slots of the observation; ``None``: read off its size (with ``alpha``).
    alpha
        Neighbours in the observation (the paper: 10).
    output
        ``"scores"``: one score per task slot (``features_dim = max_tasks``; padded slots
        :data:`PADDED_SCORE`), for a linear head that maps scores to Q-values or logits;
        ``"embeddings"``: ``embedding_dim`` features per slot, flattened (padded slots 0).
    hidden, n_hidden
        Width and depth of the per-task network.
    embedding_dim
        Features per slot with ``output="embeddings"``.
    normalization
        ``"layer"`` or ``"batch"`` (:class:`ResidualMLP`).
    bind_distance
        The world's binding distance in observation units (``d_bind / field_size``); the
        launcher sets it (and ``alpha``, ``max_tasks``) from the env's config.
    """

    def __init__(
        self,
        observation_space: spaces.Box,
        max_tasks: int | None = None,
        alpha: int = 10,
        output: str = "scores",
        hidden: int = 64,
        n_hidden: int = 2,
        embedding_dim: int = 16,
        normalization: str = "layer",
        bind_distance: float = DEFAULT_BIND_DISTANCE,
    ) -> None:
        if output not in OUTPUTS:
            raise ValueError(f"output={output!r}: must be one of {OUTPUTS}")
        obs_dim = int(observation_space.shape[0])
        max_tasks = infer_max_tasks(obs_dim, alpha) if max_tasks is None else max_tasks
        view = ObservationView(max_tasks, alpha, obs_dim, bind_distance)
        width = 1 if output == "scores" else embedding_dim
        super().__init__(observation_space, features_dim=max_tasks * width)
        self.view, self.output = view, output
        self.net = ResidualMLP(view.per_task_input, width, hidden, n_hidden, normalization)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        per_slot = self.net(self.view.per_task(observations))  # (B, T, width)
        valid = self.view.valid_tasks(observations)[..., None]
        if self.output == "scores":
            return per_slot.masked_fill(~valid, PADDED_SCORE)[..., 0]
        return (per_slot * valid).flatten(-2)


def fit_extractor_to_env(policy_kwargs: dict[str, Any] | None, config: SwarmConfig) -> None:
    """Give a :class:`PerTaskExtractor` in ``policy_kwargs`` the env's ``max_tasks``, ``alpha``
    and binding distance, in place (the entry's own ``features_extractor_kwargs`` win)."""
    extractor = (policy_kwargs or {}).get("features_extractor_class")
    if not (isinstance(extractor, type) and issubclass(extractor, PerTaskExtractor)):
        return
    policy_kwargs["features_extractor_kwargs"] = {
        "max_tasks": config.max_tasks, "alpha": config.alpha, "bind_distance": bind_distance_of(config),
        **(policy_kwargs.get("features_extractor_kwargs") or {})}
