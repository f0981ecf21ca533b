"""Registry of this project's algorithms, by the name their zips carry."""

from __future__ import annotations

from sb3_swarm.lia_maddpg import LIA_MADDPG
from sb3_swarm.linda_qmix import LINDA_QMIX
from sb3_swarm.maac import LIA_MAAC, MAAC
from sb3_swarm.mappo import LIA_MAPPO, MAPPO
from sb3_swarm.qmix import QMIX

PROJECT_ALGORITHMS: dict[str, type] = {"lia_maddpg": LIA_MADDPG, "mappo": MAPPO, "lia_mappo": LIA_MAPPO,
                                       "qmix": QMIX, "linda_qmix": LINDA_QMIX,
                                       "maac": MAAC, "lia_maac": LIA_MAAC}
