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

from sb3_swarm.common.errors import SwarmError
from sb3_swarm.envs.config import ACTION_TYPES
from sb3_swarm.zoo.samplers import sample_lia_maddpg_params, sample_maac_params, sample_mappo_params

#: An Optuna sampler in rl_zoo3's signature: ``(trial, n_actions, n_envs, additional_args) -> kwargs``.
Sampler = Callable[[Any, int, int, dict], dict[str, Any]]


class UnknownAlgorithmError(SwarmError, ValueError):
    """A name that is not in :data:`ALGORITHMS`; the message lists the known ones."""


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


def _builtin() -> dict[str, Algorithm]:
    from stable_baselines3 import DDPG, DQN, PPO

    from sb3_swarm.lia_maddpg import LIA_MADDPG
    from sb3_swarm.linda_qmix import LINDA_QMIX
    from sb3_swarm.maac import LIA_MAAC, MAAC
    from sb3_swarm.mappo import LIA_MAPPO, MAPPO
    from sb3_swarm.qmix import QMIX

    entries = [
        Algorithm("lia_maddpg", LIA_MADDPG, "continuous", sample_lia_maddpg_params),
        # MADDPG is LIA_MADDPG with critic_input: joint (zoo_configs/maddpg.yml sets it)
        Algorithm("maddpg", LIA_MADDPG, "continuous", sample_lia_maddpg_params),
        Algorithm("mappo", MAPPO, "discrete", sample_mappo_params),
        Algorithm("lia_mappo", LIA_MAPPO, "discrete", sample_mappo_params),
        Algorithm("qmix", QMIX, "discrete"),
        Algorithm("linda_qmix", LINDA_QMIX, "discrete"),
        Algorithm("maac", MAAC, "discrete", sample_maac_params),
        Algorithm("lia_maac", LIA_MAAC, "discrete", sample_maac_params),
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
        raise UnknownAlgorithmError(f"unknown algorithm {name!r}; known: {', '.join(sorted(ALGORITHMS))}")
    return ALGORITHMS[name]


def register_algorithm(name: str, cls: type, action_type: str, sampler: Sampler | None = None) -> None:
    """Make ``--algo name`` train ``cls`` on the swarm env with ``action_type`` actions."""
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
