"""Videos and interpretability plots of swarm episodes (numpy raster or PyBullet render)."""

from sb3_swarm.visuals.plots import collect_snapshots, plot_allocation, plot_side_by_side, snapshot_metrics
from sb3_swarm.visuals.recording import record_episode, render_world

__all__ = ["collect_snapshots", "plot_allocation", "plot_side_by_side", "record_episode", "render_world",
           "snapshot_metrics"]
