"""Videos and interpretability plots (sb3_swarm.visuals)."""

import imageio.v2 as iio2
import imageio.v3 as iio
import numpy as np
import pytest

from sb3_swarm.envs import make_config
from sb3_swarm.heuristics import GreedyPolicy
from sb3_swarm.visuals import collect_snapshots, plot_allocation, plot_side_by_side, record_episode


@pytest.fixture
def cfg():
    return make_config(n_robots=10, n_tasks=3, max_cycles=40)


@pytest.mark.parametrize("backend", ["numpy", "pybullet"])
def test_gif_written(cfg, tmp_path, backend):
    if backend == "pybullet":
        pytest.importorskip("pybullet")
    out = tmp_path / "run.gif"
    result = record_episode("greedy", cfg, seed=0, backend=backend, out=out, max_steps=6, progress=False)
    assert result["path"] == out and out.is_file()
    frames = iio.imread(out, index=None)
    assert frames.shape[0] == result["frames"] == 7
    height, width = frames.shape[1:3]
    assert width == 480 and height > 480 and height % 16 == 0  # the field, a header, a legend
    assert not np.array_equal(frames[0], frames[-1])
    assert list(tmp_path.iterdir()) == [out]  # no temporary file left behind
    bare = record_episode("greedy", cfg, seed=0, backend=backend, out=tmp_path / "bare.gif",
                          max_steps=2, progress=False, labels=False)
    assert iio.imread(bare["path"], index=None).shape[1:3] == (480, 480)


def test_every_frame_is_labelled(cfg, tmp_path):
    """The header changes with the step and the utility; the legend stays; the GIF's last
    status line reports the episode's utility."""
    from sb3_swarm.envs import SwarmWorld
    from sb3_swarm.visuals.frames import status_line

    result = record_episode("greedy", cfg, seed=0, out=tmp_path / "run.gif", max_steps=6,
                            progress=False, size=320)
    frames = iio.imread(result["path"], index=None)
    header, legend = slice(0, 30), slice(-20, None)
    assert not np.array_equal(frames[0][header], frames[-1][header])
    assert np.array_equal(frames[0][legend], frames[-1][legend])
    assert (frames[0][header] < 100).any() and (frames[0][legend] < 100).any()  # text drawn
    world = SwarmWorld(cfg)
    world.reset(0)
    policy = GreedyPolicy()
    policy.reset(0)
    while not world.done:
        world.step(policy.act(world, None))
    line = status_line(world.snapshot(), cfg.max_cycles, cfg.field_size)
    assert line.startswith(f"step {world.step_count}/{cfg.max_cycles}")
    assert f"utility {world.utility().sum():+.2f}" in line
    assert f"bound {int(world.robot_bound.sum())}/{cfg.n_robots}" in line


def test_tasks_at_the_edge_are_drawn_whole(cfg):
    import dataclasses

    from sb3_swarm.envs import SwarmWorld
    from sb3_swarm.envs.render import task_colors
    from sb3_swarm.visuals.frames import field_picture

    world = SwarmWorld(cfg)
    world.reset(0)
    snap = world.snapshot()
    corner = dataclasses.replace(snap, task_pos=np.array([[0.0, 0.0], [500.0, 500.0], [500, 600]]),
                                 robot_pos=np.full_like(snap.robot_pos, 500.0))

    class _Corner:
        config = cfg

        def snapshot(self):
            return corner

    picture = field_picture(_Corner(), size=480)
    color = task_colors(3)[0]
    assert (picture == color).all(axis=-1).sum() == 13 * 13  # the whole square, none cut off


def test_mp4_written(cfg, tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / "sub" / "run.mp4"  # a missing folder is created
    result = record_episode(GreedyPolicy(), cfg, seed=1, out=out, fps=5, max_steps=4, progress=False)
    assert out.is_file() and out.stat().st_size > 0
    reader = iio2.get_reader(out, format="FFMPEG")
    assert reader.count_frames() == result["frames"] == 5
    width, height = reader.get_meta_data()["size"]
    assert width == 480 and height > 480
    reader.close()


def test_pybullet_mp4(cfg, tmp_path):
    pytest.importorskip("pybullet")
    pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / "run.mp4"
    record_episode("greedy", cfg, seed=0, backend="pybullet", out=out, max_steps=3, progress=False,
                   world_kwargs={"accel_limit": 1.0})
    assert out.stat().st_size > 0


def test_bad_backend_raises_before_running(cfg, tmp_path):
    out = tmp_path / "run.gif"
    with pytest.raises(ValueError, match="backend"):
        record_episode("greedy", cfg, seed=0, backend="mujoco", out=out, progress=False)
    assert not out.exists()
    with pytest.raises(ValueError, match="backend"):
        collect_snapshots("greedy", cfg, 0, backend="gpu")


def test_unwritable_output_raises_before_running(cfg, tmp_path, monkeypatch):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    ran = []
    monkeypatch.setattr(GreedyPolicy, "reset", lambda self, seed: ran.append(seed))
    with pytest.raises(OSError, match="a_file"):
        record_episode("greedy", cfg, seed=0, out=blocker / "run.gif", progress=False)
    with pytest.raises(OSError, match="is a directory"):
        record_episode("greedy", cfg, seed=0, out=tmp_path, progress=False)
    (tmp_path / "dir.gif").mkdir()
    with pytest.raises(OSError, match="dir.gif"):
        record_episode("greedy", cfg, seed=0, out=tmp_path / "dir.gif", progress=False)
    with pytest.raises(ValueError, match="run.avi"):
        record_episode("greedy", cfg, seed=0, out=tmp_path / "run.avi", progress=False)
    with pytest.raises(ValueError, match="fps"):
        record_episode("greedy", cfg, seed=0, out=tmp_path / "run.gif", fps=0, progress=False)
    with pytest.raises(OSError, match="a_file"):
        plot_side_by_side("greedy", "oracle", cfg, 0, blocker / "side.png")
    assert ran == []  # nothing was simulated


def test_plot_allocation(cfg, tmp_path):
    snapshots = collect_snapshots("greedy", cfg, 0, max_steps=8)
    assert len(snapshots) == 9 and snapshots[-1].step == 8
    out = tmp_path / "alloc.png"
    fig = plot_allocation(snapshots, cfg, out=out, title="greedy")
    assert out.stat().st_size > 0 and len(fig.axes) == 2
    import matplotlib.pyplot as plt

    fig2, ax = plt.subplots()
    plot_allocation(snapshots, cfg, kind="trajectories", axes=ax)
    # unfinished robots are highlighted (8 steps are too few to bind everyone)
    assert any(c.get_label() == "unfinished robot" for c in ax.collections)
    with pytest.raises(ValueError, match="kind"):
        plot_allocation(snapshots, kind="paths")
    plt.close("all")


def test_plot_marks_overfull_tasks(tmp_path):
    # six robots, six tasks of capacity ceil(6 / 6) = 1, and every robot chases task 0
    cfg = make_config(n_robots=6, n_tasks=6, max_cycles=150)
    snapshots = collect_snapshots(_AllOnZero(), cfg, 0)
    last = snapshots[-1]
    assert last.task_bound[0] > last.capacity[0]
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    plot_allocation(snapshots, cfg, kind="trajectories", axes=ax)
    assert any("overfull" in t.get_text() for t in ax.texts)
    plt.close("all")


class _AllOnZero:
    needs_obs = False
    reward_mode = "paper"

    def reset(self, seed):
        pass

    def act(self, world, obs):
        return np.zeros(world.n_robots, dtype=np.int64)


def test_side_by_side(cfg, tmp_path):
    out = tmp_path / "side.png"
    results = plot_side_by_side("greedy", ("all on task 0", _AllOnZero()), cfg, seed=2, out_png=out,
                                max_steps=30)
    assert out.stat().st_size > 0
    assert set(results) == {"greedy", "all on task 0"}
    assert all(metrics["step"] == 30 for metrics in results.values())
    for metrics in results.values():
        assert {"utility", "bound_rate", "unfinished", "overfull_bindings", "step"} <= set(metrics)
