"""The one registry of algorithms: name -> class, action type, Optuna sampler.

``sb3-swarm train --algo NAME``, the sweep specs (an entry's ``algo:``), the loading of saved
zips and the contract tests all read :data:`ALGORITHMS`; a name is also the ``algo`` a model's
zip carries (``algo_name`` of the class; SB3's own classes carry their registry name). A
configuration of an algorithm (the paper's LIA_MADDPG, a flat-MLP DQN) is a zoo yaml and, in a
sweep, a label with ``algo:``, not a name here. Add an algorithm with :func:`register_algorithm`;
it then trains with the zoo (``sb3-swarm train``) and loads in ``evaluate``.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from sb3_swarm.envs.config import ACTION_TYPES
from sb3_swarm.errors import SwarmError

#: An Optuna sampler in rl_zoo3's signature: ``(trial, n_actions, n_envs, additional_args) -> kwargs``.
Sampler = Callable[[Any, int, int, dict], dict[str, Any]]


class UnknownAlgorithmError(SwarmError, ValueError):
    """A name that is not in :data:`ALGORITHMS`; the message lists the known ones."""

    @classmethod
    def naming(cls, name: object) -> UnknownAlgorithmError:
        return cls(f"unknown algorithm {name!r}; known: {', '.join(sorted(ALGORITHMS))}")


@dataclass(frozen=True)
class Algorithm:
    """One registered algorithm.

    Parameters
    ----------
    name
        Its ``--algo`` name.
    cls
        The SB3-style algorithm class.
    action_type
        The swarm env's ``action_type`` it needs: ``"discrete"`` or ``"continuous"``.
    sampler
        Optuna sampler for ``-optimize``; ``None``: rl_zoo3's own of that name, if any.
    """

    name: str
    cls: type
    action_type: str
    sampler: Sampler | None = None


# Optuna search spaces (``sb3-swarm train -optimize``): only ``trial`` is touched, so this module
# imports no Optuna.
def sample_lia_maddpg_params(trial: Any, n_actions: int, n_envs: int,
                             additional_args: dict) -> dict[str, Any]:
    """LIA_MADDPG and MADDPG: learning rates, soft-update rate, batch of swarm steps, discount,
    n-step returns, exploration."""
    return {
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True),
        "actor_learning_rate": trial.suggest_float("actor_learning_rate", 1e-4, 5e-3, log=True),
        "tau": trial.suggest_categorical("tau", [0.005, 0.01, 0.02, 0.05]),
        "batch_size": trial.suggest_categorical("batch_size", [16, 32, 64]),
        "gamma": trial.suggest_categorical("gamma", [0.9, 0.95, 0.98, 0.99]),
        "n_steps": trial.suggest_categorical("n_steps", [1, 5, 10, 25]),
        "exploration_sigma": trial.suggest_float("exploration_sigma", 0.02, 0.4, log=True),
        "exploration_epsilon": trial.suggest_float("exploration_epsilon", 0.0, 0.1),
        "gradient_steps": trial.suggest_categorical("gradient_steps", [1, 2]),
    }


def sample_mappo_params(trial: Any, n_actions: int, n_envs: int,
                        additional_args: dict) -> dict[str, Any]:
    """MAPPO and LIA_MAPPO."""
    return {
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 2e-3, log=True),
        "n_steps": trial.suggest_categorical("n_steps", [50, 150, 300]),
        "batch_size": trial.suggest_categorical("batch_size", [256, 512, 1024, 2048]),
        "n_epochs": trial.suggest_categorical("n_epochs", [3, 5, 10]),
        "gamma": trial.suggest_categorical("gamma", [0.95, 0.98, 0.99, 1.0]),
        "gae_lambda": trial.suggest_categorical("gae_lambda", [0.9, 0.95, 0.98]),
        "clip_range": trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3]),
        "ent_coef": trial.suggest_float("ent_coef", 1e-4, 5e-2, log=True),
    }


def sample_maac_params(trial: Any, n_actions: int, n_envs: int,
                       additional_args: dict) -> dict[str, Any]:
    """MAAC and LIA_MAAC."""
    return {
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True),
        "actor_learning_rate": trial.suggest_float("actor_learning_rate", 1e-4, 5e-3, log=True),
        "tau": trial.suggest_categorical("tau", [0.005, 0.01, 0.02, 0.05]),
        "batch_size": trial.suggest_categorical("batch_size", [16, 32, 64]),
        "gamma": trial.suggest_categorical("gamma", [0.95, 0.99, 1.0]),
        "n_steps": trial.suggest_categorical("n_steps", [1, 5, 10, 25]),
        "ent_coef": trial.suggest_float("ent_coef", 1e-3, 0.3, log=True),
    }


def _own(name: str, cls: type, sampler: Sampler | None = None) -> Algorithm:
    """A project algorithm's entry: its class states its action type (``cls.action_type``)."""
    return Algorithm(name, cls, cls.action_type, sampler)


def _builtin() -> dict[str, Algorithm]:
    from stable_baselines3 import DDPG, DQN, PPO

    from sb3_swarm.lia_maddpg import LIA_MADDPG
    from sb3_swarm.linda_qmix import LINDA_QMIX
    from sb3_swarm.maac import LIA_MAAC, MAAC
    from sb3_swarm.mappo import LIA_MAPPO, MAPPO
    from sb3_swarm.qmix import QMIX

    entries = [
        _own("lia_maddpg", LIA_MADDPG, sample_lia_maddpg_params),
        # MADDPG is LIA_MADDPG with critic_input: joint (zoo_configs/maddpg.yml sets it)
        _own("maddpg", LIA_MADDPG, sample_lia_maddpg_params),
        _own("mappo", MAPPO, sample_mappo_params),
        _own("lia_mappo", LIA_MAPPO, sample_mappo_params),
        _own("qmix", QMIX),
        _own("linda_qmix", LINDA_QMIX),
        _own("maac", MAAC, sample_maac_params),
        _own("lia_maac", LIA_MAAC, sample_maac_params),
        # Ind_DQN, Ind_DDPG, IPPO: SB3's own, parameter-shared over the robots
        Algorithm("dqn", DQN, "discrete"),
        Algorithm("ddpg", DDPG, "continuous"),
        Algorithm("ppo", PPO, "discrete"),
    ]
    return {entry.name: entry for entry in entries}


#: Algorithm name -> :class:`Algorithm`.
ALGORITHMS: dict[str, Algorithm] = _builtin()


def get_algorithm(name: str) -> Algorithm:
    """The registered algorithm ``name``; :class:`UnknownAlgorithmError` naming the known ones."""
    if name not in ALGORITHMS:
        raise UnknownAlgorithmError.naming(name)
    return ALGORITHMS[name]


def register_algorithm(name: str, cls: type, action_type: str | None = None,
                       sampler: Sampler | None = None) -> None:
    """Make ``--algo name`` train ``cls`` on the swarm env with ``action_type`` actions
    (``None``: the class's own ``action_type``, as every project algorithm states it)."""
    action_type = getattr(cls, "action_type", None) if action_type is None else action_type
    if not isinstance(name, str) or not name or name != name.lower():
        raise ValueError(f"algorithm name {name!r}: must be a non-empty lower-case string")
    if action_type not in ACTION_TYPES:
        raise ValueError(f"action_type={action_type!r}: must be one of {ACTION_TYPES}")
    if not inspect.isclass(cls) or not hasattr(cls, "learn"):
        raise ValueError(f"{cls!r} is not an SB3 algorithm class")
    ALGORITHMS[name] = Algorithm(name, cls, action_type, sampler)


def loadable_classes() -> dict[str, type]:
    """Name -> class for loading zips: every registered algorithm, and SB3's and sb3-contrib's
    others for plain zips given as ``algo:path.zip``."""
    from sb3_contrib import QRDQN, TQC, MaskablePPO
    from stable_baselines3 import A2C, SAC, TD3

    return {"a2c": A2C, "sac": SAC, "td3": TD3, "qrdqn": QRDQN, "tqc": TQC, "maskable_ppo": MaskablePPO,
            "ppo_mask": MaskablePPO, **{name: entry.cls for name, entry in ALGORITHMS.items()}}
