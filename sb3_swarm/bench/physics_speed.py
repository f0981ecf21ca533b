"""Speed of the PyBullet backend: decision steps per second and render frames per second.

Run ``python -m sb3_swarm.bench.physics_speed``. Each figure comes with its peer measured in
the same run: the numpy world's steps per second and the numpy raster's frames per second.
"""

from __future__ import annotations

import functools
import time
from typing import Any

from sb3_swarm.envs.config import make_config
from sb3_swarm.envs.render import render_frame
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.heuristics import GreedyPolicy

#: Scales measured by default: (n_robots, n_tasks), as the N30-M5 and N300-M10 presets.
DEFAULT_SCALES = ((30, 5), (300, 10))


def _steps_per_second(world: SwarmWorld, steps: int, seed: int) -> float:
    """Decision steps per second of ``world.step`` under greedy choices (choices not timed)."""
    policy = GreedyPolicy()
    world.reset(seed)
    elapsed, done = 0.0, 0
    while done < steps:
        if world.done:
            seed += 1
            world.reset(seed)
        choices = policy.act(world, None)
        start = time.perf_counter()
        world.step(choices)
        elapsed += time.perf_counter() - start
        done += 1
    return done / elapsed


def _raster(world: SwarmWorld) -> Any:
    cfg = world.config
    return render_frame(world.snapshot(), cfg.field_size, cfg.d_bind)


def _frames_per_second(render, frames: int) -> float:
    render()  # warm-up (first frame builds caches)
    start = time.perf_counter()
    for _ in range(frames):
        render()
    return frames / (time.perf_counter() - start)


def physics_benchmark(scales: tuple[tuple[int, int], ...] = DEFAULT_SCALES, steps: int = 30,
                      render_frames: int = 20, physics_hz: float = 20, seed: int = 0,
                      verbose: bool = True) -> list[dict[str, Any]]:
    """Measure the PyBullet backend headless, with greedy choices, at each scale.

    Parameters
    ----------
    scales
        ``(n_robots, n_tasks)`` pairs.
    steps
        Decision steps timed per scale (from the start of an episode, when every robot is
        free: the costliest steps).
    render_frames
        Frames timed per renderer (480 x 480).
    physics_hz
        Physics rate of the PyBullet world (``tau * physics_hz`` substeps per decision).
    seed
        First scenario seed.
    verbose
        Print one line per figure.

    Returns
    -------
    list of dict
        Per scale: ``n_robots``, ``n_tasks``, ``substeps``, ``pybullet_steps_per_s``,
        ``numpy_steps_per_s``, ``step_ratio`` (PyBullet / numpy), ``pybullet_robot_steps_per_s``,
        ``render_fps`` (TinyRenderer), ``raster_fps`` (numpy raster), ``render_ratio``.
    """
    from sb3_swarm.envs.pybullet_world import PyBulletSwarmWorld

    results = []
    for n_robots, n_tasks in scales:
        config = make_config(n_robots=n_robots, n_tasks=n_tasks)
        world = PyBulletSwarmWorld(config, physics_hz=physics_hz)
        try:
            pb_sps = _steps_per_second(world, steps, seed)
            world.reset(seed)
            policy = GreedyPolicy()
            for _ in range(10):  # a few steps in: robots coloured, some bound
                world.step(policy.act(world, None))
            render_fps = _frames_per_second(world.render_rgb, render_frames)
            substeps = world.substeps
        finally:
            world.close()
        np_world = SwarmWorld(config)
        np_sps = _steps_per_second(np_world, max(steps, 200), seed)
        np_world.reset(seed)
        for _ in range(10):
            np_world.step(GreedyPolicy().act(np_world, None))
        raster_fps = _frames_per_second(functools.partial(_raster, np_world), max(render_frames, 50))
        row = {"n_robots": n_robots, "n_tasks": n_tasks, "substeps": substeps,
               "physics_hz": float(physics_hz), "pybullet_steps_per_s": pb_sps,
               "pybullet_robot_steps_per_s": pb_sps * n_robots, "numpy_steps_per_s": np_sps,
               "step_ratio": pb_sps / np_sps, "render_fps": render_fps, "raster_fps": raster_fps,
               "render_ratio": render_fps / raster_fps}
        results.append(row)
        if verbose:
            print(f"physics N={n_robots} M={n_tasks}: {pb_sps:.1f} decision steps/s "
                  f"({substeps} substeps at {physics_hz:g} Hz; {pb_sps * n_robots:,.0f} robot-steps/s); "
                  f"numpy world {np_sps:,.0f} steps/s; ratio {pb_sps / np_sps:.4f}")
            print(f"render N={n_robots} M={n_tasks} 480x480: TinyRenderer {render_fps:.1f} fps; "
                  f"numpy raster {raster_fps:.1f} fps; ratio {render_fps / raster_fps:.3f}")
    return results


if __name__ == "__main__":
    physics_benchmark()
