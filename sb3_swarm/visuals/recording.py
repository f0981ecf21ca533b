"""Record an episode of any swarm policy as a GIF or MP4 (numpy raster or PyBullet render)."""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from sb3_swarm.envs.backends import BACKENDS, check_backend, make_world  # noqa: F401
from sb3_swarm.envs.config import SwarmConfig
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.storage.files import move_into_place, temporary_sibling
from sb3_swarm.visuals.frames import field_picture, labelled_frame, status_line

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
    """(size, size, 3) uint8 picture of the field: PyBullet's TinyRenderer for a PyBullet
    world, else the numpy raster (with a margin, so that tasks at the edge are whole)."""
    return field_picture(world, size)


def method_title(name: str, config: SwarmConfig, short: bool = True) -> str:
    """``name on N30-M5 (30 robots, 5 tasks)``, a model path shortened (``short``) as in
    ``summary.md``."""
    from sb3_swarm.evaluation.report import short_names

    shown = short_names([name])[name] if short else name
    return (f"{shown} on N{config.n_robots}-M{config.n_tasks} "
            f"({config.n_robots} robots, {config.n_tasks} tasks)")


class _VideoWriter:
    """Frames streamed to a hidden file beside ``path``, moved into place on success."""

    def __init__(self, path: Path, fps: float) -> None:
        self.path = path
        self.tmp = temporary_sibling(path, suffix=f".partial{path.suffix}")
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
        move_into_place(self.tmp, self.path)

    def abort(self) -> None:
        try:
            self._file.close()
        except Exception:
            pass
        self.tmp.unlink(missing_ok=True)


def _check_video_arguments(out: str | os.PathLike, fps: float, max_steps: int | None,
                           episodes: int | None) -> Path:
    """The checked output path of :func:`record_episode`; ``ValueError`` / ``OSError`` /
    ``ImportError`` for arguments it cannot record with."""
    path = check_output_path(out, VIDEO_SUFFIXES)
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps={fps!r}: must be a positive number")
    if max_steps is not None and (not isinstance(max_steps, (int, np.integer)) or max_steps < 0):
        raise ValueError(f"max_steps={max_steps!r}: must be None or an integer >= 0")
    if episodes is None and max_steps is None:
        raise ValueError("episodes=None records until max_steps: give max_steps")
    if episodes is not None and (not isinstance(episodes, (int, np.integer)) or episodes < 1):
        raise ValueError(f"episodes={episodes!r}: must be None or an integer >= 1")
    if path.suffix.lower() == ".mp4":
        try:
            import imageio_ffmpeg

            imageio_ffmpeg.get_ffmpeg_exe()
        except (ImportError, RuntimeError) as error:
            raise ImportError(f"writing {path} needs imageio-ffmpeg: pip install imageio-ffmpeg "
                              f"({error})") from error
    return path


def record_episode(policy: Any, config: SwarmConfig, seed: int, backend: str = "numpy",
                   out: str | os.PathLike = "run.gif", fps: float = 10, progress: bool = True,
                   max_steps: int | None = None, size: int = 480,
                   world_kwargs: dict[str, Any] | None = None, labels: bool = True,
                   episodes: int | None = 1, name: str | None = None) -> dict[str, Any]:
    """Run ``policy`` on scenario ``seed`` and write every step as a frame of a GIF or MP4.

    Parameters
    ----------
    policy
        A method name (``"greedy"``, ``"oracle"``, a model zip, ``+pi`` ...) or a
        :class:`~sb3_swarm.heuristics.SwarmPolicy`.
    config
        The scenario's :class:`SwarmConfig`.
    seed
        Scenario seed (further episodes: ``seed + 1``, ``seed + 2`` ...).
    backend
        ``"numpy"``: the numpy world drawn by the numpy raster; ``"pybullet"``: the PyBullet
        world drawn by PyBullet's TinyRenderer.
    out
        ``.gif`` (imageio / Pillow) or ``.mp4`` (imageio's FFMPEG plugin, from imageio-ffmpeg).
        A missing folder is created; the file appears only when complete.
    fps
        Frames (decision steps) per second of the video.
    progress
        Show progress (a bar on a terminal, plain lines elsewhere).
    max_steps
        Stop after this many steps in all (default: at the end of the episodes).
    size
        Side of the field in px for the numpy raster (the PyBullet world has its own
        ``image_size``).
    world_kwargs
        Keywords of :class:`~sb3_swarm.envs.pybullet_world.PyBulletSwarmWorld`
        (``accel_limit``, ``collisions``, ``physics_hz`` ...).
    labels
        Frame the field with a title (method, scale, scenario), a status line (step, utility
        so far, robots bound) and a legend; ``False``: the bare field.
    episodes
        Episodes to record one after the other (``None``: until ``max_steps``).
    name
        The method's name in the title (default: the method, a model path shortened).

    Returns
    -------
    dict
        ``path``, ``frames``, ``steps`` (in all), ``utility`` and ``bound_rate`` (of the last
        episode), ``episodes`` (``seed``, ``steps``, ``utility``, ``bound_rate`` of each).

    Raises
    ------
    ValueError
        Bad backend, file suffix, fps, max_steps or episodes, before anything runs.
    OSError
        ``out`` cannot be written, before anything runs.
    """
    check_backend(backend)
    path = _check_video_arguments(out, fps, max_steps, episodes)
    policy, run_config, method = resolve_policy(policy, config)
    world = make_world(run_config, backend, **(world_kwargs or {}))
    title = method_title(method, config) if name is None else method_title(name, config, short=False)
    budget = (episodes or 1) * run_config.max_cycles if max_steps is None else max_steps
    writer = None
    try:
        writer = _VideoWriter(path, fps)
        bar = None
        if progress:
            from sb3_swarm.evaluation.progress import Progress

            bar = Progress(budget, f"[render] {path.name}: steps", unit="step")
        frame = _framer(world, size, title if labels else None)
        done, steps = _play(world, policy, int(seed), episodes, budget,
                            lambda k: writer.append(frame(k)), bar)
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
    return {"path": path, "frames": writer.frames, "steps": steps, "utility": done[-1]["utility"],
            "bound_rate": done[-1]["bound_rate"], "episodes": done}


def _framer(world: SwarmWorld, size: int, title: str | None):
    """``frame(scenario)``: the world's picture, labelled with ``title`` (``None``: bare)."""
    cfg = world.config

    def frame(scenario: int) -> np.ndarray:
        picture = render_world(world, size)
        if title is None:
            return picture
        status = status_line(world.snapshot(), cfg.max_cycles, cfg.field_size)
        return labelled_frame(picture, f"{title}, scenario {scenario}", status,
                              physics=hasattr(world, "render_rgb"), n_tasks=cfg.n_tasks)

    return frame


def _play(world: SwarmWorld, policy: Any, seed: int, episodes: int | None, budget: int,
          show, bar) -> tuple[list[dict[str, Any]], int]:
    """Episodes from scenario ``seed`` on, ``show(scenario)`` after the reset and every step,
    until ``episodes`` are done or ``budget`` steps in all; each episode's results, the steps."""
    done: list[dict[str, Any]] = []
    steps = 0
    while episodes is None or len(done) < episodes:
        scenario = seed + len(done)
        world.reset(scenario)
        policy.reset(scenario)
        show(scenario)
        while not world.done and steps < budget:
            world.step(policy.act(world, world.observe() if policy.needs_obs else None))
            show(scenario)
            steps += 1
            if bar is not None:
                bar.update()
        done.append({"seed": scenario, "steps": world.step_count,
                     "utility": float(world.utility().sum()),
                     "bound_rate": float(world.robot_bound.mean())})
        if steps >= budget:
            break
    return done, steps
