"""Interpretability plots of the paper's section 4.4: initial allocations, trajectories,
unfinished robots and overfull tasks, and two methods side by side on one scenario."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from sb3_swarm.envs.config import SwarmConfig
from sb3_swarm.envs.render import task_colors
from sb3_swarm.envs.world import WorldSnapshot
from sb3_swarm.visuals.recording import check_backend, check_output_path, make_world, resolve_policy

KINDS = ("initial", "trajectories", "both")
UNFINISHED_COLOR = "red"


def _new_figure(figsize: tuple[float, float], rows: int, cols: int, pyplot: bool):
    """A figure and its (rows, cols) axes; through pyplot (shown in notebooks) or a bare
    Agg figure that touches no global state."""
    if pyplot:
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(rows, cols, figsize=figsize, squeeze=False)
        return fig, axes
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    return fig, fig.subplots(rows, cols, squeeze=False)


def collect_snapshots(policy: Any, config: SwarmConfig, seed: int, backend: str = "numpy",
                      max_steps: int | None = None,
                      world_kwargs: dict[str, Any] | None = None) -> list[WorldSnapshot]:
    """Run ``policy`` (a method name or policy object) on scenario ``seed``; return the
    snapshot after the reset and after every step."""
    check_backend(backend)
    policy, run_config, _ = resolve_policy(policy, config)
    world = make_world(run_config, backend, **(world_kwargs or {}))
    try:
        world.reset(seed)
        policy.reset(seed)
        snapshots = [world.snapshot()]
        limit = run_config.max_cycles if max_steps is None else max_steps
        while not world.done and world.step_count < limit:
            obs = world.observe() if policy.needs_obs else None
            world.step(policy.act(world, obs))
            snapshots.append(world.snapshot())
    finally:
        if hasattr(world, "close"):
            world.close()
    return snapshots


def snapshot_metrics(snapshot: WorldSnapshot, field_size: float) -> dict[str, float]:
    """Utility, bound share, unfinished robots and overfull bindings of one snapshot."""
    target = np.maximum(np.asarray(snapshot.robot_target), 0)
    chosen = np.asarray(snapshot.reward)[np.arange(len(target)), target]
    utility = np.where(snapshot.paid, chosen, 0.0) - np.asarray(snapshot.robot_path) / field_size
    bound = np.asarray(snapshot.robot_bound)
    return {"utility": float(utility.sum()), "bound_rate": float(bound.mean()),
            "unfinished": int((~bound).sum()),
            "overfull_bindings": int((bound & ~np.asarray(snapshot.paid)).sum()), "step": snapshot.step}


def _colors01(n_tasks: int) -> np.ndarray:
    return task_colors(n_tasks).astype(float) / 255.0


def _draw_field(ax, field_size: float) -> None:
    ax.set_xlim(0, field_size)
    ax.set_ylim(0, field_size)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def _draw_initial(ax, snapshots: Sequence[WorldSnapshot], field_size: float, d_bind: float) -> None:
    from matplotlib.collections import LineCollection

    start = snapshots[0]
    chosen = snapshots[1] if len(snapshots) > 1 else snapshots[0]
    colors = _colors01(len(start.task_pos))
    target = np.asarray(chosen.robot_target)
    has = target >= 0
    robots = np.asarray(start.robot_pos)
    tasks = np.asarray(start.task_pos)
    if has.any():
        segments = np.stack([robots[has], tasks[target[has]]], axis=1)
        ax.add_collection(LineCollection(segments, colors=colors[target[has]], linewidths=0.7, alpha=0.55))
    robot_colors = np.where(has[:, None], colors[np.maximum(target, 0)], 0.55)
    ax.scatter(robots[:, 0], robots[:, 1], s=12, c=robot_colors, edgecolors="none", zorder=3)
    demand = np.bincount(target[has], minlength=len(tasks))
    capacity = np.asarray(start.capacity)
    for j, (x, y) in enumerate(tasks):
        ax.add_patch(_circle((x, y), d_bind, colors[j], alpha=0.18))
        over = demand[j] > capacity[j]
        ax.scatter([x], [y], marker="s", s=70, color=colors[j], edgecolors="black" if over else "none",
                   linewidths=1.5, zorder=4)
        ax.annotate(f"{demand[j]}/{capacity[j]}", (x, y), xytext=(6, 6), textcoords="offset points",
                    fontsize=7, color="black", fontweight="bold" if over else "normal", zorder=5)
    ax.set_title("initial allocation (chosen / capacity per task)", fontsize=9)


def _circle(center, radius, color, alpha=1.0, fill=True, **kwargs):
    from matplotlib.patches import Circle

    edge = kwargs.pop("edgecolor", "none")
    return Circle(center, radius, facecolor=color if fill else "none", edgecolor=edge, alpha=alpha, **kwargs)


def _draw_trajectories(ax, snapshots: Sequence[WorldSnapshot], field_size: float, d_bind: float) -> None:
    from matplotlib.collections import LineCollection

    last = snapshots[-1]
    colors = _colors01(len(last.task_pos))
    pos = np.stack([np.asarray(s.robot_pos) for s in snapshots])  # (T, N, 2)
    if len(snapshots) > 1:
        targets = np.stack([np.asarray(s.robot_target) for s in snapshots[1:]])  # (T-1, N)
        segments = np.stack([pos[:-1], pos[1:]], axis=2).reshape(-1, 2, 2)  # step-major
        seg_colors = colors[np.maximum(targets, 0).reshape(-1)]
        moved = np.any(segments[:, 0] != segments[:, 1], axis=1)
        ax.add_collection(LineCollection(segments[moved], colors=seg_colors[moved], linewidths=0.8,
                                         alpha=0.8))
        task_paths = np.stack([np.asarray(s.task_pos) for s in snapshots])  # (T, M, 2)
        for j in range(task_paths.shape[1]):
            ax.plot(task_paths[:, j, 0], task_paths[:, j, 1], ls=":", lw=1.0, color=colors[j])
    final = pos[-1]
    bound = np.asarray(last.robot_bound)
    target = np.asarray(last.robot_target)
    robot_colors = np.where((target >= 0)[:, None], colors[np.maximum(target, 0)], 0.55)
    ax.scatter(final[:, 0], final[:, 1], s=10, c=robot_colors, edgecolors="none", zorder=3)
    if (~bound).any():
        ax.scatter(final[~bound, 0], final[~bound, 1], s=40, facecolors="none",
                   edgecolors=UNFINISHED_COLOR, linewidths=1.0, zorder=4, label="unfinished robot")
    tasks = np.asarray(last.task_pos)
    task_bound, capacity = np.asarray(last.task_bound), np.asarray(last.capacity)
    for j, (x, y) in enumerate(tasks):
        full = task_bound[j] >= capacity[j]
        ax.add_patch(_circle((x, y), d_bind, colors[j], alpha=0.18))
        ax.scatter([x], [y], marker="s", s=70, color=(0.63, 0.63, 0.63) if full else colors[j],
                   edgecolors="black", linewidths=0.6, zorder=5)
        if task_bound[j] > capacity[j]:
            ax.add_patch(_circle((x, y), 2.5 * d_bind, "black", fill=False, edgecolor="black",
                                 linewidth=1.6, linestyle="--", zorder=6))
            ax.annotate(f"overfull {task_bound[j]}/{capacity[j]}", (x, y), xytext=(8, -14),
                        textcoords="offset points", fontsize=7, zorder=7)
    if (~bound).any():
        ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    ax.set_title(f"trajectories to step {last.step} (red: unfinished, grey: full task)", fontsize=9)


def plot_allocation(snapshots: Sequence[WorldSnapshot], config: SwarmConfig | None = None, *,
                    kind: str = "both", axes: Any = None, title: str | None = None,
                    out: str | os.PathLike | None = None):
    """Draw one episode's allocation from its snapshots (:func:`collect_snapshots`).

    Parameters
    ----------
    snapshots
        ``world.snapshot()`` after the reset and after each step (at least the first).
    config
        The scenario's config (field size and binding distance; default 1000 m / 30 m).
    kind
        ``"initial"``: each robot joined to the task it chose first, with each task's
        demand against its capacity; ``"trajectories"``: the robots' paths coloured by
        their target at each step, task paths dotted, unfinished robots circled in red,
        full tasks grey and overfull tasks circled; ``"both"``: the two panels.
    axes
        Matplotlib axes to draw into (one, or two for ``"both"``); default a new figure.
    title
        Figure title (suptitle).
    out
        Save the figure there (``.png``, ``.pdf`` or ``.svg``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if kind not in KINDS:
        raise ValueError(f"kind={kind!r}: must be one of {KINDS}")
    snapshots = list(snapshots)
    if not snapshots:
        raise ValueError("snapshots is empty: give at least the snapshot after reset")
    path = check_output_path(out, (".png", ".pdf", ".svg")) if out is not None else None
    field_size = config.field_size if config is not None else 1000.0
    d_bind = config.d_bind if config is not None else 30.0
    panels = ["initial", "trajectories"] if kind == "both" else [kind]
    if axes is None:
        fig, axes = _new_figure((5.2 * len(panels), 5.2), 1, len(panels), pyplot=True)
        axes = list(axes[0])
    else:
        axes = list(np.atleast_1d(axes))
        if len(axes) != len(panels):
            raise ValueError(f"kind={kind!r} needs {len(panels)} axes, got {len(axes)}")
        fig = axes[0].figure
    for ax, panel in zip(axes, panels):
        _draw_field(ax, field_size)
        if panel == "initial":
            _draw_initial(ax, snapshots, field_size, d_bind)
        else:
            _draw_trajectories(ax, snapshots, field_size, d_bind)
    if title:
        fig.suptitle(title, fontsize=10)
    if path is not None:
        fig.savefig(path, dpi=120, bbox_inches="tight")
    return fig


def plot_side_by_side(method_a: Any, method_b: Any, config: SwarmConfig, seed: int,
                      out_png: str | os.PathLike, backend: str = "numpy", max_steps: int | None = None,
                      world_kwargs: dict[str, Any] | None = None) -> dict[str, dict[str, float]]:
    """Two methods on the same scenario: for each, its initial allocation and trajectories.

    Parameters
    ----------
    method_a, method_b
        Method names (``"greedy"``, a model zip, ``+pi`` ...), policy objects, or
        ``(label, policy)`` pairs.
    config, seed
        The scenario.
    out_png
        Where the figure goes (``.png``, ``.pdf`` or ``.svg``); checked before anything runs.
    backend, max_steps, world_kwargs
        As in :func:`collect_snapshots` (``max_steps`` compares both "after the same step").

    Returns
    -------
    dict
        Label -> metrics at the last drawn step (utility, bound_rate, unfinished,
        overfull_bindings, step).
    """
    check_backend(backend)
    path = check_output_path(out_png, (".png", ".pdf", ".svg"))
    resolved = []
    for k, method in enumerate((method_a, method_b)):
        label, policy = method if isinstance(method, tuple) else (None, method)
        policy, run_config, name = resolve_policy(policy, config)
        name = label or name
        if any(name == other for other, _, _ in resolved):
            name = f"{name} ({'ab'[k]})"
        resolved.append((name, policy, run_config))
    runs = [(name, collect_snapshots(policy, run_config, seed, backend, max_steps, world_kwargs))
            for name, policy, run_config in resolved]
    fig, axes = _new_figure((10.4, 10.8), 2, 2, pyplot=False)
    results = {}
    for row, (name, snaps) in enumerate(runs):
        metrics = snapshot_metrics(snaps[-1], config.field_size)
        results[name] = metrics
        plot_allocation(snaps, config, kind="both", axes=axes[row])
        axes[row][0].set_ylabel(f"{name}\nU = {metrics['utility']:.2f}, bound {metrics['bound_rate']:.0%}, "
                                f"overfull {metrics['overfull_bindings']}", fontsize=9)
    fig.suptitle(f"N={config.n_robots}, M={config.n_tasks}, seed {seed}, {backend} backend", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return results
