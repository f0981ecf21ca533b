"""Optuna search spaces of this project's algorithms for ``sb3-swarm train -optimize``.

Each sampler has rl_zoo3's signature ``(trial, n_actions, n_envs, additional_args) -> kwargs``;
:data:`sb3_swarm.algorithms.ALGORITHMS` names each algorithm's. Only ``trial`` is touched, so
this module imports no Optuna.
"""

from __future__ import annotations

from typing import Any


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
