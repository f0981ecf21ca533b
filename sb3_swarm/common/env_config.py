"""The :class:`SwarmConfig` behind a swarm VecEnv, checked for the algorithm that gets it."""

from __future__ import annotations

from sb3_swarm.envs.config import SwarmConfig

ACTION_MEANING = {"discrete": "one task index per robot", "continuous": "per-task scores"}


def swarm_config_of(env, algo: str, action_type: str | None = None) -> SwarmConfig:
    """The SwarmConfig of a swarm VecEnv (``make_swarm_vec_env``), or a clear error.

    Parameters
    ----------
    env
        The VecEnv given to ``algo``.
    algo
        The algorithm's name, for the message.
    action_type
        The action type ``algo`` needs (``None``: either).
    """
    try:
        config = env.get_attr("config", [0])[0]
    except (AttributeError, IndexError, TypeError):
        config = None
    if not isinstance(config, SwarmConfig):
        raise ValueError(f"{algo} needs a swarm VecEnv built by make_swarm_vec_env "
                         "(its sub-envs must expose a SwarmConfig as `config`)")
    if action_type is not None and config.action_type != action_type:
        raise ValueError(f"{algo} needs action_type={action_type!r} ({ACTION_MEANING[action_type]}); "
                         f"the env has action_type={config.action_type!r}")
    if env.num_envs % config.n_robots:
        raise ValueError(f"{algo}: the VecEnv has {env.num_envs} sub-envs, not a multiple of "
                         f"n_robots={config.n_robots}")
    return config
