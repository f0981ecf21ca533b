"""Smoke test of the env speed benchmark: it runs and reports positive rates (no timing asserts)."""

import math

from sb3_swarm.bench.env_speed import format_table, run_env_benchmark


def test_env_benchmark_quick():
    rows = run_env_benchmark(sizes=(10,), quick=True)
    assert {(row["level"], row["variant"]) for row in rows} == {
        ("world", "step+observe"), ("pettingzoo", "lean"), ("pettingzoo", "full"),
        ("vec_env", "lean"), ("vec_env", "full")}
    for row in rows:
        assert row["n_robots"] == 10
        assert math.isfinite(row["robot_steps_per_s"]) and row["robot_steps_per_s"] > 0
        assert row["ms_per_step"] > 0
        assert row["reference_robot_steps_per_s"] > 0 and row["ratio"] > 0
        assert row["floor"] is None and row["meets_floor"] is None  # floors apply at N=30 / 300
    table = format_table(rows)
    assert table.count("\n") == len(rows) + 1


def test_env_benchmark_skips_mpe_above_cap():
    rows = run_env_benchmark(sizes=(10,), quick=True, steps=3, repeats=1, mpe_max_robots=5)
    pettingzoo = [row for row in rows if row["level"] == "pettingzoo"]
    assert pettingzoo and all(row["ratio"] is None and "skipped" in row["reference"]
                              for row in pettingzoo)
    assert all(row["robot_steps_per_s"] > 0 for row in rows)


def test_learner_benchmark_quick():
    from sb3_swarm.bench.learner_speed import format_learner_table, run_learner_benchmark

    rows = run_learner_benchmark(scales=("N6-M2", "N8-M2"), algos=("lia_maddpg", "lia_mappo", "qmix"),
                                 steps=2, rollout_steps=150)
    assert [(r["algo"], r["scale"]) for r in rows] == [
        ("lia_maddpg", "N6-M2"), ("lia_mappo", "N6-M2"), ("qmix", "N6-M2"),
        ("lia_maddpg", "N8-M2"), ("lia_mappo", "N8-M2"), ("qmix", "N8-M2")]
    for row in rows:
        assert row["steps_per_s"] > 0 and row["world_steps_per_s"] > 0
        assert math.isclose(row["vs_world"], row["steps_per_s"] / row["world_steps_per_s"])
    assert all(r["cost_growth"] == 1.0 for r in rows[:3])
    assert format_learner_table(rows).count("\n") == len(rows) + 1
