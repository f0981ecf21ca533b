"""Registry of this project's algorithms, by the name their zips carry."""

from __future__ import annotations

from stable_baselines3 import DDPG, DQN, PPO

from sb3_swarm.lia_maddpg import LIA_MADDPG
from sb3_swarm.linda_qmix import LINDA_QMIX
from sb3_swarm.maac import LIA_MAAC, MAAC
from sb3_swarm.mappo import LIA_MAPPO, MAPPO
from sb3_swarm.qmix import QMIX

PROJECT_ALGORITHMS: dict[str, type] = {"lia_maddpg": LIA_MADDPG, "mappo": MAPPO, "lia_mappo": LIA_MAPPO,
                                       "qmix": QMIX, "linda_qmix": LINDA_QMIX,
                                       "maac": MAAC, "lia_maac": LIA_MAAC,
                                       # SB3's own, trained on a flat MLP (zoo_configs/*_mlp rows)
                                       "dqn_mlp": DQN, "ppo_mlp": PPO, "ddpg_mlp": DDPG}
