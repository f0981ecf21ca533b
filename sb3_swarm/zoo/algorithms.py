"""The algorithms that ``sb3-swarm train`` knows, and their registration with rl_zoo3.

rl_zoo3 has no plug-in hook for algorithms: its launcher looks them up in
``rl_zoo3.ALGOS`` and its Optuna tuner in ``rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER``.
:func:`register_with_zoo` puts every entry of :data:`ZOO_ALGORITHMS` there. To add an
algorithm (MAPPO, ...), call :func:`register_algorithm` before training.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import optuna

from sb3_swarm.envs.config import ACTION_TYPES

#: An Optuna sampler in rl_zoo3's signature: ``(trial, n_actions, n_envs, additional_args) -> kwargs``.
Sampler = Callable[[optuna.Trial, int, int, dict], dict[str, Any]]


@dataclass(frozen=True)
class ZooAlgorithm:
    """One algorithm of the launcher.

    Parameters
    ----------
    cls
        The SB3-style algorithm class.
    action_type
        The swarm env's ``action_type`` it needs: ``"discrete"`` or ``"continuous"``.
    sampler
        Optuna sampler for ``-optimize`` (rl_zoo3's signature); ``None``: keep the zoo's
        own sampler of that name, if any.
    converter
        Turns a stored trial's params back into hyperparameters (``--trial-id``);
        ``None``: identity.
    """

    cls: type
    action_type: str
    sampler: Sampler | None = None
    converter: Callable[[dict[str, Any]], dict[str, Any]] | None = None


def sample_lia_maddpg_params(trial: optuna.Trial, n_actions: int, n_envs: int,
                             additional_args: dict) -> dict[str, Any]:
    """Optuna search space of LIA_MADDPG (and MADDPG): learning rates, soft-update rate,
    batch of swarm steps, discount, n-step returns, exploration."""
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


def _identity(params: dict[str, Any]) -> dict[str, Any]:
    return dict(params)


def _default_algorithms() -> dict[str, ZooAlgorithm]:
    from stable_baselines3 import DDPG, DQN, PPO

    from sb3_swarm.lia_maddpg import LIA_MADDPG
    from sb3_swarm.linda_qmix import LINDA_QMIX
    from sb3_swarm.maac import LIA_MAAC, MAAC, sample_maac_params
    from sb3_swarm.mappo import LIA_MAPPO, MAPPO, sample_mappo_params
    from sb3_swarm.qmix import QMIX

    return {
        "lia_maddpg": ZooAlgorithm(LIA_MADDPG, "continuous", sample_lia_maddpg_params, _identity),
        # plain MADDPG is LIA_MADDPG with critic_input: joint (set in zoo_configs/maddpg.yml)
        "maddpg": ZooAlgorithm(LIA_MADDPG, "continuous", sample_lia_maddpg_params, _identity),
        # the paper's LIA_MADDPG (zoo_configs/lia_maddpg_paper.yml) and, for Table II, the
        # MADDPG twins with the same critic inputs as LIA_MADDPG's two entries (the sweep sets
        # critic_input: joint on the paper's entry; maddpg_extra adds critic_competition)
        "lia_maddpg_paper": ZooAlgorithm(LIA_MADDPG, "continuous", sample_lia_maddpg_params, _identity),
        "maddpg_paper": ZooAlgorithm(LIA_MADDPG, "continuous", sample_lia_maddpg_params, _identity),
        "maddpg_extra": ZooAlgorithm(LIA_MADDPG, "continuous", sample_lia_maddpg_params, _identity),
        # Ind_DQN, Ind_DDPG, IPPO: parameter-shared independent learners with the per-task
        # encoder (common/features_extractor.py); *_mlp: the same on a flat MLP
        "dqn": ZooAlgorithm(DQN, "discrete"),
        "ddpg": ZooAlgorithm(DDPG, "continuous"),
        "ppo": ZooAlgorithm(PPO, "discrete"),
        "dqn_mlp": ZooAlgorithm(DQN, "discrete"),
        "ddpg_mlp": ZooAlgorithm(DDPG, "continuous"),
        "ppo_mlp": ZooAlgorithm(PPO, "discrete"),
        "mappo": ZooAlgorithm(MAPPO, "discrete", sample_mappo_params, _identity),
        "lia_mappo": ZooAlgorithm(LIA_MAPPO, "discrete", sample_mappo_params, _identity),
        "qmix": ZooAlgorithm(QMIX, "discrete"),
        "linda_qmix": ZooAlgorithm(LINDA_QMIX, "discrete"),
        "maac": ZooAlgorithm(MAAC, "discrete", sample_maac_params, _identity),
        "lia_maac": ZooAlgorithm(LIA_MAAC, "discrete", sample_maac_params, _identity),
    }


#: Algorithm name (``--algo``) -> :class:`ZooAlgorithm`.
ZOO_ALGORITHMS: dict[str, ZooAlgorithm] = _default_algorithms()


def register_algorithm(name: str, cls: type, action_type: str, sampler: Sampler | None = None,
                       converter: Callable[[dict[str, Any]], dict[str, Any]] | None = None) -> None:
    """Make ``--algo name`` train ``cls`` on the swarm env with ``action_type`` actions."""
    if not isinstance(name, str) or not name or name != name.lower():
        raise ValueError(f"algorithm name {name!r}: must be a non-empty lower-case string")
    if action_type not in ACTION_TYPES:
        raise ValueError(f"action_type={action_type!r}: must be one of {ACTION_TYPES}")
    if not inspect.isclass(cls) or not hasattr(cls, "learn"):
        raise ValueError(f"{cls!r} is not an SB3 algorithm class")
    ZOO_ALGORITHMS[name] = ZooAlgorithm(cls, action_type, sampler, converter)


def register_with_zoo() -> None:
    """Put every :data:`ZOO_ALGORITHMS` entry into rl_zoo3's tables (idempotent)."""
    import rl_zoo3
    from rl_zoo3.hyperparams_opt import HYPERPARAMS_CONVERTER, HYPERPARAMS_SAMPLER

    for name, entry in ZOO_ALGORITHMS.items():
        rl_zoo3.ALGOS[name] = entry.cls
        if entry.sampler is not None:
            HYPERPARAMS_SAMPLER[name] = entry.sampler
            HYPERPARAMS_CONVERTER[name] = entry.converter or _identity


#: Keys of a zoo yaml entry that the zoo itself consumes (not passed to the algorithm).
ZOO_KEYS = frozenset({
    "n_timesteps", "n_envs", "policy", "policy_kwargs", "env_kwargs", "normalize", "env_wrapper",
    "vec_env_wrapper", "callback", "frame_stack", "monitor_kwargs", "noise_type", "noise_std",
    "replay_buffer_class", "replay_buffer_kwargs", "imitation",
})
#: Constructor arguments that the launcher sets itself.
LAUNCHER_KEYS = frozenset({"env", "tensorboard_log", "seed", "verbose", "device", "_init_setup_model"})


def hyperparameter_keys(cls: type) -> set[str]:
    """The keys a yaml entry for ``cls`` may hold."""
    names = set()
    for klass in inspect.getmro(cls):
        init = klass.__dict__.get("__init__")
        if init is None:
            continue
        parameters = inspect.signature(init).parameters
        names |= {n for n, p in parameters.items()
                  if n != "self" and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)}
        if not any(p.kind == p.VAR_KEYWORD for p in parameters.values()):
            break
    return (names | ZOO_KEYS) - LAUNCHER_KEYS
