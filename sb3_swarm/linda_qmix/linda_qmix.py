"""LINDA_QMIX: QMIX whose robots build awareness of their alpha nearest neighbours."""

from __future__ import annotations

from typing import ClassVar

from stable_baselines3.common.policies import BasePolicy

from sb3_swarm.linda_qmix.policies import LINDAPolicy
from sb3_swarm.qmix import QMIX


class LINDA_QMIX(QMIX):
    """LINDA (Cao et al. 2021) on QMIX, restricted to each robot's ``alpha`` nearest
    neighbours so that it stays usable at N = 90 and beyond.

    The algorithm is :class:`~sb3_swarm.qmix.QMIX`'s, with the awareness KL of
    :class:`~sb3_swarm.linda_qmix.policies.LINDAPolicy` added to the TD loss. LINDA's own
    hyperparameters are policy arguments (``policy_kwargs``: ``awareness_dim``,
    ``awareness_hidden``, ``kl_coefficient``); the constructor is QMIX's.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": LINDAPolicy}
    algo_name: ClassVar[str] = "linda_qmix"
    policy: LINDAPolicy
