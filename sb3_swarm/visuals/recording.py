"""Record an episode of any swarm policy as a GIF or MP4 (numpy raster or PyBullet render)."""

from __future__ import annotations

import math
import os
import tempfile
import uuid
from pathlib import Path
from typing import Any

import numpy as np

from sb3_swarm.envs.backends import BACKENDS, check_backend, make_world  # noqa: F401
from sb3_swarm.envs.config import SwarmConfig
from sb3_swarm.envs.render import render_frame
from sb3_swarm.envs.world import SwarmWorld

VIDEO_SUFFIXES = (".gif", ".mp4")


def check_output_path(out: str | os.PathLike, suffixes: tuple[str, ...]) -> Path:
    """Check that ``out`` has one of ``suffixes`` and can be written; create its folder.

    Raises ``ValueError`` for a wrong suffix and ``OSError`` (naming the path) when the
    file cannot be written there; nothing is left behind by the check.
    """
    try:
        path = Path(out)
    except TypeError:
        raise ValueError(f"out={out!r}: must be a file path") from None
    if path.is_dir():
        raise IsADirectoryError(f"cannot write {path}: it is a directory")
    if path.suffix.lower() not in suffixes:
        raise ValueError(f"out={str(path)!r}: the file name must end in one of {suffixes}")
    folder = path.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=f".{path.name}.", suffix=".probe"):
            pass
    except OSError as error:
        raise type(error)(f"cannot write {path}: {error.strerror or error}") from error
    if path.exists() and not os.access(path, os.W_OK):
        raise PermissionError(f"cannot write {path}: the file is read-only")
    return path


def resolve_policy(policy: Any, config: SwarmConfig) -> tuple[Any, SwarmConfig, str]:
    """``(policy, run_config, name)`` for a method name (see ``evaluate``) or a policy object."""
    if isinstance(policy, str):
        from sb3_swarm.evaluation.methods import resolve_method

        resolved, run_config = resolve_method(policy, config)
        return resolved, run_config, policy
    if not (hasattr(policy, "act") and hasattr(policy, "reset")):
        raise ValueError(f"policy={policy!r}: give a method name or an object with reset(seed) and "
                         f"act(world, obs)")
    return policy, config, type(policy).__name__


def render_world(world: SwarmWorld, size: int = 480) -> np.ndarray:
    """(size, size, 3) uint8 picture: PyBullet's TinyRenderer for a PyBullet world, else the
    numpy raster."""
    if hasattr(world, "render_rgb"):
        return world.render_rgb()
    cfg = world.config
    return render_frame(world.snapshot(), cfg.field_size, cfg.d_bind, size=size)


class _VideoWriter:
    """Frames streamed to a hidden file beside ``path``, moved into place on success."""

    def __init__(self, path: Path, fps: float) -> None:
        self.path = path
        # a hidden sibling (same folder: os.replace is atomic), created with the usual umask
        self.tmp = path.parent / f".{path.stem}.{os.getpid()}-{uuid.uuid4().hex[:8]}.partial{path.suffix}"
        self.tmp.touch(exist_ok=False)
        self.frames = 0
        if path.suffix.lower() == ".gif":
            import imageio.v3 as iio

            self._file = iio.imopen(self.tmp, "w", plugin="pillow", extension=".gif")
            self._duration = max(int(round(1000.0 / fps)), 10)  # ms per frame
            self._gif = True
        else:
            import imageio.v2 as iio2

            self._file = iio2.get_writer(self.tmp, format="FFMPEG", mode="I", fps=fps, codec="libx264",
                                         pixelformat="yuv420p", macro_block_size=16)
            self._gif = False

    def append(self, frame: np.ndarray) -> None:
        if self._gif:
            self._file.write(frame, duration=self._duration, loop=0)
        else:
            self._file.append_data(frame)
        self.frames += 1

    def finish(self) -> None:
        self._file.close()
        os.replace(self.tmp, self.path)

    def abort(self) -> None:
        try:
            self._file.close()
        except Exception:
            pass
        self.tmp.unlink(missing_ok=True)


def record_episode(policy: Any, config: SwarmConfig, seed: int, backend: str = "numpy",
                   out: str | os.PathLike = "run.gif", fps: float = 10, progress: bool = True,
                   max_steps: int | None = None, size: int = 480,
                   world_kwargs: dict[str, Any] | None = None) -> dict[str, Any]:
    """Run ``policy`` on scenario ``seed`` and write every step as a frame of a GIF or MP4.

    Parameters
    ----------
    policy
        A method name (``"greedy"``, ``"oracle"``, a model zip, ``+pi`` ...) or a
        :class:`~sb3_swarm.heuristics.SwarmPolicy`.
    config
        The scenario's :class:`SwarmConfig`.
    seed
        Scenario seed.
    backend
        ``"numpy"``: the numpy world drawn by the numpy raster; ``"pybullet"``: the PyBullet
        world drawn by PyBullet's TinyRenderer.
    out
        ``.gif`` (imageio / Pillow) or ``.mp4`` (imageio's FFMPEG plugin, from imageio-ffmpeg).
        A missing folder is created; the file appears only when complete.
    fps
        Frames (decision steps) per second of the video.
    progress
        Show a progress bar.
    max_steps
        Stop after this many steps (default: the end of the episode).
    size
        Frame side in px for the numpy raster (the PyBullet world has its own ``image_size``).
    world_kwargs
        Keywords of :class:`~sb3_swarm.envs.pybullet_world.PyBulletSwarmWorld`
        (``accel_limit``, ``collisions``, ``physics_hz`` ...).

    Returns
    -------
    dict
        ``path``, ``frames``, ``steps``, ``utility``, ``bound_rate``.

    Raises
    ------
    ValueError
        Bad backend, file suffix, fps or max_steps, before anything runs.
    OSError
        ``out`` cannot be written, before anything runs.
    """
    check_backend(backend)
    path = check_output_path(out, VIDEO_SUFFIXES)
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps={fps!r}: must be a positive number")
    if max_steps is not None and (not isinstance(max_steps, (int, np.integer)) or max_steps < 0):
        raise ValueError(f"max_steps={max_steps!r}: must be None or an integer >= 0")
    if path.suffix.lower() == ".mp4":
        try:
            import imageio_ffmpeg

            imageio_ffmpeg.get_ffmpeg_exe()
        except (ImportError, RuntimeError) as error:
            raise ImportError(f"writing {path} needs imageio-ffmpeg: pip install imageio-ffmpeg "
                              f"({error})") from error
    policy, run_config, _ = resolve_policy(policy, config)
    world = make_world(run_config, backend, **(world_kwargs or {}))
    writer = None
    try:
        world.reset(seed)
        policy.reset(seed)
        writer = _VideoWriter(path, fps)
        writer.append(render_world(world, size))
        limit = run_config.max_cycles if max_steps is None else min(max_steps, run_config.max_cycles)
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=limit, desc=f"recording {path.name}", unit="step")
        while not world.done and world.step_count < limit:
            obs = world.observe() if policy.needs_obs else None
            world.step(policy.act(world, obs))
            writer.append(render_world(world, size))
            if bar is not None:
                bar.update(1)
        if bar is not None:
            bar.close()
        writer.finish()
    except BaseException:
        if writer is not None:
            writer.abort()
        raise
    finally:
        if hasattr(world, "close"):
            world.close()
    return {"path": path, "frames": writer.frames, "steps": world.step_count,
            "utility": float(world.utility().sum()), "bound_rate": float(world.robot_bound.mean())}
