"""A fast top-down numpy raster of a world snapshot (``render_mode="rgb_array"``)."""

from __future__ import annotations

import numpy as np

PALETTE = np.array([
    [230, 25, 75], [60, 180, 75], [0, 130, 200], [245, 130, 48], [145, 30, 180],
    [70, 240, 240], [240, 50, 230], [210, 245, 60], [250, 190, 212], [0, 128, 128],
    [220, 190, 255], [170, 110, 40], [128, 0, 0], [170, 255, 195], [128, 128, 0],
], dtype=np.uint8)
FREE_COLOR = np.array([90, 90, 90], dtype=np.uint8)


def task_colors(n_tasks: int) -> np.ndarray:
    """(n_tasks, 3) uint8 colours, the same task always the same colour."""
    return PALETTE[np.arange(n_tasks) % len(PALETTE)]


def _stamp(frame: np.ndarray, pixels: np.ndarray, colors: np.ndarray, radius: int,
           disc: bool = False) -> None:
    size = frame.shape[0]
    offsets = np.arange(-radius, radius + 1)
    dy, dx = np.meshgrid(offsets, offsets, indexing="ij")
    keep = (dx**2 + dy**2 <= radius**2) if disc else np.ones_like(dx, dtype=bool)
    dy, dx = dy[keep], dx[keep]
    ys = np.clip(pixels[:, None, 1] + dy[None], 0, size - 1)
    xs = np.clip(pixels[:, None, 0] + dx[None], 0, size - 1)
    frame[ys, xs] = colors[:, None, :]


def render_frame(snapshot, field_size: float, d_bind: float, size: int = 480) -> np.ndarray:
    """(size, size, 3) uint8 picture: tasks as squares with their binding disc, robots as dots
    in the colour of their target (grey before the first choice), bound robots outlined dark."""
    frame = np.full((size, size, 3), 255, dtype=np.uint8)
    scale = (size - 1) / field_size

    def to_pixels(points: np.ndarray) -> np.ndarray:
        xy = np.clip(np.round(points * scale).astype(int), 0, size - 1)
        xy[:, 1] = size - 1 - xy[:, 1]
        return xy

    colors = task_colors(len(snapshot.task_pos))
    task_px = to_pixels(np.asarray(snapshot.task_pos))
    halo = (colors.astype(np.int32) + 3 * 255) // 4
    _stamp(frame, task_px, halo.astype(np.uint8), max(int(d_bind * scale), 2), disc=True)
    full = snapshot.task_bound >= snapshot.capacity
    task_fill = np.where(full[:, None], np.array([160, 160, 160], np.uint8), colors)
    _stamp(frame, task_px, task_fill.astype(np.uint8), 6)
    robot_px = to_pixels(np.asarray(snapshot.robot_pos))
    target = np.asarray(snapshot.robot_target)
    robot_colors = np.where((target >= 0)[:, None], colors[np.maximum(target, 0)], FREE_COLOR)
    bound = np.asarray(snapshot.robot_bound)
    if bound.any():
        _stamp(frame, robot_px[bound], np.zeros((int(bound.sum()), 3), np.uint8), 4, disc=True)
    _stamp(frame, robot_px, robot_colors.astype(np.uint8), 3, disc=True)
    return frame
