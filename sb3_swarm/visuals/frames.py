"""Labelled video frames: the field with a margin, a header saying what is shown, a legend.

A frame readable on its own: the method and scale in the title, the step, the utility so
far and the robots bound in a status line, and a legend of what the marks mean.
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np

from sb3_swarm.envs.render import FREE_COLOR, render_frame, task_colors
from sb3_swarm.envs.world import SwarmWorld, WorldSnapshot

BLOCK = 16  # frame sides are multiples of this (what video encoders need)
TEXT = (30, 30, 30)
BORDER = (170, 170, 170)


@lru_cache(maxsize=8)
def _font(px: int):
    from PIL import ImageFont

    return ImageFont.load_default(size=px)


def field_picture(world: SwarmWorld, size: int = 480) -> np.ndarray:
    """(size, size, 3) uint8 top-down picture of the field.

    PyBullet's TinyRenderer for a PyBullet world; else the numpy raster, drawn with a margin
    of one binding radius (and the field's border) so that tasks at the edge are whole.
    """
    if hasattr(world, "render_rgb"):
        return world.render_rgb()
    cfg = world.config
    snap = world.snapshot()
    margin = cfg.d_bind + 0.01 * cfg.field_size
    shifted = dataclasses.replace(snap, robot_pos=np.asarray(snap.robot_pos) + margin,
                                  task_pos=np.asarray(snap.task_pos) + margin)
    span = cfg.field_size + 2 * margin
    frame = render_frame(shifted, span, cfg.d_bind, size=size)
    low = int(round(margin * (size - 1) / span))
    high = size - 1 - low
    border = np.zeros(frame.shape[:2], dtype=bool)
    border[low:high + 1, [low, high]] = True
    border[[low, high], low:high + 1] = True
    frame[border & (frame == 255).all(axis=-1)] = BORDER  # under what is drawn on the field
    return frame


def status_line(snapshot: WorldSnapshot, max_cycles: int, field_size: float) -> str:
    """``step k/K · utility U · bound b/N`` of a snapshot (U: the utility so far)."""
    target = np.maximum(np.asarray(snapshot.robot_target), 0)
    chosen = np.asarray(snapshot.reward)[np.arange(len(target)), target]
    utility = float((np.where(snapshot.paid, chosen, 0.0)
                     - np.asarray(snapshot.robot_path) / field_size).sum())
    bound = np.asarray(snapshot.robot_bound)
    return (f"step {snapshot.step}/{max_cycles} · utility {utility:+.2f} · "
            f"bound {int(bound.sum())}/{bound.size}")


def _legend_items(physics: bool, n_tasks: int) -> list[tuple[str, str, tuple[int, int, int]]]:
    """(mark, text, colour): ``square`` a task, ``disc`` its binding range, ``dot`` a robot."""
    first = tuple(int(c) for c in task_colors(max(n_tasks, 1))[0])
    halo = tuple((c + 3 * 255) // 4 for c in first)
    return [("square", "task", first), ("disc", "binding range", halo),
            ("square", "full task", (160, 160, 160)),
            ("dot", "robot: colour of its task", first),
            ("dot", "no task yet", tuple(int(c) for c in FREE_COLOR)),
            ("ring" if not physics else "dot", "bound" if not physics else "bound (darker)",
             tuple(c * 3 // 5 for c in first) if physics else first)]


def _draw_mark(draw, kind: str, x: int, y: int, r: int, color) -> None:
    if kind == "square":
        draw.rectangle([x - r, y - r, x + r, y + r], fill=color)
    elif kind == "disc":
        draw.ellipse([x - r - 2, y - r - 2, x + r + 2, y + r + 2], fill=color)
    elif kind == "ring":
        draw.ellipse([x - r, y - r, x + r, y + r], fill=(0, 0, 0))
        draw.ellipse([x - r + 2, y - r + 2, x + r - 2, y + r - 2], fill=color)
    else:
        draw.ellipse([x - r + 1, y - r + 1, x + r - 1, y + r - 1], fill=color)


def _legend_rows(draw, items, width: int, font, px: int) -> list[list[tuple]]:
    rows, row, used = [], [], 0
    for item in items:
        need = 2 * px + int(draw.textlength(item[1], font=font)) + px
        if row and used + need > width - px:
            rows.append(row)
            row, used = [], 0
        row.append((item, used))
        used += need
    return rows + [row] if row else rows


def labelled_frame(picture: np.ndarray, title: str, status: str, physics: bool = False,
                   n_tasks: int = 1) -> np.ndarray:
    """``picture`` under a title and a status line, above a legend; uint8 RGB whose sides are
    multiples of 16."""
    from PIL import Image, ImageDraw

    width = picture.shape[1]
    px = max(10, width // 34)
    font, bold = _font(px), _font(px + 2)
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    rows = _legend_rows(probe, _legend_items(physics, n_tasks), width, font, px)
    header = int(2.9 * px) + 8
    legend = int(1.6 * px) * len(rows) + px // 2
    height = -(-(header + picture.shape[0] + legend) // BLOCK) * BLOCK
    canvas_width = -(-width // BLOCK) * BLOCK
    image = Image.new("RGB", (canvas_width, height), (255, 255, 255))
    image.paste(Image.fromarray(picture), ((canvas_width - width) // 2, header))
    draw = ImageDraw.Draw(image)
    draw.text((px // 2, 3), title, fill=TEXT, font=bold)
    draw.text((px // 2, 6 + int(1.4 * px)), status, fill=TEXT, font=font)
    top = header + picture.shape[0] + px // 4
    for k, row in enumerate(rows):
        y = top + int(1.6 * px) * k + px // 2 + 1
        for (kind, text, color), x in row:
            _draw_mark(draw, kind, px // 2 + x + px // 2, y, max(px // 3, 3), color)
            draw.text((px // 2 + x + int(1.5 * px), y - px // 2 - 1), text, fill=TEXT, font=font)
    return np.asarray(image)
