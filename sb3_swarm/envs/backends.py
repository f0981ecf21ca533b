"""World backends: the numpy world and the PyBullet one, behind one constructor."""

from __future__ import annotations

from typing import Any

from sb3_swarm.envs.config import SwarmConfig
from sb3_swarm.envs.world import SwarmWorld

BACKENDS = ("numpy", "pybullet")


def check_backend(backend: Any) -> str:
    """``backend`` if it is ``"numpy"`` or ``"pybullet"``, else a ``ValueError`` naming it."""
    if not isinstance(backend, str) or backend not in BACKENDS:
        raise ValueError(f"backend={backend!r}: must be one of {BACKENDS}")
    return backend


def make_world(config: SwarmConfig, backend: str = "numpy", **world_kwargs: Any) -> SwarmWorld:
    """A world of ``backend`` (PyBullet keywords such as ``accel_limit`` pass through)."""
    check_backend(backend)
    if backend == "pybullet":
        from sb3_swarm.envs.pybullet_world import PyBulletSwarmWorld

        return PyBulletSwarmWorld(config, **world_kwargs)
    if world_kwargs:
        raise ValueError(f"{sorted(world_kwargs)} need backend='pybullet'")
    return SwarmWorld(config)
